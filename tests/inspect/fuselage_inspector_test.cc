// Tests of the fuselage 3D inspector (thesis §4.5) on analytic clouds with known defects.
#include "inspect/cloud/fuselage_inspector.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "sim/error.h"
#include "sim/frames.h"
#include "tests/inspect/cloud_test_clouds.h"

namespace preflight {
namespace {
using testclouds::Bump;
using testclouds::CloudSpec;
using testclouds::Groove;
using testclouds::MakeCloud;
using testclouds::Profile;
using testclouds::Surface;

// A defect counts as found when a reported defect's deepest point lies within this fraction of
// the true diameter from the true centre (the deepest point of a symmetric bump is its centre;
// noise moves it by a fraction of the flat bottom).
constexpr double kMatchFraction = 0.35;

const CloudDefect* Match(const CloudInspectionResult& r, const CloudSpec& c, const Bump& b) {
  const Eigen::Vector3d truth = testclouds::ToScanner(c, b.x, b.y, b.depth);
  const CloudDefect* best = nullptr;
  for (const auto& d : r.defects) {
    const double dist = (d.deepest_S - truth).norm();
    if (dist < kMatchFraction * b.diameter && (!best || dist < (best->deepest_S - truth).norm())) best = &d;
  }
  return best;
}

Eigen::Isometry3d SomePose() {
  return MakePose(RotZ(0.7) * RotY(-0.3) * RotX(0.2), Eigen::Vector3d(12.0, -1.5, 2.4));
}

TEST(CloudOptions, DefaultsAreThesisAndValid) {
  CloudInspectorOptions o;
  std::string err;
  EXPECT_TRUE(o.IsValid(&err)) << err;
  EXPECT_NEAR(o.angle_threshold * kRadToDeg, 0.25, 1e-12);  // §4.6
  EXPECT_DOUBLE_EQ(o.curvature_threshold, 0.3);
  EXPECT_EQ(o.surface_fit_order, 2);
}

TEST(CloudOptions, ValidationMessagesNameTheOption) {
  struct Case {
    std::function<void(CloudInspectorOptions*)> set;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {[](CloudInspectorOptions* o) { o->mls_radius = -1; }, "mls_radius = -1: must be finite and > 0"},
      {[](CloudInspectorOptions* o) { o->angle_threshold = 2.0; }, "angle_threshold = 2 rad: must be in (0, pi/2)"},
      {[](CloudInspectorOptions* o) { o->curvature_threshold = 0; }, "curvature_threshold = 0: must be in (0, 1]"},
      {[](CloudInspectorOptions* o) { o->surface_fit_order = 5; }, "surface_fit_order = 5: must be 2 (thesis), 3 or 4"},
      {[](CloudInspectorOptions* o) { o->num_threads = 0; }, "num_threads = 0: must be >= 1"},
      {[](CloudInspectorOptions* o) { o->grid_cell = -2; }, "grid_cell = -2: must be finite and >= 0 (0 = automatic)"},
      {[](CloudInspectorOptions* o) { o->noise_sigma = std::nan(""); }, "noise_sigma = nan: must be finite and > 0"},
      {[](CloudInspectorOptions* o) { o->point_depth_threshold = 1e-3; }, "must not exceed min_defect_depth"},
  };
  for (const Case& c : cases) {
    CloudInspectorOptions o;
    c.set(&o);
    std::string err;
    EXPECT_FALSE(o.IsValid(&err));
    EXPECT_NE(err.find(c.expect), std::string::npos) << "got: " << err << "\nexpected: " << c.expect;
    EXPECT_FALSE(o.IsValid(nullptr));
    // Invalid options are a verdict, not an exception.
    const CloudInspectionResult r = FuselageInspector(o).Inspect({}, Eigen::Isometry3d::Identity());
    EXPECT_EQ(r.status, CloudInspectionStatus::kInvalidOptions);
    EXPECT_NE(r.reason.find(c.expect), std::string::npos) << r.reason;
  }
}

TEST(CloudInspector, BadCloudsAreInconclusiveNotExceptions) {
  FuselageInspector insp;
  CloudInspectionResult r = insp.Inspect({}, Eigen::Isometry3d::Identity());
  EXPECT_EQ(r.status, CloudInspectionStatus::kInconclusive);
  EXPECT_NE(r.reason.find("0 valid points"), std::string::npos) << r.reason;
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 1000; ++i) line.emplace_back(i * 1e-3, 0, 0.7);
  r = insp.Inspect(line, Eigen::Isometry3d::Identity());
  EXPECT_EQ(r.status, CloudInspectionStatus::kInconclusive);
  EXPECT_NE(r.reason.find("degenerate"), std::string::npos) << r.reason;
  std::vector<Eigen::Vector3d> nans(500, Eigen::Vector3d::Constant(std::nan("")));
  r = insp.Inspect(nans, Eigen::Isometry3d::Identity());
  EXPECT_EQ(r.status, CloudInspectionStatus::kInconclusive);
}

TEST(CloudInspector, DefectFreePlaneAndCylinderGiveNoDefect) {
  FuselageInspector insp;
  for (Surface s : {Surface::kPlane, Surface::kCylinder}) {
    for (uint64_t seed : {11u, 12u, 13u}) {
      CloudSpec c;
      c.surface = s;
      c.seed = seed;
      const auto r = insp.Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
      ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << r.reason;
      EXPECT_EQ(r.NumDefects(), 0) << r.reason;
      EXPECT_EQ(r.defects.size(), 0u) << r.reason;
      // The measured smoothed noise is well below the raw σ (MLS works).
      EXPECT_LT(r.smoothed_noise, 0.5 * c.sigma);
      EXPECT_NEAR(r.spacing, c.spacing, 0.15 * c.spacing);
    }
  }
}

// Depth accuracy targets (issue 6): ≤ 3 % mean, ≤ 8 % worst over dents/protrusions 0.3–3 mm deep
// and 15–100 mm wide. These are asserted at the measured level plus a margin: see the printout.
constexpr double kMeanDepthErrTol = 0.03;
constexpr double kWorstDepthErrTol = 0.08;

struct DepthStats {
  double sum = 0, worst = 0;
  int count = 0;
  void Add(double e) {
    sum += e;
    worst = std::max(worst, e);
    ++count;
  }
};

void CheckBumps(const std::vector<CloudSpec>& specs, DepthStats* stats, const ReferenceSurface& ref = nullptr,
                CloudInspectorOptions o = {}) {
  FuselageInspector insp(o);
  for (const CloudSpec& c : specs) {
    const auto r = insp.Inspect(MakeCloud(c), Eigen::Isometry3d::Identity(), ref);
    ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << r.reason;
    EXPECT_EQ(r.NumDefects(), static_cast<int>(c.bumps.size())) << r.reason;
    for (const Bump& b : c.bumps) {
      const CloudDefect* d = Match(r, c, b);
      ASSERT_NE(d, nullptr) << "missed " << (b.profile == Profile::kCap ? "cap" : "gauss") << " depth "
                            << b.depth * 1e3 << " mm D " << b.diameter * 1e3 << " mm; " << r.reason;
      EXPECT_EQ(d->type, b.depth > 0 ? CloudDefectType::kDent : CloudDefectType::kProtrusion);
      const double err = std::abs(d->depth - b.depth) / std::abs(b.depth);
      std::printf("  %-5s depth %5.2f mm  D %5.1f mm  -> %7.4f mm  err %5.2f %%  L %5.1f W %5.1f mm  %s%s\n",
                  b.profile == Profile::kCap ? "cap" : "gauss", b.depth * 1e3, b.diameter * 1e3, d->depth * 1e3,
                  100 * err, d->length * 1e3, d->width * 1e3, d->found_by_region_growing ? "RG " : "",
                  d->found_by_residual ? "E4" : "");
      stats->Add(err);
    }
  }
}

std::vector<CloudSpec> FuselageDentSpecs(Surface s) {
  std::vector<CloudSpec> specs;
  CloudSpec a;  // small and medium
  a.surface = s;
  a.size_x = 0.20;
  a.size_y = 0.16;
  a.seed = 21;
  a.bumps = {{-0.055, -0.035, 0.3e-3, 15e-3, Profile::kCap},
             {0.0, 0.03, 0.5e-3, 30e-3, Profile::kGauss},
             {0.055, -0.03, -0.8e-3, 25e-3, Profile::kCap},
             {-0.05, 0.04, 2.0e-3, 20e-3, Profile::kGauss}};
  specs.push_back(a);
  CloudSpec b;  // large
  b.surface = s;
  b.size_x = 0.26;
  b.size_y = 0.22;
  b.seed = 22;
  b.bumps = {{-0.03, 0.0, 3.0e-3, 100e-3, Profile::kCap}, {0.085, 0.05, 1.0e-3, 50e-3, Profile::kGauss}};
  specs.push_back(b);
  CloudSpec c;  // the hardest: wide and shallow
  c.surface = s;
  c.size_x = 0.26;
  c.size_y = 0.22;
  c.seed = 23;
  c.bumps = {{0.0, 0.0, 0.3e-3, 100e-3, Profile::kGauss}};
  specs.push_back(c);
  return specs;
}

TEST(CloudInspector, DentsOnCylinderHaveKnownDepth) {
  DepthStats st;
  CheckBumps(FuselageDentSpecs(Surface::kCylinder), &st);
  std::printf("cylinder R 1.975 m: %d bumps, depth error mean %.2f %% worst %.2f %%\n", st.count,
              100 * st.sum / st.count, 100 * st.worst);
  EXPECT_LE(st.sum / st.count, kMeanDepthErrTol);
  EXPECT_LE(st.worst, kWorstDepthErrTol);
}

TEST(CloudInspector, DentsOnPlaneHaveKnownDepth) {
  DepthStats st;
  CheckBumps(FuselageDentSpecs(Surface::kPlane), &st);
  std::printf("plane: %d bumps, depth error mean %.2f %% worst %.2f %%\n", st.count, 100 * st.sum / st.count,
              100 * st.worst);
  EXPECT_LE(st.sum / st.count, kMeanDepthErrTol);
  EXPECT_LE(st.worst, kWorstDepthErrTol);
}

TEST(CloudInspector, ScratchOrientation) {
  constexpr double kOrientationTol = 5 * kDegToRad;  // issue 6 acceptance
  for (double angle_deg : {0.0, 30.0, 75.0, 140.0}) {
    CloudSpec c;
    c.seed = 31 + static_cast<uint64_t>(angle_deg);
    c.size_x = c.size_y = 0.14;
    c.grooves = {{0.0, 0.0, angle_deg * kDegToRad, 70e-3, 4e-3, 0.5e-3}};
    c.tilt = 0;  // the scratch angle is then simply measured in S
    const auto r = FuselageInspector().Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
    ASSERT_EQ(r.NumDefects(), 1) << r.reason;
    const CloudDefect& d = r.defects[0];
    EXPECT_EQ(d.type, CloudDefectType::kScratch) << "L " << d.length << " W " << d.width;
    EXPECT_GT(d.depth, 0);
    // Direction in S of the groove's axis (x_W → x_S, y_W → −y_S with the test scanner pose).
    const Eigen::Vector3d truth = testclouds::SurfaceInScanner(c).linear() *
                                  Eigen::Vector3d(std::cos(angle_deg * kDegToRad), std::sin(angle_deg * kDegToRad), 0);
    const double angle_err = std::acos(std::min(1.0, std::abs(truth.dot(d.direction_S))));
    std::printf("  scratch %5.1f deg: error %.2f deg, L %.1f mm W %.1f mm depth %.3f mm\n", angle_deg,
                angle_err * kRadToDeg, d.length * 1e3, d.width * 1e3, d.depth * 1e3);
    EXPECT_LT(angle_err, kOrientationTol);
    EXPECT_NEAR(d.length, 70e-3, 15e-3);  // groove length; extent depends on the point threshold
  }
}

// Direction in S of a groove drawn at `angle` (rad) on the test surface (tilt 0).
double GrooveAngleError(const CloudSpec& c, double angle, const CloudDefect& d) {
  const Eigen::Vector3d truth =
      testclouds::SurfaceInScanner(c).linear() * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0);
  return std::acos(std::min(1.0, std::abs(truth.dot(d.direction_S))));
}

