#include "assets/a320.h"

#include <cmath>
#include <algorithm>
#include <set>

#include "assets/a320_internal.h"
#include "sim/error.h"
#include "sim/frames.h"

namespace preflight {
namespace a320 {

const std::vector<ItemDecl>& BuiltinItems() {
  // Port side = left = -Y (A: X aft, Y starboard, Z up).
  static const std::vector<ItemDecl> kItems = {
      {"radome_latch_left", ItemType::kRadomeLatch},
      {"radome_latch_right", ItemType::kRadomeLatch},
      {"pitot_left_fwd", ItemType::kPitotProbe},
      {"pitot_left_aft", ItemType::kPitotProbe},
      {"pitot_right_fwd", ItemType::kPitotProbe},
      {"pitot_right_aft", ItemType::kPitotProbe},
      {"aoa_left", ItemType::kAoaProbe},
      {"aoa_right", ItemType::kAoaProbe},
      {"oxygen_bay", ItemType::kOxygenBay},
      {"oxygen_indicator", ItemType::kOxygenIndicator},
      {"static_port_left_fwd", ItemType::kStaticPort},
      {"static_port_left_aft", ItemType::kStaticPort},
      {"static_port_right_fwd", ItemType::kStaticPort},
      {"static_port_right_aft", ItemType::kStaticPort},
      {"air_inlet_vent_left", ItemType::kAirInletVent},
      {"air_inlet_vent_right", ItemType::kAirInletVent},
      {"engine_left", ItemType::kEngine},
      {"engine_right", ItemType::kEngine},
      {"tyre_nose_left", ItemType::kTyre},
      {"tyre_nose_right", ItemType::kTyre},
      {"tyre_main_left_outer", ItemType::kTyre},
      {"tyre_main_left_inner", ItemType::kTyre},
      {"tyre_main_right_inner", ItemType::kTyre},
      {"tyre_main_right_outer", ItemType::kTyre},
      {"chock_nose", ItemType::kWheelChock},
      {"chock_main_left", ItemType::kWheelChock},
      {"chock_main_right", ItemType::kWheelChock},
  };
  return kItems;
}

}  // namespace a320

ItemType BuiltinItemType(const std::string& item_id) {
  std::string valid;
  for (const auto& d : a320::BuiltinItems()) {
    if (item_id == d.id) return d.type;
    valid += (valid.empty() ? "" : ", ") + std::string(d.id);
  }
  throw InputError("unknown item '" + item_id + "' (valid: " + valid + ")");
}

bool A320Params::IsValid(std::string* error) const {
  auto bad = [&](const std::string& key, double v, const std::string& valid) {
    if (error) *error = "aircraft parameter '" + key + "' = " + std::to_string(v) + " is invalid (valid: " + valid + ")";
    return false;
  };
  if (!(height_offset >= -0.5 && height_offset <= 0.5)) return bad("height_offset_m", height_offset, "-0.5 .. 0.5");
  if (tessellation < 1 || tessellation > 3) return bad("tessellation", tessellation, "1, 2 or 3");
  if (!(length > 20 && length < 60)) return bad("length_m", length, "20 .. 60");
  if (!(fuselage_width > 2 && fuselage_width < 7)) return bad("fuselage_width_m", fuselage_width, "2 .. 7");
  if (!(fuselage_height > 2 && fuselage_height < 7)) return bad("fuselage_height_m", fuselage_height, "2 .. 7");
  if (fan_blades < 8 || fan_blades > 60) return bad("fan_blades", fan_blades, "8 .. 60");
  return true;
}

namespace {

// Checkpoint design (thesis §2.7): the robot faces along the fuselage (heading 0 = facing aft,
// +X_A, or pi = facing forward) wherever possible, since rotating the robot worsens localization;
// items are then reached by panning. Each item is inspected from 3–6 m (camera to item).
// Positions derive from the same parameters as the mesh. Stations that look at chocks on the
// ground stand far enough back (≥ 3.8 m horizontally) to keep the tilt above the camera's −20°
// limit. On the right side the robot walks back toward the nose (heading 180°) and pans to look
// aft where needed (engine face, front of the right main gear) instead of turning around.
std::vector<Checkpoint> DesignCheckpoints(const A320Params& p) {
  const double hw = 0.5 * p.fuselage_width;
  const double main_x = p.nose_gear_x + p.wheelbase;
  const double main_y = 0.5 * p.main_gear_track;
  const double side = hw + 3.2;  // lateral stand-off for skin items on the forward fuselage
  std::vector<Checkpoint> cps;
  auto add = [&](const std::string& id, double x, double y, double heading_deg, std::vector<std::string> items,
                 const std::string& note) {
    cps.push_back(Checkpoint{id, x, y, heading_deg * kDegToRad, std::move(items), note});
  };
  add("P1", -3.6, 0.0, 0.0, {"radome_latch_left", "radome_latch_right"},
      "in front of the nose, facing aft: radome latches (thesis P10)");
  add("P2", 3.6, -side, 0.0, {"pitot_left_fwd", "pitot_left_aft", "aoa_left"},
      "forward left fuselage, facing aft: Pitot and AOA probes");
  add("P3", 4.4, -(hw + 2.6), 0.0, {"oxygen_bay", "oxygen_indicator", "pitot_left_fwd", "pitot_left_aft"},
      "forward left fuselage, facing aft: oxygen bay door and discharge indicator");
  add("P4", 5.9, -side, 0.0, {"static_port_left_fwd", "static_port_left_aft", "air_inlet_vent_left"},
      "left static ports and air inlet vent, facing aft");
  add("P5", p.nose_gear_x - 4.2, -2.0, 0.0, {"tyre_nose_left", "tyre_nose_right", "chock_nose"},
      "ahead of the nose gear, left of the axis, facing aft: nose tyres and chock");
  add("P6", p.fan_face_x - 4.2, -p.engine_y, 0.0, {"engine_left"},
      "in front of the left engine, facing aft (thesis P3)");
  add("P7", main_x - 5.0, -main_y - 0.5, 0.0,
      {"tyre_main_left_outer", "tyre_main_left_inner", "chock_main_left"},
      "ahead of the left main gear, facing aft (thesis P12)");
  add("P8", main_x + 4.3, -main_y - 0.5, 180.0, {"tyre_main_left_outer", "tyre_main_left_inner"},
      "behind the left main gear, facing forward (thesis P12')");
  add("P9", main_x + 4.3, main_y + 0.5, 180.0, {"tyre_main_right_outer", "tyre_main_right_inner"},
      "behind the right main gear, facing forward");
  add("P10", main_x - 5.0, main_y + 0.5, 180.0,
      {"tyre_main_right_outer", "tyre_main_right_inner", "chock_main_right"},
      "ahead of the right main gear, facing forward (walking back toward the nose), panning aft");
  add("P11", p.fan_face_x - 4.2, p.engine_y, 180.0, {"engine_right"},
      "in front of the right engine, facing forward, panning aft to the fan face");
  add("P12", 5.9, side, 180.0, {"static_port_right_fwd", "static_port_right_aft", "air_inlet_vent_right"},
      "right static ports and air inlet vent, facing forward");
  add("P13", 3.6, side, 180.0, {"pitot_right_fwd", "pitot_right_aft", "aoa_right"},
      "forward right fuselage, facing forward: Pitot and AOA probes");
  add("P14", p.nose_gear_x - 4.2, 2.0, 180.0, {"tyre_nose_right", "tyre_nose_left", "chock_nose"},
      "ahead of the nose gear, right of the axis, facing forward");
  return cps;
}

// Zoom that makes an item of `size` span `fraction` of the image width at `distance`, for a
// camera whose wide-end HFOV is `hfov_wide_deg` and whose focal length is proportional to zoom
// (SPEC §3: 4.7–94 mm, 20×). This is the prior's suggestion; the robot's strategy may refine it.
double SuggestedZoom(double size, double distance, double fraction = 0.3, double hfov_wide_deg = 55.8) {
  const double tan_half_wide = std::tan(0.5 * hfov_wide_deg * kDegToRad);
  const double tan_half = size / (2.0 * fraction * distance);
  double z = tan_half_wide / tan_half;
  z = std::clamp(z, 1.0, 20.0);
  return std::round(z * 2.0) / 2.0;  // half-zoom steps
}

}  // namespace

Aircraft BuildA320(const A320Params& params, const ItemStates& states) {
  std::string err;
  if (!params.IsValid(&err)) throw InputError(err);
  Aircraft ac;
  ac.params = params;
  // Complete and validate the states.
  for (const auto& [id, st] : states) {
    const ItemType t = BuiltinItemType(id);  // throws for unknown ids
    ac.states[id] = MakeItemState(t, st.name, st.params, "item '" + id + "'");
  }
  for (const auto& d : a320::BuiltinItems())
    if (!ac.states.count(d.id)) ac.states[d.id] = NominalState(d.type);

  std::vector<CatalogItem> items;
  a320::BuildContext ctx{params, ac.states, &ac.model, &items, params.height_offset, params.tessellation};
  a320::BuildFuselage(ctx);
  a320::BuildWingsAndTail(ctx);
  a320::BuildEngines(ctx);
  a320::BuildLandingGear(ctx);

  // Order the catalog as BuiltinItems() and check that every item was built exactly once.
  ac.catalog.model_name = "a320-builtin";
  for (const auto& d : a320::BuiltinItems()) {
    int found = 0;
    for (const auto& it : items)
      if (it.id == d.id) {
        if (found++ == 0) ac.catalog.items.push_back(it);
      }
    if (found != 1) {
      throw std::logic_error("A320 generator: item '" + std::string(d.id) + "' built " + std::to_string(found) +
                             " times");
    }
  }
  ac.catalog.checkpoints = DesignCheckpoints(params);
  for (auto& item : ac.catalog.items) {
    for (const auto& cp : ac.catalog.checkpoints)
      for (const auto& id : cp.items)
        if (id == item.id) item.checkpoints.push_back(cp.id);
    if (!item.checkpoints.empty()) {
      const Checkpoint& cp = *ac.catalog.FindCheckpoint(item.checkpoints.front());
      const double d = (item.p_AI - Eigen::Vector3d(cp.x, cp.y, 1.4)).norm();
      item.zoom = SuggestedZoom(item.size_m, d);
    }
  }
  return ac;
}

Catalog BuildA320Catalog(const A320Params& params) { return BuildA320(params).catalog; }

std::vector<Checkpoint> BuiltinCheckpoints(const A320Params& params) { return DesignCheckpoints(params); }

std::vector<std::string> BuiltinItemIds() {
  std::vector<std::string> ids;
  for (const auto& d : a320::BuiltinItems()) ids.push_back(d.id);
  return ids;
}

}  // namespace preflight
