// Scanner simulator on the real aircraft (BuildA320, render/ray/aircraft_scan.h): counts and
// residuals against the analytic skin, sub-millimetre dents on the fuselage and the radome,
// Pitot-probe projector shadows, the static-port plate, determinism across thread counts.
#include "render/ray/aircraft_scan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "render/ray/cloud_io.h"
#include "sim/error.h"

namespace preflight {
namespace {

// One-shot count vs target: the yield is estimated on the 64 x 45 probe grid: a few per cent.
constexpr double kCountRelTol = 0.05;
// RMS of ≥ 20 000 residuals: standard error < 0.5 %; 15 % covers σ's growth with range and
// incidence across the field (predicted per point below) and the projection of ray noise.
constexpr double kRmsRelTol = 0.15;
// Noise-free points on the fine patch: Catmull-Rom base (< 1 µm) + float storage (≈ 1 µm at 8 m).
constexpr double kExactTolM = 5e-6;

struct A320Fixture {
  Aircraft aircraft = BuildA320();
  AircraftScanner scanner{aircraft};
};
const A320Fixture& Fix() {
  static const A320Fixture f;
  return f;
}

Eigen::Vector3d ToA(const ScanCloud& c, size_t i) { return c.X_AS * c.points_S[i].cast<double>(); }
Eigen::Vector3d TrueA(const ScanCloud& c, size_t i) { return c.X_AS * c.true_points_S[i].cast<double>(); }

// Forward fuselage, port side, X = 7.5 m, Z = 3.4 m (clear of doors, windows, ports, vents).
ScanRequest ForwardFuselage(double standoff = 0.7) {
  const FuselageShape& shape = Fix().scanner.shape();
  const double x = 7.5, phi = shape.PhiAtZ(x, 3.4, true);
  ScanRequest r;
  r.X_AS_true = r.X_AS_believed = ScannerPoseFacing(shape.Point(x, phi), shape.Normal(x, phi), standoff);
  return r;
}

TEST(AircraftScan, OneShotOnForwardFuselageHasTargetCountAndNoiseResidual) {
  const FuselageShape& shape = Fix().scanner.shape();
  ScanRequest req = ForwardFuselage();
  const ScanResult r = Fix().scanner.Scan(req);
  const ScanCloud& c = r.cloud;
  ASSERT_TRUE(r.metadata.has_patch);
  EXPECT_EQ(r.metadata.patch_base_part, "fuselage/skin");
  EXPECT_NEAR(static_cast<double>(c.size()) / req.scanner.target_points, 1.0, kCountRelTol);
  double s2 = 0, pred2 = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const double d = shape.SignedDistance(ToA(c, i));
    s2 += d * d;
    const Eigen::Vector3d t_S = c.true_points_S[i].cast<double>();
    double x, phi;
    shape.Project(TrueA(c, i), &x, &phi);
    const Eigen::Vector3d n_S = c.X_AS.linear().transpose() * shape.Normal(x, phi);
    const double cos_t = std::abs(t_S.normalized().dot(n_S));
    const double sigma = req.scanner.RangeSigma(t_S.z(), std::acos(cos_t));
    pred2 += sigma * sigma * cos_t * cos_t;  // noise along the ray, measured along the normal
  }
  const double rms = std::sqrt(s2 / c.size()), pred = std::sqrt(pred2 / c.size());
  EXPECT_NEAR(rms / pred, 1.0, kRmsRelTol) << "rms " << rms << " predicted " << pred;
  // Noise-free: exactly on the analytic skin.
  req.scanner.sigma_m = 0;
  const ScanResult e = Fix().scanner.Scan(req);
  double worst = 0;
  for (size_t i = 0; i < e.cloud.size(); ++i) worst = std::max(worst, std::abs(shape.SignedDistance(ToA(e.cloud, i))));
  EXPECT_LT(worst, kExactTolM);
  // Without the fine patch the mesh's chords show (the reason for the patch).
  req.fine_skin = false;
  const ScanResult m = Fix().scanner.Scan(req);
  double worst_mesh = 0;
  for (size_t i = 0; i < m.cloud.size(); ++i)
    worst_mesh = std::max(worst_mesh, std::abs(shape.SignedDistance(ToA(m.cloud, i))));
  EXPECT_GT(worst_mesh, 10 * kExactTolM);
}

// Scans a 0.3 mm spherical dent of 30 mm at `p_A` with the full 0.5 mm lattice and checks the
// measured depth near its centre and the labels.
void ExpectDentMeasured(const ScanRequest& base_req, const Eigen::Vector3d& p_dent_A, double depth) {
  const FuselageShape& shape = Fix().scanner.shape();
  ScanRequest req = base_req;
  SkinDefect dent;
  dent.id = 7;
  dent.type = SkinFeatureType::kDent;
  dent.profile = DefectProfile::kSphericalCap;
  dent.size_x_m = 0.03;
  dent.depth_m = depth;
  dent.p_A = p_dent_A;
  req.defects = {dent};
  req.scanner.target_points = 0;
  const ScanResult r = Fix().scanner.Scan(req);
  ASSERT_EQ(r.metadata.defects.size(), 1u);
  EXPECT_TRUE(r.metadata.defects[0].rendered);
  EXPECT_DOUBLE_EQ(r.metadata.defects[0].depth_m, -depth);
  const ScanCloud& c = r.cloud;
  double sum_core = 0, min_true = 0;
  int n_core = 0, n_label = 0, wrong = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const double rr = (TrueA(c, i) - p_dent_A).norm();
    min_true = std::min(min_true, static_cast<double>(c.true_depth_m[i]));
    if (rr < 0.015 - 1e-3) {
      ++n_label;
      wrong += c.labels[i] != 7u;
    }
    if (rr > 0.015 + 1e-3) wrong += c.labels[i] != 0u;
    if (rr < 1.5e-3) {
      sum_core += shape.SignedDistance(ToA(c, i));
      ++n_core;
    }
  }
  EXPECT_EQ(wrong, 0);
  ASSERT_GT(n_label, 1000);
  ASSERT_GT(n_core, 15);
  // The 15 mm-radius cap is flat to 3 µm within 1.5 mm; the mean of n_core residuals of
  // σ ≈ 0.1 mm has a standard error ≤ 0.03 mm: allow 0.08 mm.
  EXPECT_NEAR(sum_core / n_core, -depth, 8e-5) << n_core << " core points";
  EXPECT_NEAR(min_true, -depth, 2e-6);
  EXPECT_EQ(r.metadata.defects[0].points, static_cast<size_t>(std::count(c.labels.begin(), c.labels.end(), 7u)));
}