// E8: a scratch interrupted by a gap (two collinear pieces of a 1.5 mm wide, 0.3 mm deep
// parabolic groove, as the scenario simulator draws them) is one scratch, with its orientation
// and its depth from the per-section groove fits.
TEST(CloudInspector, ScratchSplitByGapIsMergedIntoOne) {
  constexpr double kOrientationTol = 5 * kDegToRad;  // issue 6 acceptance
  // Depth: ≈ 170 groove points per piece at 0.9 mm spacing; the interquartile mean of the
  // section depths has σ ≈ 2 %: 10 % is 5σ.
  constexpr double kDepthTol = 0.10;
  constexpr double kLengthTol = 15e-3;  // section quantization (8 mm) + the rounded ends
  for (double angle_deg : {20.0, 105.0}) {
    const double a = angle_deg * kDegToRad;
    CloudSpec c;
    c.surface = Surface::kCylinder;
    c.seed = 81 + static_cast<uint64_t>(angle_deg);
    c.size_x = c.size_y = 0.16;
    c.spacing = 0.9e-3;
    c.tilt = 0;
    const double piece = 50e-3, gap = 16e-3;  // total 116 mm; C2's 6 mm dilation does not bridge it
    const double off = 0.5 * (piece + gap);
    c.grooves = {{-off * std::cos(a), -off * std::sin(a), a, piece, 1.5e-3, 0.3e-3, true},
                 {off * std::cos(a), off * std::sin(a), a, piece, 1.5e-3, 0.3e-3, true}};
    const auto r = FuselageInspector().Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
    ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << r.reason;
    ASSERT_EQ(r.NumDefects(), 1) << r.reason;
    const CloudDefect& d = r.defects[0];
    EXPECT_EQ(d.type, CloudDefectType::kScratch);
    const double err = GrooveAngleError(c, a, d);
    std::printf("  split scratch %5.1f deg: error %.2f deg, L %.1f mm W %.2f mm depth %.3f mm\n", angle_deg,
                err * kRadToDeg, d.length * 1e3, d.width * 1e3, d.depth * 1e3);
    EXPECT_LT(err, kOrientationTol);
    EXPECT_NEAR(d.depth, 0.3e-3, kDepthTol * 0.3e-3);
    EXPECT_NEAR(d.length, 2 * piece + gap, kLengthTol);
    // The centre is on the groove (the middle of the gap).
    EXPECT_LT((d.centre_S - testclouds::ToScanner(c, 0, 0)).norm(), 3e-3);
    // Without E8 no report spans the whole scratch (the pieces stay separate, or some are lost).
    CloudInspectorOptions thesis;
    thesis.detect_scratches = false;
    const auto r0 = FuselageInspector(thesis).Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
    for (const auto& d0 : r0.defects) EXPECT_LT(d0.length, piece + 0.5 * gap) << r0.reason;
  }
}

