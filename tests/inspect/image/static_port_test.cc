// The static port inspector (thesis §3.7.1) on synthetic views with a known answer: the built-in
// A320's static-port parts (red frame, plate, sealant) painted where the TRUE pose puts them, a
// cover painted over them (type 1: a pad with its strap; type 2: a cup with its strap), the robot
// looking from a believed pose that is off. No renderer: the image is drawn from the CAD.

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

#include "assets/a320.h"
#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/item_inspector.h"
#include "sim/frames.h"
#include "sim/pointing.h"

namespace preflight {
namespace {

enum class Cover { kNone, kPadRed, kCupRed, kPadGrey };

struct Scene {
  Cover cover = Cover::kNone;
  cv::Scalar frame_rgb{165, 25, 25};  ///< the decal's red (a grey frame = no landmark)
  double noise_sigma = 0;             ///< Gaussian pixel noise (DN)
  uint32_t seed = 1;
};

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

// The frame of `id` as the TRUE pose shows it: filled outline (the item's region) and its side.
struct TrueFrame {
  std::vector<cv::Point> outline;
  cv::Point2d centre;
  double side = 0;
};

TrueFrame FrameOf(const std::string& id, const Eigen::Isometry3d& X_true, const PtzState& s) {
  const ProjectedItem f = ProjectItem(P().camera, P().ac.model, P().ac.catalog.Item(id), X_true, s, {id + "/frame"});
  TrueFrame t;
  t.outline = image::ToCvPoints(f.outline_px);
  t.centre = image::ContourCentroid(t.outline);
  t.side = std::sqrt(cv::contourArea(t.outline));
  return t;
}

// Paints both ports of the P4 side (left) and the cover on `covered_id`.
Image8 Paint(const Eigen::Isometry3d& X_true, const PtzState& s, const Scene& sc, const std::string& covered_id) {
  const CameraIntrinsics& k = P().camera.IntrinsicsAt(s.zoom);
  cv::Mat img(k.height, k.width, CV_8UC3);
  for (int y = 0; y < img.rows; ++y) img.row(y).setTo(cv::Scalar(205 - 25 * y / img.rows, 205 - 25 * y / img.rows, 200 - 25 * y / img.rows));
  for (const std::string id : {"static_port_left_fwd", "static_port_left_aft"}) {
    const CatalogItem& it = P().ac.catalog.Item(id);
    img.setTo(sc.frame_rgb, Mask(ProjectItem(P().camera, P().ac.model, it, X_true, s, {id + "/frame"})));
    img.setTo(cv::Scalar(25, 25, 28), Mask(ProjectItem(P().camera, P().ac.model, it, X_true, s, {id + "/sealant"})));
    img.setTo(cv::Scalar(150, 152, 156), Mask(ProjectItem(P().camera, P().ac.model, it, X_true, s, {id + "/plate"})));
    img.setTo(cv::Scalar(20, 20, 20), Mask(ProjectItem(P().camera, P().ac.model, it, X_true, s, {id + "/holes"})));
    if (id != covered_id || sc.cover == Cover::kNone) continue;
    const TrueFrame f = FrameOf(id, X_true, s);
    const cv::Point c(static_cast<int>(f.centre.x), static_cast<int>(f.centre.y));
    const int u = static_cast<int>(f.side);
    if (sc.cover == Cover::kPadRed || sc.cover == Cover::kPadGrey) {
      // Type 1 (as the catalog's): a 0.17 × 0.10 m pad over the plate, its 0.035 m strap hanging
      // from the pad's lower edge down past the frame.
      const cv::Scalar col = sc.cover == Cover::kPadRed ? cv::Scalar(200, 60, 25) : cv::Scalar(95, 95, 95);
      cv::rectangle(img, cv::Rect(c.x - 3 * u / 10, c.y - 18 * u / 100, 6 * u / 10, 36 * u / 100), col, cv::FILLED);
      cv::rectangle(img, cv::Rect(c.x + u / 10, c.y, u / 8, 150 * u / 100), col, cv::FILLED);
    } else {
      // Type 2: a 0.14 m cup over the plate, the strap attached below it.
      const cv::Scalar col(120, 12, 18);
      cv::circle(img, c, u / 4, col, cv::FILLED);
      cv::rectangle(img, cv::Rect(c.x - u / 20, c.y, u / 10, 120 * u / 100), col, cv::FILLED);
    }
  }
  if (sc.noise_sigma > 0) {
    cv::Mat n(img.size(), CV_16SC3);
    cv::theRNG().state = sc.seed;
    cv::randn(n, cv::Scalar::all(0), cv::Scalar::all(sc.noise_sigma));
    cv::Mat f;
    img.convertTo(f, CV_16SC3);
    f += n;
    f.convertTo(img, CV_8UC3);
  }
  return image::FromMat(img);
}

struct Result {
  ViewAnalysis analysis;
  Verdict verdict;
  double iou = 0;  ///< detection vs the TRUE frame's filled outline
};

// The robot at P4, believed `dx` m aft / 0.2 m out and 5° off; the camera pointed from the TRUE
// pose at the item (re-centred, as the loop would) at `zoom`.
Result Inspect(const std::string& id, const Scene& sc, double zoom = 1.0, double dx = 0.3, double delta_px = 800,
               const std::string& covered_id = "") {
  const CatalogItem& item = P().ac.catalog.Item(id);
  const Checkpoint& cp = P().ac.catalog.GetCheckpoint("P4");
  const Eigen::Isometry3d X_true = PlanarPose(cp.x, cp.y, cp.heading);
  Eigen::Isometry3d X_believed = X_true;
  X_believed.translation() += Eigen::Vector3d(dx, -0.2, 0);
  X_believed.linear() = RotZ(5 * kDegToRad) * X_true.linear();
  const PtzState s = BlindPoint(P().camera, X_true, item.p_AI, P().camera.SnapZoom(zoom));
  const Image8 img = Paint(X_true, s, sc, covered_id.empty() ? id : covered_id);
  ViewInput v;
  v.image = &img;
  v.image_index = 0;
  v.commanded = s;
  v.X_AR_prior = X_believed;
  v.position_uncertainty_px = delta_px;
  auto insp = MakeImageInspector(ItemType::kStaticPort);
  EXPECT_TRUE(insp);
  ItemContext ctx{&P().prior, &item};
  Result r;
  r.analysis = insp->Analyze(ctx, v);
  const std::vector<Verdict> vs = insp->Decide(ctx, {r.analysis});
  EXPECT_EQ(vs.size(), 1u);
  if (!vs.empty()) r.verdict = vs[0];
  std::printf("  %s: %s | %s\n", id.c_str(), r.analysis.detection.reason.c_str(), r.verdict.reason.c_str());
  if (r.analysis.detection.found) {
    const TrueFrame f = FrameOf(id, X_true, s);
    cv::Mat a = cv::Mat::zeros(img.height, img.width, CV_8U), b = a.clone();
    cv::fillPoly(a, std::vector<std::vector<cv::Point>>{f.outline}, cv::Scalar(255));
    cv::fillPoly(b, std::vector<std::vector<cv::Point>>{image::ToCvPoints(r.analysis.detection.contour_px)}, cv::Scalar(255));
    r.iou = cv::countNonZero(a & b) / std::max(1.0, static_cast<double>(cv::countNonZero(a | b)));
  }
  return r;
}

constexpr double kMinIou = 0.85;  // the detected square against the frame's filled outline

TEST(StaticPort, UncoveredPortIsDetectedAndUncovered) {
  for (const char* id : {"static_port_left_fwd", "static_port_left_aft"}) {
    const Result r = Inspect(id, {});
    ASSERT_TRUE(r.analysis.detection.found) << id << ": " << r.analysis.detection.reason;
    EXPECT_GE(r.iou, kMinIou) << id;
    EXPECT_EQ(r.verdict.outcome, Outcome::kRegular) << id << ": " << r.verdict.reason;
    EXPECT_EQ(r.verdict.type, Verification::kUncoveredCovered);
  }
}

TEST(StaticPort, BothCoverTypesAreCovered) {
  for (Cover c : {Cover::kPadRed, Cover::kCupRed}) {
    Scene sc;
    sc.cover = c;
    for (const char* id : {"static_port_left_fwd", "static_port_left_aft"}) {
      const Result r = Inspect(id, sc);
      ASSERT_TRUE(r.analysis.detection.found) << id << ": " << r.analysis.detection.reason;
      EXPECT_GE(r.iou, kMinIou) << id;
      EXPECT_EQ(r.verdict.outcome, Outcome::kIrregular) << id << ": " << r.verdict.reason;
    }
  }
}

// The thesis's cue alone: a cover of no red at all, concave (pad + strap), is COVERED by the
// solidity of the grown region (the redness cue cannot have fired).
TEST(StaticPort, GreyConcaveCoverIsCoveredBySolidity) {
  Scene sc;
  sc.cover = Cover::kPadGrey;
  const Result r = Inspect("static_port_left_fwd", sc);
  ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
  EXPECT_EQ(r.verdict.outcome, Outcome::kIrregular) << r.verdict.reason;
}

// The landmark is the RED frame: the same frame painted grey is not found (not a false verdict).
TEST(StaticPort, GreyFrameIsNotFound) {
  Scene sc;
  sc.frame_rgb = cv::Scalar(120, 120, 120);
  const Result r = Inspect("static_port_left_fwd", sc);
  EXPECT_FALSE(r.analysis.detection.found) << r.analysis.detection.reason;
  EXPECT_EQ(r.verdict.outcome, Outcome::kNotFound);
}

// The believed pose 0.47 m forward of the truth puts the aft port's projection on the forward
// port's frame: the inspector still returns the aft frame (the frame variant and the common
// offset of both ports), not the nearest one.
TEST(StaticPort, PortsOfOneSideAreNotConfused) {
  const Result r = Inspect("static_port_left_aft", {}, 1.0, -0.47, 800);
  ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
  EXPECT_GE(r.iou, kMinIou);
  Scene sc;
  sc.cover = Cover::kPadRed;
  // Only the forward port is covered: inspecting the aft one must say UNCOVERED.
  const Result q = Inspect("static_port_left_aft", sc, 1.0, -0.47, 800, "static_port_left_fwd");
  ASSERT_TRUE(q.analysis.detection.found) << q.analysis.detection.reason;
  EXPECT_GE(q.iou, kMinIou);
  EXPECT_EQ(q.verdict.outcome, Outcome::kRegular) << q.verdict.reason;
}

TEST(StaticPort, VerdictsHoldUnderNoiseAndAtTheInspectionZoom) {
  for (Cover c : {Cover::kNone, Cover::kPadRed, Cover::kCupRed}) {
    Scene sc;
    sc.cover = c;
    sc.noise_sigma = 8;
    sc.seed = 7 + static_cast<uint32_t>(c);
    const std::string id = "static_port_left_fwd";
    const double zoom = P().ac.catalog.Item(id).zoom;
    for (double z : {1.0, zoom}) {
      const Result r = Inspect(id, sc, z, 0.3, z > 1 ? 300 : 800);
      ASSERT_TRUE(r.analysis.detection.found) << "zoom " << z << ": " << r.analysis.detection.reason;
      EXPECT_GE(r.iou, kMinIou) << "zoom " << z;
      EXPECT_EQ(r.verdict.outcome, c == Cover::kNone ? Outcome::kRegular : Outcome::kIrregular)
          << "zoom " << z << ": " << r.verdict.reason;
    }
  }
}

}  // namespace
}  // namespace preflight
