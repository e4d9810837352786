#pragma once
/// @file Pinhole camera intrinsics with OpenCV's distortion model (SPEC §2: pixel (0,0) at the
/// top-left, K = [fx s cx; 0 fy cy; 0 0 1]). Used by the PTZ model, the renderers and inspectors.

#include <Eigen/Core>

namespace preflight {

/// Intrinsics of one camera state (one PTZ zoom step). Distortion: OpenCV (k1, k2, p1, p2, k3).
struct CameraIntrinsics {
  int width = 1920;
  int height = 1080;
  double fx = 1000, fy = 1000, cx = 959.5, cy = 539.5, skew = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;

  Eigen::Matrix3d K() const {
    Eigen::Matrix3d k;
    k << fx, skew, cx, 0, fy, cy, 0, 0, 1;
    return k;
  }
  /// Horizontal field of view of the undistorted pinhole (radians).
  double HfovRad() const;
  bool HasDistortion() const { return k1 != 0 || k2 != 0 || p1 != 0 || p2 != 0 || k3 != 0; }

  /// Projects a point in the camera optical frame C (z forward) to pixels, with distortion.
  /// @return false when the point is behind the camera (z <= 0); *px is then untouched.
  bool Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* px) const;
  /// Applies distortion to normalized image coordinates (x/z, y/z).
  Eigen::Vector2d Distort(const Eigen::Vector2d& xn) const;
  /// Inverse of Distort by fixed-point iteration (converges for the moderate distortion of a
  /// PTZ; 20 iterations).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& xd) const;
  /// Unit ray in C through pixel (u, v) (distortion removed).
  Eigen::Vector3d Ray(const Eigen::Vector2d& px) const;
};

}  // namespace preflight
