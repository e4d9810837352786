// Blind pointing (thesis §2.5) and projection of points and CAD meshes (thesis §2.6).
#include "sim/pointing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace {

constexpr double kGeomTol = 1e-12;  // exact rotations in double precision

// The camera without quantization or repeatability error: what the thesis formulas assume.
PtzCameraConfig IdealCamera() {
  PtzCameraConfig c = BuiltinPtzCamera();
  c.pan_step = c.tilt_step = 0;
  c.pan_repeatability = c.tilt_repeatability = 0;
  return c;
}

// A random target around a robot at X_AR: distance 2–30 m from the mount, any azimuth,
// elevation inside the tilt limits (minus a margin so quantization cannot push it out).
Eigen::Vector3d RandomTarget(const PtzCameraConfig& c, const Eigen::Isometry3d& X_AR, Rng* rng) {
  const double d = rng->Uniform(2.0, 30.0);
  const double az = rng->Uniform(-M_PI, M_PI);
  const double el = rng->Uniform(c.tilt_min + 0.01, c.tilt_max - 0.01);
  const Eigen::Vector3d p_M(d * std::cos(el) * std::cos(az), d * std::cos(el) * std::sin(az), d * std::sin(el));
  return X_AR * (c.t_RM + p_M);
}

Eigen::Isometry3d RandomRobot(Rng* rng) {
  return PlanarPose(rng->Uniform(-20, 40), rng->Uniform(-15, 15), rng->Uniform(-M_PI, M_PI));
}

TEST(PtzMountFrame, ZeroPanTiltLooksForwardWithImageRightAndDownAlongMinusYAndMinusZ) {
  const PtzCameraConfig c = BuiltinPtzCamera();
  const Eigen::Isometry3d X = X_RC(c, {0, 0, 1});
  EXPECT_TRUE(X.linear().col(2).isApprox(Eigen::Vector3d::UnitX(), kGeomTol)) << "optical axis = +X_R";
  EXPECT_TRUE(X.linear().col(0).isApprox(-Eigen::Vector3d::UnitY(), kGeomTol)) << "image right = -Y_R";
  EXPECT_TRUE(X.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ(), kGeomTol)) << "image down = -Z_R";
  EXPECT_TRUE(X.translation().isApprox(Eigen::Vector3d(0.580, -0.320, 1.40), kGeomTol));
}

TEST(BlindPoint, ThesisFormulasOnAnalyticCases) {
  const PtzCameraConfig c = IdealCamera();
  const Eigen::Isometry3d X_AR = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d m = c.t_RM;
  auto deg = [](double r) { return r * kRadToDeg; };
  PtzState s = BlindPoint(c, X_AR, m + Eigen::Vector3d(10, 0, 0), 1);
  EXPECT_NEAR(deg(s.pan), 0, 1e-9);
  EXPECT_NEAR(deg(s.tilt), 0, 1e-9);
  s = BlindPoint(c, X_AR, m + Eigen::Vector3d(0, -10, 0), 1);  // robot's right
  EXPECT_NEAR(deg(s.pan), 90, 1e-9);
  s = BlindPoint(c, X_AR, m + Eigen::Vector3d(0, 0, 5), 1);  // straight up
  EXPECT_NEAR(deg(s.tilt), 90, 1e-9);
  s = BlindPoint(c, X_AR, m + Eigen::Vector3d(10, 10, std::hypot(10, 10) * std::tan(20 * kDegToRad)), 7.3);
  EXPECT_NEAR(deg(s.pan), -45, 1e-9) << "front-left is negative pan";
  EXPECT_NEAR(deg(s.tilt), 20, 1e-9);
  EXPECT_EQ(s.zoom, 7.0) << "zoom snapped to the calibrated step";
  // The robot's heading enters through X_AR: a robot facing +Y_A sees an item at +Y_A ahead.
  s = BlindPoint(c, PlanarPose(0, 0, M_PI / 2), Eigen::Vector3d(0.320, 10.580, 1.40), 1);
  EXPECT_NEAR(deg(s.pan), 0, 1e-9);
  EXPECT_NEAR(deg(s.tilt), 0, 1e-9);
  // Degenerate: item at the rotation centre.
  s = BlindPoint(c, X_AR, m, 1);
  EXPECT_EQ(s.pan, 0);
  EXPECT_EQ(s.tilt, 0);
}

