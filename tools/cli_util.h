#pragma once
/// @file Helpers shared by the sub-commands: building the aircraft from CLI options, JSON output.

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "assets/a320.h"

namespace preflight::cli {

/// Options that select the world: the built-in A320 (--state ITEM=STATE repeatable,
/// --height-offset, --tessellation) or an external model (--model FILE --catalog FILE,
/// --model-scale, --y-up).
struct WorldOptions {
  std::vector<std::string> states;  ///< "oxygen_bay=open:open_angle_deg=5"
  double height_offset_m = 0.0;
  int tessellation = 1;
  std::string model_path;    ///< external mesh (glTF/OBJ/STL/PLY/AC3D ...), with catalog_path
  std::string catalog_path;  ///< external catalog JSON
  double model_scale = 1.0;  ///< file units -> metres (0.001 for a CAD in millimetres)
  bool y_up = false;         ///< the file is Y-up (glTF convention): rotate to Z-up

  void Add(CLI::App* cmd, bool with_states = true);
  /// Parsed item states. @throws InputError naming the bad argument and valid choices.
  ItemStates ParseStates() const;
  A320Params Params() const;
  /// The selected aircraft: external when --model is given, else the built-in A320.
  /// @throws InputError for bad options or files.
  Aircraft Load() const;
  /// The selected catalog: --catalog FILE when given, else the built-in one.
  Catalog LoadCatalog() const;
};

/// Prints `text` to stdout (with a trailing newline when missing).
void PrintOut(const std::string& text);

/// A number as a user reads it in an error ("1e+308", "0.5").
std::string Shown(double v);

/// --out checked before any work (issue 24: an existing file as --out was refused only after the
/// render). @throws InputError for the filesystem root or an existing non-folder, and for a
/// folder that holds `input` (the command's input file, when given).
void CheckOutFolder(const std::string& out, const std::string& input = "");

/// CLI11 check of a --seed argument: digits only, within 64 bits (issue 24: "-1" wrapped to 2^64−1).
CLI::Validator SeedValidator();

}  // namespace preflight::cli