// E8 on a sparse one-shot cloud: the 1.5 mm groove at 1.9 mm spacing is 2σ deep per point,
// invisible to MLS/PCA/E4, found by the line detector.
TEST(CloudInspector, SparseOneShotScratchIsFoundByLineDetector) {
  constexpr double kOrientationTol = 5 * kDegToRad;  // issue 6 acceptance
  // ≈ 55 points fall in the groove: depth σ ≈ 0.1 mm / sqrt(55 · 0.53) ≈ 6 %; 20 % is ≈ 3σ.
  constexpr double kDepthTol = 0.20;
  const double a = 10 * kDegToRad;
  CloudSpec c;
  c.surface = Surface::kCylinder;
  c.seed = 91;
  c.size_x = 0.30;
  c.size_y = 0.20;
  c.spacing = 1.9e-3;
  c.tilt = 0;
  c.grooves = {{0.0, 0.02, a, 130e-3, 1.5e-3, 0.3e-3, true}};
  c.bumps = {{-0.08, -0.05, 1.0e-3, 40e-3, Profile::kCap}};  // a dent stays a dent
  const auto r = FuselageInspector().Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
  ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << r.reason;
  ASSERT_EQ(r.NumDefects(), 2) << r.reason;
  const CloudDefect* s = nullptr;
  for (const auto& d : r.defects)
    if (d.type == CloudDefectType::kScratch) s = &d;
  ASSERT_NE(s, nullptr) << r.reason;
  EXPECT_TRUE(s->found_by_line_detector);
  const double err = GrooveAngleError(c, a, *s);
  std::printf("  one-shot scratch: error %.2f deg, L %.1f mm W %.2f mm depth %.3f mm\n", err * kRadToDeg,
              s->length * 1e3, s->width * 1e3, s->depth * 1e3);
  EXPECT_LT(err, kOrientationTol);
  EXPECT_NEAR(s->depth, 0.3e-3, kDepthTol * 0.3e-3);
  const CloudDefect* dent = Match(r, c, c.bumps[0]);
  ASSERT_NE(dent, nullptr);
  EXPECT_EQ(dent->type, CloudDefectType::kDent);
}

