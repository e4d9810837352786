#pragma once
/// @file Helpers shared by the sub-commands: building the aircraft from CLI options, JSON output.

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "assets/a320.h"

namespace preflight::cli {

/// Options that select the world: --state ITEM=STATE (repeatable), --height-offset.
struct WorldOptions {
  std::vector<std::string> states;  ///< "oxygen_bay=open:open_angle_deg=5"
  double height_offset_m = 0.0;
  int tessellation = 1;

  void Add(CLI::App* cmd, bool with_states = true);
  /// Parsed item states. @throws InputError naming the bad argument and valid choices.
  ItemStates ParseStates() const;
  A320Params Params() const;
};

/// Prints `text` to stdout (with a trailing newline when missing).
void PrintOut(const std::string& text);

}  // namespace preflight::cli
