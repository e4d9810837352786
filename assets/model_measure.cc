#include "assets/model_measure.h"

#include <cmath>
#include <limits>

namespace preflight {

ModelDimensions MeasureAircraft(const Aircraft& ac) {
  ModelDimensions d;
  const Eigen::AlignedBox3d box = ac.model.Bounds();
  if (box.isEmpty()) return d;
  d.length_m = box.sizes().x();
  d.wingspan_m = box.sizes().y();
  d.height_m = box.max().z();

  // Fuselage slice at mid-cabin (between the wing trailing edge and the tail cone: x = 26 m for
  // the A320 proportions is too far aft; 8.5 m ahead of the wing is clean of wings and engines).
  const double x_slice = 0.25 * box.sizes().x() + box.min().x();
  Eigen::AlignedBox3d slice;
  for (const auto& part : ac.model.parts) {
    if (part.name.rfind("fuselage/", 0) != 0) continue;
    for (const auto& p : part.mesh.positions)
      if (std::abs(p.x() - x_slice) < 0.15) slice.extend(p.cast<double>());
  }
  if (!slice.isEmpty()) {
    d.fuselage_width_m = slice.sizes().y();
    d.fuselage_height_m = slice.sizes().z();
    d.fuselage_axis_z_m = slice.center().z();
  }

  // Gear from the tyre catalog entries (their centres of gravity).
  double nose_x = 0, main_x = 0, left_y = 0, right_y = 0;
  int n_nose = 0, n_main = 0, n_left = 0, n_right = 0;
  for (const auto& it : ac.catalog.items) {
    if (it.type != ItemType::kTyre) continue;
    if (it.id.find("nose") != std::string::npos) {
      nose_x += it.p_AI.x();
      ++n_nose;
    } else {
      main_x += it.p_AI.x();
      ++n_main;
      if (it.p_AI.y() < 0) {
        left_y += it.p_AI.y();
        ++n_left;
      } else {
        right_y += it.p_AI.y();
        ++n_right;
      }
    }
  }
  if (n_nose && n_main) {
    d.nose_gear_x_m = nose_x / n_nose;
    d.wheelbase_m = main_x / n_main - d.nose_gear_x_m;
  }
  if (n_left && n_right) d.main_gear_track_m = right_y / n_right - left_y / n_left;
  return d;
}

}  // namespace preflight
