// The Pitot probe inspector (thesis §3.6.5 INTACT/BROKEN, §3.6.6 REMOVED/IN PLACE): synthetic views
// with a known answer — the built-in A320's probes painted where the TRUE pose puts them (metal on
// a uniform skin), a red rectangle over the tube head (the cover), a probe whose tube is cut (the
// catalog's broken geometry), the robot looking from a believed pose that is off — then rendered
// views of the built-in A320 at P2 through the CLI, and the small CI sweep behind gate terms.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "inspect/image/item_inspector.h"
#include "sim/files.h"
#include "synthetic_door.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using testing::Prior;

enum class Probe { kIntact, kCut, kCovered, kAbsent };

struct Scene {
  Probe fwd = Probe::kIntact;  ///< pitot_left_fwd
  Probe aft = Probe::kIntact;  ///< pitot_left_aft
  double noise_sigma = 0;
};

// The world's probe geometry for a drawn state (the catalog's broken state for a cut tube).
const Aircraft& World(bool fwd_cut, bool aft_cut) {
  static std::map<int, Aircraft> cache;
  const int key = (fwd_cut ? 1 : 0) + (aft_cut ? 2 : 0);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  ItemStates st;
  const ItemState broken =
      MakeItemState(ItemType::kPitotProbe, "broken", {{"broken_fraction", 0.45}, {"bend_deg", 0.0}});
  if (fwd_cut) st["pitot_left_fwd"] = broken;
  if (aft_cut) st["pitot_left_aft"] = broken;
  return cache.emplace(key, BuildA320({}, st)).first->second;
}

Image8 Paint(const Eigen::Isometry3d& X_true, const PtzState& s, const Scene& sc) {
  const testing::TestPrior& P = Prior();
  const CameraIntrinsics& k = P.camera.IntrinsicsAt(s.zoom);
  cv::Mat img(k.height, k.width, CV_8UC3);
  for (int y = 0; y < img.rows; ++y) img.row(y).setTo(cv::Scalar(210 - 20 * y / img.rows, 210 - 20 * y / img.rows, 205 - 20 * y / img.rows));
  cv::line(img, cv::Point(0, k.height / 3), cv::Point(k.width, k.height / 3 + 40), cv::Scalar(170, 170, 170), 1);
  const Aircraft& w = World(sc.fwd == Probe::kCut, sc.aft == Probe::kCut);
  // The fixed parts nearby: the left AoA probe (metal) and the left static ports' red frames.
  img.setTo(cv::Scalar(120, 122, 126),
            testing::Mask(ProjectItem(P.camera, w.model, w.catalog.Item("aoa_left"), X_true, s)));
  for (const char* id : {"static_port_left_fwd", "static_port_left_aft"})
    img.setTo(cv::Scalar(165, 25, 25), testing::Mask(ProjectItem(P.camera, w.model, w.catalog.Item(id), X_true, s,
                                                                 {std::string(id) + "/frame"})));
  for (const auto& [id, what] : {std::pair<std::string, Probe>{"pitot_left_fwd", sc.fwd}, {"pitot_left_aft", sc.aft}}) {
    if (what == Probe::kAbsent) continue;
    const CatalogItem& it = w.catalog.Item(id);
    const ProjectedItem pm = ProjectItem(P.camera, w.model, it, X_true, s, {id + "/probe"});
    if (!pm.in_view) continue;
    img.setTo(cv::Scalar(120, 122, 126), testing::Mask(pm));
    if (what == Probe::kCovered) {
      // A red rectangle over the tube head (the thesis's "red cubic shape"), the tube's length.
      Eigen::Vector2d a, b;
      ProjectPoint(P.camera, X_true, s, it.key_points[3].p_A, &a);  // tube_aft
      ProjectPoint(P.camera, X_true, s, it.key_points[2].p_A, &b);  // tube_tip
      const cv::Point2d c(0.5 * (a.x() + b.x()), 0.5 * (a.y() + b.y()));
      const double len = (b - a).norm();
      const cv::RotatedRect r(cv::Point2f(static_cast<float>(c.x), static_cast<float>(c.y)),
                              cv::Size2f(static_cast<float>(1.1 * len), static_cast<float>(0.16 * len)),
                              static_cast<float>(std::atan2(b.y() - a.y(), b.x() - a.x()) * 180 / CV_PI));
      cv::Point2f v[4];
      r.points(v);
      std::vector<cv::Point> poly;
      for (const auto& q : v) poly.emplace_back(static_cast<int>(q.x), static_cast<int>(q.y));
      cv::fillConvexPoly(img, poly, cv::Scalar(200, 30, 28));
    }
  }
  if (sc.noise_sigma > 0) {
    cv::Mat n(img.size(), CV_16SC3), f;
    cv::theRNG().state = 7;
    cv::randn(n, cv::Scalar::all(0), cv::Scalar::all(sc.noise_sigma));
    img.convertTo(f, CV_16SC3);
    f += n;
    f.convertTo(img, CV_8UC3);
  }
  return image::FromMat(img);
}

