// 3D scanner rig (SPEC §3, thesis §4.4.1): published FOV, working volume, pose chain, aiming
// and the shipped configuration file.
#include "sim/scanner_rig.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "sim/error.h"
#include "sim/files.h"
#include "sim/rng.h"

namespace preflight {
namespace {

const std::filesystem::path kShippedFile =
    std::filesystem::path(PREFLIGHT_SOURCE_DIR) / "assets/config/scanner_artec_eva.yaml";
constexpr double kGeomTol = 1e-12;  // exact rotations in double precision

std::string ErrorOf(const std::string& yaml) {
  try {
    ParseScannerRig(yaml, "rig.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string BuiltinYamlWith(const std::string& from, const std::string& to) {
  std::string text = ScannerRigToYaml(BuiltinScannerRig());
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

TEST(ScannerFov, MatchesThePublishedLinearFov) {
  const ScannerRigConfig c = BuiltinScannerRig();
  std::string error;
  ASSERT_TRUE(c.IsValid(&error)) << error;
  // Artec Eva datasheet: 214 x 148 mm at 0.4 m, 536 x 371 mm at 1.0 m. 3 % (brief).
  constexpr double kFovRelTol = 0.03;
  const Eigen::Vector2d near = LinearFov(c, 0.4), far = LinearFov(c, 1.0);
  EXPECT_NEAR(near.x(), 0.214, kFovRelTol * 0.214);
  EXPECT_NEAR(near.y(), 0.148, kFovRelTol * 0.148);
  EXPECT_NEAR(far.x(), 0.536, kFovRelTol * 0.536);
  EXPECT_NEAR(far.y(), 0.371, kFovRelTol * 0.371);
  EXPECT_EQ(c.range_min, 0.4);
  EXPECT_EQ(c.range_max, 1.0);
  EXPECT_EQ(c.resolution, 0.5e-3);
  EXPECT_NEAR(c.accuracy, 0.1e-3, 1e-18);
  EXPECT_EQ(c.frame_rate, 16.0);
  // Frustum corners agree with the linear FOV and are in image order.
  const auto k = FrustumCorners(c, 1.0);
  EXPECT_NEAR(k[1].x() - k[0].x(), far.x(), kGeomTol);
  EXPECT_NEAR(k[3].y() - k[0].y(), far.y(), kGeomTol);
  EXPECT_LT(k[0].x(), 0);
  EXPECT_LT(k[0].y(), 0);
  EXPECT_GT(k[2].x(), 0);
  EXPECT_GT(k[2].y(), 0);
  for (const auto& p : k) EXPECT_EQ(p.z(), 1.0);
}

TEST(ScannerFov, WorkingVolumeIsTheFrustumBetweenTheRanges) {
  const ScannerRigConfig c = BuiltinScannerRig();
  EXPECT_TRUE(InWorkingVolume(c, {0, 0, 0.7}));
  EXPECT_FALSE(InWorkingVolume(c, {0, 0, 0.39}));
  EXPECT_FALSE(InWorkingVolume(c, {0, 0, 1.01}));
  EXPECT_TRUE(InWorkingVolume(c, {0, 0, 0.4}));
  EXPECT_TRUE(InWorkingVolume(c, {0, 0, 1.0}));
  for (double range : {0.4, 0.7, 1.0}) {
    for (const Eigen::Vector3d& corner : FrustumCorners(c, range)) {
      EXPECT_TRUE(InWorkingVolume(c, Eigen::Vector3d(0.999 * corner.x(), 0.999 * corner.y(), range)));
      EXPECT_FALSE(InWorkingVolume(c, Eigen::Vector3d(1.001 * corner.x(), 0.999 * corner.y(), range)));
      EXPECT_FALSE(InWorkingVolume(c, Eigen::Vector3d(0.999 * corner.x(), 1.001 * corner.y(), range)));
    }
  }
  EXPECT_FALSE(InWorkingVolume(c, {0, 0, -0.7})) << "behind the scanner";
}

TEST(ScannerChain, CompositionAndConventions) {
  const ScannerRigConfig c = BuiltinScannerRig();
  Rng rng(3);
  for (int i = 0; i < 100; ++i) {
    const ScannerRigState s{rng.Uniform(c.elevation_min, c.elevation_max), rng.Uniform(-M_PI, M_PI),
                            rng.Uniform(c.tilt_min, c.tilt_max)};
    const Eigen::Isometry3d X = X_RS(c, s);
    const Eigen::Isometry3d chain = X_RB(c) * X_BE(s.elevation) * X_EP(s.pan, s.tilt) * X_PS(c);
    EXPECT_TRUE(X.isApprox(chain, kGeomTol));
    EXPECT_NEAR(X.linear().determinant(), 1.0, kGeomTol);
    EXPECT_TRUE((X.linear().transpose() * X.linear()).isApprox(Eigen::Matrix3d::Identity(), kGeomTol));
    // The PTU rotates about its centre: the scanner origin stays at |t_PS| from it.
    const Eigen::Vector3d ptu_centre = c.t_RB + Eigen::Vector3d(0, 0, s.elevation);
    EXPECT_NEAR((X.translation() - ptu_centre).norm(), c.t_PS.norm(), kGeomTol);
    // The image stays upright (no roll): x_S horizontal.
    EXPECT_NEAR(X.linear().col(0).z(), 0.0, kGeomTol);
    // Projector: baseline along x_S.
    const Eigen::Isometry3d X_RL = X * X_SL(c);
    EXPECT_NEAR((X_RL.translation() - X.translation()).dot(X.linear().col(0)), c.projector_baseline, kGeomTol);
  }
  // Zero pan/tilt: viewing axis +X_R, image right −Y_R, image down −Z_R; origin at the offsets.
  const Eigen::Isometry3d X0 = X_RS(c, {1.2, 0, 0});
  EXPECT_TRUE(X0.linear().col(2).isApprox(Eigen::Vector3d::UnitX(), kGeomTol));
  EXPECT_TRUE(X0.linear().col(0).isApprox(-Eigen::Vector3d::UnitY(), kGeomTol));
  EXPECT_TRUE(X0.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ(), kGeomTol));
  EXPECT_TRUE(X0.translation().isApprox(c.t_RB + Eigen::Vector3d(0, 0, 1.2) + c.t_PS, kGeomTol));
  // Pan right, tilt up (the PTZ camera's convention).
  EXPECT_TRUE(X_RS(c, {1.2, M_PI / 2, 0}).linear().col(2).isApprox(-Eigen::Vector3d::UnitY(), kGeomTol));
  EXPECT_TRUE(X_RS(c, {1.2, 0, M_PI / 2}).linear().col(2).isApprox(Eigen::Vector3d::UnitZ(), kGeomTol));
}

TEST(ScannerAim, ReachableTargetsLandOnTheAxisAtTheStandoff) {
  const ScannerRigConfig c = BuiltinScannerRig();
  // The solution is analytic: on-axis and range errors are rounding only.
  constexpr double kAimTol = 1e-9;
  Rng rng(17);
  int reachable = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Isometry3d X_AR = PlanarPose(rng.Uniform(-10, 30), rng.Uniform(-8, 8), rng.Uniform(-M_PI, M_PI));
    // Build a target the rig can reach by construction: a random joint state, the point at the
    // standoff on its axis, a normal facing the scanner (tilted by up to 30°).
    const ScannerRigState truth{rng.Uniform(c.elevation_min + 0.05, c.elevation_max - 0.05),
                                rng.Uniform(-3.0, 3.0), rng.Uniform(c.tilt_min + 0.05, c.tilt_max - 0.05)};
    const double standoff = rng.Uniform(c.range_min, c.range_max);
    const Eigen::Isometry3d X_AS = X_AR * X_RS(c, truth);
    const Eigen::Vector3d p_A = X_AS * Eigen::Vector3d(0, 0, standoff);
    const Eigen::Vector3d n_S = Eigen::Vector3d(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5), -1.0);
    const Eigen::Vector3d n_A = X_AS.linear() * n_S;
    const ScannerAim aim = AimScanner(c, X_AR, p_A, n_A, standoff);
    ASSERT_TRUE(aim.reachable) << aim.reason;
    ++reachable;
    EXPECT_TRUE(aim.reason.empty());
    const Eigen::Vector3d p_S = (X_AR * X_RS(c, aim.state)).inverse() * p_A;
    EXPECT_NEAR(p_S.x(), 0, kAimTol);
    EXPECT_NEAR(p_S.y(), 0, kAimTol);
    EXPECT_NEAR(p_S.z(), standoff, kAimTol);
    EXPECT_NEAR(aim.range, standoff, kAimTol);
    EXPECT_TRUE(InWorkingVolume(c, p_S));
    // The generating state is one of the two solutions, so the chosen one faces at least as well.
    const double truth_incidence = std::acos(X_AS.linear().col(2).dot(-n_A.normalized()));
    EXPECT_LE(aim.incidence, truth_incidence + 1e-9)
        << "truth e/pan/tilt " << truth.elevation << " " << truth.pan << " " << truth.tilt << " got "
        << aim.state.elevation << " " << aim.state.pan << " " << aim.state.tilt;
    EXPECT_GE(aim.state.elevation, c.elevation_min);
    EXPECT_LE(aim.state.elevation, c.elevation_max);
    EXPECT_GE(aim.state.tilt, c.tilt_min);
    EXPECT_LE(aim.state.tilt, c.tilt_max);
  }
  EXPECT_EQ(reachable, 500);
}

TEST(ScannerAim, LooksStraightAtTheSkinWhenTheRobotIsWellPlaced) {
  const ScannerRigConfig c = BuiltinScannerRig();
  // Robot facing +Y_A; a vertical skin patch 0.8 m ahead of the PTU column, normal facing the
  // robot: a horizontal view is exactly at the standoff when the horizontal distance is a + s.
  const Eigen::Isometry3d X_AR = PlanarPose(10.0, -4.0, M_PI / 2);
  const double standoff = 0.7;
  const double ahead = c.t_RB.x() + c.t_PS.x() + standoff;  // in R, along X_R
  const Eigen::Vector3d p_A = X_AR * Eigen::Vector3d(ahead, c.t_RB.y(), 2.3);
  const Eigen::Vector3d n_A(0, -1, 0);  // towards the robot
  const ScannerAim aim = AimScanner(c, X_AR, p_A, n_A, standoff);
  ASSERT_TRUE(aim.reachable) << aim.reason;
  EXPECT_NEAR(aim.incidence, 0.0, 1e-6);
  EXPECT_NEAR(aim.state.tilt, 0.0, 1e-9);
  EXPECT_NEAR(aim.state.pan, 0.0, 1e-9);
  EXPECT_NEAR(aim.state.elevation, 2.3 - c.t_RB.z() - c.t_PS.z(), 1e-9);
}

TEST(ScannerAim, UnreachableTargetsAreReportedWithTheReason) {
  const ScannerRigConfig c = BuiltinScannerRig();
  const Eigen::Isometry3d X_AR = Eigen::Isometry3d::Identity();
  // Too far: 5 m ahead, the axis reaches ≈ 0.8 m at a 0.7 m standoff.
  ScannerAim aim = AimScanner(c, X_AR, {5.0, 0, 2.0}, {-1, 0, 0}, 0.7);
  EXPECT_FALSE(aim.reachable);
  EXPECT_NE(aim.reason.find("horizontally from the pantograph column"), std::string::npos) << aim.reason;
  EXPECT_GT(aim.range, 1.0) << "best effort still points at the target";
  // Too high: 6 m up, 0.5 m ahead: the pantograph cannot lift that far.
  aim = AimScanner(c, X_AR, {0.5, 0, 6.0}, {0, 0, -1}, 0.7);
  EXPECT_FALSE(aim.reachable);
  EXPECT_NE(aim.reason.find("elevation"), std::string::npos) << aim.reason;
  EXPECT_EQ(aim.state.elevation, c.elevation_max);
  // Steeply down at the ground beside the robot: needs an elevation below the minimum.
  aim = AimScanner(c, X_AR, {0.0, 0, 0.0}, {0, 0, 1}, 0.4);
  EXPECT_FALSE(aim.reachable);
  EXPECT_GE(aim.state.elevation, c.elevation_min);
  EXPECT_GE(aim.state.tilt, c.tilt_min);
  // Tilt limit: a rig whose PTU cannot look up, aimed at a target above it.
  ScannerRigConfig low = c;
  low.tilt_max = 10 * kDegToRad;
  aim = AimScanner(low, X_AR, {0.0, 0, 3.4}, {0, 0, -1}, 0.7);
  EXPECT_FALSE(aim.reachable);
  EXPECT_NE(aim.reason.find("tilt"), std::string::npos) << aim.reason;
  EXPECT_LE(aim.state.tilt, low.tilt_max);
  // Bad input.
  EXPECT_THROW(AimScanner(c, X_AR, {1, 0, 2}, Eigen::Vector3d::Zero(), 0.7), InputError);
  EXPECT_THROW(AimScanner(c, X_AR, {1, 0, 2}, {-1, 0, 0}, 0.0), InputError);
}

TEST(ScannerFile, ShippedFileEqualsBuiltin) {
  const std::string expected = ScannerRigToYaml(BuiltinScannerRig());
  if (std::getenv("PREFLIGHT_UPDATE_CONFIGS")) WriteFileAtomic(kShippedFile, expected);
  EXPECT_TRUE(LoadScannerRig(kShippedFile) == BuiltinScannerRig()) << "regenerate with PREFLIGHT_UPDATE_CONFIGS=1";
  EXPECT_EQ(ReadFile(kShippedFile), expected);
}

TEST(ScannerFile, RoundTripsExactly) {
  ScannerRigConfig c = BuiltinScannerRig();
  c.t_RB = {-0.123456789, 0.1, 1.0 / 3.0};
  c.tilt_min = -47.3 * kDegToRad;
  c.hfov = 1.0 / 3.0;
  c.accuracy = 0.07 * 1e-3;
  c.projector_baseline = 0.0915;
  EXPECT_TRUE(ParseScannerRig(ScannerRigToYaml(c), "roundtrip") == c);
}

TEST(ScannerFile, ErrorsNamePositionKeyValueAndValidChoices) {
  std::string e = ErrorOf(BuiltinYamlWith("  scanner_offset_xyz_m:", "  lift_speed: 3\n  scanner_offset_xyz_m:"));
  EXPECT_NE(e.find("rig.yaml:15:3: rig.lift_speed: unknown key; valid keys here: base_xyz_m"), std::string::npos) << e;
  e = ErrorOf(BuiltinYamlWith("hfov_deg: 30", "hfov_deg: 190"));
  EXPECT_NE(e.find("scanner.hfov_deg: value '190' out of range; valid: (0, 180) degrees"), std::string::npos) << e;
  e = ErrorOf(BuiltinYamlWith("range_max_m: 1", "range_max_m: 0.3"));
  EXPECT_NE(e.find("scanner.range_max_m: value '0.3' must be greater than range_min_m 0.4"), std::string::npos) << e;
  e = ErrorOf(BuiltinYamlWith("  resolution_mm: 0.5\n", ""));
  EXPECT_NE(e.find("scanner.resolution_mm: missing required key"), std::string::npos) << e;
  e = ErrorOf(BuiltinYamlWith("frame_rate_hz: 16", "frame_rate_hz: sixteen"));
  EXPECT_NE(e.find("scanner.frame_rate_hz: expected a number in (0, 10000] hertz, got 'sixteen'"), std::string::npos) << e;
  try {
    LoadScannerRig("/nonexistent/rig.yaml");
    FAIL() << "no exception";
  } catch (const InputError& ex) {
    EXPECT_NE(std::string(ex.what()).find("/nonexistent/rig.yaml"), std::string::npos) << ex.what();
  }
}

}  // namespace
}  // namespace preflight
