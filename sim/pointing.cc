#include "sim/pointing.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace preflight {

PtzState BlindPoint(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const Eigen::Vector3d& p_AI,
                    double zoom) {
  // §2.5: T_C^R has identity rotation (the "camera frame" of the formulas has the axes of R),
  // so the item is expressed in the mount frame M.
  Eigen::Isometry3d X_RM = Eigen::Isometry3d::Identity();
  X_RM.translation() = config.t_RM;
  const Eigen::Vector3d p_M = (X_AR * X_RM).inverse() * p_AI;
  const double norm = p_M.norm();
  PtzState s;
  s.zoom = config.SnapZoom(zoom);
  if (norm == 0) return s;  // degenerate: the item is at the rotation centre
  // §2.5 spherical coordinates for a camera looking up ...
  double pan = std::atan2(p_M.y(), p_M.x());
  double tilt = std::acos(std::clamp(p_M.z() / norm, -1.0, 1.0));
  // ... and the thesis's correction to a camera that starts looking forward:
  // "PAN = −PAN because positive pan for the camera means rotating right", "TILT = −TILT + 90°
  // because we need to start by looking up and not forward".
  pan = -pan;
  tilt = -tilt + 0.5 * M_PI;
  s.pan = WrapAngle(pan);
  s.tilt = tilt;
  return s;
}

Eigen::Isometry3d X_AC(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const PtzState& state) {
  return X_AR * X_RC(config, state);
}

bool ProjectPoint(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const PtzState& state,
                  const Eigen::Vector3d& p_A, Eigen::Vector2d* px) {
  const Eigen::Vector3d p_C = X_AC(config, X_AR, state).inverse() * p_A;
  return config.IntrinsicsAt(state.zoom).Project(p_C, px);
}

bool InImage(const CameraIntrinsics& k, const Eigen::Vector2d& px) {
  return px.x() >= 0 && px.y() >= 0 && px.x() < k.width && px.y() < k.height;
}

ProjectedMesh ProjectMesh(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const PtzState& state,
                          const std::vector<Eigen::Vector3f>& positions_A,
                          const std::vector<Eigen::Vector3i>& triangles) {
  const CameraIntrinsics& k = config.IntrinsicsAt(state.zoom);
  const Eigen::Isometry3d X_AC_cam = X_AC(config, X_AR, state);
  const Eigen::Isometry3d X_CA = X_AC_cam.inverse();
  // Valid field of the distortion polynomial: 1.5 × the largest undistorted corner radius.
  double corner_r = 0;
  for (const Eigen::Vector2d& c : {Eigen::Vector2d(0, 0), Eigen::Vector2d(k.width, 0), Eigen::Vector2d(0, k.height),
                                  Eigen::Vector2d(k.width, k.height)}) {
    const Eigen::Vector3d ray = k.Ray(c);
    corner_r = std::max(corner_r, std::hypot(ray.x(), ray.y()) / ray.z());
  }
  constexpr double kValidFieldFactor = 1.5;  // generous: beyond it the polynomial is extrapolated
  const double max_r = kValidFieldFactor * corner_r;

  ProjectedMesh out;
  const size_t n = positions_A.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.px.assign(n, Eigen::Vector2d(nan, nan));
  out.visible.assign(n, 0);
  out.depth.resize(n);
  std::vector<uint8_t> projectable(n, 0);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p_C = X_CA * positions_A[i].cast<double>();
    out.depth[i] = p_C.z();
    if (p_C.z() <= 0) continue;
    if (std::hypot(p_C.x(), p_C.y()) / p_C.z() > max_r) continue;
    Eigen::Vector2d px;
    k.Project(p_C, &px);
    out.px[i] = px;
    projectable[i] = 1;
    out.visible[i] = InImage(k, px) ? 1 : 0;
  }
  const Eigen::Vector3d o_A = X_AC_cam.translation();
  out.front_facing.assign(triangles.size(), 0);
  out.in_view.assign(triangles.size(), 0);
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    for (int j = 0; j < 3; ++j)
      if (tri[j] < 0 || static_cast<size_t>(tri[j]) >= n)
        throw std::out_of_range("ProjectMesh: triangle " + std::to_string(t) + " indexes vertex " +
                                std::to_string(tri[j]) + " of " + std::to_string(n));
    const Eigen::Vector3d a = positions_A[tri[0]].cast<double>();
    const Eigen::Vector3d b = positions_A[tri[1]].cast<double>();
    const Eigen::Vector3d c = positions_A[tri[2]].cast<double>();
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    out.front_facing[t] = normal.dot(o_A - a) > 0 ? 1 : 0;
    const bool all_projectable = projectable[tri[0]] && projectable[tri[1]] && projectable[tri[2]];
    const bool any_visible = out.visible[tri[0]] || out.visible[tri[1]] || out.visible[tri[2]];
    out.in_view[t] = all_projectable && any_visible ? 1 : 0;
  }
  return out;
}

}  // namespace preflight
