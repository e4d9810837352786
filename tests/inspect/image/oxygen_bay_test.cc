// The oxygen bay inspector (thesis §3.6.1) on synthetic drawn doors with exact expected verdicts.

#include <gtest/gtest.h>

#include "inspect/image/item_inspector.h"
#include "synthetic_door.h"

namespace preflight {
namespace {

using testing::DoorState;
using testing::Prior;
using testing::RenderSynthetic;
using testing::SyntheticScene;

struct Case {
  ViewAnalysis analysis;
  std::vector<Verdict> verdicts;
};

// The robot at P3, believed 0.3 m / 0.2 m / 4° off; the camera pointed blind from the belief,
// then re-centred on the true door (as the loop would) at the inspection zoom.
Case Inspect(DoorState state, double blur = 0, bool zoomed = true) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.door();
  const Eigen::Isometry3d X_true = P.AtCheckpoint();
  Eigen::Isometry3d X_believed = X_true;
  X_believed.translation() += Eigen::Vector3d(0.3, 0.2, 0);
  X_believed.linear() = RotZ(4 * kDegToRad) * X_true.linear();
  const double zoom = zoomed ? P.camera.SnapZoom(item.zoom) : 1.0;
  const PtzState s = BlindPoint(P.camera, X_true, item.p_AI, zoom);  // re-centred: the door in the middle
  SyntheticScene sc;
  sc.state = state;
  sc.blur_sigma_px = blur;
  const Image8 img = RenderSynthetic(X_true, s, sc);
  ViewInput v;
  v.image = &img;
  v.image_index = 0;
  v.commanded = s;
  v.X_AR_prior = X_believed;
  v.position_uncertainty_px = 800;
  v.zoomed = zoomed;
  auto insp = MakeImageInspector(ItemType::kOxygenBay);
  ItemContext ctx{&P.prior, &item};
  Case c;
  c.analysis = insp->Analyze(ctx, v);
  c.verdicts = insp->Decide(ctx, {c.analysis});
  for (const auto& x : c.verdicts) std::printf("  %s: %s\n", ToString(x.type).c_str(), x.reason.c_str());
  return c;
}

Outcome Of(const Case& c, Verification v) {
  for (const auto& x : c.verdicts)
    if (x.type == v) return x.outcome;
  ADD_FAILURE() << "no verdict " << ToString(v);
  return Outcome::kNotFound;
}

TEST(OxygenBay, ClosedLatchedIsRegularOnBoth) {
  const Case c = Inspect(DoorState::kClosedLatched);
  ASSERT_TRUE(c.analysis.detection.found) << c.analysis.detection.reason;
  EXPECT_EQ(Of(c, Verification::kClosedOpen), Outcome::kRegular) << c.verdicts[0].reason;
  EXPECT_EQ(Of(c, Verification::kLatchedUnlatched), Outcome::kRegular) << c.verdicts[1].reason;
  ASSERT_EQ(c.verdicts.size(), 2u);
  EXPECT_EQ(c.verdicts[0].type, Verification::kClosedOpen);  // catalog order
  EXPECT_EQ(c.verdicts[0].image_index, 0);
  EXPECT_FALSE(c.verdicts[1].roi.empty());  // the handle ROI is the evidence
}

TEST(OxygenBay, DetectionIsTheDoorAndThePoseExplainsIt) {
  const Case c = Inspect(DoorState::kClosedLatched);
  ASSERT_TRUE(c.analysis.detection.found);
  ASSERT_TRUE(c.analysis.pose.ok) << c.analysis.pose.reason;
  // The re-estimated pose reprojects the door onto the detection: its outline's centroid within
  // 2 % of the door's size of the detected centre (the detection follows the seam's outer edge).
  ASSERT_GE(c.analysis.reprojected_outline_px.size(), 3u);
  const cv::Point2d rc = image::ContourCentroid(image::ToCvPoints(c.analysis.reprojected_outline_px));
  const cv::Rect bb = cv::boundingRect(image::ToCvPoints(c.analysis.detection.contour_px));
  constexpr double kReprojectionFrac = 0.02;
  EXPECT_LT(cv::norm(rc - cv::Point2d(c.analysis.detection.centre_px.x(), c.analysis.detection.centre_px.y())),
            kReprojectionFrac * bb.width);
  EXPECT_LT(c.analysis.pose.reprojection_rms_px, 0.02 * std::sqrt(bb.area()));
  for (const char* stage : {"segment", "pnp", "closed_open", "latch", "total"})
    EXPECT_TRUE(c.analysis.timings_s.count(stage)) << stage;
}

TEST(OxygenBay, OpenGapIsIrregularOnBoth) {
  const Case c = Inspect(DoorState::kOpenGap);
  ASSERT_TRUE(c.analysis.detection.found) << c.analysis.detection.reason;
  EXPECT_EQ(Of(c, Verification::kClosedOpen), Outcome::kIrregular) << c.verdicts[0].reason;
  EXPECT_EQ(Of(c, Verification::kLatchedUnlatched), Outcome::kIrregular) << c.verdicts[1].reason;
  EXPECT_NE(c.verdicts[1].reason.find("door OPEN"), std::string::npos) << c.verdicts[1].reason;
}

TEST(OxygenBay, WideOpenIsIrregularOnBoth) {
  const Case c = Inspect(DoorState::kOpenWide);
  ASSERT_TRUE(c.analysis.detection.found) << c.analysis.detection.reason;
  EXPECT_EQ(Of(c, Verification::kClosedOpen), Outcome::kIrregular) << c.verdicts[0].reason;
  EXPECT_EQ(Of(c, Verification::kLatchedUnlatched), Outcome::kIrregular);
}

TEST(OxygenBay, UnlatchedHandleIsIrregularLatchOnly) {
  const Case c = Inspect(DoorState::kClosedUnlatched);
  ASSERT_TRUE(c.analysis.detection.found) << c.analysis.detection.reason;
  EXPECT_EQ(Of(c, Verification::kClosedOpen), Outcome::kRegular) << c.verdicts[0].reason;
  EXPECT_EQ(Of(c, Verification::kLatchedUnlatched), Outcome::kIrregular) << c.verdicts[1].reason;
}

TEST(OxygenBay, WideImageDecidesClosedOpenOnlyAndNoDoorIsNotFound) {
  const Case wide = Inspect(DoorState::kClosedLatched, 0, /*zoomed=*/false);
  ASSERT_TRUE(wide.analysis.detection.found) << wide.analysis.detection.reason;
  EXPECT_EQ(Of(wide, Verification::kClosedOpen), Outcome::kRegular);
  EXPECT_EQ(Of(wide, Verification::kLatchedUnlatched), Outcome::kNotFound);  // needs the zoomed image
  const Case none = Inspect(DoorState::kAbsent);
  EXPECT_FALSE(none.analysis.detection.found);
  EXPECT_FALSE(none.analysis.detection.reason.empty());
  EXPECT_EQ(Of(none, Verification::kClosedOpen), Outcome::kNotFound);
  EXPECT_EQ(Of(none, Verification::kLatchedUnlatched), Outcome::kNotFound);
}

TEST(OxygenBay, StrongDefocusIsNotFoundAndLowSharpness) {
  // Thesis §3.6.1.9: blur from an unsettled auto-focus → no detection. The inspector reports the
  // sharpness the loop uses to ask for a refocus.
  const Case sharp = Inspect(DoorState::kClosedLatched);
  const Case blurred = Inspect(DoorState::kClosedLatched, 12.0);
  EXPECT_FALSE(blurred.analysis.detection.found);
  EXPECT_LT(blurred.analysis.sharpness, 0.2 * sharp.analysis.sharpness);
}

}  // namespace
}  // namespace preflight