struct Result {
  ViewAnalysis a;
  std::vector<Verdict> v;  ///< INTACT/BROKEN, REMOVED/IN PLACE
  double centre_err_px = 0;
};

// The robot at P2, believed 0.3 m aft / 0.2 m out and 5° off; the camera pointed from the TRUE
// pose at the item (re-centred, as the loop would) at `zoom` (0 = the catalog's inspection zoom).
Result Inspect(const std::string& id, const Scene& sc, double zoom = 0) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.ac.catalog.Item(id);
  const Eigen::Isometry3d X_true = P.AtCheckpoint("P2");
  Eigen::Isometry3d X_bel = X_true;
  X_bel.translation() += Eigen::Vector3d(0.3, -0.2, 0);
  X_bel.linear() = RotZ(5 * kDegToRad) * X_true.linear();
  const double z = P.camera.SnapZoom(zoom > 0 ? zoom : item.zoom);
  const PtzState s = BlindPoint(P.camera, X_true, item.p_AI, z);
  const Image8 img = Paint(X_true, s, sc);
  ViewInput v;
  v.image = &img;
  v.image_index = 0;
  v.commanded = s;
  v.X_AR_prior = X_bel;
  v.position_uncertainty_px = zoom > 0 && zoom < item.zoom ? 900 : 500;
  v.zoomed = z >= P.camera.SnapZoom(item.zoom) - 1e-9;
  auto insp = MakeImageInspector(ItemType::kPitotProbe);
  EXPECT_TRUE(insp);
  ItemContext ctx{&P.prior, &item};
  Result r;
  r.a = insp->Analyze(ctx, v);
  r.v = insp->Decide(ctx, {r.a});
  EXPECT_EQ(r.v.size(), 2u);
  Eigen::Vector2d c;
  ProjectPoint(P.camera, X_true, s, item.p_AI, &c);
  r.centre_err_px = (r.a.detection.centre_px - c).norm();
  std::printf("  %s: %s\n", id.c_str(), r.a.detection.reason.c_str());
  for (const auto& x : r.v) std::printf("    %s %s: %s\n", ToString(x.type).c_str(), OutcomeName(x.outcome), x.reason.c_str());
  return r;
}

const Verdict& Get(const Result& r, Verification t) {
  for (const auto& x : r.v)
    if (x.type == t) return x;
  static Verdict none;
  ADD_FAILURE() << "no verdict " << ToString(t);
  return none;
}

TEST(PitotProbe, IntactProbeIsLocatedRemovedAndIntact) {
  for (const char* id : {"pitot_left_fwd", "pitot_left_aft"}) {
    const Result r = Inspect(id, {});
    ASSERT_TRUE(r.a.detection.found) << id << ": " << r.a.detection.reason;
    EXPECT_EQ(Get(r, Verification::kRemovedInPlace).outcome, Outcome::kRegular) << id;
    EXPECT_EQ(Get(r, Verification::kIntactBroken).outcome, Outcome::kRegular) << id;
  }
}

