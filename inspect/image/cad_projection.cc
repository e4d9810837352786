#include "inspect/image/cad_projection.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "inspect/image/image_internal.h"
#include "sim/pointing.h"

namespace preflight {

ProjectedItem ProjectItem(const PtzCameraConfig& camera, const Model& cad, const CatalogItem& item,
                          const Eigen::Isometry3d& X_AR, const PtzState& state, const std::vector<std::string>& parts) {
  const CameraIntrinsics& k = camera.IntrinsicsAt(state.zoom);
  ProjectedItem out;
  cv::Mat mask(k.height, k.width, CV_8UC1, cv::Scalar(0));
  // §2.6: every CAD part of the item, its vertices through the calibrated projection
  // (ProjectMesh: the same X_AC = X_AR · X_RC and distortion as everywhere), then each
  // front-facing in-view triangle filled. Sub-pixel vertices (4 fractional bits).
  constexpr int kShift = 4;
  constexpr double kScale = 1 << kShift;
  const std::vector<std::string>& names = parts.empty() ? item.cad_parts : parts;
  for (const std::string& name : names) {
    const Part* part = cad.FindPart(name);
    if (!part || part->mesh.Empty()) continue;
    const ProjectedMesh pm = ProjectMesh(camera, X_AR, state, part->mesh.positions, part->mesh.triangles);
    for (size_t t = 0; t < part->mesh.triangles.size(); ++t) {
      if (!pm.front_facing[t] || !pm.in_view[t]) continue;
      const Eigen::Vector3i& tri = part->mesh.triangles[t];
      cv::Point p[3];
      bool ok = true;
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector2d& q = pm.px[tri[j]];
        if (!std::isfinite(q.x()) || !std::isfinite(q.y()) || std::abs(q.x()) > 1e5 || std::abs(q.y()) > 1e5) {
          ok = false;
          break;
        }
        // OpenCV's pixel centres are integers; ours too (pixel (u, v) covers [u − .5, u + .5]).
        p[j] = cv::Point(static_cast<int>(std::lround(q.x() * kScale)), static_cast<int>(std::lround(q.y() * kScale)));
      }
      if (!ok) continue;
      cv::fillConvexPoly(mask, p, 3, cv::Scalar(255), cv::LINE_8, kShift);
      out.in_view = true;
    }
  }
  if (out.in_view) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    double best = -1;
    for (const auto& c : contours) {
      const double a = cv::contourArea(c);
      if (a > best) {
        best = a;
        out.outline_px = image::ToEigen(c);
      }
    }
    out.area_px = cv::countNonZero(mask);
    if (out.area_px == 0) out.in_view = false;
    const int w = mask.cols, h = mask.rows;
    out.touches_border = cv::countNonZero(mask.row(0)) > 0 || cv::countNonZero(mask.row(h - 1)) > 0 ||
                         cv::countNonZero(mask.col(0)) > 0 || cv::countNonZero(mask.col(w - 1)) > 0;
  }
  out.mask = image::FromMat(mask);
  for (const KeyPoint& kp : item.key_points) {
    ProjectedKeyPoint p;
    p.name = kp.name;
    p.p_A = kp.p_A;
    p.in_front = ProjectPoint(camera, X_AR, state, kp.p_A, &p.px);
    p.in_image = p.in_front && InImage(k, p.px);
    out.key_points.push_back(p);
  }
  out.centre_in_front = ProjectPoint(camera, X_AR, state, item.p_AI, &out.centre_px);
  return out;
}

Eigen::Isometry3d RobotPoseFromCamera(const PtzCameraConfig& camera, const Eigen::Isometry3d& X_AC,
                                      const PtzState& state) {
  return X_AC * X_RC(camera, state).inverse();
}

PtzState RecentrePanTilt(const PtzCameraConfig& camera, const PtzState& state, const Eigen::Vector2d& px,
                         double zoom) {
  const CameraIntrinsics& k = camera.IntrinsicsAt(state.zoom);
  const Eigen::Vector3d ray_C = k.Ray(px);
  // The mount frame M has the axes of R; X_RC's rotation maps C into R (= M).
  const Eigen::Vector3d d_M = (X_RC(camera, state).linear() * ray_C).normalized();
  // Optical axis at (pan, tilt) in M: (cos t cos p, −cos t sin p, sin t) (sim/ptz_camera.h).
  PtzState s;
  s.pan = std::atan2(-d_M.y(), d_M.x());
  s.tilt = std::asin(std::clamp(d_M.z(), -1.0, 1.0));
  s.zoom = camera.SnapZoom(zoom);
  return s;
}

}  // namespace preflight
