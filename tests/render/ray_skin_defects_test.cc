// Analytic tests of the displaced skin patches (render/ray/skin_defects.h).
#include "render/ray/skin_defects.h"

#include <gtest/gtest.h>

#include <cmath>

#include "assets/fuselage_shape.h"
#include "sim/error.h"
#include "sim/rng.h"
#include "tests/render/ray_test_scenes.h"

namespace preflight {
namespace {

constexpr double kFuselageRadiusM = 1.975;
// Marching stops within 0.1 µm of the surface (kHitEpsilonM); allow 1 µm.
constexpr double kMarchTolM = 1e-6;

SkinDefect Dent(uint32_t id, DefectProfile profile, double diameter, double depth, const Eigen::Vector3d& p_A) {
  SkinDefect d;
  d.id = id;
  d.type = SkinFeatureType::kDent;
  d.profile = profile;
  d.size_x_m = diameter;
  d.depth_m = depth;
  d.p_A = p_A;
  return d;
}

TEST(SkinDefects, ProfilesReachDepthAtCentreAndZeroAtRim) {
  for (DefectProfile prof : {DefectProfile::kGaussian, DefectProfile::kSphericalCap, DefectProfile::kCosine}) {
    const DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 0.1, 0.1,
                            {Dent(3, prof, 0.03, 0.3e-3, Eigen::Vector3d::Zero())});
    uint32_t id = 0;
    EXPECT_NEAR(patch.Displacement(0, 0, &id), -0.3e-3, 1e-12) << DefectProfileName(prof);
    EXPECT_EQ(id, 3u);
    EXPECT_NEAR(patch.Displacement(0.015 - 1e-9, 0, &id), 0.0, 1e-9) << DefectProfileName(prof);
    EXPECT_EQ(patch.Displacement(0.02, 0, &id), 0.0);
    EXPECT_EQ(id, 0u);
  }
}

TEST(SkinDefects, SphericalCapIsASphere) {
  // Sagitta d over chord radius a: sphere radius (a² + d²) / 2d.
  const double a = 0.02, d = 1e-3, rs = (a * a + d * d) / (2 * d);
  const DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 0.05, 0.05,
                          {Dent(1, DefectProfile::kSphericalCap, 2 * a, d, Eigen::Vector3d::Zero())});
  for (double r : {0.0, 0.005, 0.01, 0.019}) {
    const double z = patch.Height(r, 0);
    // Centre of the sphere at z = −d + rs.
    EXPECT_NEAR(std::hypot(r, z - (rs - d)), rs, 1e-9) << r;
  }
}

TEST(SkinDefects, CylinderBaseIsExact) {
  const BaseSurface b = BaseSurface::Cylinder(kFuselageRadiusM);
  for (double y : {-0.2, -0.05, 0.0, 0.1, 0.25}) {
    const double z = b.Height(0.3, y);
    EXPECT_NEAR(std::hypot(y, z + kFuselageRadiusM), kFuselageRadiusM, 1e-12) << y;
  }
}

// Property test: random rays hit the displaced cylinder on the surface, and the surface is
// not crossed earlier along the ray (checked by dense sampling of the height gap).
TEST(SkinDefects, RandomRaysFindTheFirstRoot) {
  std::vector<SkinDefect> f = {Dent(1, DefectProfile::kGaussian, 0.05, 2e-3, {0.02, 0.01, 0}),
                               Dent(2, DefectProfile::kCosine, 0.01, 0.4e-3, {-0.03, -0.02, 0})};
  SkinDefect s;
  s.id = 3;
  s.type = SkinFeatureType::kScratch;
  s.p_A = {0, -0.04, 0};
  s.polyline_m = {{-0.03, 0}, {0.0, 0.004}, {0.03, 0.0}};
  s.width_m = 0.6e-3;
  s.depth_m = 0.2e-3;
  f.push_back(s);
  SkinDefect rivets;
  rivets.id = 4;
  rivets.type = SkinFeatureType::kRivetRow;
  rivets.p_A = {-0.06, 0.05, 0};
  rivets.size_x_m = 0.006;
  rivets.depth_m = 0.8e-3;
  rivets.count = 5;
  rivets.pitch_m = 0.025;
  f.push_back(rivets);
  const DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Cylinder(kFuselageRadiusM), 0.08, 0.08, f);
  Rng rng(99);
  int hits = 0;
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Vector3d o(rng.Uniform(-0.3, 0.3), rng.Uniform(-0.3, 0.3), rng.Uniform(0.4, 0.8));
    const Eigen::Vector3d target(rng.Uniform(-0.08, 0.08), rng.Uniform(-0.08, 0.08), 0);
    const Eigen::Vector3d d = (target - o).normalized();
    PatchHit h;
    if (!patch.Intersect(o, d, 0, 10, &h)) continue;
    ++hits;
    const Eigen::Vector3d p = o + h.t * d;
    ASSERT_NEAR(p.z(), patch.Height(p.x(), p.y()), kMarchTolM) << k;
    EXPECT_NEAR((p - h.p_A).norm(), 0.0, kMarchTolM) << k;
    EXPECT_NEAR(h.true_depth_m, patch.Height(p.x(), p.y()) - patch.base().Height(p.x(), p.y()), kMarchTolM) << k;
    EXPECT_GT(h.n_A.z(), 0.3) << k;  // outward, and never steeper than the features allow
    // No earlier crossing: sample the gap at 20 µm steps along the ray.
    for (double t = 0.0; t < h.t - 2e-5; t += 2e-5) {
      const Eigen::Vector3d q = o + t * d;
      if (std::abs(q.x()) > 0.08 || std::abs(q.y()) > 0.08) continue;
      ASSERT_GT(q.z() - patch.Height(q.x(), q.y()), -kMarchTolM) << "ray " << k << " crossed the surface at t=" << t;
    }
  }
  EXPECT_GT(hits, 800);
}

