#pragma once
// A fake PTZ camera for the walk-around tests: draws the oxygen bay door where a given (true)
// robot pose and PTZ state put it, with the cues of thesis §3.6.1 — a dark seam around the door,
// a dark handle recess with a flush handle (latched) or a handle out (unlatched), a dark gap along
// the aft edge (barely open) or the whole cavity (wide open) — on a uniform skin. The geometry is
// the built-in A320's CAD (the same parts the inspector projects); no renderer involved.

#include <opencv2/imgproc.hpp>

#include "assets/a320.h"
#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/walkaround.h"
#include "sim/frames.h"
#include "sim/pointing.h"

namespace preflight::testing {

enum class DoorState { kClosedLatched, kClosedUnlatched, kOpenGap, kOpenWide, kAbsent };

struct SyntheticScene {
  DoorState state = DoorState::kClosedLatched;
  double blur_sigma_px = 0;   ///< Gaussian defocus
  int skin = 150, dark = 25;  ///< grey levels
  double seam_m = 0.004, gap_m = 0.02;
};

/// The shared prior: camera calibration, nominal A320 CAD and catalog.
struct TestPrior {
  PtzCameraConfig camera = BuiltinPtzCamera();
  Aircraft ac = BuildA320();
  WalkaroundPrior prior{&camera, &ac.catalog, &ac.model};
  const CatalogItem& door() const { return ac.catalog.Item("oxygen_bay"); }
  /// The robot standing at checkpoint P3 (the oxygen bay's), on the ground.
  Eigen::Isometry3d AtCheckpoint(const std::string& id = "P3") const {
    const Checkpoint& c = ac.catalog.GetCheckpoint(id);
    return PlanarPose(c.x, c.y, c.heading);
  }
};

inline const TestPrior& Prior() {
  static const TestPrior p;
  return p;
}

inline cv::Mat Mask(const ProjectedItem& p) { return image::WrapImage(p.mask).clone(); }

/// Renders the synthetic view (RGB, the calibrated size of the zoom step).
inline Image8 RenderSynthetic(const Eigen::Isometry3d& X_AR_true, const PtzState& actual, const SyntheticScene& sc) {
  const TestPrior& P = Prior();
  const CatalogItem& item = P.door();
  const CameraIntrinsics& k = P.camera.IntrinsicsAt(actual.zoom);
  cv::Mat g(k.height, k.width, CV_8UC1, cv::Scalar(sc.skin));
  // A gentle skin shading gradient and a panel line, so the image is not trivially uniform.
  for (int y = 0; y < g.rows; ++y) g.row(y).setTo(sc.skin - 10 + 20 * y / g.rows);
  cv::line(g, cv::Point(0, k.height / 5), cv::Point(k.width, k.height / 4), cv::Scalar(sc.skin - 40), 1);
  if (sc.state != DoorState::kAbsent) {
    const ProjectedItem door = ProjectItem(P.camera, P.ac.model, item, X_AR_true, actual, {"oxygen_bay/door"});
    if (door.in_view) {
      const double range = (X_AC(P.camera, X_AR_true, actual).translation() - item.p_AI).norm();
      const double m_to_px = k.fx / range;
      cv::Mat dm = Mask(door);
      std::vector<std::vector<cv::Point>> cs;
      cv::findContours(dm.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
      const int seam = std::max(2, static_cast<int>(std::lround(sc.seam_m * m_to_px)));
      // Recess and handle.
      const ProjectedItem recess =
          ProjectItem(P.camera, P.ac.model, item, X_AR_true, actual, {"oxygen_bay/handle_recess"});
      const ProjectedItem handle = ProjectItem(P.camera, P.ac.model, item, X_AR_true, actual, {"oxygen_bay/handle"});
      g.setTo(sc.dark + 5, Mask(recess));
      cv::Mat hm = Mask(handle);
      const bool out = sc.state == DoorState::kClosedUnlatched || sc.state == DoorState::kOpenGap ||
                       sc.state == DoorState::kOpenWide;
      // Forward / aft direction of the door in the image, from its key points.
      Eigen::Vector2d fwd, aft;
      ProjectPoint(P.camera, X_AR_true, actual, item.key_points[1].p_A, &fwd);  // mid_fwd
      ProjectPoint(P.camera, X_AR_true, actual, item.key_points[2].p_A, &aft);  // mid_aft
      const Eigen::Vector2d axis = (aft - fwd).normalized(), mid = 0.5 * (aft + fwd);
      const double half = 0.5 * (aft - fwd).norm();
      if (out) {
        // The lever's aft end out of the skin: only its forward 45 % still covers the recess (the
        // handle spans 0.045–0.155 m aft of the door centre, the door's half-width is 0.225 m).
        for (int y = 0; y < hm.rows; ++y)
          for (int x = 0; x < hm.cols; ++x)
            if (hm.at<uint8_t>(y, x)) {
              const Eigen::Vector2d q(x, y);
              hm.at<uint8_t>(y, x) = (q - mid).dot(axis) < 0.42 * half ? 255 : 0;
            }
      }
      g.setTo(sc.skin, hm);
      if (sc.state == DoorState::kOpenWide) {
        g.setTo(sc.dark, dm);
      } else if (sc.state == DoorState::kOpenGap) {
        // The cavity seen through the gap along the aft edge (and the aft ends of the sides).
        cv::Mat dist;
        cv::distanceTransform(dm, dist, cv::DIST_L2, 3);
        const double gap = sc.gap_m * m_to_px;
        for (int y = 0; y < g.rows; ++y)
          for (int x = 0; x < g.cols; ++x)
            if (dm.at<uint8_t>(y, x) && dist.at<float>(y, x) < gap && (Eigen::Vector2d(x, y) - mid).dot(axis) > 0.6 * half)
              g.at<uint8_t>(y, x) = static_cast<uint8_t>(sc.dark);
      }
      cv::drawContours(g, cs, -1, cv::Scalar(sc.dark), seam);
    }
  }
  if (sc.blur_sigma_px > 0) cv::GaussianBlur(g, g, cv::Size(0, 0), sc.blur_sigma_px);
  cv::Mat rgb;
  cv::cvtColor(g, rgb, cv::COLOR_GRAY2RGB);
  return image::FromMat(rgb);
}

}  // namespace preflight::testing
