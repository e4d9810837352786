// Analytic tests of the structured-light scanner simulator and the cloud writers
// (render/ray/scanner_sim.h, render/ray/cloud_io.h). S = A here unless stated (X_AS = I):
// the scanner looks along +z.
#include "render/ray/scanner_sim.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include "render/ray/cloud_io.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "tests/render/ray_test_scenes.h"

namespace preflight {
namespace {

using ray_test::AddPlane;
using ray_test::AddTube;
using ray_test::Facing;

constexpr double kFuselageRadiusM = 1.975;
// Points are stored as float in S: 0.7 m carries ≈ 0.06 µm ulps; allow 2 µm (float t from
// Embree as well).
constexpr double kFloatTolM = 2e-6;
// RMS estimated from N ≥ 20 000 Gaussian residuals: relative standard error 1/sqrt(2N) < 0.5 %;
// 5 % leaves room for the incidence/range mix across the field.
constexpr double kRmsRelTol = 0.05;
// One-shot count vs target: the yield is estimated on a 64 x 45 probe grid: a few per cent.
constexpr double kCountRelTol = 0.05;

Model PlaneModel(double z, const std::string& material = "paint_white") {
  Model m;
  AddPlane(&m.AddPart("wall", material).mesh, 1.5, 8, Facing({0, 0, z}, {0, 0, -1}));
  return m;
}

ScannerModel NoiseFree() {
  ScannerModel s;
  s.sigma_m = 0;
  return s;
}

double Rms(const std::vector<double>& r) {
  double s = 0;
  for (double v : r) s += v * v;
  return std::sqrt(s / r.size());
}

TEST(ScannerSim, PlaneAt0p7NoiseFreeIsExactlyOnThePlane) {
  const RayCaster rc(PlaneModel(0.7));
  const ScanCloud c = ScanOneShot(rc, NoiseFree(), Eigen::Isometry3d::Identity(), 1);
  ASSERT_GT(c.size(), 1000u);
  for (size_t i = 0; i < c.size(); ++i) {
    ASSERT_NEAR(c.points_S[i].z(), 0.7, kFloatTolM) << i;
    EXPECT_EQ(c.labels[i], 0u);
    EXPECT_EQ(c.true_depth_m[i], 0.0f);
    EXPECT_EQ(c.parts[i], 0);
  }
  EXPECT_NEAR(c.frame_working_distance_m[0], 0.7, 1e-5);
}

TEST(ScannerSim, PlaneResidualRmsMatchesSigma) {
  const RayCaster rc(PlaneModel(0.7));
  ScannerModel s;  // σ = 0.1 mm at 0.7 m, growing with range and incidence
  const ScanCloud c = ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 2);
  ASSERT_GT(c.size(), 20000u);
  std::vector<double> res;
  double pred2 = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d d = c.true_points_S[i].cast<double>().normalized();
    res.push_back(c.points_S[i].z() - 0.7);
    // Noise is along the ray: the plane-normal component is σ · cos θ.
    const double cos_t = d.z();
    const double sigma = s.RangeSigma(c.true_points_S[i].z(), std::acos(cos_t));
    pred2 += sigma * sigma * cos_t * cos_t;
  }
  const double predicted = std::sqrt(pred2 / c.size());
  EXPECT_NEAR(predicted, 0.1e-3, 0.01e-3);  // the field of view barely changes σ on a 0.7 m plane
  EXPECT_NEAR(Rms(res) / predicted, 1.0, kRmsRelTol) << "rms " << Rms(res) << " predicted " << predicted;
}

// Cylinder of the fuselage radius, axis along x, nearest line at z = 0.7.
Model FuselageModel() {
  Model m;
  AddTube(&m.AddPart("fuselage", "paint_white").mesh, kFuselageRadiusM, 1.2, 4096,
          MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.7 + kFuselageRadiusM}));
  return m;
}

double RadialResidual(const Eigen::Vector3f& p) {
  return std::hypot(p.y(), p.z() - (0.7 + kFuselageRadiusM)) - kFuselageRadiusM;  // > 0 outward (toward the scanner)
}

