// The engine inspector (thesis §3.6.4, CLEAR/UNCLEAR): a synthetic drawn fan of 36 blades with a
// known answer for each stage (the Hough circle and centre, CLEAR, one blade missing, a blob on
// the blades), then rendered views of the built-in A320 at P6 through the CLI (nominal, foreign
// object, missing blade).
//
// Development: PREFLIGHT_ENGINE_DEV_DIRS=dir1:dir2 (`preflight render … --item engine_left`
// outputs) analyses each image from its believed pose and writes dirN/engine_overlay.png.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "inspect/image/item_inspector.h"
#include "synthetic_door.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using testing::Prior;

enum class Fan { kClear, kMissingBlade, kBlob };

struct Drawn {
  Image8 image;
  cv::Point2d centre;
  double radius = 0;  // blade tip radius, pixels
};

// The fan drawn where the CAD fan projects from the true pose at P6: a bright lip ring, the dark
// duct, 36 bright blades 5° wide on a dark background, the spinner disc; one blade left out
// (kMissingBlade) or a bright blob on the blades (kBlob). The camera pointed at the fan centre.
Drawn DrawFan(Fan fan, const PtzState& s, const Eigen::Isometry3d& X_AR) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.ac.catalog.Item("engine_left");
  const ProjectedItem pf = ProjectItem(P.camera, P.ac.model, item, X_AR, s, {"engine_left/fan"});
  std::vector<cv::Point2f> pts;
  for (const auto& q : pf.outline_px) pts.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  cv::Point2f c;
  float r = 0;
  cv::minEnclosingCircle(pts, c, r);
  const CameraIntrinsics& K = P.camera.IntrinsicsAt(s.zoom);
  cv::Mat g(K.height, K.width, CV_8UC1, cv::Scalar(120));
  cv::circle(g, c, static_cast<int>(1.14 * r), 220, cv::FILLED, cv::LINE_AA);
  cv::circle(g, c, static_cast<int>(1.06 * r), 30, cv::FILLED, cv::LINE_AA);
  cv::circle(g, c, static_cast<int>(r), 50, cv::FILLED, cv::LINE_AA);
  for (int k = 0; k < 36; ++k) {
    if (fan == Fan::kMissingBlade && k == 7) continue;
    std::vector<cv::Point> wedge{cv::Point(c)};
    for (int j = 0; j <= 8; ++j) {
      const double a = (10.0 * k + 5.0 * j / 8) * kDegToRad;
      wedge.emplace_back(static_cast<int>(std::lround(c.x + r * std::cos(a))),
                         static_cast<int>(std::lround(c.y + r * std::sin(a))));
    }
    cv::fillConvexPoly(g, wedge, 170, cv::LINE_AA);
  }
  if (fan == Fan::kBlob)
    cv::circle(g, cv::Point2d(c.x + 0.65 * r * std::cos(0.7), c.y + 0.65 * r * std::sin(0.7)),
               static_cast<int>(0.12 * r), 240, cv::FILLED, cv::LINE_AA);
  cv::circle(g, c, static_cast<int>(0.37 * r), 140, cv::FILLED, cv::LINE_AA);
  cv::GaussianBlur(g, g, cv::Size(0, 0), 1.0);
  cv::Mat rgb;
  cv::cvtColor(g, rgb, cv::COLOR_GRAY2RGB);
  return {image::FromMat(rgb), c, r};
}

struct Result {
  Drawn drawn;
  ViewAnalysis a;
  Verdict v;
};

// The robot believed 0.3 m / 0.2 m / 4° off at P6; the fan drawn from the true pose.
Result Inspect(Fan fan) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.ac.catalog.Item("engine_left");
  const Eigen::Isometry3d X_true = P.AtCheckpoint("P6");
  Eigen::Isometry3d X_believed = X_true;
  X_believed.translation() += Eigen::Vector3d(0.3, 0.2, 0);
  X_believed.linear() = RotZ(4 * kDegToRad) * X_true.linear();
  const PtzState s = BlindPoint(P.camera, X_true, item.p_AI, 1.0);
  Result r;
  r.drawn = DrawFan(fan, s, X_true);
  ViewInput v;
  v.image = &r.drawn.image;
  v.image_index = 0;
  v.commanded = s;
  v.X_AR_prior = X_believed;
  v.position_uncertainty_px = 500;
  auto insp = MakeImageInspector(ItemType::kEngine);
  EXPECT_NE(insp, nullptr);
  ItemContext ctx{&P.prior, &item};
  r.a = insp->Analyze(ctx, v);
  const std::vector<Verdict> vs = insp->Decide(ctx, {r.a});
  EXPECT_EQ(vs.size(), 1u);
  if (!vs.empty()) r.v = vs[0];
  std::printf("  %s | %s\n", r.a.detection.reason.c_str(), r.v.reason.c_str());
  return r;
}

