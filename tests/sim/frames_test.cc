// Rigid-transform helpers (sim/frames.h): monogram composition, inverses, row-major layout,
// planar poses and angle wrapping, as property tests on random poses.
#include "sim/frames.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/rng.h"

namespace preflight {
namespace {

constexpr double kTol = 1e-12;  // products of a few rotations in double precision

Eigen::Isometry3d RandomPose(Rng* rng) {
  const Eigen::Vector3d axis = Eigen::Vector3d(rng->Normal(), rng->Normal(), rng->Normal()).normalized();
  const double angle = rng->Uniform(-M_PI, M_PI);
  const Eigen::Vector3d t(rng->Uniform(-50, 50), rng->Uniform(-50, 50), rng->Uniform(-5, 15));
  return MakePose(Eigen::AngleAxisd(angle, axis).toRotationMatrix(), t);
}

TEST(Frames, InverseAndCompositionProperties) {
  Rng rng(1);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Isometry3d X_AB = RandomPose(&rng), X_BC = RandomPose(&rng), X_CD = RandomPose(&rng);
    const Eigen::Isometry3d X_BA = X_AB.inverse();
    EXPECT_TRUE((X_AB * X_BA).isApprox(Eigen::Isometry3d::Identity(), kTol));
    EXPECT_TRUE((X_BA * X_AB).isApprox(Eigen::Isometry3d::Identity(), kTol));
    EXPECT_TRUE(((X_AB * X_BC) * X_CD).isApprox(X_AB * (X_BC * X_CD), kTol * 100)) << "associativity";
    // Inner letters cancel: p_A = X_AB * (X_BC * p_C) = X_AC * p_C.
    const Eigen::Vector3d p_C(rng.Uniform(-3, 3), rng.Uniform(-3, 3), rng.Uniform(-3, 3));
    const Eigen::Isometry3d X_AC = X_AB * X_BC;
    EXPECT_TRUE((X_AC * p_C).isApprox(X_AB * (X_BC * p_C), kTol * 100));
    EXPECT_TRUE(X_AC.inverse().isApprox(X_BC.inverse() * X_AB.inverse(), kTol * 100));
    // Rigid: distances preserved.
    const Eigen::Vector3d q_C(1, 2, 3);
    EXPECT_NEAR((X_AC * p_C - X_AC * q_C).norm(), (p_C - q_C).norm(), 1e-10);
  }
}

TEST(Frames, RotationHelpersAreRightHanded) {
  EXPECT_TRUE((RotZ(M_PI / 2) * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), kTol));
  EXPECT_TRUE((RotX(M_PI / 2) * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitZ(), kTol));
  EXPECT_TRUE((RotY(M_PI / 2) * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX(), kTol));
  EXPECT_NEAR(kDegToRad * kRadToDeg, 1.0, 1e-16);
  EXPECT_NEAR(180 * kDegToRad, M_PI, 1e-15);
}

TEST(Frames, RowMajorRoundTripAndLayout) {
  Rng rng(2);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Isometry3d X = RandomPose(&rng);
    const std::array<double, 16> m = ToRowMajor(X);
    EXPECT_EQ(m[3], X.translation().x()) << "translation in the last column";
    EXPECT_EQ(m[7], X.translation().y());
    EXPECT_EQ(m[11], X.translation().z());
    EXPECT_EQ(m[1], X.linear()(0, 1)) << "row-major";
    EXPECT_EQ(m[12], 0.0);
    EXPECT_EQ(m[15], 1.0);
    EXPECT_TRUE(FromRowMajor(m).matrix() == X.matrix()) << "bit-exact round trip";
  }
}

TEST(Frames, PlanarPoseAndHeading) {
  Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    const double x = rng.Uniform(-30, 30), y = rng.Uniform(-30, 30), h = rng.Uniform(-M_PI, M_PI);
    const Eigen::Isometry3d X_AR = PlanarPose(x, y, h, 0.25);
    EXPECT_NEAR(HeadingOf(X_AR), h, kTol);
    EXPECT_TRUE(X_AR.translation().isApprox(Eigen::Vector3d(x, y, 0.25), kTol));
    // Robot X forward maps to (cos h, sin h) in A; Z stays up.
    EXPECT_TRUE((X_AR.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(std::cos(h), std::sin(h), 0), kTol));
    EXPECT_TRUE((X_AR.linear() * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitZ(), kTol));
  }
  EXPECT_NEAR(HeadingOf(PlanarPose(0, 0, M_PI)), M_PI, kTol);
}

TEST(Frames, WrapAngleRangeAndEquivalence) {
  EXPECT_NEAR(WrapAngle(M_PI), M_PI, kTol) << "pi maps to +pi (range is (-pi, pi])";
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, kTol);
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, kTol);
  EXPECT_NEAR(WrapAngle(-7.0), -7.0 + 2 * M_PI, kTol);
  EXPECT_EQ(WrapAngle(0.0), 0.0);
  Rng rng(4);
  for (int i = 0; i < 1000; ++i) {
    const double a = rng.Uniform(-100, 100);
    const double w = WrapAngle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    EXPECT_NEAR(std::cos(w), std::cos(a), 1e-12);
    EXPECT_NEAR(std::sin(w), std::sin(a), 1e-12);
  }
}

}  // namespace
}  // namespace preflight