TEST(ScannerSim, FuselageCylinderResidual) {
  const RayCaster rc(FuselageModel());
  // 4096 segments: chord sagitta 0.6 µm.
  constexpr double kChordTolM = 1e-6 + kFloatTolM;
  const ScanCloud c0 = ScanOneShot(rc, NoiseFree(), Eigen::Isometry3d::Identity(), 3);
  ASSERT_GT(c0.size(), 20000u);
  for (size_t i = 0; i < c0.size(); ++i) ASSERT_NEAR(RadialResidual(c0.points_S[i]), 0.0, kChordTolM) << i;
  ScannerModel s;
  const ScanCloud c = ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 3);
  std::vector<double> res;
  double pred2 = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    res.push_back(RadialResidual(c.points_S[i]));
    const Eigen::Vector3d p = c.true_points_S[i].cast<double>();
    const Eigen::Vector3d d = p.normalized();
    const Eigen::Vector3d n = Eigen::Vector3d(0, p.y(), p.z() - (0.7 + kFuselageRadiusM)).normalized();
    const double cos_t = std::abs(d.dot(n));
    const double sigma = s.RangeSigma(p.z(), std::acos(cos_t));
    pred2 += sigma * sigma * cos_t * cos_t;
  }
  EXPECT_NEAR(Rms(res) / std::sqrt(pred2 / c.size()), 1.0, kRmsRelTol);
}

TEST(ScannerSim, SphericalDentOnFuselageGivesItsDepth) {
  const double depth = 0.5e-3, diameter = 0.03;
  const Model m = FuselageModel();
  SkinDefect dent;
  dent.id = 21;
  dent.type = SkinFeatureType::kDent;
  dent.profile = DefectProfile::kSphericalCap;
  dent.size_x_m = diameter;
  dent.depth_m = depth;
  dent.p_A = {0.01, -0.02, 0.7};
  // P: origin on the nearest line, z toward the scanner, x along the cylinder axis.
  const DefectPatch patch(Facing({0, 0, 0.7}, {0, 0, -1}, {1, 0, 0}), BaseSurface::Cylinder(kFuselageRadiusM), 0.1,
                          0.1, {dent}, 0);
  const RayCaster rc(m, {}, {patch});
  // Full lattice (0.5 mm) so the dent carries ~2800 points.
  ScannerModel s;
  s.target_points = 0;
  const ScanCloud c = ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 4);
  // Dent centre in S: P's y is −y_A here.
  double min_res = 1, sum_core = 0, min_true = 1;
  int n_core = 0, n_label = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3f& p = c.points_S[i];
    const double r = std::hypot(p.x() - 0.01, p.y() + 0.02);
    const double res = RadialResidual(p);
    // Residual toward the scanner is positive; a dent reads negative.
    min_res = std::min(min_res, res);
    min_true = std::min(min_true, static_cast<double>(c.true_depth_m[i]));
    if (r < 0.5 * diameter - 1e-3) {
      EXPECT_EQ(c.labels[i], 21u) << i;
      ++n_label;
    }
    if (r > 0.5 * diameter + 1e-3) {
      EXPECT_EQ(c.labels[i], 0u) << i;
    }
    if (r < 1.5e-3) {
      sum_core += res;
      ++n_core;
    }
  }
  ASSERT_GT(n_label, 1000);
  ASSERT_GT(n_core, 20);
  // Within 1.5 mm of the centre a 15 mm-radius cap of 0.5 mm is flat to 5 µm; the mean of
  // n_core noisy residuals has standard error σ / sqrt(n_core) ≈ 15 µm: allow 50 µm.
  EXPECT_NEAR(sum_core / n_core, -depth, 5e-5);
  // Truth carries the exact depth; the noisy minimum lies within a few σ below it.
  EXPECT_NEAR(min_true, -depth, 2e-6);
  EXPECT_LT(min_res, -depth + 1e-4);
  EXPECT_GT(min_res, -depth - 6e-4);
}

// Probe (a 10 mm square bar along y) 0.1 m in front of a plane at 0.7 m; the rig's projector
// at x_S = +85 mm casts its shadow on the plane near x ≈ −14 mm, away from the camera's own
// occlusion (|x| < 6 mm).
struct ProbeScene {
  Model m;
  Eigen::AlignedBox3d box{Eigen::Vector3d(-0.005, -0.1, 0.595), Eigen::Vector3d(0.005, 0.1, 0.605)};
  ProbeScene() {
    m = PlaneModel(0.7);
    AddBox(&m.AddPart("probe", "probe_metal").mesh, Eigen::Vector3d(0.005, 0.1, 0.005),
           MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0.6}));
  }
};