TEST(Engine, SyntheticFanHoughCircleIsTheFan) {
  const Result r = Inspect(Fan::kClear);
  ASSERT_TRUE(r.a.detection.found) << r.a.detection.reason;
  // The detected circle: centre within 2 % and radius within 8 % of the drawn blade disc (the
  // chosen circle may be the duct's edge, 6 % outside the tips).
  const double d = (r.a.detection.centre_px - Eigen::Vector2d(r.drawn.centre.x, r.drawn.centre.y)).norm();
  EXPECT_LT(d, 0.02 * r.drawn.radius);
  const double R = (r.a.detection.contour_px[0] - r.a.detection.centre_px).norm();
  EXPECT_NEAR(R / r.drawn.radius, 1.0, 0.08);
}

TEST(Engine, SyntheticClearFanIsClear) {
  const Result r = Inspect(Fan::kClear);
  EXPECT_EQ(r.v.type, Verification::kClearUnclear);
  EXPECT_EQ(r.v.outcome, Outcome::kRegular) << r.v.reason;
  EXPECT_EQ(r.v.image_index, 0);
}

TEST(Engine, SyntheticMissingBladeIsUnclearAtThatBlade) {
  const Result r = Inspect(Fan::kMissingBlade);
  ASSERT_EQ(r.v.outcome, Outcome::kIrregular) << r.v.reason;
  // The evidence ROI is on the missing blade (drawn at 70–75°, image angles).
  ASSERT_FALSE(r.v.roi.empty());
  Eigen::Vector2d m(0, 0);
  for (const auto& q : r.v.roi) m += q;
  m /= static_cast<double>(r.v.roi.size());
  const double ang = std::atan2(m.y() - r.drawn.centre.y, m.x() - r.drawn.centre.x) / kDegToRad;
  EXPECT_NEAR(ang, 72.5, 15.0) << r.v.reason;
}

TEST(Engine, SyntheticBlobOnTheBladesIsUnclear) {
  const Result r = Inspect(Fan::kBlob);
  EXPECT_EQ(r.v.outcome, Outcome::kIrregular) << r.v.reason;
}

TEST(Engine, NoFanInTheImageIsNotFound) {
  const testing::TestPrior& P = Prior();
  const CatalogItem& item = P.ac.catalog.Item("engine_left");
  const Eigen::Isometry3d X = P.AtCheckpoint("P6");
  const PtzState s = BlindPoint(P.camera, X, item.p_AI, 1.0);
  const CameraIntrinsics& K = P.camera.IntrinsicsAt(s.zoom);
  const Image8 img = image::FromMat(cv::Mat(K.height, K.width, CV_8UC3, cv::Scalar(120, 120, 120)));
  ViewInput v;
  v.image = &img;
  v.image_index = 0;
  v.commanded = s;
  v.X_AR_prior = X;
  auto insp = MakeImageInspector(ItemType::kEngine);
  ItemContext ctx{&P.prior, &item};
  const std::vector<Verdict> vs = insp->Decide(ctx, {insp->Analyze(ctx, v)});
  ASSERT_EQ(vs.size(), 1u);
  EXPECT_EQ(vs[0].outcome, Outcome::kNotFound) << vs[0].reason;
}

// --- rendered views of the built-in A320 at P6, through the CLI (the harness renders) ---------

nlohmann::json RunEngine(const std::string& name, const std::string& state_yaml) {
  using testing_cli::Preflight;
  const fs::path dir = testing_cli::TempDir("engine_" + name);
  fs::create_directories(dir);
  std::ofstream(dir / "s.yaml") << "version: 1\nseed: 7\nrobot:\n  checkpoints: [P6]\nitems:\n  engine_left: "
                                << state_yaml << "\nenvironment:\n  site: tarmac\n  time: day\n";
  const testing_cli::CliRun r = Preflight("run " + (dir / "s.yaml").string() + " --out " + (dir / "out").string(), name);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  const nlohmann::json m = nlohmann::json::parse(ReadFile(dir / "out" / "metrics.json"));
  for (const auto& v : m["walkaround"]["verdicts"])
    if (v["item_id"] == "engine_left") return v;
  ADD_FAILURE() << "no engine_left verdict: " << m["walkaround"].dump(1);
  return {};
}

