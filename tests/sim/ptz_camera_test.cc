// PTZ camera model: built-in calibration vs published figures, the shipped calibration file,
// strict loading, zoom snapping, mount frame conventions and Command() (limits, quantization,
// repeatability).
#include "sim/ptz_camera.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/error.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace {

const std::filesystem::path kShippedFile = std::filesystem::path(PREFLIGHT_SOURCE_DIR) / "assets/config/ptz_axis_q6045e.yaml";

// Exact-geometry tolerance: rotations of unit vectors in double precision.
constexpr double kGeomTol = 1e-12;

std::string ErrorOf(const std::string& yaml) {
  try {
    ParsePtzCamera(yaml, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Replaces the first occurrence of `from` in the built-in's YAML text.
std::string BuiltinYamlWith(const std::string& from, const std::string& to) {
  std::string text = PtzCameraToYaml(BuiltinPtzCamera());
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

int LineOf(const std::string& text, const std::string& needle) {
  const size_t at = text.find(needle);
  return at == std::string::npos ? -1 : 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
}

TEST(PtzBuiltin, IsValidWithAtLeastTwentySortedSteps) {
  const PtzCameraConfig c = BuiltinPtzCamera();
  std::string error;
  ASSERT_TRUE(c.IsValid(&error)) << error;
  ASSERT_GE(c.calibration.size(), 20u);
  EXPECT_EQ(c.calibration.front().zoom, 1.0);
  EXPECT_EQ(c.calibration.back().zoom, 20.0);
  for (size_t i = 1; i < c.calibration.size(); ++i) {
    EXPECT_GT(c.calibration[i].zoom, c.calibration[i - 1].zoom);
    EXPECT_GT(c.calibration[i].intrinsics.fx, c.calibration[i - 1].intrinsics.fx) << "focal grows with zoom";
  }
  EXPECT_EQ(c.calibration[0].intrinsics.width, 1920);
  EXPECT_EQ(c.calibration[0].intrinsics.height, 1080);
  EXPECT_EQ(c.t_RM, Eigen::Vector3d(0.580, -0.320, 1.40));
}

TEST(PtzBuiltin, FieldOfViewMatchesPublishedFigures) {
  const PtzCameraConfig c = BuiltinPtzCamera();
  // Datasheet HFOV is given to 0.1°; intrinsics are rounded to 1e-3 px.
  constexpr double kFovTolDeg = 0.05;
  EXPECT_NEAR(c.IntrinsicsAt(1).HfovRad() * kRadToDeg, 55.8, kFovTolDeg);
  EXPECT_NEAR(c.IntrinsicsAt(20).HfovRad() * kRadToDeg, 3.2, kFovTolDeg);
  // Nominal 20x: the published FOVs imply a real magnification a little under 20.
  const double ratio = c.IntrinsicsAt(20).fx / c.IntrinsicsAt(1).fx;
  EXPECT_GT(ratio, 17.0);
  EXPECT_LE(ratio, 20.0);
}

TEST(PtzBuiltin, DistortionAndPrincipalPointVaryWithZoomLikeARealLens) {
  const PtzCameraConfig c = BuiltinPtzCamera();
  EXPECT_NEAR(c.calibration.front().intrinsics.k1, -0.25, 1e-9);
  EXPECT_NEAR(c.calibration.back().intrinsics.k1, 0.0, 1e-9);
  double cx_min = 1e9, cx_max = -1e9;
  for (size_t i = 0; i < c.calibration.size(); ++i) {
    const CameraIntrinsics& k = c.calibration[i].intrinsics;
    if (i > 0) {
      EXPECT_GE(k.k1, c.calibration[i - 1].intrinsics.k1) << "barrel distortion fades with zoom";
    }
    // Principal point drifts "a few pixels" around the image centre.
    constexpr double kDriftPx = 6.0;
    EXPECT_NEAR(k.cx, 959.5, kDriftPx);
    EXPECT_NEAR(k.cy, 539.5, kDriftPx);
    cx_min = std::min(cx_min, k.cx);
    cx_max = std::max(cx_max, k.cx);
    // Radial mapping stays monotonic up to 1.5x the image corner (no fold-back in the field).
    const double r_corner = std::hypot(k.width / 2.0 / k.fx, k.height / 2.0 / k.fy);
    double prev = 0;
    for (int j = 1; j <= 300; ++j) {
      const double r = 1.5 * r_corner * j / 300.0;
      const double rd = k.Distort(Eigen::Vector2d(r / std::sqrt(2.0), r / std::sqrt(2.0))).norm();
      EXPECT_GT(rd, prev) << "zoom " << c.calibration[i].zoom << " r " << r;
      prev = rd;
    }
  }
  EXPECT_GT(cx_max - cx_min, 1.0) << "the principal point should drift with zoom";
}

TEST(PtzZoom, SnapsToNearestCalibratedStep) {
  const PtzCameraConfig c = BuiltinPtzCamera();
  EXPECT_EQ(c.SnapZoom(1.0), 1.0);
  EXPECT_EQ(c.SnapZoom(3.4), 3.0);
  EXPECT_EQ(c.SnapZoom(3.6), 4.0);
  EXPECT_EQ(c.SnapZoom(3.5), 3.0) << "a tie goes to the wider zoom";
  EXPECT_EQ(c.SnapZoom(0.2), 1.0);
  EXPECT_EQ(c.SnapZoom(35.0), 20.0);
  EXPECT_EQ(&c.IntrinsicsAt(7.2), &c.calibration[6].intrinsics);
  PtzCameraConfig empty = c;
  empty.calibration.clear();
  EXPECT_THROW(empty.SnapZoom(1), std::logic_error);
}

TEST(PtzFrames, PanTiltConventions) {
  const PtzCameraConfig c = BuiltinPtzCamera();
  auto axis = [&](double pan_deg, double tilt_deg) {
    return Eigen::Vector3d(X_RC(c, {pan_deg * kDegToRad, tilt_deg * kDegToRad, 1}).linear().col(2));
  };
  EXPECT_TRUE(axis(90, 0).isApprox(-Eigen::Vector3d::UnitY(), kGeomTol)) << "positive pan turns right";
  EXPECT_TRUE(axis(-90, 0).isApprox(Eigen::Vector3d::UnitY(), kGeomTol));
  EXPECT_TRUE(axis(0, 90).isApprox(Eigen::Vector3d::UnitZ(), kGeomTol)) << "positive tilt looks up";
  EXPECT_TRUE(axis(0, -20).isApprox(Eigen::Vector3d(std::cos(20 * kDegToRad), 0, -std::sin(20 * kDegToRad)), kGeomTol));
  const double p = -45 * kDegToRad, t = 30 * kDegToRad;
  EXPECT_TRUE(axis(-45, 30).isApprox(Eigen::Vector3d(std::cos(t) * std::cos(p), -std::cos(t) * std::sin(p), std::sin(t)), kGeomTol));
  // The image stays upright: x_C horizontal, y_C pointing downwards, for any pan and tilt < 90.
  Rng rng(7);
  for (int i = 0; i < 200; ++i) {
    const PtzState s{rng.Uniform(-M_PI, M_PI), rng.Uniform(-20, 89) * kDegToRad, 1};
    const Eigen::Isometry3d X = X_RC(c, s);
    EXPECT_NEAR(X.linear().col(0).z(), 0.0, kGeomTol);
    EXPECT_LT(X.linear().col(1).z(), 0.0);
    EXPECT_NEAR(X.linear().determinant(), 1.0, kGeomTol);
    EXPECT_EQ(X.translation(), c.t_RM) << "rotation centre = optical centre";
  }
}

TEST(PtzCommand, WrapsClampsAndReportsReachability) {
  PtzCameraConfig c = BuiltinPtzCamera();
  c.pan_step = c.tilt_step = 0;
  PtzCommandResult r = Command(c, {1.5 * M_PI, 0.2, 4.2}, nullptr);
  EXPECT_TRUE(r.reachable) << r.reason;
  EXPECT_TRUE(r.reason.empty());
  EXPECT_NEAR(r.state.pan, -0.5 * M_PI, kGeomTol) << "pan is endless and wrapped";
  EXPECT_EQ(r.state.tilt, 0.2);
  EXPECT_EQ(r.state.zoom, 4.0);

  r = Command(c, {0, 100 * kDegToRad, 1}, nullptr);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.state.tilt, c.tilt_max);
  EXPECT_NE(r.reason.find("tilt 100.00 deg above limit 90.00 deg"), std::string::npos) << r.reason;

  r = Command(c, {0, -35 * kDegToRad, 1}, nullptr);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.state.tilt, c.tilt_min);
  EXPECT_NE(r.reason.find("below limit -20.00 deg"), std::string::npos) << r.reason;

  r = Command(c, {0, 0, 30}, nullptr);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.state.zoom, 20.0);
  EXPECT_NE(r.reason.find("zoom 30 outside the calibrated range [1, 20]"), std::string::npos) << r.reason;

  // Exactly at a limit is reachable.
  EXPECT_TRUE(Command(c, {0, c.tilt_max, 1}, nullptr).reachable);
  EXPECT_TRUE(Command(c, {0, c.tilt_min, 1}, nullptr).reachable);
  EXPECT_THROW(Command(c, {NAN, 0, 1}, nullptr), InputError);
}

TEST(PtzCommand, QuantizesToTheStepInsideTheLimits) {
  const PtzCameraConfig c = BuiltinPtzCamera();
  Rng rng(11);
  for (int i = 0; i < 2000; ++i) {
    const PtzState want{rng.Uniform(-M_PI, M_PI), rng.Uniform(c.tilt_min, c.tilt_max), rng.Uniform(1, 20)};
    const PtzCommandResult r = Command(c, want, nullptr);
    ASSERT_TRUE(r.reachable) << r.reason;
    // Multiples of the step (to rounding of the multiplication).
    constexpr double kMultipleTol = 1e-9;
    const double np = r.state.pan / c.pan_step, nt = r.state.tilt / c.tilt_step;
    EXPECT_NEAR(np, std::round(np), kMultipleTol);
    EXPECT_NEAR(nt, std::round(nt), kMultipleTol);
    EXPECT_LE(std::abs(WrapAngle(r.state.pan - want.pan)), 0.5 * c.pan_step + 1e-12);
    EXPECT_LE(std::abs(r.state.tilt - want.tilt), 0.5 * c.tilt_step + 1e-12);
    EXPECT_GE(r.state.tilt, c.tilt_min);
    EXPECT_LE(r.state.tilt, c.tilt_max);
  }
  // A limit that is not a multiple of the step: the quantized tilt steps inwards.
  PtzCameraConfig odd = c;
  odd.tilt_max = 45.03 * kDegToRad;
  const PtzCommandResult r = Command(odd, {0, 45.03 * kDegToRad, 1}, nullptr);
  EXPECT_LE(r.state.tilt, odd.tilt_max);
  EXPECT_NEAR(r.state.tilt * kRadToDeg, 45.0, 1e-9);
}

TEST(PtzCommand, RepeatabilityErrorIsSeededAndHasTheConfiguredSpread) {
  PtzCameraConfig c = BuiltinPtzCamera();
  c.pan_step = c.tilt_step = 0;
  const PtzState want{0.3, 0.2, 5};
  Rng a(42), b(42);
  const PtzCommandResult ra = Command(c, want, &a), rb = Command(c, want, &b);
  EXPECT_EQ(ra.state.pan, rb.state.pan);
  EXPECT_EQ(ra.state.tilt, rb.state.tilt);
  EXPECT_NE(ra.state.pan, want.pan);
  EXPECT_EQ(Command(c, want, nullptr).state.pan, want.pan) << "no rng, no error";
  // Spread: N = 4000 draws; the sample std is within 5 % of sigma (SE of a std ≈ 1/sqrt(2N) = 1.1 %).
  Rng rng(5);
  double s2p = 0, s2t = 0;
  constexpr int kN = 4000;
  for (int i = 0; i < kN; ++i) {
    const PtzCommandResult r = Command(c, want, &rng);
    s2p += std::pow(r.state.pan - want.pan, 2);
    s2t += std::pow(r.state.tilt - want.tilt, 2);
  }
  EXPECT_NEAR(std::sqrt(s2p / kN), c.pan_repeatability, 0.05 * c.pan_repeatability);
  EXPECT_NEAR(std::sqrt(s2t / kN), c.tilt_repeatability, 0.05 * c.tilt_repeatability);
}

TEST(PtzFile, ShippedFileEqualsBuiltin) {
  const std::string expected = PtzCameraToYaml(BuiltinPtzCamera());
  if (std::getenv("PREFLIGHT_UPDATE_CONFIGS")) WriteFileAtomic(kShippedFile, expected);
  const PtzCameraConfig loaded = LoadPtzCamera(kShippedFile);
  EXPECT_TRUE(loaded == BuiltinPtzCamera()) << "regenerate with PREFLIGHT_UPDATE_CONFIGS=1 " << kShippedFile;
  EXPECT_EQ(ReadFile(kShippedFile), expected) << "the shipped file drifted from PtzCameraToYaml(BuiltinPtzCamera())";
}

TEST(PtzFile, RoundTripsExactly) {
  PtzCameraConfig c = BuiltinPtzCamera();
  c.model = "test \"quoted\" camera";
  c.t_RM = Eigen::Vector3d(0.1234567, -0.3, 1.0 / 3.0);
  c.tilt_min = -17.3 * kDegToRad;
  c.pan_step = 0.0;
  c.tilt_repeatability = 1.0 / 7.0 * kDegToRad;
  c.calibration[3].intrinsics.k3 = 1e-7 / 3;
  c.calibration[5].zoom = 5.5;
  const PtzCameraConfig back = ParsePtzCamera(PtzCameraToYaml(c), "roundtrip");
  EXPECT_TRUE(back == c);
  EXPECT_EQ(back.model, c.model);
}

TEST(PtzFile, ErrorsNamePositionKeyValueAndValidChoices) {
  const std::string text = PtzCameraToYaml(BuiltinPtzCamera());
  // Unknown key at the top level.
  std::string e = ErrorOf(text + "colour: red\n");
  const int last_line = 1 + static_cast<int>(std::count(text.begin(), text.end(), '\n'));
  EXPECT_NE(e.find("bad.yaml:" + std::to_string(last_line) + ":1: colour: unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("valid keys here: version, model"), std::string::npos) << e;
  // Unknown key inside a zoom step.
  e = ErrorOf(BuiltinYamlWith("    k3: 0\n", "    k3: 0\n    k4: 0\n"));
  EXPECT_NE(e.find("calibration[0].k4: unknown key"), std::string::npos) << e;
  // A bad value: names the key path, the value and what is valid, at its line and column.
  const std::string bad_fx = BuiltinYamlWith("  - zoom: 2\n    fx: ", "  - zoom: 2\n    fx: -5\n    fx_old: ");
  e = ErrorOf(bad_fx);
  EXPECT_NE(e.find("bad.yaml:" + std::to_string(LineOf(bad_fx, "fx: -5")) + ":9: calibration[1].fx: expected a positive "
                   "number of pixels, got '-5'"),
            std::string::npos)
      << e;
  e = ErrorOf(BuiltinYamlWith("tilt_max_deg: 90", "tilt_max_deg: 120"));
  EXPECT_NE(e.find("tilt_max_deg: value '120' invalid; valid: greater than tilt_min_deg and at most 90"), std::string::npos) << e;
  e = ErrorOf(BuiltinYamlWith("pan_step_deg: 0.1", "pan_step_deg: fast"));
  EXPECT_NE(e.find("pan_step_deg: expected degrees, 0 = no quantization, got 'fast'"), std::string::npos) << e;
  // Unsorted zoom steps.
  e = ErrorOf(BuiltinYamlWith("  - zoom: 3\n", "  - zoom: 1.5\n"));
  EXPECT_NE(e.find("calibration[2].zoom: zoom '1.5' must be greater than the previous step's 2"), std::string::npos) << e;
  // Missing key, wrong version, wrong shape, syntax error.
  e = ErrorOf(BuiltinYamlWith("image_height: 1080\n", ""));
  EXPECT_NE(e.find("image_height: missing required key"), std::string::npos) << e;
  e = ErrorOf(BuiltinYamlWith("version: 1", "version: 2"));
  EXPECT_NE(e.find("version: unsupported version '2'; valid: 1"), std::string::npos) << e;
  e = ErrorOf(BuiltinYamlWith("mount_xyz_m: [0.58, -0.32, 1.4]", "mount_xyz_m: [0.58, -0.32]"));
  EXPECT_NE(e.find("mount_xyz_m: expected [x, y, z]"), std::string::npos) << e;
  e = ErrorOf("version: [1\n");
  EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("YAML syntax error"), std::string::npos) << e;
  // Duplicate key.
  e = ErrorOf(BuiltinYamlWith("image_width: 1920\n", "image_width: 1920\nimage_width: 1280\n"));
  EXPECT_NE(e.find("image_width: duplicate key"), std::string::npos) << e;
}

TEST(PtzFile, UnreadableFileIsAnInputErrorNamingThePath) {
  try {
    LoadPtzCamera("/nonexistent/dir/ptz.yaml");
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/ptz.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace preflight
