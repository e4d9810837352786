#pragma once
/// @file Frames and rigid transforms (SPEC §2, thesis §2.3).
///
/// Monogram notation: X_AB is the pose of frame B in frame A and maps B coordinates into A
/// (p_A = X_AB * p_B). Frames: A aircraft (= world), R robot (X forward, Y left, Z up, origin
/// on the ground), M PTZ mount (axes of R, at t_RM), C PTZ camera optical frame (OpenCV:
/// +z along the optical axis, +x to image right, +y to image down), I item, S 3D scanner.
/// SI units: metres and radians.

#include <Eigen/Geometry>
#include <array>

namespace preflight {

constexpr double kDegToRad = 0.017453292519943295;
constexpr double kRadToDeg = 57.29577951308232;

inline Eigen::Matrix3d RotX(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
inline Eigen::Matrix3d RotY(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
inline Eigen::Matrix3d RotZ(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

/// Pose from a rotation and a translation.
inline Eigen::Isometry3d MakePose(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = t;
  return X;
}

/// Planar robot pose in A: position (x, y) on the ground at height z, heading = angle from +X_A
/// to +X_R about +Z_A (thesis §2.5, φ).
inline Eigen::Isometry3d PlanarPose(double x, double y, double heading, double z = 0.0) {
  return MakePose(RotZ(heading), Eigen::Vector3d(x, y, z));
}

/// Heading (rotation about +Z) of a pose whose Z axis is (nearly) vertical.
inline double HeadingOf(const Eigen::Isometry3d& X) {
  return std::atan2(X.linear()(1, 0), X.linear()(0, 0));
}

/// Row-major 4x4 of a pose (the layout of every JSON output).
inline std::array<double, 16> ToRowMajor(const Eigen::Isometry3d& X) {
  std::array<double, 16> m{};
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[r * 4 + c] = M(r, c);
  return m;
}

inline Eigen::Isometry3d FromRowMajor(const std::array<double, 16>& m) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = m[r * 4 + c];
  Eigen::Isometry3d X;
  X.matrix() = M;
  return X;
}

/// Wraps an angle to (-pi, pi].
inline double WrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0) a += 2.0 * M_PI;
  return a - M_PI;
}

}  // namespace preflight
