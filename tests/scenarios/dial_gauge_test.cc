// The simulated AIRBUS dial gauge (thesis §4.1.1, Fig. 4.2, §4.6.1): analytic readings of dents
// narrower and wider than the 34 mm stand, zeroing on curved skin, tilt invariance, protrusions.
#include <gtest/gtest.h>

#include <cmath>

#include "render/ray/skin_defects.h"
#include "scenarios/dial_gauge.h"
#include "sim/error.h"

namespace preflight {
namespace {

constexpr double kStandRadius = 0.017;  // 34 mm stand (§4.6.1)
constexpr double kGraduation = 0.01e-3;  // DialGaugeOptions default
// Rounded readings: half a graduation, plus 1 µm for the discrete rim (72 samples: the support
// points of a ring on a smooth bowl sit up to 2.5° from the continuous ones) and the search.
constexpr double kReadTol = 0.5 * kGraduation + 1e-6;
// Unrounded fixed-position readings against closed forms: the rim discretization only.
constexpr double kRawTol = 0.2e-6;

SkinDefect Dent(double diameter_m, double depth_m, DefectProfile profile, double x = 0, double y = 0,
                SkinFeatureType type = SkinFeatureType::kDent) {
  SkinDefect d;
  d.id = 1;
  d.type = type;
  d.profile = profile;
  d.p_A = Eigen::Vector3d(x, y, 0);
  d.size_x_m = diameter_m;
  d.depth_m = depth_m;
  return d;
}

DefectPatch Patch(const BaseSurface& base, std::vector<SkinDefect> features) {
  return DefectPatch(Eigen::Isometry3d::Identity(), base, 0.15, 0.15, std::move(features));
}

HeightFunction Surface(const DefectPatch& patch) {
  return [&patch](double x, double y) { return patch.Height(x, y); };
}
HeightFunction Base(const DefectPatch& patch) {
  return [&patch](double x, double y) { return patch.base().Height(x, y); };
}

// Sagitta of a sphere of radius rs over a chord of half-length r.
double Sagitta(double rs, double r) { return rs - std::sqrt(rs * rs - r * r); }

TEST(DialGauge, DentNarrowerThanStandReadsItsDepth) {
  // A 20 mm, 0.5 mm spherical cap off the search centre: the ring rests on the sound skin
  // around it and the operator finds the bottom.
  const double h = 0.5e-3;
  const DefectPatch patch = Patch(BaseSurface::Plane(), {Dent(0.020, h, DefectProfile::kSphericalCap, 0.004, -0.003)});
  const DialGaugeResult r =
      DialGaugeMax(Surface(patch), Base(patch), Eigen::Vector2d::Zero(), DialGaugeSense::kDent);
  EXPECT_NEAR(r.value_m, h, kReadTol);
  EXPECT_NEAR(r.raw_m, h, 1e-6);
  EXPECT_NEAR((r.position_P - Eigen::Vector2d(0.004, -0.003)).norm(), 0.0, 0.2e-3);
  EXPECT_DOUBLE_EQ(DialGaugeDepth(Surface(patch), Base(patch), Eigen::Vector2d::Zero()), r.value_m);
  // Fixed position at the bottom: exactly the depth (the stand plane is the skin plane).
  EXPECT_NEAR(DialGaugeReadingAt(Surface(patch), Base(patch), Eigen::Vector2d(0.004, -0.003)), h, kRawTol);
}

TEST(DialGauge, WideSphericalCapReadsTheSagittaOfTheStand) {
  // Fig. 4.2: a 100 mm, 2 mm spherical-cap dent (sphere radius Rs = (a² + h²) / 2h = 0.626 m).
  // Wherever the ring lies inside the cap it rests on the sphere, and the probe (on the axis,
  // which passes through the sphere centre) reads the sagitta of the stand:
  //   reading = Rs − sqrt(Rs² − (D/2)²) = 0.2309 mm, far below the true 2 mm.
  // Straddling the rim reads less (to first order the reading falls as the ring leaves the cap).
  const double a = 0.05, h = 2e-3;
  const double rs = (a * a + h * h) / (2 * h);
  const double expected = Sagitta(rs, kStandRadius);
  const DefectPatch patch = Patch(BaseSurface::Plane(), {Dent(2 * a, h, DefectProfile::kSphericalCap)});
  EXPECT_NEAR(DialGaugeReadingAt(Surface(patch), Base(patch), Eigen::Vector2d::Zero()), expected, kRawTol);
  // Off-centre but inside the cap: the same reading (the ring on a sphere), tilted stand.
  EXPECT_NEAR(DialGaugeReadingAt(Surface(patch), Base(patch), Eigen::Vector2d(0.012, 0.009)), expected, kRawTol);
  const DialGaugeResult r =
      DialGaugeMax(Surface(patch), Base(patch), Eigen::Vector2d::Zero(), DialGaugeSense::kDent);
  EXPECT_NEAR(r.value_m, expected, kReadTol);
  EXPECT_LT(r.value_m, 0.2 * h);
}

TEST(DialGauge, WideCosineDentUnderReads) {
  // Cosine dent z = −h·½(1 + cos πρ), ρ = r / a, a = 50 mm, h = 2 mm. Centred, the rim samples
  // are all at ρ = D/2a, so the stand is level and reads h − h·½(1 + cos(π D/2a))
  //   = h·½(1 − cos(0.34 π)) = 0.5182 mm.
  // The operator's maximum is at the centre too (the second difference of a cosine is largest
  // at its crest): within the graduation of the same value.
  const double a = 0.05, h = 2e-3;
  const double expected = h * 0.5 * (1 - std::cos(M_PI * kStandRadius / a));
  const DefectPatch patch = Patch(BaseSurface::Plane(), {Dent(2 * a, h, DefectProfile::kCosine)});
  EXPECT_NEAR(DialGaugeReadingAt(Surface(patch), Base(patch), Eigen::Vector2d::Zero()), expected, kRawTol);
  const DialGaugeResult r =
      DialGaugeMax(Surface(patch), Base(patch), Eigen::Vector2d(0.003, 0.002), DialGaugeSense::kDent);
  EXPECT_NEAR(r.value_m, expected, kReadTol);
  EXPECT_LT(r.value_m, 0.3 * h);
}

TEST(DialGauge, ThesisTable41LargeDentsUnderReadLikeTheAirbusGauge) {
  // Table 4.1: the AIRBUS gauge read 1.42 / 1.73 mm on dents of 1.80 / 2.40 mm (79 %, 72 %).
  // A Gaussian dent 60 mm wide and 1.8 mm deep is of that kind: the gauge must read clearly
  // less than the depth but much more than nothing, and a wider one of the same depth less.
  const double h = 1.8e-3;
  const DefectPatch d60 = Patch(BaseSurface::Plane(), {Dent(0.060, h, DefectProfile::kGaussian)});
  const DefectPatch d120 = Patch(BaseSurface::Plane(), {Dent(0.120, h, DefectProfile::kGaussian)});
  const double r60 = DialGaugeDepth(Surface(d60), Base(d60), Eigen::Vector2d::Zero());
  const double r120 = DialGaugeDepth(Surface(d120), Base(d120), Eigen::Vector2d::Zero());
  EXPECT_LT(r60, 0.95 * h);
  EXPECT_GT(r60, 0.5 * h);
  EXPECT_LT(r120, r60);
}

TEST(DialGauge, ZeroedOnCurvedSoundSkin) {
  // On a concave cylinder (R = −2 m) the raw stand rests on the rim points across the axis and
  // reads the sagitta R − sqrt(R² − (D/2)²) = 72.3 µm of sound skin; on a convex one (R = 2 m)
  // it rocks on the crown and reads 0. Zeroed on the base, both read 0.
  for (double radius : {-2.0, 2.0}) {
    SCOPED_TRACE(radius);
    const DefectPatch patch = Patch(BaseSurface::Cylinder(radius), {});
    const double raw = PlaceDialGauge(Surface(patch), Eigen::Vector2d::Zero()).probe_m;
    EXPECT_NEAR(raw, radius < 0 ? Sagitta(2.0, kStandRadius) : 0.0, kRawTol);
    const DialGaugeResult r =
        DialGaugeMax(Surface(patch), Base(patch), Eigen::Vector2d(0.01, 0.02), DialGaugeSense::kDent);
    EXPECT_EQ(r.value_m, 0.0);
    EXPECT_LT(r.raw_m, 1e-9);
  }
  // A narrow dent on the concave skin reads its depth, not depth + sagitta.
  const double h = 0.3e-3;
  const DefectPatch patch = Patch(BaseSurface::Cylinder(-2.0), {Dent(0.015, h, DefectProfile::kSphericalCap)});
  EXPECT_NEAR(DialGaugeDepth(Surface(patch), Base(patch), Eigen::Vector2d::Zero()), h, kReadTol);
}

// The surface of `f` (a height field over frame P) seen from a frame Q rotated by beta about y_P
// (p_Q = R_y(−beta) p_P): z_Q(xq, yq), by fixed-point iteration on the P abscissa.
HeightFunction Tilted(HeightFunction f, double beta) {
  return [f, beta](double xq, double yq) {
    const double c = std::cos(beta), s = std::sin(beta);
    // p_Q = (c x + s z, y, −s x + c z) for p_P = (x, y, z).
    double x = xq / c;
    for (int i = 0; i < 60; ++i) {
      const double next = (xq - s * f(x, yq)) / c;
      const bool done = std::abs(next - x) < 1e-15;
      x = next;
      if (done) break;
    }
    return -s * x + c * f(x, yq);
  };
}

TEST(DialGauge, InvariantToATiltOfTheLocalFrame) {
  // The same skin described in a frame tilted by 10°: the stand axis tilts with the skin and
  // the probe reads along it, so the reading does not change (beyond the rim discretization).
  const double beta = 10.0 * M_PI / 180.0;
  const double c = std::cos(beta), s = std::sin(beta);
  const DefectPatch narrow = Patch(BaseSurface::Plane(), {Dent(0.020, 0.5e-3, DefectProfile::kSphericalCap)});
  const DefectPatch wide = Patch(BaseSurface::Plane(), {Dent(0.100, 2e-3, DefectProfile::kSphericalCap)});
  for (const DefectPatch* patch : {&narrow, &wide}) {
    const HeightFunction f = Surface(*patch), base = Base(*patch);
    const HeightFunction fq = Tilted(f, beta), base_q = Tilted(base, beta);
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(0, 0), Eigen::Vector2d(0.006, -0.004)}) {
      // The P position p puts the ring centre at (p, a); in Q that point is over (c px + s a, py).
      const DialGaugeStand stand = PlaceDialGauge(f, p);
      const Eigen::Vector2d pq(c * p.x() + s * stand.p_PC.z(), p.y());
      const DialGaugeStand stand_q = PlaceDialGauge(fq, pq);
      EXPECT_NEAR(stand_q.probe_m, stand.probe_m, kRawTol);
      // The tilted axis is the P axis rotated: n_Q · (z_P in Q) = n_P · z_P, z_P in Q = (s, 0, c).
      EXPECT_NEAR(stand_q.n_P.dot(Eigen::Vector3d(s, 0, c)), stand.n_P.z(), 1e-9);
      const double zero = DialGaugeReadingAt(fq, base_q, pq) - DialGaugeReadingAt(f, base, p);
      EXPECT_NEAR(zero, 0.0, kRawTol);
    }
    const double flat = DialGaugeMax(f, base, Eigen::Vector2d::Zero(), DialGaugeSense::kDent).raw_m;
    const double tilted = DialGaugeMax(fq, base_q, Eigen::Vector2d::Zero(), DialGaugeSense::kDent).raw_m;
    EXPECT_NEAR(tilted, flat, 0.5e-6);
  }
}

