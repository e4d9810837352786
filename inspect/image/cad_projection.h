#pragma once
/// @file Projection of a catalog item's CAD parts onto the PTZ image (thesis §2.6), on the robot's
/// side: from the pose the robot believes (or re-estimated), the PTZ state it commanded and the
/// calibrated intrinsics of that zoom step. Built on sim/pointing.h ProjectMesh (the same
/// projection the harness uses) and a polygon fill of the projected front-facing, in-view
/// triangles — never the rasterizer (inspect/ does not link render/). No occlusion test.
///
/// Frames: A aircraft, R robot, C camera optical frame. Pixels: (0, 0) top-left. SI units.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "assets/catalog.h"
#include "assets/mesh.h"
#include "sim/image.h"
#include "sim/ptz_camera.h"

namespace preflight {

/// A key point of the item projected into the image.
struct ProjectedKeyPoint {
  std::string name;
  Eigen::Vector3d p_A{0, 0, 0};
  Eigen::Vector2d px{0, 0};
  bool in_front = false;  ///< z_C > 0 (px valid)
  bool in_image = false;  ///< in front and inside the image
};

/// An item's CAD parts as the camera should see them.
struct ProjectedItem {
  /// Silhouette (1 channel, 255 = item): the filled projected front-facing in-view triangles of
  /// the parts. Same size as the image of the zoom step.
  Image8 mask;
  /// Outer outline of the silhouette (the largest external contour, pixels); empty when the item
  /// does not project into the image.
  std::vector<Eigen::Vector2d> outline_px;
  std::vector<ProjectedKeyPoint> key_points;  ///< catalog order
  Eigen::Vector2d centre_px{0, 0};   ///< projection of p_AI (valid when centre_in_front)
  bool centre_in_front = false;
  double area_px = 0;                ///< silhouette area (pixels)
  /// Whether any triangle was drawn (false: out of view, behind the camera, or no CAD part).
  bool in_view = false;
  /// True when the silhouette touches the image border (the item is cut by the frame).
  bool touches_border = false;
};

/// Projects the named parts (default: item.cad_parts) of `cad` for a robot at X_AR with the PTZ at
/// `state`. Parts missing from the model are skipped (an item not in the CAD prior projects
/// nothing: in_view = false). @throws std::logic_error when the config has no calibration.
ProjectedItem ProjectItem(const PtzCameraConfig& camera, const Model& cad, const CatalogItem& item,
                          const Eigen::Isometry3d& X_AR, const PtzState& state,
                          const std::vector<std::string>& parts = {});

/// The robot pose implied by a camera pose and the PTZ state the camera was commanded to:
/// X_AR = X_AC · X_RC(state)⁻¹ (the unknown repeatability error is absorbed into the result).
Eigen::Isometry3d RobotPoseFromCamera(const PtzCameraConfig& camera, const Eigen::Isometry3d& X_AC,
                                      const PtzState& state);

/// Pan/tilt that bring the ray through pixel `px` of the image taken at `state` onto the optical
/// axis (thesis §3.1 re-centring): the ray in C from the calibrated intrinsics (distortion
/// removed), rotated into the mount frame with the commanded pan/tilt, then pan = atan2(−y, x),
/// tilt = asin(z) (the conventions of sim/ptz_camera.h). The zoom of the result is `zoom`
/// (snapped). The result is the desired state; Command() applies limits and quantization.
PtzState RecentrePanTilt(const PtzCameraConfig& camera, const PtzState& state, const Eigen::Vector2d& px,
                         double zoom);

}  // namespace preflight
