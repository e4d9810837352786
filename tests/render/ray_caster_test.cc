// Analytic and property tests of the Embree ray-caster (render/ray/raycaster.h).
#include "render/ray/raycaster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "sim/error.h"
#include "sim/frames.h"
#include "sim/rng.h"
#include "tests/render/ray_test_scenes.h"

namespace preflight {
namespace {

using ray_test::AddPlane;
using ray_test::AddSphere;
using ray_test::Facing;

// Embree intersects in float: t at 1 m is exact to a few float ulps (1e-7 relative).
constexpr double kFloatTolM = 2e-6;

Model OneTriangle() {
  Model m;
  Part& p = m.AddPart("tri", "paint_white");
  p.mesh.AddVertex({-1, -1, 1}, {0, 0, -1});
  p.mesh.AddVertex({1, -1, 1}, {0, 0, -1});
  p.mesh.AddVertex({0, 1, 1}, {0, 0, -1});
  p.mesh.AddTriangle(0, 1, 2);  // CCW seen from +z: normal +z
  return m;
}

TEST(RayCaster, HitsTriangleAtTOne) {
  const RayCaster rc(OneTriangle());
  Ray r;
  r.origin_A = Eigen::Vector3d::Zero();
  r.dir_A = Eigen::Vector3d::UnitZ();
  const RayHit h = rc.Intersect(r);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 1.0, kFloatTolM);
  EXPECT_NEAR((h.p_A - Eigen::Vector3d(0, 0, 1)).norm(), 0.0, kFloatTolM);
  EXPECT_NEAR(h.n_A.z(), 1.0, 1e-12);
  EXPECT_FALSE(h.front_face);  // the ray comes from below, the CCW normal points up
  EXPECT_EQ(h.part_index, 0);
  EXPECT_EQ(h.instance_id, 1);
  EXPECT_EQ(h.primitive, 0);
  EXPECT_EQ(h.patch, -1);
  EXPECT_TRUE(rc.Occluded(r));
}

TEST(RayCaster, MissesAreValues) {
  const RayCaster rc(OneTriangle());
  Ray r;
  r.dir_A = -Eigen::Vector3d::UnitZ();
  EXPECT_FALSE(rc.Intersect(r).hit);
  EXPECT_FALSE(rc.Occluded(r));
  r.dir_A = Eigen::Vector3d::UnitZ();
  r.tfar = 0.99;  // stops short of the triangle
  EXPECT_FALSE(rc.Intersect(r).hit);
  EXPECT_FALSE(rc.Occluded(r));
}

TEST(RayCaster, GroundPlaneCarriesConfiguredId) {
  RayCasterOptions o;
  o.ground_plane = true;
  o.ground_z_m = -0.5;
  o.ground_instance_id = 77;
  const RayCaster rc(OneTriangle(), o);
  Ray r;
  r.dir_A = -Eigen::Vector3d::UnitZ();
  const RayHit h = rc.Intersect(r);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 0.5, kFloatTolM);
  EXPECT_EQ(h.part_index, kGroundPart);
  EXPECT_EQ(h.instance_id, 77);
  EXPECT_EQ(rc.PartMaterial(kGroundPart), "tarmac_asphalt");
}

TEST(RayCaster, BadTriangleIndexIsInputError) {
  Model m = OneTriangle();
  m.parts[0].mesh.AddTriangle(0, 1, 7);
  try {
    RayCaster rc(m);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("part 'tri'"), std::string::npos) << e.what();
  }
}

Model SphereModel(double r, const Eigen::Vector3d& c) {
  Model m;
  AddSphere(&m.AddPart("sphere", "paint_white").mesh, r, c, 96, 48);
  return m;
}

// Random point on a random triangle of the sphere mesh, and its face normal.
void RandomSurfacePoint(const TriangleMesh& mesh, Rng* rng, Eigen::Vector3d* p, Eigen::Vector3d* n, int* tri) {
  Eigen::Vector3d a, b, c;
  do {  // skip the zero-area triangles at the UV sphere's poles
    *tri = static_cast<int>(rng->UniformInt(0, static_cast<int64_t>(mesh.triangles.size()) - 1));
    const Eigen::Vector3i t = mesh.triangles[*tri];
    a = mesh.positions[t[0]].cast<double>();
    b = mesh.positions[t[1]].cast<double>();
    c = mesh.positions[t[2]].cast<double>();
  } while ((b - a).cross(c - a).norm() < 1e-9);
  double u = rng->Uniform(), v = rng->Uniform();
  if (u + v > 1) {
    u = 1 - u;
    v = 1 - v;
  }
  *p = a + u * (b - a) + v * (c - a);
  *n = (b - a).cross(c - a).normalized();
}

Eigen::Vector3d RandomHemisphere(const Eigen::Vector3d& n, Rng* rng) {
  for (;;) {
    Eigen::Vector3d d(rng->Normal(), rng->Normal(), rng->Normal());
    if (d.norm() < 1e-9) continue;
    d.normalize();
    if (d.dot(n) > 1e-3) return d;
  }
}

