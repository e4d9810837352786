// Localization error model (SPEC §2, thesis §2.4): validation, bounds and statistics of each
// shape, determinism, and the true pose.
#include "sim/localization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace {

constexpr int kN = 20000;

// Sample mean/std tolerance: 5 standard errors (false-failure odds ≈ 6e-7 per check).
double MeanTol(double std, int n) { return 5.0 * std / std::sqrt(static_cast<double>(n)); }

struct Stats {
  double mean = 0, std = 0, max_abs = 0;
};
template <typename F>
Stats Collect(const LocalizationErrorModel& m, F get) {
  double s = 0, s2 = 0, mx = 0;
  for (int i = 0; i < kN; ++i) {
    const double v = get(SampleLocalizationError(m, DeriveSeed(99, i)));
    s += v;
    s2 += v * v;
    mx = std::max(mx, std::abs(v));
  }
  Stats st;
  st.mean = s / kN;
  st.std = std::sqrt(s2 / kN - st.mean * st.mean);
  st.max_abs = mx;
  return st;
}

TEST(LocalizationModel, IsValidNamesTheOffendingField) {
  LocalizationErrorModel m;
  std::string error;
  EXPECT_TRUE(m.IsValid(&error)) << error;
  m.shape = PositionErrorShape::kDisk;
  m.disk_radius = -0.5;
  EXPECT_FALSE(m.IsValid(&error));
  EXPECT_NE(error.find("disk_radius"), std::string::npos) << error;
  EXPECT_NE(error.find("negative"), std::string::npos) << error;
  m.disk_radius = 0.5;
  m.sigma_y = std::nan("");
  EXPECT_FALSE(m.IsValid(&error));
  EXPECT_NE(error.find("sigma_y: value is not finite"), std::string::npos) << error;
  m.sigma_y = 0;
  m.max_heading = 4.0;
  EXPECT_FALSE(m.IsValid(&error));
  EXPECT_NE(error.find("max_heading"), std::string::npos) << error;
  m.max_heading = 20 * kDegToRad;
  EXPECT_TRUE(m.IsValid(&error)) << error;
}

TEST(LocalizationSample, NoneGivesZeroPositionError) {
  LocalizationErrorModel m;
  m.max_heading = 0.1;
  for (uint64_t seed = 0; seed < 100; ++seed) {
    const LocalizationError e = SampleLocalizationError(m, seed);
    EXPECT_EQ(e.dx, 0);
    EXPECT_EQ(e.dy, 0);
    EXPECT_LE(std::abs(e.dheading), 0.1);
  }
}

TEST(LocalizationSample, DiskIsBoundedAndAreaUniform) {
  LocalizationErrorModel m;
  m.shape = PositionErrorShape::kDisk;
  m.disk_radius = 0.5;  // thesis §3.7.2.4: trolley misplaced within a 50 cm circle
  double sum_r = 0;
  int inner = 0;
  for (int i = 0; i < kN; ++i) {
    const LocalizationError e = SampleLocalizationError(m, DeriveSeed(1, i));
    const double r = std::hypot(e.dx, e.dy);
    ASSERT_LE(r, m.disk_radius);
    sum_r += r;
    inner += r < 0.5 * m.disk_radius;
  }
  // Area-uniform: E[r] = 2R/3 with std R/sqrt(18); P(r < R/2) = 1/4 (radius-uniform gives 1/2).
  EXPECT_NEAR(sum_r / kN, 2.0 * m.disk_radius / 3.0, MeanTol(m.disk_radius / std::sqrt(18.0), kN));
  EXPECT_NEAR(static_cast<double>(inner) / kN, 0.25, MeanTol(std::sqrt(0.25 * 0.75), kN));
}

TEST(LocalizationSample, BoxIsUniformPerAxis) {
  LocalizationErrorModel m;
  m.shape = PositionErrorShape::kBox;
  m.max_dx = 1.0;  // thesis §2.4: 1 m along X_A, 0.5 m along Y_A
  m.max_dy = 0.5;
  const Stats x = Collect(m, [](const LocalizationError& e) { return e.dx; });
  const Stats y = Collect(m, [](const LocalizationError& e) { return e.dy; });
  EXPECT_LE(x.max_abs, 1.0);
  EXPECT_LE(y.max_abs, 0.5);
  EXPECT_GT(x.max_abs, 0.99) << "the whole interval is used";
  EXPECT_NEAR(x.mean, 0, MeanTol(1.0 / std::sqrt(3.0), kN));
  EXPECT_NEAR(y.mean, 0, MeanTol(0.5 / std::sqrt(3.0), kN));
  // Std of a sample std ≈ sigma·sqrt((kurtosis − 1)/(4N)); uniform kurtosis 1.8 -> 0.0032·sigma.
  EXPECT_NEAR(x.std, 1.0 / std::sqrt(3.0), 0.02 * x.std);
  EXPECT_NEAR(y.std, 0.5 / std::sqrt(3.0), 0.02 * y.std);
}