TEST(SkinDefects, RayThroughHoleMisses) {
  SkinDefect hole;
  hole.id = 9;
  hole.type = SkinFeatureType::kHole;
  hole.size_x_m = 0.01;
  const DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 0.05, 0.05, {hole});
  PatchHit h;
  EXPECT_FALSE(patch.Intersect({0, 0, 1}, {0, 0, -1}, 0, 10, &h));
  EXPECT_TRUE(patch.Intersect({0.008, 0, 1}, {0, 0, -1}, 0, 10, &h));
  EXPECT_EQ(h.feature_id, 0u);
}

TEST(SkinDefects, RepairPatchAndLabels) {
  SkinDefect rp;
  rp.id = 12;
  rp.type = SkinFeatureType::kRepairPatch;
  rp.size_x_m = 0.08;
  rp.size_y_m = 0.05;
  rp.depth_m = 1e-3;
  rp.bevel_m = 0.005;
  rp.orientation_rad = M_PI / 2;  // long side along y_P
  EXPECT_FALSE(rp.IsDefect());
  const DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 0.1, 0.1, {rp});
  uint32_t id = 0;
  EXPECT_NEAR(patch.Displacement(0, 0.03, &id), 1e-3, 1e-12);  // inside along the rotated long side
  EXPECT_EQ(id, 12u);
  EXPECT_NEAR(patch.Displacement(0.03, 0, &id), 0.0, 1e-12);  // outside the short side
  EXPECT_EQ(id, 0u);
}

TEST(SkinDefects, InvalidFeatureNamesTheField) {
  SkinDefect s;
  s.id = 4;
  s.type = SkinFeatureType::kScratch;
  s.polyline_m = {{0, 0}};
  try {
    DefectPatch p(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 0.1, 0.1, {s});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("skin feature 4 (scratch)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("polyline"), std::string::npos) << e.what();
  }
  SkinDefect z;
  z.id = 0;
  std::string err;
  EXPECT_FALSE(z.IsValid(&err));
  EXPECT_NE(err.find("id must be > 0"), std::string::npos) << err;
}

TEST(SkinDefects, QuadricFitRecoversMeshCurvature) {
  // A fuselage-radius tube mesh (axis along x, 720 segments: chord sagitta 19 µm).
  TriangleMesh mesh;
  ray_test::AddTube(&mesh, kFuselageRadiusM, 2.0, 720, Eigen::Isometry3d::Identity());
  const Eigen::Vector3d p_A(0.0, 0.0, kFuselageRadiusM);  // top of the tube, normal +z
  const DefectPatch patch =
      DefectPatch::OverMesh(mesh, 0, p_A, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 0.1, 0.1, {});
  // P: x along the axis, z up. The fitted base must follow the true cylinder over the
  // footprint within the mesh's own chord error (20 µm) plus fit slack.
  for (double y : {-0.1, -0.05, 0.0, 0.05, 0.1}) {
    const Eigen::Vector3d q_A = patch.X_AP() * Eigen::Vector3d(0.03, y, patch.base().Height(0.03, y));
    EXPECT_NEAR(std::hypot(q_A.y(), q_A.z()), kFuselageRadiusM, 4e-5) << y;
  }
}

// The height-grid base reproduces the analytic skin, also on the strongly curved radome.
TEST(SkinDefects, FuselageBaseIsTheAnalyticSkin) {
  const FuselageShape shape{A320Params()};
  // Catmull-Rom on a 3 mm grid: error ≈ step³ times the height's third derivative, < 1 µm; allow 2 µm.
  constexpr double kGridTolM = 2e-6;
  Rng rng(5);
  for (const auto& xp : {std::make_pair(1.2, 1.5 * M_PI), std::make_pair(7.5, 4.4), std::make_pair(0.6, 1.3)}) {
    const DefectPatch patch = DefectPatch::OverFuselage(shape, -1, shape.Point(xp.first, xp.second),
                                                        Eigen::Vector3d::UnitX(), 0.12, 0.09, {});
    ASSERT_EQ(patch.base().kind, BaseSurface::Kind::kHeightGrid);
    for (int k = 0; k < 300; ++k) {
      const double x = rng.Uniform(-0.12, 0.12), y = rng.Uniform(-0.09, 0.09);
      const Eigen::Vector3d q_A = patch.X_AP() * Eigen::Vector3d(x, y, patch.base().Height(x, y));
      ASSERT_NEAR(shape.SignedDistance(q_A), 0.0, kGridTolM) << xp.first << " " << x << " " << y;
    }
    // Rays from 0.7 m hit the skin, not a mesh chord.
    PatchHit h;
    ASSERT_TRUE(patch.Intersect(patch.X_AP() * Eigen::Vector3d(0.02, 0.01, 0.7), -patch.X_AP().linear().col(2), 0, 2, &h));
    EXPECT_NEAR(shape.SignedDistance(h.p_A), 0.0, kGridTolM);
  }
  // Near the nose tip a large footprint is not a height field: an InputError naming the point.
  try {
    DefectPatch::OverFuselage(shape, -1, shape.Point(0.05, 1.5 * M_PI), Eigen::Vector3d::UnitX(), 0.4, 0.4, {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fuselage patch base"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace preflight
