#include "scenarios/skin_patches.h"

#include <cmath>

#include "sim/error.h"
#include "sim/frames.h"

namespace preflight {
namespace {

struct PatchDecl {
  const char* name;
  double x;          // station along X_A, metres
  double angle_deg;  // around the fuselage axis: 0 = top, +90 = starboard (+Y), -90 = port, 180 = belly
};

// Stations picked from SPEC §4 placements: the radome (strong curvature), the forward fuselage
// both sides, the textured static-port areas (X ≈ 5.5–6.5), below door 1, the belly, aft skin.
const std::vector<PatchDecl>& Decls() {
  static const std::vector<PatchDecl> k = {
      {"radome", 1.2, -120.0},          {"radome_lower", 1.4, 180.0},
      {"nose_left", 3.0, -100.0},       {"nose_right", 3.0, 100.0},
      {"static_port_area_left", 6.0, -95.0}, {"static_port_area_right", 6.0, 95.0},
      {"forward_left", 7.5, -90.0},     {"forward_right", 7.5, 90.0},
      {"door1_lower_left", 5.04, -120.0}, {"belly_forward", 8.0, 180.0},
      {"aft_left", 25.0, -90.0},        {"aft_right", 25.0, 90.0},
  };
  return k;
}

}  // namespace

const std::vector<std::string>& SkinPatchNames() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> v;
    for (const auto& d : Decls()) v.push_back(d.name);
    return v;
  }();
  return k;
}

Eigen::Isometry3d SkinPatchFrame(const std::string& name, const A320Params& p) {
  const PatchDecl* decl = nullptr;
  for (const auto& d : Decls())
    if (name == d.name) decl = &d;
  if (!decl) {
    std::string valid;
    for (const auto& n : SkinPatchNames()) valid += (valid.empty() ? "" : ", ") + n;
    throw InputError("unknown skin patch '" + name + "' (valid: " + valid + ")");
  }
  const double a = 0.5 * p.fuselage_width, b = 0.5 * p.fuselage_height;
  // Radome: the cross-section shrinks like a paraboloid towards the nose tip (scale s(x)).
  double s = 1.0, ds_dx = 0.0;
  if (decl->x < p.radome_length + 1.5) {
    const double L = p.radome_length + 1.5;
    s = std::sqrt(std::max(decl->x / L, 1e-3));
    ds_dx = 0.5 / (L * s);
  }
  const double t = decl->angle_deg * kDegToRad;
  const double axis_z = p.fuselage_axis_z + p.height_offset;
  // Ellipse point: angle from the top, towards +Y.
  const Eigen::Vector3d c(decl->x, s * a * std::sin(t), axis_z + s * b * std::cos(t));
  // Tangent around (v) and along (u), then the outward normal.
  Eigen::Vector3d tv(0, s * a * std::cos(t), -s * b * std::sin(t));
  tv.normalize();
  Eigen::Vector3d tu(1, ds_dx * a * std::sin(t), ds_dx * b * std::cos(t));
  tu.normalize();
  Eigen::Vector3d n = tu.cross(tv).normalized();
  if (n.dot(c - Eigen::Vector3d(decl->x, 0, axis_z)) < 0) n = -n;
  tv = n.cross(tu).normalized();
  Eigen::Matrix3d R;
  R.col(0) = tu;
  R.col(1) = tv;
  R.col(2) = n;
  return MakePose(R, c);
}

Eigen::Vector3d SkinPatchPoint(const std::string& name, double u_mm, double v_mm, const A320Params& p) {
  return SkinPatchFrame(name, p) * Eigen::Vector3d(u_mm * 1e-3, v_mm * 1e-3, 0.0);
}

}  // namespace preflight
