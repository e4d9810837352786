#include "assets/items.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "sim/error.h"
#include "sim/frames.h"

namespace preflight {
namespace {

constexpr double kDeg = kDegToRad;
constexpr double kMm = 1e-3;

std::vector<StateSpec> MakeSpecs(ItemType t) {
  switch (t) {
    case ItemType::kOxygenBay:
      return {{"closed_latched", true, "door closed, handle flush", {}},
              {"closed_unlatched", false, "door closed, handle out", {}},
              {"open", false, "door swung open about its forward hinge; a few degrees is 'barely open'",
               {{"open_angle_deg", 0.5, 90.0, 5.0, kDeg, "opening angle about the hinge", {}}}}};
    case ItemType::kOxygenIndicator:
      return {{"intact", true, "green disc in place", {}},
              {"discharged", false, "green disc blown out, dark port visible", {}}};
    case ItemType::kPitotProbe:
      return {{"intact", true, "probe intact, no cover", {}},
              {"broken", false, "a fraction of the tube missing, optionally bent",
               {{"broken_fraction", 0.05, 1.0, 0.5, 1.0, "fraction of the tube length missing", {}},
                {"bend_deg", 0.0, 60.0, 0.0, kDeg, "bend of the remaining tube", {}}}},
              {"covered", false, "red protective cover with flag on the probe", {}}};
    case ItemType::kAoaProbe:
      return {{"nominal", true, "vane aligned", {}}};
    case ItemType::kStaticPort:
      return {{"uncovered", true, "no cover on the static port plate", {}},
              {"covered_type1", false, "rectangular red cover with flag strap", {}},
              {"covered_type2", false, "round red suction-cup cover with flag", {}}};
    case ItemType::kAirInletVent:
      return {{"closed", true, "flap flush with the skin", {}},
              {"open", false, "flap opened inward by an angle (partially open = small angle)",
               {{"open_angle_deg", 1.0, 60.0, 30.0, kDeg, "flap angle", {}}}}};
    case ItemType::kRadomeLatch:
      return {{"latched", true, "latch handle flush", {}},
              {"unlatched", false, "latch handle out",
               {{"handle_angle_deg", 10.0, 90.0, 45.0, kDeg, "handle opening angle", {}}}}};
    case ItemType::kEngine:
      return {{"clear", true, "nothing in the inlet, 36 blades", {}},
              {"foreign_object", false, "an object lodged between the fan blades",
               {{"shape", 0, 3, 0, 1.0, "object shape", {"box", "sphere", "bag", "bottle"}},
                {"angle_deg", 0.0, 360.0, 30.0, kDeg, "angular position on the fan (0 = up, clockwise seen from the front)", {}},
                {"radius_fraction", 0.3, 0.95, 0.65, 1.0, "radial position as a fraction of the fan radius", {}},
                {"size_mm", 30.0, 500.0, 150.0, kMm, "object size", {}}}},
              {"missing_blade", false, "one fan blade missing",
               {{"blade_index", 0, 35, 0, 1.0, "index of the missing blade (0 = top, clockwise seen from the front)", {}}}}};
    case ItemType::kTyre:
      return {{"new", true, "full tread depth on all 4 grooves", {}},
              {"worn", false, "reduced tread depth, possibly only along part of the circumference",
               {{"tread_depth_fraction", 0.0, 0.95, 0.0, 1.0, "remaining groove depth (0 = fully worn, grooves gone)", {}},
                {"wear_start_deg", 0.0, 360.0, 0.0, kDeg, "start of the worn arc (0 = ground contact, forward)", {}},
                {"wear_extent_deg", 10.0, 360.0, 360.0, kDeg, "angular extent of the worn arc", {}}}}};
    case ItemType::kWheelChock:
      return {{"removed", true, "no chock", {}},
              {"in_place", false, "chock against the tyre (defaults: today's chock, in front, touching, square)",
               {{"side", 0, 1, 0, 1.0, "which side of the tyre the chock stands (front = -X, toward the nose)", {"front", "behind"}},
                {"gap_mm", 0.0, 300.0, 0.0, kMm, "gap between the chock's sloped face and the tyre, along X", {}},
                {"yaw_deg", -30.0, 30.0, 0.0, kDeg, "rotation of the chock about the vertical through its centre", {}},
                {"material", 0, 2, 0, 1.0, "chock material (item = the item's own: wood at the nose, yellow rubber at the mains)",
                 {"item", "wood", "yellow_rubber"}}}}};
  }
  return {};
}

std::string ValidStateNames(ItemType t) {
  std::string s;
  for (const auto& spec : StatesOf(t)) s += (s.empty() ? "" : ", ") + spec.name;
  return s;
}

std::string ValidParamNames(const StateSpec& spec) {
  if (spec.params.empty()) return "none";
  std::string s;
  for (const auto& p : spec.params) s += (s.empty() ? "" : ", ") + p.key;
  return s;
}

std::string FormatNumber(double v) {
  std::ostringstream ss;
  ss.precision(12);
  ss << v;
  return ss.str();
}

}  // namespace

std::string ToString(ItemType t) {
  switch (t) {
    case ItemType::kOxygenBay: return "oxygen_bay";
    case ItemType::kOxygenIndicator: return "oxygen_indicator";
    case ItemType::kPitotProbe: return "pitot_probe";
    case ItemType::kAoaProbe: return "aoa_probe";
    case ItemType::kStaticPort: return "static_port";
    case ItemType::kAirInletVent: return "air_inlet_vent";
    case ItemType::kRadomeLatch: return "radome_latch";
    case ItemType::kEngine: return "engine";
    case ItemType::kTyre: return "tyre";
    case ItemType::kWheelChock: return "wheel_chock";
  }
  return "?";
}

std::vector<ItemType> AllItemTypes() {
  return {ItemType::kOxygenBay,   ItemType::kOxygenIndicator, ItemType::kPitotProbe,
          ItemType::kAoaProbe,    ItemType::kStaticPort,      ItemType::kAirInletVent,
          ItemType::kRadomeLatch, ItemType::kEngine,          ItemType::kTyre,
          ItemType::kWheelChock};
}

ItemType ItemTypeFromString(const std::string& s) {
  std::string valid;
  for (ItemType t : AllItemTypes()) {
    if (ToString(t) == s) return t;
    valid += (valid.empty() ? "" : ", ") + ToString(t);
  }
  throw InputError("unknown item type '" + s + "' (valid: " + valid + ")");
}

std::string ToString(Verification v) {
  switch (v) {
    case Verification::kClosedOpen: return "CLOSED/OPEN";
    case Verification::kLatchedUnlatched: return "LATCHED/UNLATCHED";
    case Verification::kClearUnclear: return "CLEAR/UNCLEAR";
    case Verification::kIntactBroken: return "INTACT/BROKEN";
    case Verification::kRemovedInPlace: return "REMOVED/IN PLACE";
    case Verification::kUncoveredCovered: return "UNCOVERED/COVERED";
    case Verification::kUsableUsed: return "USABLE/USED";
    case Verification::kCondition: return "CONDITION";
  }
  return "?";
}

std::string VerificationSlug(Verification v) {
  switch (v) {
    case Verification::kClosedOpen: return "closed_open";
    case Verification::kLatchedUnlatched: return "latched_unlatched";
    case Verification::kClearUnclear: return "clear_unclear";
    case Verification::kIntactBroken: return "intact_broken";
    case Verification::kRemovedInPlace: return "removed_in_place";
    case Verification::kUncoveredCovered: return "uncovered_covered";
    case Verification::kUsableUsed: return "usable_used";
    case Verification::kCondition: return "condition";
  }
  return "?";
}

std::string ToString(Strategy s) {
  switch (s) {
    case Strategy::kImage: return "image";
    case Strategy::kCadImage: return "cad+image";
    case Strategy::kCloud: return "cloud";
  }
  return "?";
}

const std::vector<StateSpec>& StatesOf(ItemType type) {
  static const std::map<ItemType, std::vector<StateSpec>> kSpecs = [] {
    std::map<ItemType, std::vector<StateSpec>> m;
    for (ItemType t : AllItemTypes()) m[t] = MakeSpecs(t);
    return m;
  }();
  return kSpecs.at(type);
}

double ItemState::Si(ItemType type, const std::string& key) const {
  auto it = params.find(key);
  if (it == params.end()) throw std::logic_error("state '" + name + "' has no parameter '" + key + "'");
  for (const auto& spec : StatesOf(type))
    if (spec.name == name)
      for (const auto& p : spec.params)
        if (p.key == key) return it->second * p.si_scale;
  throw std::logic_error("state '" + name + "' of " + preflight::ToString(type) + " has no parameter '" + key + "'");
}

std::string ItemState::Choice(ItemType type, const std::string& key) const {
  for (const auto& spec : StatesOf(type))
    if (spec.name == name)
      for (const auto& p : spec.params)
        if (p.key == key && !p.choices.empty()) return p.choices.at(static_cast<size_t>(params.at(key)));
  throw std::logic_error("state '" + name + "' has no choice parameter '" + key + "'");
}

std::string ItemState::ToString() const {
  // A choice parameter prints its name (shape=bag, as `--state` reads it), not its index. The
  // state names a choice parameter belongs to are unique across item types; if two types ever
  // shared one with different choices, the index is printed.
  auto choice_name = [this](const std::string& key, double v) -> std::string {
    const std::vector<std::string>* names = nullptr;
    for (ItemType t : AllItemTypes())
      for (const auto& spec : StatesOf(t))
        if (spec.name == name)
          for (const auto& p : spec.params)
            if (p.key == key && !p.choices.empty()) {
              if (names && *names != p.choices) return "";
              names = &p.choices;
            }
    const double i = std::round(v);
    if (!names || i != v || i < 0 || i >= static_cast<double>(names->size())) return "";
    return (*names)[static_cast<size_t>(i)];
  };
  std::string s = name;
  char sep = ':';
  for (const auto& [k, v] : params) {
    const std::string c = choice_name(k, v);
    s += sep + k + "=" + (c.empty() ? FormatNumber(v) : c);
    sep = ',';
  }
  return s;
}

ItemState NominalState(ItemType type) { return MakeItemState(type, StatesOf(type).front().name, {}); }

ItemState MakeItemState(ItemType type, const std::string& name, const std::map<std::string, double>& params,
                        const std::string& context) {
  const std::string where = context.empty() ? "" : context + ": ";
  const StateSpec* spec = nullptr;
  for (const auto& s : StatesOf(type))
    if (s.name == name) spec = &s;
  if (!spec) {
    throw InputError(where + "unknown state '" + name + "' for " + ToString(type) + " (valid: " +
                     ValidStateNames(type) + ")");
  }
  ItemState st;
  st.name = name;
  for (const auto& [k, v] : params) {
    const StateParamSpec* ps = nullptr;
    for (const auto& p : spec->params)
      if (p.key == k) ps = &p;
    if (!ps) {
      throw InputError(where + "unknown parameter '" + k + "' for state '" + name + "' of " + ToString(type) +
                       " (valid: " + ValidParamNames(*spec) + ")");
    }
    if (!std::isfinite(v) || v < ps->min_value || v > ps->max_value) {
      throw InputError(where + "parameter '" + k + "' = " + FormatNumber(v) + " is out of range (valid: " +
                       FormatNumber(ps->min_value) + " .. " + FormatNumber(ps->max_value) + ")");
    }
    if (!ps->choices.empty() && std::floor(v) != v) {
      throw InputError(where + "parameter '" + k + "' = " + FormatNumber(v) + " must be a choice index");
    }
    if (ps->key == "blade_index" && std::floor(v) != v) {
      throw InputError(where + "parameter '" + k + "' = " + FormatNumber(v) + " must be an integer");
    }
    st.params[k] = v;
  }
  for (const auto& p : spec->params)
    if (!st.params.count(p.key)) st.params[p.key] = p.default_value;
  return st;
}

ItemState ParseItemState(ItemType type, const std::string& text) {
  const auto colon = text.find(':');
  const std::string name = text.substr(0, colon);
  std::map<std::string, double> params;
  if (colon != std::string::npos) {
    // Resolve the spec first so choice names can be translated.
    const StateSpec* spec = nullptr;
    for (const auto& s : StatesOf(type))
      if (s.name == name) spec = &s;
    if (!spec) MakeItemState(type, name, {});  // throws the unknown-state message
    std::stringstream ss(text.substr(colon + 1));
    std::string kv;
    while (std::getline(ss, kv, ',')) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw InputError("bad state parameter '" + kv + "' in '" + text + "' (expected key=value)");
      }
      const std::string key = kv.substr(0, eq);
      const std::string val = kv.substr(eq + 1);
      const StateParamSpec* ps = nullptr;
      for (const auto& p : spec->params)
        if (p.key == key) ps = &p;
      if (ps && !ps->choices.empty()) {
        bool found = false;
        for (size_t i = 0; i < ps->choices.size(); ++i)
          if (ps->choices[i] == val) {
            params[key] = static_cast<double>(i);
            found = true;
          }
        if (!found) {
          std::string valid;
          for (const auto& c : ps->choices) valid += (valid.empty() ? "" : ", ") + c;
          throw InputError("bad value '" + val + "' for '" + key + "' in '" + text + "' (valid: " + valid + ")");
        }
        continue;
      }
      char* end = nullptr;
      const double v = std::strtod(val.c_str(), &end);
      if (val.empty() || end != val.c_str() + val.size()) {
        throw InputError("bad number '" + val + "' for '" + key + "' in '" + text + "'");
      }
      params[key] = v;
    }
  }
  return MakeItemState(type, name, params, "state '" + text + "'");
}

bool IsRegular(ItemType type, const ItemState& state) {
  for (const auto& s : StatesOf(type))
    if (s.name == state.name) return s.regular;
  return false;
}

}  // namespace preflight
