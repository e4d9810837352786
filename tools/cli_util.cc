#include "tools/cli_util.h"

#include <filesystem>
#include <iostream>
#include <sstream>

#include "sim/files.h"

#include "assets/external_model.h"
#include "assets/mesh_io.h"
#include "sim/error.h"

namespace preflight::cli {

void WorldOptions::Add(CLI::App* cmd, bool with_states) {
  if (with_states) {
    cmd->add_option("--state", states,
                    "Item state, repeatable: ITEM=STATE[:key=value,...] e.g. oxygen_bay=open:open_angle_deg=5 "
                    "(see `preflight catalog` for items and states)");
  }
  cmd->add_option("--model", model_path, "External model (glTF/GLB, OBJ, STL, PLY, AC3D ...) instead of the built-in A320; needs --catalog");
  cmd->add_option("--catalog", catalog_path, "Catalog JSON of the external model (format of `preflight catalog --json`)");
  cmd->add_option("--model-scale", model_scale, "External model units to metres (0.001 for millimetres)")->default_val(1.0);
  cmd->add_flag("--y-up", y_up, "External model is Y-up (rotate to the Z-up aircraft frame)");
  cmd->add_option("--height-offset", height_offset_m, "Airframe raised (+) / lowered (-) in metres, -0.5..0.5")
      ->default_val(0.0);
  cmd->add_option("--tessellation", tessellation, "Tessellation multiplier 1..3")->default_val(1);
}

ItemStates WorldOptions::ParseStates() const {
  ItemStates out;
  for (const auto& s : states) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == s.size()) {
      throw InputError("--state '" + s + "': expected ITEM=STATE (e.g. oxygen_bay=open)");
    }
    const std::string id = s.substr(0, eq);
    const ItemType type = BuiltinItemType(id);
    try {
      out[id] = ParseItemState(type, s.substr(eq + 1));
    } catch (const InputError& e) {
      throw InputError("--state '" + s + "': " + e.what());
    }
  }
  return out;
}

A320Params WorldOptions::Params() const {
  A320Params p;
  p.height_offset = height_offset_m;
  p.tessellation = tessellation;
  std::string err;
  if (!p.IsValid(&err)) throw InputError(err);
  return p;
}

Aircraft WorldOptions::Load() const {
  if (model_path.empty()) {
    if (!catalog_path.empty()) throw InputError("--catalog '" + catalog_path + "' needs --model FILE (the mesh it describes)");
    return BuildA320(Params(), ParseStates());
  }
  if (catalog_path.empty()) throw InputError("--model '" + model_path + "' needs --catalog FILE (its item catalog)");
  if (!states.empty()) throw InputError("--state applies to the built-in A320 only, not to --model '" + model_path + "'");
  ImportOptions io;
  io.scale = model_scale;
  io.up_axis = y_up ? UpAxis::kY : UpAxis::kZ;
  return LoadExternalAircraft(model_path, catalog_path, io);
}

Catalog WorldOptions::LoadCatalog() const {
  if (!catalog_path.empty() && model_path.empty()) return CatalogFromJson(ReadFile(catalog_path), catalog_path);
  if (!model_path.empty()) return Load().catalog;
  return BuildA320Catalog(Params());
}

std::string Shown(double v) {
  std::ostringstream ss;
  ss.precision(6);
  ss << v;
  return ss.str();
}

void CheckOutFolder(const std::string& out, const std::string& input) {
  const std::filesystem::path p = StagedDir::NormalizedOut(out);
  CheckOutHoldsNoInput(p, {input});
  std::error_code ec;
  if (std::filesystem::exists(p, ec) && !std::filesystem::is_directory(p, ec))
    throw InputError("output path '" + out + "' exists and is not a folder (valid: a new or existing folder)");
}

CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        const bool digits = !v.empty() && v.size() <= 20 && v.find_first_not_of("0123456789") == std::string::npos;
        if (digits && (v.size() < 20 || v <= "18446744073709551615")) return "";
        return "'" + v + "' is not a seed (valid: an integer 0 .. 18446744073709551615)";
      },
      "SEED");
}

void PrintOut(const std::string& text) {
  std::cout << text;
  if (!text.empty() && text.back() != '\n') std::cout << '\n';
  std::cout.flush();
}

}  // namespace preflight::cli