TEST(AircraftScan, DentOnForwardFuselageAppearsWithItsDepth) {
  const FuselageShape& shape = Fix().scanner.shape();
  const double x = 7.52, phi = shape.PhiAtZ(x, 3.38, true);
  ExpectDentMeasured(ForwardFuselage(), shape.Point(x, phi), 0.3e-3);
}

TEST(AircraftScan, DentOnRadomeAppearsWithItsDepth) {
  const FuselageShape& shape = Fix().scanner.shape();
  const double x = 1.2, phi = 1.5 * M_PI;  // port side of the radome: strong curvature
  ScanRequest req;
  req.X_AS_true = req.X_AS_believed = ScannerPoseFacing(shape.Point(x, phi), shape.Normal(x, phi), 0.7);
  DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 1, 1, {});
  ASSERT_TRUE(Fix().scanner.PatchFor(req, &patch, nullptr));
  EXPECT_EQ(patch.base().kind, BaseSurface::Kind::kHeightGrid);
  EXPECT_EQ(Fix().aircraft.model.parts[patch.base_part()].name, "radome/skin");
  // The radome curves away: over the footprint the skin falls well below the tangent plane.
  EXPECT_LT(patch.base().Height(0.0, patch.half_y() * 0.9), -5e-3);
  ExpectDentMeasured(req, shape.Point(x + 0.01, phi + 0.005), 0.3e-3);
}