TEST(DialGauge, ProtrusionReadsUpwardAndNoDepth) {
  // A 20 mm, 0.4 mm bump: the ring rests on the skin around it and the probe is pushed up by
  // the bump height (reading −0.4 mm).
  const double h = 0.4e-3;
  const DefectPatch patch = Patch(BaseSurface::Plane(),
                                  {Dent(0.020, h, DefectProfile::kSphericalCap, 0, 0, SkinFeatureType::kProtrusion)});
  EXPECT_NEAR(DialGaugeReadingAt(Surface(patch), Base(patch), Eigen::Vector2d::Zero()), -h, kRawTol);
  // The dent reading over a bump is the rocking artifact: the stand tipped with its rim on the
  // crown and the opposite side on the skin, its centre h/2 above the skin, which the probe
  // reads as depth (the operator's maximum; measured exactly h/2 for bumps 5 to 34 mm wide).
  const double rocked = DialGaugeDepth(Surface(patch), Base(patch), Eigen::Vector2d::Zero());
  EXPECT_NEAR(rocked, 0.5 * h, kReadTol);
  // Centred over the bump the inward reading is 0: the artifact needs the rim on the crown.
  DialGaugeOptions fixed;
  fixed.search_radius_m = 0;
  fixed.refine_step_m = fixed.search_step_m;
  EXPECT_EQ(DialGaugeDepth(Surface(patch), Base(patch), Eigen::Vector2d::Zero(), fixed), 0.0);
  const DialGaugeResult up =
      DialGaugeMax(Surface(patch), Base(patch), Eigen::Vector2d::Zero(), DialGaugeSense::kProtrusion);
  EXPECT_NEAR(up.value_m, h, kReadTol);
  // Wider than the stand: the ring sits on the bump and under-reads.
  const DefectPatch wide = Patch(BaseSurface::Plane(),
                                 {Dent(0.100, 2e-3, DefectProfile::kSphericalCap, 0, 0, SkinFeatureType::kProtrusion)});
  const DialGaugeResult wide_up =
      DialGaugeMax(Surface(wide), Base(wide), Eigen::Vector2d::Zero(), DialGaugeSense::kProtrusion);
  EXPECT_LT(wide_up.value_m, 1e-3);
  EXPECT_GT(wide_up.value_m, 0.1e-3);
}