bool SegmentHitsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::AlignedBox3d& box) {
  double t0 = 0, t1 = 1;
  const Eigen::Vector3d d = b - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < box.min()[k] || a[k] > box.max()[k]) return false;
      continue;
    }
    double ta = (box.min()[k] - a[k]) / d[k], tb = (box.max()[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

int CountInProjectorShadow(const ScanCloud& c, const Eigen::Vector3d& p_SP_geometric, const Eigen::AlignedBox3d& box) {
  int n = 0;
  for (size_t i = 0; i < c.size(); ++i)
    if (c.parts[i] == 0 && SegmentHitsBox(c.true_points_S[i].cast<double>(), p_SP_geometric, box)) ++n;
  return n;
}

TEST(ScannerSim, PointsInTheProbesProjectorShadowAreAbsent) {
  ProbeScene scene;
  const RayCaster rc(scene.m);
  ScannerModel s = ScannerModelFromRig(BuiltinScannerRig());
  s.sigma_m = 0;
  s.target_points = 0;
  const Eigen::Vector3d p_SP = s.p_SP;
  ASSERT_NEAR(p_SP.x(), 0.085, 1e-12);  // the rig's baseline along +x_S
  const ScanCloud shadowed = ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 5);
  EXPECT_EQ(CountInProjectorShadow(shadowed, p_SP, scene.box), 0);
  // Control: with the projector at the camera centre the same region is lit and scanned.
  s.p_SP = Eigen::Vector3d::Zero();
  const ScanCloud lit = ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 5);
  EXPECT_GT(CountInProjectorShadow(lit, p_SP, scene.box), 1000);
  EXPECT_GT(lit.size(), shadowed.size());
  // The probe itself is scanned (its face toward the scanner).
  int probe_pts = 0;
  for (size_t i = 0; i < shadowed.size(); ++i) probe_pts += shadowed.parts[i] == 1;
  EXPECT_GT(probe_pts, 100);
}

TEST(ScannerSim, OneShotCountIsTheTarget) {
  for (int target : {30000, 10000}) {
    const RayCaster rc(FuselageModel());
    ScannerModel s;
    s.target_points = target;
    const ScanCloud c = ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 6);
    EXPECT_NEAR(static_cast<double>(c.size()) / target, 1.0, kCountRelTol) << target;
  }
}

TEST(ScannerSim, SpacingIsTheResolutionOnAPerpendicularSurface) {
  const RayCaster rc(PlaneModel(0.7));
  ScannerModel s = NoiseFree();
  s.target_points = 0;
  const ScanCloud c = ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 7);
  // Expected lattice: 2 tan(15°) · 0.7 / 0.5 mm ≈ 750 columns, ≈ 518 rows.
  EXPECT_NEAR(static_cast<double>(c.size()), 750.0 * 518.0, 0.01 * 750 * 518);
  // Consecutive points of a lattice row are neighbours.
  std::vector<double> gaps;
  for (size_t i = 1; i < c.size(); ++i)
    if (std::abs(c.points_S[i].y() - c.points_S[i - 1].y()) < 1e-6)
      gaps.push_back((c.points_S[i] - c.points_S[i - 1]).norm());
  ASSERT_GT(gaps.size(), 100000u);
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  EXPECT_NEAR(gaps[gaps.size() / 2], 0.5e-3, 0.005e-3);  // pinhole lattice: exact at the centre
}

// A 60 mm square panel at 0.7 m tilted about x_S: fewer points as it turns away.
int PanelCount(double tilt_rad, const std::string& material) {
  Model m;
  AddPlane(&m.AddPart("panel", material).mesh, 0.03, 2,
           Facing({0, 0, 0.7}, RotX(tilt_rad) * Eigen::Vector3d(0, 0, -1), {1, 0, 0}));
  const RayCaster rc(m);
  ScannerModel s;
  s.target_points = 0;  // the baseline (+x_S) lies along the tilt axis: camera and projector see the same angle ± 7°
  return static_cast<int>(ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 8).size());
}

TEST(ScannerSim, FewerPointsAtGrazingAngles) {
  const int n0 = PanelCount(0, "paint_white");
  const int n40 = PanelCount(40 * kDegToRad, "paint_white");
  const int n65 = PanelCount(65 * kDegToRad, "paint_white");
  const int n80 = PanelCount(80 * kDegToRad, "paint_white");
  EXPECT_NEAR(n0, 120 * 120, 0.03 * 120 * 120);  // 60 mm / 0.5 mm squared
  EXPECT_LT(n40, n0);
  EXPECT_LT(n65, n40);
  EXPECT_EQ(n80, 0);  // beyond the 75° incidence limit
  // At 65° the projector's signal 0.9 · cos(≈65°) is in the dropout ramp: below foreshortening.
  EXPECT_LT(n65, std::cos(65 * kDegToRad) * n0);
  // Dark and specular materials drop out.
  EXPECT_EQ(PanelCount(0, "glass_dark"), 0);
  const int rubber = PanelCount(0, "rubber_black");
  EXPECT_GT(rubber, 0);
  EXPECT_LT(rubber, n0 / 2);
}

