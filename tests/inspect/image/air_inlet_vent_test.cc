// The air inlet vent inspector (thesis §3.6.3) on views with a known answer: per stage, a drawn
// ellipse pair (the vent and a decoy) for EDCircles + the §3.5 matching; then the built-in A320's
// vent painted where the TRUE pose puts it at P4 / P12 — the skin, the 3 mm seam round the cut-out,
// and, open, the flap of the opened CAD (its own shade) over the dark duct — the robot looking from
// a believed pose that is off. No renderer: the image is drawn from the CAD.

#include <gtest/gtest.h>

#include <map>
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

// §3.4.2 + §3.5 stage: two ellipses drawn as dark rings on a grey image — the vent's (2:1) and a
// round one of another size beside it; the model primitive is the vent's, displaced by 40 px.
TEST(AirInletVent, EllipsePairMatchesTheVentNotTheDecoy) {
  cv::Mat g(600, 800, CV_8U, cv::Scalar(170));
  cv::ellipse(g, cv::Point(300, 300), cv::Size(120, 60), 10, 0, 360, cv::Scalar(30), 3);
  cv::ellipse(g, cv::Point(560, 320), cv::Size(70, 66), 0, 0, 360, cv::Scalar(30), 3);
  const std::vector<image::EllipseFeature> e = image::MergeEllipses(image::DetectEllipsesEd(g));
  ASSERT_GE(e.size(), 2u);
  image::EllipseFeature model;
  model.centre = {340, 290};
  model.a = 115, model.b = 62, model.angle_rad = 10 * CV_PI / 180;
  std::vector<image::Primitive> im;
  for (const auto& x : e) im.push_back(image::Primitive::FromEllipse(x));
  image::SimilarityParams sp;
  sp.delta_centre_px = 200;
  const auto m = image::MatchPrimitives({image::Primitive::FromEllipse(model)}, im, 0.5, sp);
  ASSERT_EQ(m.size(), 1u);
  ASSERT_GE(m[0].image, 0);
  EXPECT_NEAR(e[m[0].image].centre.x, 300, 4);
  EXPECT_NEAR(e[m[0].image].centre.y, 300, 4);
}

struct Scene {
  double open_deg = 0;  ///< 0 = closed
  bool absent = false;  ///< no vent painted at all
  int skin = 175;
};

// Paints the vent `id` as the TRUE pose shows it.
Image8 Paint(const std::string& id, const Eigen::Isometry3d& X_true, const PtzState& s, const Scene& sc) {
  const CameraIntrinsics& k = P().camera.IntrinsicsAt(s.zoom);
  cv::Mat img(k.height, k.width, CV_8UC3);
  for (int y = 0; y < img.rows; ++y) img.row(y).setTo(cv::Scalar::all(sc.skin - 15 + 30 * y / img.rows));
  if (sc.absent) return image::FromMat(img);
  const CatalogItem& it = P().ac.catalog.Item(id);
  const cv::Mat flap = Mask(ProjectItem(P().camera, P().ac.model, it, X_true, s, {id + "/flap"}));
  const double range = (X_AC(P().camera, X_true, s).translation() - it.p_AI).norm();
  const int seam = std::max(1, static_cast<int>(std::lround(0.003 * k.fx / range)));
  cv::Mat hole;
  cv::dilate(flap, hole, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * seam + 1, 2 * seam + 1}));
  img.setTo(cv::Scalar::all(18), hole);
  if (sc.open_deg <= 0) {
    img.setTo(cv::Scalar::all(sc.skin + 3), flap);
  } else {
    ItemStates st;
    st[id] = MakeItemState(ItemType::kAirInletVent, "open", {{"open_angle_deg", sc.open_deg}});
    static std::map<std::pair<std::string, double>, Aircraft> open_ac;
    const auto key = std::make_pair(id, sc.open_deg);
    if (!open_ac.count(key)) open_ac.emplace(key, BuildA320(A320Params{}, st));
    const Aircraft& oa = open_ac.at(key);
    const cv::Mat of = Mask(ProjectItem(P().camera, oa.model, oa.catalog.Item(id), X_true, s, {id + "/flap"}));
    // The flap tilted into the duct is in the duct's shadow.
    img.setTo(cv::Scalar::all(60), of & hole);
  }
  return image::FromMat(img);
}

struct Result {
  ViewAnalysis analysis;
  Verdict verdict;
};