bool HaveCli() { return fs::exists(fs::path(PREFLIGHT_BINARY_DIR) / "tools" / "preflight"); }

TEST(EngineRendered, NominalFanAtP6IsClear) {
  if (!HaveCli()) GTEST_SKIP() << "build the preflight target first";
  const nlohmann::json v = RunEngine("clear", "clear");
  EXPECT_EQ(v["outcome"], "regular") << v.dump(1);
}

TEST(EngineRendered, BoxBetweenTheBladesAtP6IsUnclear) {
  if (!HaveCli()) GTEST_SKIP() << "build the preflight target first";
  const nlohmann::json v =
      RunEngine("box", "{state: foreign_object, shape: box, angle_deg: 40, radius_fraction: 0.6, size_mm: 200}");
  EXPECT_EQ(v["outcome"], "irregular") << v.dump(1);
}

TEST(EngineRendered, MissingBladeAtP6IsUnclear) {
  if (!HaveCli()) GTEST_SKIP() << "build the preflight target first";
  const nlohmann::json v = RunEngine("blade", "{state: missing_blade, blade_index: 5}");
  EXPECT_EQ(v["outcome"], "irregular") << v.dump(1);
}

// --- development driver ---------------------------------------------------------------------

Eigen::Isometry3d Mat4(const nlohmann::json& j) {
  std::array<double, 16> a;
  for (int i = 0; i < 16; ++i) a[i] = j.at(i).get<double>();
  return FromRowMajor(a);
}

TEST(EngineDev, OverlaysOfRenders) {
  const char* env = std::getenv("PREFLIGHT_ENGINE_DEV_DIRS");
  if (!env) GTEST_SKIP() << "set PREFLIGHT_ENGINE_DEV_DIRS";
  const testing::TestPrior& P = Prior();
  std::stringstream ss(env);
  std::string d;
  while (std::getline(ss, d, ':')) {
    if (d.empty()) continue;
    const nlohmann::json j = nlohmann::json::parse(ReadFile(fs::path(d) / "frame.json"));
    const CatalogItem& item = P.ac.catalog.Item(j.at("item").get<std::string>());
    cv::Mat bgr = cv::imread((fs::path(d) / "image.png").string(), cv::IMREAD_COLOR), rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    const Image8 img = image::FromMat(rgb);
    ViewInput v;
    v.image = &img;
    v.image_index = 0;
    v.commanded.pan = j.at("pan_deg").get<double>() * kDegToRad;
    v.commanded.tilt = j.at("tilt_deg").get<double>() * kDegToRad;
    v.commanded.zoom = j.at("zoom").get<double>();
    v.X_AR_prior = RobotPoseFromCamera(P.camera, Mat4(j.at("X_AC_believed")), v.commanded);
    auto insp = MakeImageInspector(item.type);
    ItemContext ctx{&P.prior, &item};
    const ViewAnalysis a = insp->Analyze(ctx, v);
    std::printf("DEV %s | %s | %s\n", d.c_str(), a.detection.reason.c_str(),
                a.evidence.empty() ? "-" : a.evidence[0].reason.c_str());
    auto draw = [&](const std::vector<Eigen::Vector2d>& p, cv::Scalar c, int t) {
      if (p.size() < 2) return;
      std::vector<std::vector<cv::Point>> cs{image::ToCvPoints(p)};
      cv::polylines(bgr, cs, true, c, t, cv::LINE_AA);
    };
    draw(a.projected_outline_px, cv::Scalar(255, 0, 0), 2);
    draw(a.detection.contour_px, cv::Scalar(0, 255, 0), 2);
    for (const auto& e : a.evidence) draw(e.roi, cv::Scalar(0, 0, 255), 3);
    cv::Mat small;
    cv::resize(bgr, small, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
    cv::imwrite((fs::path(d) / "engine_overlay.png").string(), small, {cv::IMWRITE_PNG_COMPRESSION, 9});
  }
}

}  // namespace
}  // namespace preflight