// Scanner 0.7 m from the skin at the forward left Pitot probe's base, looking at it.
TEST(AircraftScan, PointsBehindThePitotProbeFromTheProjectorAreAbsent) {
  const A320Fixture& f = Fix();
  const Model& model = f.aircraft.model;
  const int probe = model.PartIndex("pitot_left_fwd/probe");
  ASSERT_GE(probe, 0);
  const CatalogItem* item = nullptr;
  for (const auto& it : f.aircraft.catalog.items)
    if (it.id == "pitot_left_fwd") item = &it;
  ASSERT_NE(item, nullptr);
  double x, phi;
  const FuselageShape& shape = f.scanner.shape();
  shape.Project(item->p_AI, &x, &phi);
  ScanRequest req;
  req.X_AS_true = req.X_AS_believed = ScannerPoseFacing(shape.Point(x, phi), shape.Normal(x, phi), 0.7);
  req.scanner.target_points = 0;
  req.scanner.sigma_m = 0;
  // The probe alone, to test segments against it.
  Model probe_only;
  probe_only.parts.push_back(model.parts[probe]);
  const RayCaster probe_rc(probe_only);
  auto count_shadowed = [&](const ScanCloud& c, const Eigen::Vector3d& p_SP) {
    int n = 0;
    const Eigen::Vector3d p_AP = c.X_AS * p_SP;
    for (size_t i = 0; i < c.size(); ++i) {
      if (c.parts[i] == probe) continue;
      Ray s;
      s.origin_A = TrueA(c, i);
      s.dir_A = (p_AP - s.origin_A).normalized();
      s.tfar = (p_AP - s.origin_A).norm();
      n += probe_rc.Occluded(s);
    }
    return n;
  };
  const ScanResult shadowed = f.scanner.Scan(req);
  const Eigen::Vector3d p_SP = req.scanner.p_SP;
  EXPECT_EQ(count_shadowed(shadowed.cloud, p_SP), 0);
  int probe_pts = 0;
  for (int16_t p : shadowed.cloud.parts) probe_pts += p == probe;
  EXPECT_GT(probe_pts, 200);  // the probe itself is scanned
  // Control: a projector at the camera centre lights the same region, so the test can fail.
  req.scanner.p_SP = Eigen::Vector3d::Zero();
  const ScanResult lit = f.scanner.Scan(req);
  EXPECT_GT(count_shadowed(lit.cloud, p_SP), 500);
}

// The static-port plate (0.4 mm proud) and red frame decal (0.5 mm) are real parts in the
// cloud: the textured non-defects that fool the thesis method (§4.5), with label 0.
TEST(AircraftScan, StaticPortPlateStandsProudOfTheSkin) {
  const A320Fixture& f = Fix();
  const Model& model = f.aircraft.model;
  const int plate = model.PartIndex("static_port_left_fwd/plate");
  const int frame = model.PartIndex("static_port_left_fwd/frame");
  ASSERT_GE(plate, 0);
  const CatalogItem* item = nullptr;
  for (const auto& it : f.aircraft.catalog.items)
    if (it.id == "static_port_left_fwd") item = &it;
  ASSERT_NE(item, nullptr);
  const FuselageShape& shape = f.scanner.shape();
  double x, phi;
  shape.Project(item->p_AI, &x, &phi);
  ScanRequest req;
  req.X_AS_true = req.X_AS_believed = ScannerPoseFacing(shape.Point(x, phi), shape.Normal(x, phi), 0.7);
  req.scanner.sigma_m = 0;
  const ScanResult r = f.scanner.Scan(req);
  std::vector<double> d_plate, d_frame, d_skin;
  for (size_t i = 0; i < r.cloud.size(); ++i) {
    const double d = shape.SignedDistance(ToA(r.cloud, i));
    EXPECT_EQ(r.cloud.labels[i], 0u);
    if (r.cloud.parts[i] == plate) d_plate.push_back(d);
    else if (r.cloud.parts[i] == frame) d_frame.push_back(d);
    else if (model.parts[r.cloud.parts[i]].name == "fuselage/skin") d_skin.push_back(d);
  }
  ASSERT_GT(d_plate.size(), 300u);
  ASSERT_GT(d_frame.size(), 300u);
  ASSERT_GT(d_skin.size(), 5000u);
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  // The item meshes follow the skin chart with their own chords (≤ 0.1 mm here).
  EXPECT_NEAR(median(d_plate), 0.4e-3, 0.1e-3);
  EXPECT_NEAR(median(d_frame), 0.5e-3, 0.1e-3);
  EXPECT_NEAR(median(d_skin), 0.0, kExactTolM);
}