// pbrt-style property: rays spawned outward from a convex surface never re-hit it, and rays
// spawned inward hit another face, never their own.
TEST(RayCaster, SpawnedRaysNeverReHitTheirSurface) {
  const Eigen::Vector3d c(12.0, -3.0, 2.5);  // away from the origin: float ulps of tens of metres
  const Model m = SphereModel(1.5, c);
  const RayCaster rc(m);
  Rng rng(1234);
  int inward_hits = 0;
  for (int k = 0; k < 4000; ++k) {
    Eigen::Vector3d p, n;
    int tri;
    RandomSurfacePoint(m.parts[0].mesh, &rng, &p, &n, &tri);
    RayHit from;
    from.hit = true;
    from.p_A = p;
    from.n_A = n;
    const Eigen::Vector3d out = RandomHemisphere(n, &rng);
    Ray r;
    r.origin_A = RayCaster::SpawnOrigin(from, out);
    r.dir_A = out;
    const RayHit h = rc.Intersect(r);
    EXPECT_FALSE(h.hit) << "outward ray " << k << " re-hit triangle " << h.primitive << " at t = " << h.t;
    const Eigen::Vector3d in = -RandomHemisphere(n, &rng);
    r.origin_A = RayCaster::SpawnOrigin(from, in);
    r.dir_A = in;
    const RayHit hi = rc.Intersect(r);
    ASSERT_TRUE(hi.hit) << "inward ray " << k << " escaped a closed sphere";
    EXPECT_NE(hi.primitive, tri) << "inward ray " << k << " re-hit its own triangle";
    inward_hits += hi.hit;
  }
  EXPECT_EQ(inward_hits, 4000);
}

std::vector<Ray> RandomRaysAt(const Eigen::Vector3d& c, int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Ray> rays(n);
  for (auto& r : rays) {
    r.origin_A = c + Eigen::Vector3d(rng.Uniform(-4, 4), rng.Uniform(-4, 4), rng.Uniform(3, 4));
    const Eigen::Vector3d target = c + Eigen::Vector3d(rng.Uniform(-2, 2), rng.Uniform(-2, 2), rng.Uniform(-2, 2));
    r.dir_A = (target - r.origin_A).normalized();
  }
  return rays;
}

TEST(RayCaster, BatchAgreesWithSingleRays) {
  const Eigen::Vector3d c(0, 0, 0);
  const RayCaster rc(SphereModel(1.5, c));
  const std::vector<Ray> rays = RandomRaysAt(c, 3001, 7);  // not a multiple of the packet size
  std::vector<RayHit> hits;
  rc.IntersectBatch(rays, &hits);
  std::vector<float> t;
  rc.IntersectDistances(rays, &t);
  std::vector<uint8_t> occ;
  rc.OccludedBatch(rays, &occ);
  ASSERT_EQ(hits.size(), rays.size());
  int n_hit = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const RayHit s = rc.Intersect(rays[i]);
    ASSERT_EQ(s.hit, hits[i].hit) << i;
    EXPECT_EQ(occ[i] != 0, s.hit) << i;
    if (!s.hit) {
      EXPECT_TRUE(std::isinf(t[i]));
      continue;
    }
    ++n_hit;
    EXPECT_NEAR(s.t, hits[i].t, kFloatTolM) << i;
    EXPECT_NEAR(s.t, t[i], kFloatTolM) << i;
    EXPECT_EQ(s.primitive, hits[i].primitive) << i;
    // The hit is on the sphere (mesh chord error of a 96 x 48 sphere of 1.5 m: < 2 mm).
    EXPECT_NEAR((s.p_A - c).norm(), 1.5, 2e-3) << i;
  }
  EXPECT_GT(n_hit, 1000);  // the test exercises hits, not only misses
}

TEST(RayCaster, BatchIsIdenticalForOneAndTwoThreads) {
  const Eigen::Vector3d c(0, 0, 0);
  RayCasterOptions o1, o2;
  o1.num_threads = 1;
  o2.num_threads = 2;
  const RayCaster a(SphereModel(1.5, c), o1), b(SphereModel(1.5, c), o2);
  const std::vector<Ray> rays = RandomRaysAt(c, 20000, 11);
  std::vector<float> ta, tb;
  a.IntersectDistances(rays, &ta);
  b.IntersectDistances(rays, &tb);
  ASSERT_EQ(ta.size(), tb.size());
  EXPECT_EQ(0, std::memcmp(ta.data(), tb.data(), ta.size() * sizeof(float)));
}