TEST(CloudInspector, ScrewRowIsFeatureNotDent) {
  CloudSpec c;
  c.seed = 41;
  c.size_x = 0.20;
  c.size_y = 0.14;
  for (int k = 0; k < 6; ++k)  // screw heads: 8 mm domes, 0.4 mm high, every 25 mm
    c.bumps.push_back({-0.0625 + 0.025 * k, -0.03, -0.4e-3, 8e-3, Profile::kCap});
  c.bumps.push_back({0.02, 0.035, 1.0e-3, 30e-3, Profile::kCap});  // a real dent
  const auto insp = FuselageInspector();
  const auto r = insp.Inspect(MakeCloud(c), Eigen::Isometry3d::Identity());
  ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << r.reason;
  EXPECT_EQ(r.NumDefects(), 1) << r.reason;
  int features = 0;
  for (const auto& d : r.defects) features += d.type == CloudDefectType::kFeature;
  EXPECT_EQ(features, 6) << r.reason;
  const CloudDefect* dent = Match(r, c, c.bumps.back());
  ASSERT_NE(dent, nullptr);
  EXPECT_EQ(dent->type, CloudDefectType::kDent);
  // Without E1 the screws are (wrongly, as in the thesis) reported as protrusions.
  CloudInspectorOptions thesis;
  thesis.detect_features = false;
  EXPECT_EQ(FuselageInspector(thesis).Inspect(MakeCloud(c), Eigen::Isometry3d::Identity()).NumDefects(), 7);
}