TEST(AircraftScan, BytesIdenticalAcrossThreadCountsOnTheA320) {
  RayCasterOptions o1 = AircraftScanner::DefaultOptions(), o2 = o1;
  o1.num_threads = 1;
  o2.num_threads = 2;
  const AircraftScanner s1(Fix().aircraft, o1), s2(Fix().aircraft, o2);
  ScanRequest req = ForwardFuselage();
  const FuselageShape& shape = s1.shape();
  SkinDefect dent;
  dent.id = 3;
  dent.size_x_m = 0.05;
  dent.depth_m = 0.5e-3;
  dent.p_A = shape.Point(7.45, shape.PhiAtZ(7.45, 3.42, true));
  req.defects = {dent};
  const ScanResult a = s1.Scan(req), b = s2.Scan(req);
  ASSERT_GT(a.cloud.size(), 20000u);
  EXPECT_EQ(EncodePcd(a.cloud, true), EncodePcd(b.cloud, true));
  EXPECT_EQ(EncodeTruth(a.cloud), EncodeTruth(b.cloud));
  EXPECT_EQ(ScanMetadataJson(a.metadata), ScanMetadataJson(b.metadata));
  req.mode = ScanMode::kScanning;
  req.sweep.frames = 12;
  req.sweep.target_points = 24000;
  const ScanResult sa = s1.Scan(req), sb = s2.Scan(req);
  EXPECT_NEAR(static_cast<double>(sa.cloud.size()) / req.sweep.target_points, 1.0, 0.1);
  EXPECT_EQ(EncodePcd(sa.cloud, true), EncodePcd(sb.cloud, true));
  EXPECT_EQ(EncodeTruth(sa.cloud), EncodeTruth(sb.cloud));
}

TEST(AircraftScan, MetadataJsonRecordsPosesScannerAndDefects) {
  ScanRequest req = ForwardFuselage();
  req.X_AS_believed.translation() += Eigen::Vector3d(0.2, 0, 0);
  SkinDefect far;
  far.id = 9;
  far.p_A = Eigen::Vector3d(20.0, -1.975, 3.9);  // far outside the field of view
  req.defects = {far};
  const ScanResult r = Fix().scanner.Scan(req);
  const std::string j = ScanMetadataJson(r.metadata);
  for (const char* key : {"\"mode\": \"one-shot\"", "\"X_AS_true\"", "\"X_AS_believed\"", "\"p_SP\"", "\"patch\"",
                          "\"id\": 9", "\"rendered\": false", "\"base_part\": \"fuselage/skin\""})
    EXPECT_NE(j.find(key), std::string::npos) << key << "\n" << j;
  EXPECT_FALSE(r.metadata.X_AS_true.isApprox(r.metadata.X_AS_believed));
  EXPECT_EQ(r.metadata.points, r.cloud.size());
}

}  // namespace
}  // namespace preflight
