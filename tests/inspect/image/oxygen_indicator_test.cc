// The oxygen discharge indicator inspector (issue 17) on views with a known answer: the built-in
// A320's indicator painted where the TRUE pose puts it at P3 — the metal frame, the dark port and,
// intact, the green disc — the robot looking from a believed pose that is off. No renderer.

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "assets/a320.h"
#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/item_inspector.h"
#include "sim/frames.h"
#include "sim/pointing.h"

namespace preflight {
namespace {

struct Prior {
  PtzCameraConfig camera = BuiltinPtzCamera();
  Aircraft ac = BuildA320();
  WalkaroundPrior prior{&camera, &ac.catalog, &ac.model};
};

const Prior& P() {
  static const Prior p;
  return p;
}

cv::Mat Mask(const ProjectedItem& p) { return image::WrapImage(p.mask).clone(); }

enum class Disc { kGreen, kNone, kGreyDisc, kAbsentItem };

Image8 Paint(const Eigen::Isometry3d& X_true, const PtzState& s, Disc d, int skin) {
  const CameraIntrinsics& k = P().camera.IntrinsicsAt(s.zoom);
  cv::Mat img(k.height, k.width, CV_8UC3);
  for (int y = 0; y < img.rows; ++y) img.row(y).setTo(cv::Scalar(skin - 10 + 20 * y / img.rows, skin - 10 + 20 * y / img.rows, skin - 12 + 20 * y / img.rows));
  if (d == Disc::kAbsentItem) return image::FromMat(img);
  const CatalogItem& it = P().ac.catalog.Item("oxygen_indicator");
  auto part = [&](const char* p) { return Mask(ProjectItem(P().camera, P().ac.model, it, X_true, s, {std::string("oxygen_indicator/") + p})); };
  img.setTo(cv::Scalar(0.9 * skin, 0.9 * skin, 0.92 * skin), part("frame"));
  img.setTo(cv::Scalar(14, 14, 16), part("port"));
  if (d == Disc::kGreen) img.setTo(cv::Scalar(40, 150, 60), part("disc"));
  if (d == Disc::kGreyDisc) img.setTo(cv::Scalar(120, 120, 120), part("disc"));
  return image::FromMat(img);
}

struct Result {
  ViewAnalysis analysis;
  Verdict verdict;
};

Result Inspect(Disc d, double zoom, int skin = 170, double dx = 0.3) {
  const CatalogItem& item = P().ac.catalog.Item("oxygen_indicator");
  const Checkpoint& cp = P().ac.catalog.GetCheckpoint("P3");
  const Eigen::Isometry3d X_true = PlanarPose(cp.x, cp.y, cp.heading);
  Eigen::Isometry3d X_believed = X_true;
  X_believed.translation() += Eigen::Vector3d(dx, -0.2, 0);
  X_believed.linear() = RotZ(5 * kDegToRad) * X_true.linear();
  const PtzState s = BlindPoint(P().camera, X_true, item.p_AI, P().camera.SnapZoom(zoom));
  const Image8 img = Paint(X_true, s, d, skin);
  ViewInput v;
  v.image = &img;
  v.image_index = 0;
  v.commanded = s;
  v.X_AR_prior = X_believed;
  v.position_uncertainty_px = 800;
  v.zoomed = zoom > 1;
  auto insp = MakeImageInspector(ItemType::kOxygenIndicator);
  EXPECT_TRUE(insp);
  ItemContext ctx{&P().prior, &item};
  Result r;
  r.analysis = insp->Analyze(ctx, v);
  const std::vector<Verdict> vs = insp->Decide(ctx, {r.analysis});
  EXPECT_EQ(vs.size(), 1u);
  if (!vs.empty()) r.verdict = vs[0];
  std::printf("  zoom %.1f: %s | %s\n", zoom, r.analysis.detection.reason.c_str(), r.verdict.reason.c_str());
  return r;
}

TEST(OxygenIndicator, CatalogGivesItAScoredVerification) {
  const CatalogItem& item = P().ac.catalog.Item("oxygen_indicator");
  EXPECT_EQ(item.verifications, std::vector<Verification>{Verification::kIntactBroken});
  EXPECT_TRUE(HasImageInspector(ItemType::kOxygenIndicator));
}

TEST(OxygenIndicator, GreenDiscIsIntactAtBothZooms) {
  for (double zoom : {1.0, P().ac.catalog.Item("oxygen_indicator").zoom}) {
    const Result r = Inspect(Disc::kGreen, zoom);
    ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
    EXPECT_EQ(r.verdict.outcome, Outcome::kRegular) << r.verdict.reason;
  }
}

TEST(OxygenIndicator, DarkPortIsDischargedAtBothZooms) {
  for (double zoom : {1.0, P().ac.catalog.Item("oxygen_indicator").zoom}) {
    const Result r = Inspect(Disc::kNone, zoom);
    ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
    EXPECT_EQ(r.verdict.outcome, Outcome::kIrregular) << r.verdict.reason;
  }
}

// Colour, not only presence: a disc of the right size but grey is not the green disc, and a dim
// (dusk-like) green disc is still green.
TEST(OxygenIndicator, ColourMattersAndADimDiscIsStillGreen) {
  const Result grey = Inspect(Disc::kGreyDisc, P().ac.catalog.Item("oxygen_indicator").zoom);
  EXPECT_NE(grey.verdict.outcome, Outcome::kRegular) << grey.verdict.reason;
  const Result dim = Inspect(Disc::kGreen, P().ac.catalog.Item("oxygen_indicator").zoom, 90);
  ASSERT_TRUE(dim.analysis.detection.found) << dim.analysis.detection.reason;
  EXPECT_EQ(dim.verdict.outcome, Outcome::kRegular) << dim.verdict.reason;
}

TEST(OxygenIndicator, NoIndicatorIsNotFound) {
  const Result r = Inspect(Disc::kAbsentItem, 1.0);
  EXPECT_FALSE(r.analysis.detection.found);
  EXPECT_EQ(r.verdict.outcome, Outcome::kNotFound);
}

}  // namespace
}  // namespace preflight