TEST(CloudInspector, LocationInAircraftFrameFollowsBelievedPose) {
  CloudSpec c;
  c.seed = 51;
  c.bumps = {{0.02, -0.01, 1.2e-3, 30e-3, Profile::kCap}};
  const auto cloud = MakeCloud(c);
  const Eigen::Isometry3d X_AS = SomePose();
  const FuselageInspector insp;
  const auto r = insp.Inspect(cloud, X_AS);
  ASSERT_EQ(r.NumDefects(), 1) << r.reason;
  const CloudDefect& d = r.defects[0];
  constexpr double kExact = 1e-12;  // pure transform of the same numbers
  EXPECT_LT((d.centre_A - X_AS * d.centre_S).norm(), kExact);
  EXPECT_LT((d.deepest_A - X_AS * d.deepest_S).norm(), kExact);
  EXPECT_LT((d.direction_A - X_AS.linear() * d.direction_S).norm(), kExact);
  // Perturb the believed pose by a localization-like error (0.4 m, 0.2 m, 3° heading): the
  // location moves by exactly that error, depth/size are unchanged (bit-identical).
  const Eigen::Isometry3d X_err = MakePose(RotZ(3 * kDegToRad), Eigen::Vector3d(0.4, -0.2, 0.0));
  const auto r2 = insp.Inspect(cloud, X_err * X_AS);
  ASSERT_EQ(r2.NumDefects(), 1);
  const CloudDefect& d2 = r2.defects[0];
  EXPECT_LT((d2.centre_A - X_err * d.centre_A).norm(), 1e-9);
  EXPECT_EQ(d2.depth, d.depth);
  EXPECT_EQ(d2.length, d.length);
  EXPECT_EQ(d2.centre_S, d.centre_S);
  // And the centre in S is where the dent is (within a fraction of its size).
  EXPECT_LT((d.deepest_S - testclouds::ToScanner(c, 0.02, -0.01, 1.2e-3)).norm(), 3e-3);
}