// The robot at the checkpoint, believed 0.3 m aft / 0.2 m out and 5° off; the camera pointed from
// the TRUE pose at the vent (re-centred, as the loop would). At the inspection zoom the CAD is
// projected, as in the loop, from the pose re-estimated on the wide image (δ 150 px).
Result Inspect(const std::string& id, const std::string& cp_id, const Scene& sc, double zoom) {
  const CatalogItem& item = P().ac.catalog.Item(id);
  const Checkpoint& cp = P().ac.catalog.GetCheckpoint(cp_id);
  const Eigen::Isometry3d X_true = PlanarPose(cp.x, cp.y, cp.heading);
  Eigen::Isometry3d X_believed = X_true;
  X_believed.translation() += Eigen::Vector3d(0.3, -0.2, 0);
  X_believed.linear() = RotZ(5 * kDegToRad) * X_true.linear();
  auto insp = MakeImageInspector(ItemType::kAirInletVent);
  EXPECT_TRUE(insp);
  ItemContext ctx{&P().prior, &item};
  auto view = [&](double z, const Image8& img, const PtzState& s, const Eigen::Isometry3d& X_prior, double delta) {
    ViewInput v;
    v.image = &img;
    v.image_index = 0;
    v.commanded = s;
    v.X_AR_prior = X_prior;
    v.position_uncertainty_px = delta;
    v.zoomed = z > 1;
    return insp->Analyze(ctx, v);
  };
  const PtzState s = BlindPoint(P().camera, X_true, item.p_AI, P().camera.SnapZoom(zoom));
  const Image8 img = Paint(id, X_true, s, sc);
  Result r;
  if (zoom > 1) {
    const PtzState sw = BlindPoint(P().camera, X_true, item.p_AI, 1.0);
    const ViewAnalysis wide = view(1.0, Paint(id, X_true, sw, sc), sw, X_believed, 800);
    EXPECT_TRUE(wide.pose.ok) << id << ": " << wide.pose.reason;
    r.analysis = view(zoom, img, s, wide.pose.ok ? wide.pose.X_AR : X_believed, 150);
  } else {
    r.analysis = view(zoom, img, s, X_believed, 800);
  }
  const std::vector<Verdict> vs = insp->Decide(ctx, {r.analysis});
  EXPECT_EQ(vs.size(), 1u);
  if (!vs.empty()) r.verdict = vs[0];
  std::printf("  %s zoom %.1f open %.0f: %s | %s\n", id.c_str(), zoom, sc.open_deg, r.analysis.detection.reason.c_str(),
              r.verdict.reason.c_str());
  return r;
}

const std::pair<const char*, const char*> kVents[] = {{"air_inlet_vent_left", "P4"}, {"air_inlet_vent_right", "P12"}};

TEST(AirInletVent, ClosedVentIsDetectedAndClosedAtBothZooms) {
  for (const auto& [id, cp] : kVents)
    for (double zoom : {1.0, P().ac.catalog.Item(id).zoom}) {
      const Result r = Inspect(id, cp, {}, zoom);
      ASSERT_TRUE(r.analysis.detection.found) << id << " " << r.analysis.detection.reason;
      EXPECT_EQ(r.verdict.type, Verification::kClosedOpen);
      EXPECT_EQ(r.verdict.outcome, Outcome::kRegular) << id << " zoom " << zoom << ": " << r.verdict.reason;
    }
}

TEST(AirInletVent, OpenVentIsOpenFromWideToPartial) {
  for (const auto& [id, cp] : kVents)
    for (double deg : {60.0, 15.0, 5.0}) {
      Scene sc;
      sc.open_deg = deg;
      const Result r = Inspect(id, cp, sc, P().ac.catalog.Item(id).zoom);
      ASSERT_TRUE(r.analysis.detection.found) << id << " " << r.analysis.detection.reason;
      EXPECT_EQ(r.verdict.outcome, Outcome::kIrregular) << id << " " << deg << " deg: " << r.verdict.reason;
    }
}

TEST(AirInletVent, NoVentIsNotFound) {
  Scene sc;
  sc.absent = true;
  const Result r = Inspect("air_inlet_vent_left", "P4", sc, 1.0);
  EXPECT_FALSE(r.analysis.detection.found);
  EXPECT_EQ(r.verdict.outcome, Outcome::kNotFound);
}

}  // namespace
}  // namespace preflight
