// The acquisition step machine (thesis §3.1) driven by a fake camera that draws the synthetic
// door where the TRUE pose puts it: blind → re-centre + zoom → inspect; not found; refocus.

#include <gtest/gtest.h>

#include <functional>

#include "inspect/image/walkaround.h"
#include "sim/error.h"
#include "synthetic_door.h"

namespace preflight {
namespace {

using testing::DoorState;
using testing::Prior;
using testing::SyntheticScene;

struct Drive {
  std::vector<std::string> purposes;
  std::vector<PtzState> states;
  ItemInspection result;
};

// The robot is at P3 but believes it is 0.5 m / 0.3 m / 8° off. The camera reaches the
// commanded pan/tilt with a small repeatability error the robot does not know.
Drive DriveLoop(const std::function<SyntheticScene(int image)>& scene, const AcquisitionOptions& opt = {},
          const std::string& item = "oxygen_bay") {
  const testing::TestPrior& P = Prior();
  const Eigen::Isometry3d X_true = P.AtCheckpoint();
  Eigen::Isometry3d X_believed = X_true;
  X_believed.translation() += Eigen::Vector3d(0.5, -0.3, 0);
  X_believed.linear() = RotZ(8 * kDegToRad) * X_true.linear();
  ItemAcquisition acq(P.prior, X_believed, "P3", item, opt);
  Drive d;
  ItemAcquisition::ImageRequest r = acq.Next(nullptr);
  int k = 0;
  while (!r.done) {
    EXPECT_LT(k, 20) << "the loop must be bounded";
    if (k >= 20) break;
    d.purposes.push_back(r.purpose);
    d.states.push_back(r.ptz);
    PtzState actual = r.ptz;
    actual.pan += 0.04 * kDegToRad;
    actual.tilt -= 0.03 * kDegToRad;
    const Image8 img = testing::RenderSynthetic(X_true, actual, scene(k++));
    r = acq.Next(&img);
  }
  EXPECT_TRUE(acq.Next(nullptr).done);  // after done, done again
  d.result = acq.result();
  return d;
}

SyntheticScene Door(DoorState s, double blur = 0) {
  SyntheticScene sc;
  sc.state = s;
  sc.blur_sigma_px = blur;
  return sc;
}

const Verdict& Get(const ItemInspection& r, Verification v) {
  for (const auto& x : r.verdicts)
    if (x.type == v) return x;
  throw std::runtime_error("no verdict");
}

TEST(Acquisition, BlindThenRecentredZoomThenInspect) {
  const Drive d = DriveLoop([](int) { return Door(DoorState::kClosedLatched); });
  ASSERT_EQ(d.purposes, (std::vector<std::string>{"blind", "zoom"}));
  const testing::TestPrior& P = Prior();
  EXPECT_EQ(d.states[0].zoom, 1.0);                              // wide_zoom
  EXPECT_EQ(d.states[1].zoom, P.camera.SnapZoom(P.door().zoom));  // the catalog zoom
  // Re-centred: on the zoomed image the true door centre is near the principal point (within
  // 3 % of the width: the re-centring is exact, the centroid of the detection is not the CAD centre).
  Eigen::Vector2d px;
  ASSERT_TRUE(ProjectPoint(P.camera, P.AtCheckpoint(), d.states[1], P.door().p_AI, &px));
  const CameraIntrinsics& k = P.camera.IntrinsicsAt(d.states[1].zoom);
  EXPECT_LT((px - Eigen::Vector2d(k.cx, k.cy)).norm(), 0.03 * k.width);
  const ItemInspection& r = d.result;
  EXPECT_TRUE(r.found) << r.reason;
  EXPECT_EQ(r.item_id, "oxygen_bay");
  EXPECT_EQ(r.checkpoint_id, "P3");
  ASSERT_EQ(r.images.size(), 2u);
  for (const ImageRecord& rec : r.images) {
    EXPECT_TRUE(rec.detection.found) << rec.purpose << ": " << rec.detection.reason;
    EXPECT_FALSE(rec.projected_outline_px.empty());
    EXPECT_TRUE(rec.timings_s.count("total"));
  }
  EXPECT_FALSE(r.images[1].reprojected_outline_px.empty());
  EXPECT_TRUE(r.pose.ok) << r.pose.reason;
  EXPECT_EQ(r.pose.image_index, 1);
  ASSERT_EQ(r.verdicts.size(), 2u);
  EXPECT_EQ(Get(r, Verification::kClosedOpen).outcome, Outcome::kRegular);
  EXPECT_EQ(Get(r, Verification::kLatchedUnlatched).outcome, Outcome::kRegular);
  EXPECT_EQ(Get(r, Verification::kLatchedUnlatched).image_index, 1);  // decided on the zoomed image
  // The re-estimated robot pose is nearer the truth than the belief (0.58 m off) at the door's
  // range — translation along the line of sight is what a 0.45 m door constrains least.
  EXPECT_LT((r.pose.X_AR.translation() - P.AtCheckpoint().translation()).norm(), 0.58);
}

TEST(Acquisition, DefectsAreReported) {
  const Drive open = DriveLoop([](int) { return Door(DoorState::kOpenGap); });
  EXPECT_EQ(Get(open.result, Verification::kClosedOpen).outcome, Outcome::kIrregular);
  EXPECT_EQ(Get(open.result, Verification::kLatchedUnlatched).outcome, Outcome::kIrregular);
  const Drive unl = DriveLoop([](int) { return Door(DoorState::kClosedUnlatched); });
  EXPECT_EQ(Get(unl.result, Verification::kClosedOpen).outcome, Outcome::kRegular);
  EXPECT_EQ(Get(unl.result, Verification::kLatchedUnlatched).outcome, Outcome::kIrregular);
}

TEST(Acquisition, NotFoundAfterABoundedReacquisition) {
  // The synthetic skin without a door is nearly featureless: below the default sharpness it
  // would count as blurred (and be refocused once). Here any image counts as sharp.
  AcquisitionOptions sharp;
  sharp.min_sharpness = 1e-9;
  const Drive d = DriveLoop([](int) { return Door(DoorState::kAbsent); }, sharp);
  ASSERT_EQ(d.purposes, (std::vector<std::string>{"blind", "reacquire", "reacquire"}));
  // Re-acquisition: heading hypotheses either side of the blind pointing.
  EXPECT_LT(d.states[1].pan, d.states[0].pan);
  EXPECT_GT(d.states[2].pan, d.states[0].pan);
  const ItemInspection& r = d.result;
  EXPECT_FALSE(r.found);
  ASSERT_EQ(r.verdicts.size(), 2u);
  for (const Verdict& v : r.verdicts) {
    EXPECT_EQ(v.outcome, Outcome::kNotFound);
    EXPECT_NE(v.reason.find("not found"), std::string::npos) << v.reason;
  }
  EXPECT_NE(r.reason.find("not found after 3 image"), std::string::npos) << r.reason;
  AcquisitionOptions few = sharp;
  few.max_images = 2;
  EXPECT_EQ(DriveLoop([](int) { return Door(DoorState::kAbsent); }, few).purposes.size(), 2u);
}

TEST(Acquisition, RefocusOnABlurredImageThenInspect) {
  // The first image is taken before the auto-focus settled (thesis Fig. 3.30d).
  auto scene = [](int k) { return Door(DoorState::kClosedLatched, k == 0 ? 12.0 : 0.0); };
  const Drive d = DriveLoop(scene);
  ASSERT_EQ(d.purposes, (std::vector<std::string>{"blind", "refocus", "zoom"}));
  EXPECT_EQ(d.states[1].pan, d.states[0].pan);  // the same view again
  EXPECT_EQ(d.states[1].tilt, d.states[0].tilt);
  EXPECT_EQ(d.states[1].zoom, d.states[0].zoom);
  EXPECT_TRUE(d.result.found);
  EXPECT_EQ(Get(d.result, Verification::kClosedOpen).outcome, Outcome::kRegular);
  // Without the refocus step (the thesis): blur → not found.
  AcquisitionOptions thesis;
  thesis.refocus_retries = 0;
  thesis.max_reacquisitions = 0;
  const Drive t = DriveLoop(scene, thesis);
  ASSERT_EQ(t.purposes, (std::vector<std::string>{"blind"}));
  EXPECT_FALSE(t.result.found);
  EXPECT_NE(t.result.reason.find("blurred"), std::string::npos) << t.result.reason;
}

TEST(Acquisition, SameImagesSameDecisions) {
  const Drive a = DriveLoop([](int) { return Door(DoorState::kOpenGap); });
  const Drive b = DriveLoop([](int) { return Door(DoorState::kOpenGap); });
  ASSERT_EQ(a.states.size(), b.states.size());
  for (size_t i = 0; i < a.states.size(); ++i) {
    EXPECT_EQ(a.states[i].pan, b.states[i].pan);
    EXPECT_EQ(a.states[i].tilt, b.states[i].tilt);
  }
  for (size_t i = 0; i < a.result.verdicts.size(); ++i) {
    EXPECT_EQ(a.result.verdicts[i].score, b.result.verdicts[i].score);
    EXPECT_EQ(a.result.verdicts[i].reason, b.result.verdicts[i].reason);
  }
}

TEST(Acquisition, ItemsWithoutInspectorAndBadInput) {
  EXPECT_TRUE(HasImageInspector(ItemType::kOxygenBay));
  EXPECT_TRUE(HasImageInspector(ItemType::kEngine));
  EXPECT_TRUE(HasImageInspector(ItemType::kPitotProbe));
  EXPECT_FALSE(HasImageInspector(ItemType::kAoaProbe));
  const testing::TestPrior& P = Prior();
  ItemAcquisition eng(P.prior, P.AtCheckpoint("P2"), "P2", "aoa_left");  // no inspector yet
  const auto r = eng.Next(nullptr);
  EXPECT_TRUE(r.done);
  for (const Verdict& v : eng.result().verdicts) EXPECT_EQ(v.outcome, Outcome::kNotFound);  // the AoA probe has none yet
  EXPECT_NE(eng.result().reason.find("no image inspector"), std::string::npos) << eng.result().reason;
  EXPECT_THROW(ItemAcquisition(P.prior, P.AtCheckpoint(), "P3", "no_such_item"), InputError);
  WalkaroundPrior incomplete = P.prior;
  incomplete.cad = nullptr;
  EXPECT_THROW(ItemAcquisition(incomplete, P.AtCheckpoint(), "P3", "oxygen_bay"), InputError);
  AcquisitionOptions bad;
  bad.max_images = 0;
  std::string err;
  EXPECT_FALSE(bad.IsValid(&err));
  EXPECT_NE(err.find("max_images"), std::string::npos);
  EXPECT_THROW(ItemAcquisition(P.prior, P.AtCheckpoint(), "P3", "oxygen_bay", bad), InputError);
  EXPECT_STREQ(OutcomeName(Outcome::kNotFound), "not_found");
  // A missing image (the harness could not take it) ends the loop with a reason.
  ItemAcquisition acq(P.prior, P.AtCheckpoint(), "P3", "oxygen_bay");
  EXPECT_FALSE(acq.Next(nullptr).done);
  EXPECT_TRUE(acq.Next(nullptr).done);
  EXPECT_NE(acq.result().reason.find("no image delivered"), std::string::npos);
}

}  // namespace
}  // namespace preflight