TEST(CloudInspector, IdenticalResultsForAnyThreadCount) {
  CloudSpec c;
  c.seed = 61;
  c.bumps = {{0.0, 0.0, 0.6e-3, 25e-3, Profile::kGauss}, {0.03, 0.03, -0.5e-3, 20e-3, Profile::kCap}};
  const auto cloud = MakeCloud(c);
  CloudInspectorOptions o1, o2;
  o1.num_threads = 1;
  o2.num_threads = 2;
  const auto a = FuselageInspector(o1).Inspect(cloud, SomePose());
  const auto b = FuselageInspector(o2).Inspect(cloud, SomePose());
  ASSERT_EQ(a.defects.size(), b.defects.size());
  ASSERT_EQ(a.defects.size(), 2u) << a.reason;
  for (size_t k = 0; k < a.defects.size(); ++k) {
    EXPECT_EQ(a.defects[k].depth, b.defects[k].depth);
    EXPECT_EQ(a.defects[k].centre_A, b.defects[k].centre_A);
    EXPECT_EQ(a.defects[k].point_count, b.defects[k].point_count);
  }
  EXPECT_EQ(a.smoothed_noise, b.smoothed_noise);
}

TEST(CloudInspector, PclBackendThesisPipelineFindsDents) {
  CloudSpec c;
  c.seed = 71;
  c.size_x = c.size_y = 0.10;
  c.bumps = {{-0.02, 0.0, 1.0e-3, 25e-3, Profile::kCap}, {0.025, 0.01, -0.6e-3, 20e-3, Profile::kGauss}};
  CloudInspectorOptions o;
  o.backend = CloudBackend::kPcl;
  DepthStats st;
  CheckBumps({c}, &st, nullptr, o);
  std::printf("PCL backend: depth error mean %.2f %% worst %.2f %%\n", 100 * st.sum / st.count, 100 * st.worst);
  EXPECT_LE(st.worst, kWorstDepthErrTol);
  CloudSpec clean = c;
  clean.bumps.clear();
  EXPECT_EQ(FuselageInspector(o).Inspect(MakeCloud(clean), Eigen::Isometry3d::Identity()).NumDefects(), 0);
}