struct DeterminismScene {
  ProbeScene probe;
  std::unique_ptr<RayCaster> rc1, rc2;
  DeterminismScene() {
    SkinDefect dent;
    dent.id = 3;
    dent.size_x_m = 0.04;
    dent.depth_m = 1e-3;
    dent.p_A = {0.05, 0.05, 0.7};
    const DefectPatch patch(Facing({0, 0, 0.7}, {0, 0, -1}), BaseSurface::Plane(), 0.08, 0.08, {dent}, 0);
    RayCasterOptions o1, o2;
    o1.num_threads = 1;
    o2.num_threads = 2;
    rc1 = std::make_unique<RayCaster>(probe.m, o1, std::vector<DefectPatch>{patch});
    rc2 = std::make_unique<RayCaster>(probe.m, o2, std::vector<DefectPatch>{patch});
  }
};

TEST(ScannerSim, OneShotBytesIdenticalAcrossRunsAndThreads) {
  DeterminismScene sc;
  const ScannerModel s;
  const ScanCloud a = ScanOneShot(*sc.rc1, s, Eigen::Isometry3d::Identity(), 42);
  const ScanCloud b = ScanOneShot(*sc.rc2, s, Eigen::Isometry3d::Identity(), 42);
  const ScanCloud b2 = ScanOneShot(*sc.rc2, s, Eigen::Isometry3d::Identity(), 42);
  const ScanCloud other = ScanOneShot(*sc.rc2, s, Eigen::Isometry3d::Identity(), 43);
  ASSERT_GT(a.size(), 10000u);
  EXPECT_EQ(EncodePcd(a, true), EncodePcd(b, true));
  EXPECT_EQ(EncodePly(a, true), EncodePly(b, true));
  EXPECT_EQ(EncodeTruth(a), EncodeTruth(b));
  EXPECT_EQ(EncodeTruth(b), EncodeTruth(b2));
  EXPECT_NE(EncodePcd(a, false), EncodePcd(other, false));  // the seed matters
  int dent_pts = 0;
  for (uint32_t l : a.labels) dent_pts += l == 3;
  EXPECT_GT(dent_pts, 100);
}

TEST(ScannerSim, SweepBytesIdenticalForOneAndTwoThreads) {
  DeterminismScene sc;
  ScannerModel s;
  SweepOptions o;
  o.frames = 12;
  o.target_points = 24000;
  const auto poses = PanSweepPoses(Eigen::Isometry3d::Identity(), o);
  const ScanCloud a = ScanSweep(*sc.rc1, s, Eigen::Isometry3d::Identity(), poses, o, 9);
  const ScanCloud b = ScanSweep(*sc.rc2, s, Eigen::Isometry3d::Identity(), poses, o, 9);
  EXPECT_EQ(EncodePcd(a, true), EncodePcd(b, true));
  EXPECT_EQ(EncodeTruth(a), EncodeTruth(b));
  EXPECT_NEAR(static_cast<double>(a.size()) / o.target_points, 1.0, 0.1);
}

TEST(ScannerSim, SweepMergesFramesWithSmallRegistrationError) {
  const RayCaster rc(FuselageModel());
  ScannerModel s;
  SweepOptions o;  // 150 frames, 10° pan, ≈ 170 000 points
  const auto poses = PanSweepPoses(Eigen::Isometry3d::Identity(), o);
  ASSERT_EQ(poses.size(), 150u);
  // The pan spans 10°: the first and last optical axes are 10° apart.
  const double span = std::acos(poses.front().linear().col(2).dot(poses.back().linear().col(2)));
  EXPECT_NEAR(span, 10 * kDegToRad, 1e-9);
  const ScanCloud c = ScanSweep(rc, s, Eigen::Isometry3d::Identity(), poses, o, 10);
  EXPECT_NEAR(static_cast<double>(c.size()) / o.target_points, 1.0, 0.1);
  EXPECT_EQ(c.frames.front(), 0);
  EXPECT_EQ(c.frames.back(), 149);
  // Measured vs true: range noise (≈ 0.1 mm) plus registration (0.01° at ~0.8 m ≈ 0.14 mm,
  // 0.05 mm): RMS distance well under 0.5 mm, and truth lies on the cylinder.
  double s2 = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    s2 += (c.points_S[i] - c.true_points_S[i]).cast<double>().squaredNorm();
    ASSERT_NEAR(RadialResidual(c.true_points_S[i]), 0.0, 1e-6 + kFloatTolM);
  }
  const double rms = std::sqrt(s2 / c.size());
  EXPECT_LT(rms, 0.5e-3);
  EXPECT_GT(rms, 0.05e-3);  // errors are present
}