TEST(BlindPoint, ThenProjectPutsTheItemAtThePrincipalPoint) {
  const PtzCameraConfig c = IdealCamera();
  // Analytic: the point lies on the optical axis, where distortion is zero, so only rounding
  // remains (≈ 1e-9 px at fx = 34 000 px); far stricter than the 1 px the brief asks for.
  constexpr double kCentreTolPx = 1e-4;
  Rng rng(2016);
  int checked = 0;
  for (double zoom : {1.0, 5.0, 12.0, 20.0}) {
    for (int i = 0; i < 500; ++i) {
      const Eigen::Isometry3d X_AR = RandomRobot(&rng);
      const Eigen::Vector3d p_A = RandomTarget(c, X_AR, &rng);
      const PtzCommandResult cmd = Command(c, BlindPoint(c, X_AR, p_A, zoom), nullptr);
      ASSERT_TRUE(cmd.reachable) << cmd.reason;
      Eigen::Vector2d px;
      ASSERT_TRUE(ProjectPoint(c, X_AR, cmd.state, p_A, &px));
      const CameraIntrinsics& k = c.IntrinsicsAt(zoom);
      EXPECT_NEAR(px.x(), k.cx, kCentreTolPx);
      EXPECT_NEAR(px.y(), k.cy, kCentreTolPx);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2000);
}

TEST(BlindPoint, QuantizedPointingStaysWithinTheStepBound) {
  const PtzCameraConfig c = [] {
    PtzCameraConfig q = BuiltinPtzCamera();
    q.pan_repeatability = q.tilt_repeatability = 0;
    return q;
  }();
  Rng rng(7);
  for (double zoom : {1.0, 10.0, 20.0}) {
    const CameraIntrinsics& k = c.IntrinsicsAt(zoom);
    // A pan error e rotates about the vertical: the item moves across the image by at most
    // fx·tan(e) (less when tilted); a tilt error moves it vertically by fy·tan(e). Second-order
    // cross terms (≈ fx·e²) and distortion near the centre add well under kSlackPx.
    const double bound_u = k.fx * std::tan(0.5 * c.pan_step);
    const double bound_v = k.fy * std::tan(0.5 * c.tilt_step);
    constexpr double kSlackPx = 0.1;
    double max_du = 0, max_dv = 0;
    for (int i = 0; i < 1000; ++i) {
      const Eigen::Isometry3d X_AR = RandomRobot(&rng);
      const Eigen::Vector3d p_A = RandomTarget(c, X_AR, &rng);
      const PtzCommandResult cmd = Command(c, BlindPoint(c, X_AR, p_A, zoom), nullptr);
      ASSERT_TRUE(cmd.reachable) << cmd.reason;
      Eigen::Vector2d px;
      ASSERT_TRUE(ProjectPoint(c, X_AR, cmd.state, p_A, &px));
      const double du = std::abs(px.x() - k.cx), dv = std::abs(px.y() - k.cy);
      EXPECT_LE(du, bound_u + kSlackPx);
      EXPECT_LE(dv, bound_v + kSlackPx);
      max_du = std::max(max_du, du);
      max_dv = std::max(max_dv, dv);
    }
    // The bound is approached: quantization really happens (else this test could not fail).
    EXPECT_GT(max_du, 0.5 * bound_u) << "zoom " << zoom;
    EXPECT_GT(max_dv, 0.5 * bound_v) << "zoom " << zoom;
  }
}

TEST(BlindPoint, TiltOutOfLimitsIsReportedUnreachable) {
  const PtzCameraConfig c = IdealCamera();
  // A point on the ground 2.4 m in front of the mount: ≈ 30° below the horizon (< −20°).
  const Eigen::Vector3d p_A(c.t_RM.x() + 2.4, c.t_RM.y(), 0.0);
  const PtzState want = BlindPoint(c, Eigen::Isometry3d::Identity(), p_A, 1);
  EXPECT_NEAR(want.tilt * kRadToDeg, -std::atan2(1.40, 2.4) * kRadToDeg, 1e-9);
  const PtzCommandResult r = Command(c, want, nullptr);
  EXPECT_FALSE(r.reachable);
  EXPECT_EQ(r.state.tilt, c.tilt_min);
  EXPECT_NE(r.reason.find("below limit"), std::string::npos) << r.reason;
  // The camera still points as close as it can: the point projects below the centre.
  Eigen::Vector2d px;
  ASSERT_TRUE(ProjectPoint(c, Eigen::Isometry3d::Identity(), r.state, p_A, &px));
  EXPECT_GT(px.y(), c.IntrinsicsAt(1).cy);
  // Straight below the centre; tangential distortion (p1, p2 ≈ 2e-4) shifts u by < 0.05 px.
  constexpr double kTangentialPx = 0.05;
  EXPECT_NEAR(px.x(), c.IntrinsicsAt(1).cx, kTangentialPx);
}

TEST(ProjectPoint, UsesTheZoomStepsIntrinsicsAndDistortion) {
  const PtzCameraConfig c = IdealCamera();
  const Eigen::Isometry3d X_AR = PlanarPose(3, -2, 0.4);
  const PtzState s{0.1, 0.05, 1};
  const Eigen::Isometry3d X_CA = X_AC(c, X_AR, s).inverse();
  // A point near the image corner at wide zoom, where barrel distortion (k1 < 0) pulls it in.
  const CameraIntrinsics& k = c.IntrinsicsAt(1);
  const Eigen::Vector3d p_C(0.45 * 6.0, 0.25 * 6.0, 6.0);
  const Eigen::Vector3d p_A = X_CA.inverse() * p_C;
  Eigen::Vector2d px;
  ASSERT_TRUE(ProjectPoint(c, X_AR, s, p_A, &px));
  Eigen::Vector2d expected;
  ASSERT_TRUE(k.Project(p_C, &expected));
  EXPECT_TRUE(px.isApprox(expected, 1e-12));
  const Eigen::Vector2d pinhole(k.fx * 0.45 + k.cx, k.fy * 0.25 + k.cy);
  EXPECT_LT((px - Eigen::Vector2d(k.cx, k.cy)).norm(), (pinhole - Eigen::Vector2d(k.cx, k.cy)).norm())
      << "barrel distortion moves off-axis points towards the centre";
  EXPECT_TRUE(InImage(k, px));
  // Behind the camera: false, px untouched.
  Eigen::Vector2d untouched(-7, -7);
  EXPECT_FALSE(ProjectPoint(c, X_AR, s, X_CA.inverse() * Eigen::Vector3d(0, 0, -3), &untouched));
  EXPECT_EQ(untouched, Eigen::Vector2d(-7, -7));
}

TEST(ProjectMesh, VisibilityFacingAndAgreementWithProjectPoint) {
  const PtzCameraConfig c = IdealCamera();
  const Eigen::Isometry3d X_AR = PlanarPose(1, 2, -0.3);
  const PtzState s{0.2, 0.1, 3};
  const Eigen::Isometry3d X_AC_ = X_AC(c, X_AR, s);
  auto to_A = [&](double x, double y, double z) { return (X_AC_ * Eigen::Vector3d(x, y, z)).cast<float>().eval(); };
  // A 1 m plate 8 m in front of the camera, facing it (CCW seen from the camera = normal −z_C),
  // one vertex far off to the side (in front, outside the image) and one behind the camera.
  std::vector<Eigen::Vector3f> pos = {to_A(-0.5, -0.5, 8), to_A(-0.5, 0.5, 8), to_A(0.5, 0.5, 8), to_A(0.5, -0.5, 8),
                                      to_A(1.5, 0.0, 8), to_A(0, 0, -2)};
  std::vector<Eigen::Vector3i> tris = {{0, 1, 2}, {0, 2, 3}, {0, 2, 1}, {2, 4, 3}, {0, 1, 5}};
  const ProjectedMesh m = ProjectMesh(c, X_AR, s, pos, tris);
  ASSERT_EQ(m.px.size(), pos.size());
  ASSERT_EQ(m.front_facing.size(), tris.size());
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(m.visible[i], 1) << i;
    Eigen::Vector2d px;
    ASSERT_TRUE(ProjectPoint(c, X_AR, s, pos[i].cast<double>(), &px));
    EXPECT_TRUE(m.px[i].isApprox(px, 1e-9)) << i;  // float vertices, same pipeline
    EXPECT_NEAR(m.depth[i], 8.0, 1e-5);             // float precision of the positions
  }
  EXPECT_EQ(m.visible[4], 0) << "in front but outside the image";
  EXPECT_TRUE(std::isfinite(m.px[4].x())) << "still projected (inside the valid lens field)";
  EXPECT_EQ(m.visible[5], 0) << "behind the camera";
  EXPECT_TRUE(std::isnan(m.px[5].x()));
  EXPECT_LT(m.depth[5], 0);
  EXPECT_EQ(m.front_facing[0], 1);
  EXPECT_EQ(m.front_facing[1], 1);
  EXPECT_EQ(m.front_facing[2], 0) << "reversed winding faces away";
  EXPECT_EQ(m.in_view[0], 1);
  EXPECT_EQ(m.in_view[3], 1) << "partly in the image";
  EXPECT_EQ(m.in_view[4], 0) << "a vertex behind the camera";
  // The plate spans 1 m at 8 m: ≈ fx/8 pixels.
  const double width_px = (m.px[3] - m.px[0]).x();
  EXPECT_NEAR(width_px, c.IntrinsicsAt(3).fx / 8.0, 0.01 * c.IntrinsicsAt(3).fx / 8.0);
  EXPECT_THROW(ProjectMesh(c, X_AR, s, pos, {{0, 1, 9}}), std::out_of_range);
}

}  // namespace
}  // namespace preflight
