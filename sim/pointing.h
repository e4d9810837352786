#pragma once
/// @file Blind pointing of the PTZ camera (thesis §2.5) and projection of points and CAD parts
/// onto its image (thesis §2.6).
///
/// Frames: A aircraft, R robot, M PTZ mount (axes of R at t_RM), C camera optical frame
/// (sim/ptz_camera.h). Inputs are the robot pose X_AR the caller chooses: the *believed* pose for
/// what the robot computes (pointing, expected projections), the *true* pose for rendering.
/// SI units: metres, radians; pixels with (0,0) at the top-left.

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "sim/ptz_camera.h"

namespace preflight {

/// Pan/tilt that put the item centre p_AI on the optical axis, following thesis §2.5 exactly:
/// p_M = (X_AR · X_RM)⁻¹ p_AI with X_RM = [I | t_RM]; PAN = atan2(y_M, x_M),
/// TILT = arccos(z_M / |p_M|) (spherical angles from a camera "looking up"), then the thesis's
/// correction PAN ← −PAN (positive pan turns right), TILT ← −TILT + 90° (start looking
/// forward). The result is the *desired* state: pan in (−pi, pi], tilt possibly outside the
/// limits, zoom snapped to the nearest calibrated step. Pass it to Command() to get what the
/// camera reaches (limits, quantization, repeatability) and whether it was reachable.
/// An item exactly at the mount centre gives pan = 0, tilt = 0.
/// @throws std::logic_error when the config has no calibration (zoom cannot be snapped).
PtzState BlindPoint(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const Eigen::Vector3d& p_AI,
                    double zoom);

/// Pose of the camera optical frame in A: X_AC = X_AR · X_RC(config, state).
Eigen::Isometry3d X_AC(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const PtzState& state);

/// Projects a point given in A to pixels with the intrinsics (and distortion) of the state's
/// zoom step. @return false when the point is behind the camera (z_C <= 0); *px is then
/// untouched. A true return does not mean the pixel is inside the image: see InImage().
/// @throws std::logic_error when the config has no calibration.
bool ProjectPoint(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const PtzState& state,
                  const Eigen::Vector3d& p_A, Eigen::Vector2d* px);

/// True when a pixel lies inside the image [0, width) × [0, height) of `intrinsics`.
bool InImage(const CameraIntrinsics& intrinsics, const Eigen::Vector2d& px);

/// A CAD part projected onto the PTZ image (thesis §2.6).
struct ProjectedMesh {
  /// Pixel position per input vertex (distortion included). Undefined (NaN) for vertices
  /// behind the camera or too far off-axis to project reliably.
  std::vector<Eigen::Vector2d> px;
  /// Per vertex: 1 when the vertex is in front of the camera, inside the image and inside the
  /// lens's valid field (see below); else 0. No occlusion test (that is the renderer's job).
  std::vector<uint8_t> visible;
  /// Per vertex: depth z_C along the optical axis (metres; <= 0 behind the camera).
  std::vector<double> depth;
  /// Per triangle: 1 when the camera centre is on the outer side of the triangle
  /// (counter-clockwise seen from outside, as assets/mesh.h defines), else 0.
  std::vector<uint8_t> front_facing;
  /// Per triangle: 1 when all three vertices are in front of the camera and project reliably
  /// and at least one is visible (the triangle can be drawn), else 0.
  std::vector<uint8_t> in_view;
};

/// Projects every vertex of a mesh given in A (`positions_A`, e.g. Part::mesh.positions of a
/// catalog item's CAD part) into the image of the camera at `state` on a robot at X_AR.
/// "Valid field": a vertex whose undistorted normalized radius exceeds 1.5 × the image corner's
/// radius is not projected (polynomial distortion is meaningless far outside the calibrated
/// field, where it can fold points back into the image).
/// @throws std::out_of_range when a triangle indexes a vertex that does not exist.
ProjectedMesh ProjectMesh(const PtzCameraConfig& config, const Eigen::Isometry3d& X_AR, const PtzState& state,
                          const std::vector<Eigen::Vector3f>& positions_A,
                          const std::vector<Eigen::Vector3i>& triangles);

}  // namespace preflight