TEST(LocalizationSample, NormalIsTruncatedAtThreeSigma) {
  LocalizationErrorModel m;
  m.shape = PositionErrorShape::kNormal;
  m.sigma_x = 0.3;
  m.sigma_y = 0.15;
  const Stats x = Collect(m, [](const LocalizationError& e) { return e.dx; });
  const Stats y = Collect(m, [](const LocalizationError& e) { return e.dy; });
  EXPECT_LE(x.max_abs, 3 * m.sigma_x);
  EXPECT_LE(y.max_abs, 3 * m.sigma_y);
  EXPECT_GT(x.max_abs, 2.5 * m.sigma_x) << "tails exist (P(|z| > 2.5) ≈ 1.2 %)";
  // Std of a normal truncated at ±3: sqrt(1 − 6·phi(3)/(Phi(3) − Phi(−3))) = 0.98658.
  const double trunc_std = std::sqrt(1 - 6 * std::exp(-4.5) / std::sqrt(2 * M_PI) / std::erf(3 / std::sqrt(2.0)));
  EXPECT_NEAR(trunc_std, 0.98658, 1e-5);
  EXPECT_NEAR(x.mean, 0, MeanTol(m.sigma_x, kN));
  EXPECT_NEAR(x.std, trunc_std * m.sigma_x, 0.02 * m.sigma_x);  // SE of a std ≈ 0.5 %
  EXPECT_NEAR(y.std, trunc_std * m.sigma_y, 0.02 * m.sigma_y);
  // Shape check: P(|z| < 1) = 0.6827 / 0.9973.
  int inside = 0;
  for (int i = 0; i < kN; ++i) inside += std::abs(SampleLocalizationError(m, DeriveSeed(99, i)).dx) < m.sigma_x;
  EXPECT_NEAR(static_cast<double>(inside) / kN, 0.682689 / 0.997300, MeanTol(0.46, kN));
}

TEST(LocalizationSample, HeadingAndHeightAreUniform) {
  LocalizationErrorModel m;
  m.max_heading = 20 * kDegToRad;  // SPEC: up to 20°
  m.max_height_offset = 0.5;       // thesis §2.4: ±50 cm
  const Stats h = Collect(m, [](const LocalizationError& e) { return e.dheading; });
  const Stats z = Collect(m, [](const LocalizationError& e) { return e.height_offset; });
  EXPECT_LE(h.max_abs, m.max_heading);
  EXPECT_LE(z.max_abs, 0.5);
  EXPECT_NEAR(h.mean, 0, MeanTol(m.max_heading / std::sqrt(3.0), kN));
  EXPECT_NEAR(h.std, m.max_heading / std::sqrt(3.0), 0.02 * h.std);
  EXPECT_NEAR(z.std, 0.5 / std::sqrt(3.0), 0.02 * z.std);
}

TEST(LocalizationSample, DeterministicPerSeedAndIndependentOfTheShape) {
  LocalizationErrorModel m;
  m.shape = PositionErrorShape::kBox;
  m.max_dx = 1;
  m.max_dy = 0.5;
  m.max_heading = 0.3;
  m.max_height_offset = 0.5;
  std::set<double> seen;
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const LocalizationError a = SampleLocalizationError(m, seed), b = SampleLocalizationError(m, seed);
    EXPECT_EQ(a.dx, b.dx);
    EXPECT_EQ(a.dy, b.dy);
    EXPECT_EQ(a.dheading, b.dheading);
    EXPECT_EQ(a.height_offset, b.height_offset);
    seen.insert(a.dx);
    // Changing the position shape leaves the heading/height draws unchanged.
    LocalizationErrorModel d = m;
    d.shape = PositionErrorShape::kDisk;
    d.disk_radius = 0.7;
    const LocalizationError c = SampleLocalizationError(d, seed);
    EXPECT_EQ(c.dheading, a.dheading);
    EXPECT_EQ(c.height_offset, a.height_offset);
  }
  EXPECT_EQ(seen.size(), 200u) << "different seeds give different draws";
}

TEST(TruePose, MovesByExactlyTheErrorAndRotatesAboutTheRobotZ) {
  const Eigen::Isometry3d believed = PlanarPose(5.0, 2.0, 0.3);
  LocalizationError e;
  e.dx = 0.4;
  e.dy = -0.2;
  e.dheading = 0.1;
  e.height_offset = 0.35;
  const Eigen::Isometry3d truth = TruePose(believed, e);
  EXPECT_TRUE(truth.translation().isApprox(Eigen::Vector3d(5.4, 1.8, 0.0), 1e-15));
  EXPECT_NEAR(HeadingOf(truth), 0.4, 1e-15);
  EXPECT_TRUE(truth.linear().col(2).isApprox(Eigen::Vector3d::UnitZ(), 1e-15)) << "stays upright";
  EXPECT_EQ(truth.translation().z(), 0.0) << "the height offset moves the aircraft, not the robot";
  // A zero error is the identity.
  const Eigen::Isometry3d same = TruePose(believed, LocalizationError{});
  EXPECT_TRUE(same.isApprox(believed, 1e-15));
}

}  // namespace
}  // namespace preflight