TEST(ScannerSim, ModelFromRigUsesTheRigAsSourceOfTruth) {
  ScannerRigConfig rig = BuiltinScannerRig();
  rig.range_min = 0.45;
  rig.range_max = 0.95;
  rig.hfov = 28 * kDegToRad;
  rig.vfov = 20 * kDegToRad;
  rig.resolution = 0.6e-3;
  rig.accuracy = 0.12e-3;
  rig.projector_baseline = 0.09;
  const ScannerModel m = ScannerModelFromRig(rig);
  EXPECT_EQ(m.min_range_m, 0.45);
  EXPECT_EQ(m.max_range_m, 0.95);
  EXPECT_EQ(m.hfov_rad, rig.hfov);
  EXPECT_EQ(m.vfov_rad, rig.vfov);
  EXPECT_EQ(m.resolution_m, 0.6e-3);
  EXPECT_EQ(m.sigma_m, 0.12e-3);
  EXPECT_TRUE(m.p_SP.isApprox(X_SL(rig).translation()));
  EXPECT_EQ(m.p_SP.x(), 0.09);
  // The defaults equal the built-in rig.
  const ScannerModel d = ScannerModelFromRig(BuiltinScannerRig());
  const ScannerModel def;
  EXPECT_EQ(d.p_SP, def.p_SP);
  EXPECT_EQ(d.hfov_rad, def.hfov_rad);
  EXPECT_EQ(d.sigma_m, def.sigma_m);
  rig.range_max = 0.3;  // below range_min
  EXPECT_THROW(ScannerModelFromRig(rig), InputError);
}

TEST(ScannerSim, InvalidModelIsInputErrorNamingTheField) {
  const RayCaster rc(PlaneModel(0.7));
  ScannerModel s;
  s.min_range_m = 1.2;
  try {
    ScanOneShot(rc, s, Eigen::Isometry3d::Identity(), 1);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("range [1.2, 1]"), std::string::npos) << e.what();
  }
}

TEST(ScannerSim, NothingInRangeIsAnEmptyCloud) {
  const RayCaster rc(PlaneModel(3.0));
  const ScanCloud c = ScanOneShot(rc, ScannerModel(), Eigen::Isometry3d::Identity(), 1);
  EXPECT_EQ(c.size(), 0u);
  EXPECT_EQ(c.frame_working_distance_m[0], 0.0);
}

TEST(CloudIo, PcdAndPlyLayout) {
  ScanCloud c;
  c.points_S = {{1.0f, 2.0f, 3.0f}, {-0.5f, 0.25f, 0.7f}};
  c.labels = {0, 7};
  c.true_depth_m = {0, -1e-3f};
  c.true_points_S = c.points_S;
  c.base_points_S = c.points_S;
  c.parts = {0, -1};
  c.frames = {0, 3};
  const std::string pcd = EncodePcd(c, true);
  const std::string header =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z label\nSIZE 4 4 4 4\nTYPE F F F U\n"
      "COUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary\n";
  ASSERT_EQ(pcd.substr(0, header.size()), header);
  ASSERT_EQ(pcd.size(), header.size() + 2 * 16);
  float y1;
  uint32_t l1;
  std::memcpy(&y1, pcd.data() + header.size() + 16 + 4, 4);
  std::memcpy(&l1, pcd.data() + header.size() + 16 + 12, 4);
  EXPECT_EQ(y1, 0.25f);
  EXPECT_EQ(l1, 7u);
  EXPECT_EQ(EncodePcd(c, false).size(), EncodePcd(c, false).find("DATA binary\n") + 12 + 2 * 12);
  const std::string ply = EncodePly(c, true);
  const size_t end = ply.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  EXPECT_EQ(ply.size(), end + 11 + 2 * 16);
  EXPECT_NE(ply.find("format binary_little_endian 1.0\n"), std::string::npos);
  const std::string truth = EncodeTruth(c);
  EXPECT_EQ(truth.substr(0, 8), "PFTRUTH1");
  EXPECT_EQ(truth.size(), 16u + 2 * 36);
  const auto dir = std::filesystem::path(PREFLIGHT_BINARY_DIR) / "tmp_ray_cloud_io";
  WritePcd(dir / "cloud.pcd", c);
  WritePly(dir / "cloud.ply", c);
  WriteTruth(dir / "labels.bin", c);
  EXPECT_EQ(ReadFile(dir / "cloud.pcd"), pcd);
  EXPECT_EQ(ReadFile(dir / "cloud.ply"), ply);
  EXPECT_EQ(ReadFile(dir / "labels.bin"), truth);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace preflight
