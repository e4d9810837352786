#include "tools/cli_util.h"

#include <iostream>

#include "sim/error.h"

namespace preflight::cli {

void WorldOptions::Add(CLI::App* cmd, bool with_states) {
  if (with_states) {
    cmd->add_option("--state", states,
                    "Item state, repeatable: ITEM=STATE[:key=value,...] e.g. oxygen_bay=open:open_angle_deg=5 "
                    "(see `preflight catalog` for items and states)");
  }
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

void PrintOut(const std::string& text) {
  std::cout << text;
  if (!text.empty() && text.back() != '\n') std::cout << '\n';
  std::cout.flush();
}

}  // namespace preflight::cli