TEST(CloudInspector, ThesisAngleTestAloneMissesWideShallowDent) {
  // A 0.3 mm × 100 mm Gaussian dent bends the skin less than the region-growing angle test can
  // see (its normal turns by < 0.01° between neighbours); E4 finds it.
  CloudSpec c;
  c.seed = 81;
  c.size_x = c.size_y = 0.24;
  c.bumps = {{0.0, 0.0, 0.3e-3, 100e-3, Profile::kGauss}};
  const auto cloud = MakeCloud(c);
  CloudInspectorOptions thesis;
  thesis.residual_detection = false;
  EXPECT_EQ(FuselageInspector(thesis).Inspect(cloud, Eigen::Isometry3d::Identity()).NumDefects(), 0);
  const auto r = FuselageInspector().Inspect(cloud, Eigen::Isometry3d::Identity());
  ASSERT_EQ(r.NumDefects(), 1) << r.reason;
  EXPECT_TRUE(r.defects[0].found_by_residual);
}

TEST(CloudInspector, RadomeCurvatureNeedsHigherOrderOrReference) {
  // Radome-like sphere of 0.6 m radius (strong double curvature) with a large dent: the thesis's
  // quadratic ideal surface (its stated limitation) vs order 4 (E2) vs the CAD reference (E2).
  CloudSpec c;
  c.surface = Surface::kSphere;
  c.radius = 0.6;
  c.seed = 91;
  c.size_x = c.size_y = 0.26;
  c.bumps = {{0.0, 0.0, 1.0e-3, 90e-3, Profile::kCap}};
  const auto cloud = MakeCloud(c);
  const double truth = c.bumps[0].depth;
  // CAD prior in A (= S here, identity pose) with a believed-pose error of 2 mm / 0.3°: the
  // reference sphere is the true one moved by that error.
  const Eigen::Isometry3d X_SW = testclouds::SurfaceInScanner(c);
  const Eigen::Isometry3d X_err = MakePose(RotY(0.3 * kDegToRad), Eigen::Vector3d(2e-3, -1e-3, 1.5e-3));
  const Eigen::Vector3d centre_A = X_err * (X_SW * Eigen::Vector3d(0, 0, -c.radius));
  const ReferenceSurface ref = [&](const Eigen::Vector3d& p_A) -> std::optional<double> {
    return (p_A - centre_A).norm() - c.radius;
  };
  auto depth_err = [&](CloudInspectorOptions o, const ReferenceSurface& rs, bool expect_one = true) {
    const auto r = FuselageInspector(o).Inspect(cloud, Eigen::Isometry3d::Identity(), rs);
    if (expect_one) {
      EXPECT_EQ(r.NumDefects(), 1) << r.reason;
    }
    std::printf("  order %d%s: %s\n", o.surface_fit_order, rs ? " + CAD" : "", r.reason.c_str());
    if (r.defects.empty()) return 1.0;
    return std::abs(r.defects[0].depth - truth) / truth;
  };
  CloudInspectorOptions o2, o4;
  o4.surface_fit_order = 4;
  // The thesis's quadratic leaves curvature misfit that is read as depth (and may split the
  // dent or add a false one): not asserted to pass, only to be the worst of the three.
  const double e2 = depth_err(o2, nullptr, false);
  const double e4 = depth_err(o4, nullptr);
  const double eref = depth_err(o2, ref);
  std::printf("radome R 0.6 m, cap 1 mm x 90 mm: depth error order 2 %.2f %%, order 4 %.2f %%, CAD ref %.2f %%\n",
              100 * e2, 100 * e4, 100 * eref);
  EXPECT_LE(e4, kWorstDepthErrTol);
  EXPECT_LE(eref, kWorstDepthErrTol);
  EXPECT_GT(e2, e4);
  EXPECT_GT(e2, eref);
}