TEST(PitotProbe, WideViewTellsTheTwoProbesApart) {
  // At zoom 1 both probes are in view; each item's detection must be its own probe.
  for (const char* id : {"pitot_left_fwd", "pitot_left_aft"}) {
    const Result r = Inspect(id, {}, 1.0);
    ASSERT_TRUE(r.a.detection.found) << id << ": " << r.a.detection.reason;
    EXPECT_LT(r.centre_err_px, 25) << id;
    EXPECT_EQ(Get(r, Verification::kRemovedInPlace).outcome, Outcome::kRegular) << id;
  }
}

TEST(PitotProbe, RedRectangleIsACoverInPlaceAndTheProbeIsNotJudged) {
  Scene sc;
  sc.fwd = Probe::kCovered;
  const Result r = Inspect("pitot_left_fwd", sc);
  ASSERT_TRUE(r.a.detection.found) << r.a.detection.reason;
  EXPECT_EQ(Get(r, Verification::kRemovedInPlace).outcome, Outcome::kIrregular);
  const Verdict& ib = Get(r, Verification::kIntactBroken);
  EXPECT_EQ(ib.outcome, Outcome::kNotFound);
  EXPECT_NE(ib.reason.find("cover is IN PLACE"), std::string::npos) << ib.reason;
  // The uncovered neighbour is REMOVED even though the red cover is in its wide view.
  const Result o = Inspect("pitot_left_aft", sc, 1.0);
  ASSERT_TRUE(o.a.detection.found) << o.a.detection.reason;
  EXPECT_EQ(Get(o, Verification::kRemovedInPlace).outcome, Outcome::kRegular);
}

TEST(PitotProbe, CutTubeIsBroken) {
  Scene sc;
  sc.fwd = Probe::kCut;
  const Result r = Inspect("pitot_left_fwd", sc);
  ASSERT_TRUE(r.a.detection.found) << r.a.detection.reason;
  EXPECT_EQ(Get(r, Verification::kRemovedInPlace).outcome, Outcome::kRegular);
  EXPECT_EQ(Get(r, Verification::kIntactBroken).outcome, Outcome::kIrregular);
}

TEST(PitotProbe, VerdictsHoldUnderNoise) {
  Scene sc;
  sc.noise_sigma = 6;
  const Result r = Inspect("pitot_left_fwd", sc);
  ASSERT_TRUE(r.a.detection.found) << r.a.detection.reason;
  EXPECT_EQ(Get(r, Verification::kIntactBroken).outcome, Outcome::kRegular);
  sc.fwd = Probe::kCut;
  const Result b = Inspect("pitot_left_fwd", sc);
  EXPECT_EQ(Get(b, Verification::kIntactBroken).outcome, Outcome::kIrregular);
}

TEST(PitotProbe, NoProbeIsNotFound) {
  Scene sc;
  sc.fwd = sc.aft = Probe::kAbsent;
  const Result r = Inspect("pitot_left_fwd", sc);
  EXPECT_FALSE(r.a.detection.found);
  for (const auto& x : r.v) EXPECT_EQ(x.outcome, Outcome::kNotFound) << x.reason;
}

// --- rendered views of the built-in A320 at P2, through the CLI (the harness renders) ---------

bool HaveCli() { return fs::exists(fs::path(PREFLIGHT_BINARY_DIR) / "tools" / "preflight"); }

std::map<std::string, nlohmann::json> RunPitots(const std::string& name, const std::string& fwd_state) {
  using testing_cli::Preflight;
  const fs::path dir = testing_cli::TempDir("pitot_" + name);
  fs::create_directories(dir);
  std::ofstream(dir / "s.yaml") << "version: 1\nseed: 7\nrobot:\n  checkpoints: [P2]\nitems:\n  pitot_left_fwd: "
                                << fwd_state << "\nenvironment:\n  site: tarmac\n  time: day\n";
  const testing_cli::CliRun r = Preflight("run " + (dir / "s.yaml").string() + " --out " + (dir / "out").string(), name);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  std::map<std::string, nlohmann::json> out;
  const nlohmann::json m = nlohmann::json::parse(ReadFile(dir / "out" / "metrics.json"));
  for (const auto& v : m["walkaround"]["verdicts"])
    if (v["item_id"] == "pitot_left_fwd") out[v["verification"].get<std::string>()] = v;
  fs::remove_all(dir);
  return out;
}

