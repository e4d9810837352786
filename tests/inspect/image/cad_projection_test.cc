// CAD projection on the robot's side (thesis §2.6) and the re-centring inversion (§3.1).

#include <gtest/gtest.h>

#include "inspect/image/cad_projection.h"
#include "synthetic_door.h"

namespace preflight {
namespace {

using testing::Prior;

TEST(CadProjection, KeyPointsEqualProjectPointForTheSamePose) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.door();
  Eigen::Isometry3d X_AR = P.AtCheckpoint();
  X_AR.translation() += Eigen::Vector3d(0.4, -0.3, 0);  // any pose: a believed one
  for (double zoom : {1.0, 2.0, 5.0}) {
    const PtzState s = BlindPoint(P.camera, X_AR, item.p_AI, zoom);
    const ProjectedItem p = ProjectItem(P.camera, P.ac.model, item, X_AR, s);
    ASSERT_TRUE(p.in_view) << zoom;
    ASSERT_EQ(p.key_points.size(), item.key_points.size());
    for (size_t i = 0; i < item.key_points.size(); ++i) {
      Eigen::Vector2d px;
      ASSERT_TRUE(ProjectPoint(P.camera, X_AR, s, item.key_points[i].p_A, &px));
      EXPECT_EQ(p.key_points[i].name, item.key_points[i].name);
      EXPECT_TRUE(p.key_points[i].in_image);
      EXPECT_DOUBLE_EQ(p.key_points[i].px.x(), px.x());  // the same function, the same pixel
      EXPECT_DOUBLE_EQ(p.key_points[i].px.y(), px.y());
    }
    // Blind pointing puts the item centre at the principal point: the silhouette covers it.
    const cv::Mat m = testing::Mask(p);
    const CameraIntrinsics& k = P.camera.IntrinsicsAt(s.zoom);
    EXPECT_EQ(m.at<uint8_t>(static_cast<int>(k.cy), static_cast<int>(k.cx)), 255);
    // The silhouette's area is the door's (0.45 × 0.30 m rounded rectangle) at its range within
    // 15 % (foreshortening at the P3 view angle, and the handle).
    const double range = (X_AC(P.camera, X_AR, s).translation() - item.p_AI).norm();
    const double expect = 0.45 * 0.30 * std::pow(k.fx / range, 2);
    EXPECT_GT(p.area_px, 0.6 * expect);
    EXPECT_LT(p.area_px, 1.15 * expect);
    EXPECT_GE(p.outline_px.size(), 20u);
    EXPECT_FALSE(p.touches_border);
  }
}

TEST(CadProjection, OutOfViewAndMissingParts) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.door();
  const Eigen::Isometry3d X_AR = P.AtCheckpoint();
  PtzState s = BlindPoint(P.camera, X_AR, item.p_AI, 1.0);
  s.pan += M_PI;  // looking away
  const ProjectedItem away = ProjectItem(P.camera, P.ac.model, item, X_AR, s);
  EXPECT_FALSE(away.in_view);
  EXPECT_TRUE(away.outline_px.empty());
  EXPECT_EQ(away.area_px, 0);
  const ProjectedItem none = ProjectItem(P.camera, P.ac.model, item, X_AR, BlindPoint(P.camera, X_AR, item.p_AI, 1.0),
                                         {"no_such_part"});
  EXPECT_FALSE(none.in_view);
}

TEST(CadProjection, RobotPoseFromCameraInvertsXAC) {
  const testing::TestPrior& P = Prior();
  const Eigen::Isometry3d X_AR = P.AtCheckpoint() * Eigen::Translation3d(0.2, 0.1, 0);
  const PtzState s{-1.2, 0.3, 2};
  const Eigen::Isometry3d back = RobotPoseFromCamera(P.camera, X_AC(P.camera, X_AR, s), s);
  EXPECT_LT((back.matrix() - X_AR.matrix()).norm(), 1e-12);
}

TEST(CadProjection, RecentreBringsThePixelToThePrincipalPoint) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.door();
  const Eigen::Isometry3d X_AR = P.AtCheckpoint();
  PtzState s = BlindPoint(P.camera, X_AR, item.p_AI, 1.0);
  s.pan += 12 * kDegToRad;  // the item off-centre (pose error)
  s.tilt -= 7 * kDegToRad;
  Eigen::Vector2d px;
  ASSERT_TRUE(ProjectPoint(P.camera, X_AR, s, item.p_AI, &px));
  for (double zoom : {1.0, 3.0}) {
    const PtzState r = RecentrePanTilt(P.camera, s, px, zoom);
    EXPECT_EQ(r.zoom, zoom);
    Eigen::Vector2d q;
    ASSERT_TRUE(ProjectPoint(P.camera, X_AR, r, item.p_AI, &q));
    const CameraIntrinsics& k = P.camera.IntrinsicsAt(zoom);
    // Exact inversion up to the Undistort fixed point (20 iterations of a k1 = −0.25 lens).
    constexpr double kRecentreTolPx = 0.05;
    EXPECT_NEAR(q.x(), k.cx, kRecentreTolPx) << zoom;
    EXPECT_NEAR(q.y(), k.cy, kRecentreTolPx) << zoom;
  }
}

}  // namespace
}  // namespace preflight
