#pragma once
/// @file Named skin patches of the built-in A320: places where the hangar scenario scans the
/// skin (thesis §4.4) and where scenario files may put defects by (u, v) instead of a point in A.
///
/// A patch frame P has its origin on the nominal skin surface, x_P along +X_A projected on the
/// surface (u), y_P around the fuselage (v), z_P the outward normal. The surface is the exact
/// analytic outer mould line (assets/fuselage_shape.h) that generates the skin mesh and the
/// scanner's fine defect geometry, so anchors are exact on the scanned skin (u, v are on the
/// tangent plane: 100 mm away on the 2 m fuselage radius that is 2.5 mm above the skin, which
/// only the projection along the normal removes).

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "assets/a320.h"

namespace preflight {

/// Patch names, in a stable order.
const std::vector<std::string>& SkinPatchNames();

/// Pose X_AP of a patch frame. @throws InputError "unknown skin patch 'x' (valid: ...)".
Eigen::Isometry3d SkinPatchFrame(const std::string& name, const A320Params& params = {});

/// Point of a patch at (u_mm, v_mm) in A (on the patch tangent plane, metres).
Eigen::Vector3d SkinPatchPoint(const std::string& name, double u_mm, double v_mm, const A320Params& params = {});

}  // namespace preflight