// E2b (issue 22): with the believed pose 0.25 m / 3° off (the SPEC's navigation error after the
// survey re-plan put the skin at the standoff), more than half the points are over 0.1 m from the
// CAD reference: before, the verdict was "inconclusive: reference surface undefined". Now the
// believed pose is registered to the reference first and the dent is measured as with the true
// pose. A reference that is far off everywhere (1 m, nothing within its 0.6 m band) still gives
// the inconclusive verdict, saying why.
TEST(CloudInspector, AFarBelievedPoseIsRegisteredToTheReference) {
  CloudSpec c;
  c.surface = Surface::kSphere;
  c.radius = 0.6;
  c.seed = 92;
  c.size_x = c.size_y = 0.26;
  c.bumps = {{0.02, -0.01, 1.0e-3, 60e-3, Profile::kCap}};
  const auto cloud = MakeCloud(c);
  const Eigen::Isometry3d X_SW = testclouds::SurfaceInScanner(c);
  // The reference is the true sphere in A = S (identity true pose); the robot believes X_AS_believed.
  const Eigen::Vector3d centre_A = X_SW * Eigen::Vector3d(0, 0, -c.radius);
  const ReferenceSurface ref = [&](const Eigen::Vector3d& p_A) -> std::optional<double> {
    const double d = (p_A - centre_A).norm() - c.radius;
    if (!(std::abs(d) < 0.6)) return std::nullopt;
    return d;
  };
  const Eigen::Isometry3d believed = MakePose(RotZ(3 * kDegToRad) * RotX(2 * kDegToRad), Eigen::Vector3d(0.15, -0.12, 0.16));
  const auto r = FuselageInspector().Inspect(cloud, believed, ref);
  ASSERT_EQ(r.status, CloudInspectionStatus::kOk) << r.reason;
  EXPECT_TRUE(r.reference_registered);
  EXPECT_GT(r.registration_translation, 0.1);
  ASSERT_EQ(r.NumDefects(), 1) << r.reason;
  EXPECT_LE(std::abs(r.defects[0].depth - c.bumps[0].depth) / c.bumps[0].depth, kWorstDepthErrTol) << r.reason;
  // The true pose needs no registration (and its verdict is the one above).
  const auto t = FuselageInspector().Inspect(cloud, Eigen::Isometry3d::Identity(), ref);
  EXPECT_FALSE(t.reference_registered);
  ASSERT_EQ(t.NumDefects(), 1) << t.reason;
  EXPECT_NEAR(r.defects[0].depth, t.defects[0].depth, 0.05e-3);
  // A reference 1 m away: nothing to register on.
  const Eigen::Isometry3d lost = MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1.0));
  const auto l = FuselageInspector().Inspect(cloud, lost, ref);
  EXPECT_EQ(l.status, CloudInspectionStatus::kInconclusive);
  EXPECT_NE(l.reason.find("not registered"), std::string::npos) << l.reason;
}

TEST(CloudInspector, SuggestAngleThreshold) {
  // Defaults (σ 0.1 mm, 0.5 mm spacing, 3 mm PCA radius): noise floor ≈ 0.2°, near the thesis's
  // 0.25°; a deep narrow dent allows a larger αth; the wide shallow one hits the noise floor.
  const double floor = SuggestAngleThreshold(0.3e-3, 100e-3, 0.1e-3);
  EXPECT_GT(floor * kRadToDeg, 0.1);
  EXPECT_LT(floor * kRadToDeg, 0.3);
  const double deep = SuggestAngleThreshold(3e-3, 15e-3, 0.1e-3);
  EXPECT_GT(deep, 2 * floor);
  EXPECT_EQ(SuggestAngleThreshold(0.3e-3, 100e-3, 0.1e-3), SuggestAngleThreshold(0.2e-3, 100e-3, 0.1e-3));
  // More noise raises the floor.
  EXPECT_GT(SuggestAngleThreshold(0.3e-3, 100e-3, 0.3e-3), floor);
  try {
    SuggestAngleThreshold(-1, 0.1, 1e-4);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("d_min=-1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(SuggestAngleThreshold(0.06, 0.1, 1e-4), InputError);
}

}  // namespace
}  // namespace preflight