// A plane n·p = d seen by a pinhole: depth z_C = d / (n·d_C) · d_C.z along each pixel ray.
void ExpectPlaneDepth(const CameraIntrinsics& K) {
  Model m;
  const Eigen::Vector3d n_A = Eigen::Vector3d(0.2, -0.1, -1.0).normalized();  // faces the camera
  const Eigen::Vector3d p0_A(0.1, 0.05, 2.0);
  AddPlane(&m.AddPart("wall", "paint_white").mesh, 10.0, 4, Facing(p0_A, n_A));
  const Eigen::Isometry3d X_AC = MakePose(RotX(0.05) * RotY(-0.03), Eigen::Vector3d(0.02, -0.01, 0.0));
  const RayCaster rc(m);
  const DepthInstanceImage img = rc.RenderDepthInstance(K, X_AC);
  ASSERT_EQ(img.width, K.width);
  ASSERT_EQ(img.height, K.height);
  double worst = 0;
  for (int v = 0; v < K.height; ++v)
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d d_C = K.Ray(Eigen::Vector2d(u, v));
      const Eigen::Vector3d d_A = X_AC.linear() * d_C;
      const double t = n_A.dot(p0_A - X_AC.translation()) / n_A.dot(d_A);
      const double z = t * d_C.z();
      const size_t i = static_cast<size_t>(v) * K.width + u;
      ASSERT_EQ(img.instance[i], 1) << u << "," << v;
      worst = std::max(worst, std::abs(img.depth[i] - z));
    }
  // Float intersection at ~2 m: a few µm.
  EXPECT_LT(worst, 1e-5);
}

TEST(RayCaster, PinholeDepthOfPlaneIsAnalytic) {
  CameraIntrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = K.fy = 150;
  K.cx = 79.5;
  K.cy = 59.5;
  ExpectPlaneDepth(K);
}

TEST(RayCaster, PinholeDepthHonoursDistortion) {
  CameraIntrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = K.fy = 150;
  K.cx = 81.0;
  K.cy = 58.0;
  K.k1 = -0.2;
  K.k2 = 0.05;
  K.p1 = 0.001;
  ExpectPlaneDepth(K);
}

TEST(RayCaster, DepthImageMissIsInfinityAndBackground) {
  CameraIntrinsics K;
  K.width = 8;
  K.height = 6;
  K.fx = K.fy = 10;
  K.cx = 3.5;
  K.cy = 2.5;
  const RayCaster rc(OneTriangle());
  const DepthInstanceImage img = rc.RenderDepthInstance(K, MakePose(RotX(M_PI), Eigen::Vector3d::Zero()));
  for (size_t i = 0; i < img.depth.size(); ++i) {
    EXPECT_TRUE(std::isinf(img.depth[i]));
    EXPECT_EQ(img.instance[i], 0);
  }
}

// A patch replaces its base part's mesh inside the footprint only.
TEST(RayCaster, PatchReplacesCoarseSkinInsideFootprint) {
  Model m;
  AddPlane(&m.AddPart("skin", "paint_white").mesh, 1.0, 2, Eigen::Isometry3d::Identity());
  SkinDefect dent;
  dent.id = 5;
  dent.type = SkinFeatureType::kDent;
  dent.profile = DefectProfile::kSphericalCap;
  dent.size_x_m = 0.04;
  dent.depth_m = 2e-3;
  dent.p_A = Eigen::Vector3d(0, 0, 0);
  const DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 0.1, 0.1, {dent}, 0);
  const RayCaster rc(m, {}, {patch});
  Ray r;
  r.origin_A = Eigen::Vector3d(0, 0, 0.7);
  r.dir_A = -Eigen::Vector3d::UnitZ();
  const RayHit h = rc.Intersect(r);
  ASSERT_TRUE(h.hit);
  EXPECT_EQ(h.patch, 0);
  EXPECT_EQ(h.feature_id, 5u);
  EXPECT_EQ(h.part_index, 0);
  EXPECT_EQ(h.instance_id, 1);
  EXPECT_NEAR(h.p_A.z(), -2e-3, 1e-6);  // double-precision patch: sub-µm
  EXPECT_NEAR(h.true_depth_m, -2e-3, 1e-6);
  EXPECT_NEAR(h.p_base_A.z(), 0.0, 1e-9);
  // Outside the footprint the mesh answers.
  r.origin_A = Eigen::Vector3d(0.3, 0, 0.7);
  const RayHit o = rc.Intersect(r);
  ASSERT_TRUE(o.hit);
  EXPECT_EQ(o.patch, -1);
  EXPECT_NEAR(o.t, 0.7, kFloatTolM);
  // A shadow ray leaving the dent floor upward is not blocked by the replaced mesh above it.
  Ray up;
  up.origin_A = RayCaster::SpawnOrigin(h, Eigen::Vector3d::UnitZ());
  up.dir_A = Eigen::Vector3d::UnitZ();
  EXPECT_FALSE(rc.Occluded(up));
}

TEST(RayCaster, PatchWithBadBasePartIsInputError) {
  const DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 0.1, 0.1, {}, 3);
  try {
    RayCaster rc(OneTriangle(), {}, {patch});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("base_part 3"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace preflight
