#include "scenarios/skin_patches.h"

#include <cmath>

#include "assets/fuselage_shape.h"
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
// both sides, the textured static-port areas (around the ports: X 5.75–6.22, Z 3.15–3.30), below
// door 1, the belly, aft skin. The side patches sit on the lower half of the fuselage (120° from
// the crown, about 1 m below the axis), where the scanner on its pantograph (≤ 3.1 m) reaches
// them at the 0.7 m standoff with a small incidence, as in the Air-Cobot hangar tests (§4.4).
const std::vector<PatchDecl>& Decls() {
  static const std::vector<PatchDecl> k = {
      {"radome", 1.2, -120.0},          {"radome_lower", 1.4, 180.0},
      {"nose_left", 3.0, -120.0},       {"nose_right", 3.0, 120.0},
      {"static_port_area_left", 6.0, -110.0}, {"static_port_area_right", 6.0, 110.0},
      {"forward_left", 7.5, -120.0},    {"forward_right", 7.5, 120.0},
      {"door1_lower_left", 5.04, -125.0}, {"belly_forward", 8.0, 180.0},
      {"aft_left", 25.0, -120.0},       {"aft_right", 25.0, 120.0},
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
  // The exact outer mould line the generator and the scanner use (assets/fuselage_shape.h):
  // its phi is the declared angle (0 top, +90 starboard).
  const FuselageShape shape(p);
  const double phi = decl->angle_deg * kDegToRad;
  const Eigen::Vector3d c = shape.Point(decl->x, phi);
  const Eigen::Vector3d n = shape.Normal(decl->x, phi);
  Eigen::Vector3d dPdx, dPdphi;
  shape.Tangents(decl->x, phi, &dPdx, &dPdphi);
  const Eigen::Vector3d tu = (dPdx - dPdx.dot(n) * n).normalized();
  const Eigen::Vector3d tv = n.cross(tu).normalized();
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