TEST(DialGauge, RoundsToTheGraduationAndStaysCheap) {
  const double h = 0.4737e-3;
  const DefectPatch patch = Patch(BaseSurface::Plane(), {Dent(0.010, h, DefectProfile::kCosine)});
  DialGaugeOptions o;
  o.resolution_m = 0.1e-3;
  const DialGaugeResult r =
      DialGaugeMax(Surface(patch), Base(patch), Eigen::Vector2d::Zero(), DialGaugeSense::kDent, o);
  EXPECT_NEAR(r.value_m, 0.5e-3, 1e-12);
  EXPECT_NEAR(r.raw_m, h, 1e-6);
  // The default search: a disc of radius 17 mm at 1 mm (≈ 900 positions) then a few pattern
  // searches; each position places the stand twice (skin and base). A bound on the cost that
  // keeps a report of many defects fast (not a timing test).
  EXPECT_LT(r.placements, 2600);
}

TEST(DialGauge, InvalidOptionsNameTheField) {
  const HeightFunction flat = [](double, double) { return 0.0; };
  DialGaugeOptions o;
  o.stand_diameter_m = 0;
  try {
    DialGaugeDepth(flat, flat, Eigen::Vector2d::Zero(), o);
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("stand_diameter_m = 0"), std::string::npos) << e.what();
  }
  o = {};
  o.rim_samples = 3;
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("rim_samples = 3"), std::string::npos) << error;
  o = {};
  o.refine_step_m = std::nan("");
  EXPECT_THROW(PlaceDialGauge(flat, Eigen::Vector2d::Zero(), o), InputError);
}

TEST(DialGauge, NonFiniteHeightsGiveNaN) {
  const HeightFunction bad = [](double, double) { return std::nan(""); };
  const HeightFunction flat = [](double, double) { return 0.0; };
  EXPECT_TRUE(std::isnan(PlaceDialGauge(bad, Eigen::Vector2d::Zero()).probe_m));
  EXPECT_TRUE(std::isnan(DialGaugeDepth(bad, flat, Eigen::Vector2d::Zero())));
  // NaN only on the right half: the search still reads the left.
  const HeightFunction half = [](double x, double) { return x > 0.02 ? std::nan("") : 0.0; };
  EXPECT_EQ(DialGaugeDepth(half, flat, Eigen::Vector2d::Zero()), 0.0);
}

}  // namespace
}  // namespace preflight