TEST(PitotRendered, NominalProbeAtP2IsIntactAndUncovered) {
  if (!HaveCli()) GTEST_SKIP() << "build the preflight target first";
  auto v = RunPitots("intact", "intact");
  EXPECT_EQ(v["removed_in_place"]["outcome"], "regular") << v["removed_in_place"].dump(1);
  EXPECT_EQ(v["intact_broken"]["outcome"], "regular") << v["intact_broken"].dump(1);
}

TEST(PitotRendered, CoveredProbeAtP2IsInPlace) {
  if (!HaveCli()) GTEST_SKIP() << "build the preflight target first";
  auto v = RunPitots("covered", "covered");
  EXPECT_EQ(v["removed_in_place"]["outcome"], "irregular") << v["removed_in_place"].dump(1);
  EXPECT_EQ(v["intact_broken"]["outcome"], "not_found") << v["intact_broken"].dump(1);
}

TEST(PitotRendered, BrokenProbeAtP2IsBroken) {
  if (!HaveCli()) GTEST_SKIP() << "build the preflight target first";
  auto v = RunPitots("broken", "{state: broken, broken_fraction: 0.5, bend_deg: 0}");
  EXPECT_EQ(v["removed_in_place"]["outcome"], "regular") << v["removed_in_place"].dump(1);
  EXPECT_EQ(v["intact_broken"]["outcome"], "irregular") << v["intact_broken"].dump(1);
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {
// Development: PREFLIGHT_PITOT_DEV_JPG=a.jpg:b.jpg writes a.jpg.png … (the harness's overlays, to look at).
TEST(PitotDev, OverlaysToPng) {
  const char* env = std::getenv("PREFLIGHT_PITOT_DEV_JPG");
  if (!env) GTEST_SKIP() << "set PREFLIGHT_PITOT_DEV_JPG";
  std::stringstream ss(env);
  std::string f;
  while (std::getline(ss, f, ':')) {
    cv::Mat m = cv::imread(f);
    ASSERT_FALSE(m.empty()) << f;
    cv::imwrite(f + ".png", m);
  }
}
}  // namespace
}  // namespace preflight

namespace preflight {
namespace {
// The CI sweep (scenarios/examples/walkaround_pitot_ci.yaml: the left forward probe intact,
// covered, broken at P2, clear day, 0.5 m / ±15°) behind the goals. The goals are NOT met
// yet (README "Pitot probe and cover"); the test asserts the gate ran on every probe and, as a
// LABELLED REGRESSION BOUND (not a goal), that the probes of the set are located and none of the
// covers in the set is missed (the worst miss: a covered probe called REMOVED).
TEST(PitotCi, SweepRunsBehindTheGoalsAndMissesNoCover) {
  if (!fs::exists(fs::path(PREFLIGHT_BINARY_DIR) / "tools" / "preflight")) GTEST_SKIP() << "build the preflight target first";
  const fs::path out = testing_cli::TempDir("pitot_ci");
  const std::string sweep = (fs::path(PREFLIGHT_SOURCE_DIR) / "scenarios/examples/walkaround_pitot_ci.yaml").string();
  const testing_cli::CliRun r = testing_cli::Preflight(
      "sweep " + sweep + " --jobs 2 --out " + out.string() +
          " --gate \"pitot_probe.removed_in_place.fnr<=0,pitot_probe.intact_broken.fnr<=0,pitot_probe.detection>=0.98\"",
      "pitotci");
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.out << r.err;
  const nlohmann::json m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["walkaround"]["totals"]["pitot_probe.items"].get<double>(), 6);
  int covers = 0;
  for (const auto& v : m["walkaround"]["verdicts"]) {
    if (v["item_type"] != "pitot_probe" || v["verification"] != "removed_in_place") continue;
    if (v["truth_irregular"].get<bool>()) {
      ++covers;
      EXPECT_NE(v["outcome"], "regular") << "a missed cover: " << v.dump(1);
    }
  }
  EXPECT_EQ(covers, 1);
  fs::remove_all(out);
}
}  // namespace
}  // namespace preflight
