// Geometry of the rasterizer's camera: projection, pixel convention, distortion, depth.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "render/raster/rasterizer.h"
#include "sim/rng.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

using raster_test::At;
using raster_test::LookAt;

// Slab method ray/box intersection; returns entry distance along the unit ray or +inf.
double RayBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::AlignedBox3d& b) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double inv = 1.0 / d[a];
    double ta = (b.min()[a] - o[a]) * inv, tb = (b.max()[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
}

bool NearMaskEdge(const RasterFrame& f, int u, int v, int r) {
  const uint16_t c = f.instance[static_cast<size_t>(v) * f.width + u];
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du) {
      const int x = u + du, y = v + dv;
      if (x < 0 || y < 0 || x >= f.width || y >= f.height) return true;
      if (f.instance[static_cast<size_t>(y) * f.width + x] != c) return true;
    }
  return false;
}

struct BoxScene {
  Model model;
  Eigen::AlignedBox3d box;
};

BoxScene MakeBox() {
  BoxScene s;
  const Eigen::Vector3d c(9.0, 0.7, 1.6), h(0.8, 1.1, 0.6);
  Part& p = s.model.AddPart("box", "paint_white", "box_item");
  AddBox(&p.mesh, h, At(c.x(), c.y(), c.z()));
  s.box = Eigen::AlignedBox3d(c - h, c + h);
  return s;
}

// Every sampled pixel away from mask edges must show the box iff the camera ray through it
// (CameraIntrinsics::Ray) hits the analytic box, with the analytic depth.
void CheckRays(const CameraIntrinsics& k, double tol_edge_px, double depth_tol_m) {
  const BoxScene s = MakeBox();
  RasterEnvironment env;
  env.clutter_density = 0;
  env.draw_ground = false;
  auto r = MakeRasterizer();
  r->SetModel(s.model);
  r->SetEnvironment(env);
  const Eigen::Isometry3d X_AC = LookAt({1.0, -1.5, 2.2}, {9.0, 0.3, 1.4});
  const RasterFrame f = r->Render(k, X_AC);
  ASSERT_EQ(f.width, k.width);
  ASSERT_EQ(f.instance.size(), static_cast<size_t>(k.width) * k.height);
  Rng rng(7);
  int checked_hits = 0, checked_misses = 0;
  for (int i = 0; i < 4000; ++i) {
    const int u = static_cast<int>(rng.UniformInt(0, k.width - 1)), v = static_cast<int>(rng.UniformInt(0, k.height - 1));
    if (NearMaskEdge(f, u, v, static_cast<int>(std::ceil(tol_edge_px)))) continue;
    const Eigen::Vector3d ray_C = k.Ray(Eigen::Vector2d(u, v));
    const double t = RayBox(X_AC.translation(), X_AC.linear() * ray_C, s.box);
    const size_t idx = static_cast<size_t>(v) * k.width + u;
    if (std::isfinite(t)) {
      ASSERT_EQ(f.instance[idx], 1) << "pixel " << u << "," << v << " should show the box";
      EXPECT_NEAR(f.depth[idx], t * ray_C.z(), depth_tol_m) << "pixel " << u << "," << v;
      ++checked_hits;
    } else {
      ASSERT_EQ(f.instance[idx], 0) << "pixel " << u << "," << v << " should be background";
      EXPECT_TRUE(std::isinf(f.depth[idx]));
      ++checked_misses;
    }
  }
  EXPECT_GT(checked_hits, 200);
  EXPECT_GT(checked_misses, 200);
}

// Depth is the interpolated z_C attribute in float32: ~1e-6 relative at 10 m plus the
// rasterizer's sub-pixel snapping (1/256 px) on slanted faces.
constexpr double kDepthTolM = 2e-3;

TEST(RasterGeometry, PinholeRaysAgreeWithIntrinsics) {
  CameraIntrinsics k = raster_test::SmallCamera();
  // Off-centre principal point and skew exercise the full K.
  k.cx = 301.25;
  k.cy = 190.75;
  k.skew = 0.8;
  // Mask edges can be off by the half-pixel coverage rule only: a 1 px guard band.
  CheckRays(k, 1.0, kDepthTolM);
}

TEST(RasterGeometry, DistortedRaysAgreeWithIntrinsics) {
  CameraIntrinsics k = raster_test::SmallCamera();
  k.k1 = -0.18;
  k.k2 = 0.05;
  k.p1 = 0.002;
  k.p2 = -0.001;
  // Nearest-neighbour resampling of the pinhole render moves an edge by up to ~0.7 px.
  CheckRays(k, 2.0, kDepthTolM);
}

TEST(RasterGeometry, MaskCentroidMatchesProjectedSilhouette) {
  // A convex box's silhouette is the convex hull of its projected corners: compare the mask's
  // centroid, area and bbox with that polygon.
  const BoxScene s = MakeBox();
  RasterEnvironment env;
  env.clutter_density = 0;
  auto r = MakeRasterizer();
  r->SetModel(s.model);
  r->SetEnvironment(env);
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d X_AC = LookAt({2.0, -3.0, 2.5}, {9.0, 0.7, 1.6});
  const RasterFrame f = r->Render(k, X_AC);
  std::vector<Eigen::Vector2d> pts;
  for (int c = 0; c < 8; ++c) {
    Eigen::Vector2d px;
    ASSERT_TRUE(k.Project(X_AC.inverse() * s.box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)), &px));
    pts.push_back(px);
  }
  // Convex hull (monotone chain) and its area centroid.
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::vector<Eigen::Vector2d> hull;
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  for (int pass = 0; pass < 2; ++pass) {
    const size_t start = hull.size();
    for (size_t i = 0; i < pts.size(); ++i) {
      const auto& p = pass == 0 ? pts[i] : pts[pts.size() - 1 - i];
      while (hull.size() >= start + 2 && cross(hull[hull.size() - 2], hull.back(), p) <= 0) hull.pop_back();
      hull.push_back(p);
    }
    hull.pop_back();
  }
  double area = 0;
  Eigen::Vector2d c(0, 0);
  for (size_t i = 0; i < hull.size(); ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % hull.size()];
    const double w = a.x() * b.y() - b.x() * a.y();
    area += w;
    c += (a + b) * w;
  }
  c /= 3 * area;
  area *= 0.5;
  double n = 0;
  Eigen::Vector2d m(0, 0);
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u)
      if (f.instance[static_cast<size_t>(v) * f.width + u] == 1) {
        n += 1;
        m += Eigen::Vector2d(u, v);
      }
  ASSERT_GT(n, 1000);
  m /= n;
  // Pixel-centre sampling of a polygon: the centroid error is a small fraction of a pixel.
  constexpr double kCentroidTolPx = 0.25;
  EXPECT_NEAR(m.x(), c.x(), kCentroidTolPx);
  EXPECT_NEAR(m.y(), c.y(), kCentroidTolPx);
  // Area: boundary pixels are in or out by the centre rule; ~perimeter/8 px of noise.
  EXPECT_NEAR(n, std::abs(area), 0.01 * std::abs(area));
  const VisibleObject* item = raster_test::FindObject(f.items, "box_item");
  ASSERT_NE(item, nullptr);
  EXPECT_EQ(item->pixel_count, static_cast<int>(n));
  Eigen::Vector2d lo = hull[0], hi = hull[0];
  for (const auto& p : hull) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // bbox of pixel centres inside the polygon: within one pixel of the polygon's bounds.
  EXPECT_NEAR(item->bbox[0], lo.x(), 1.0);
  EXPECT_NEAR(item->bbox[1], lo.y(), 1.0);
  EXPECT_NEAR(item->bbox[2], hi.x(), 1.0);
  EXPECT_NEAR(item->bbox[3], hi.y(), 1.0);
  EXPECT_FALSE(item->cut_by_border);
  ASSERT_FALSE(item->contours.empty());
  EXPECT_GE(item->contours[0].size(), 4u);
  EXPECT_NEAR(item->occluded_fraction, 0.0, 1e-9);
}

TEST(RasterGeometry, DepthOfAFrontalPlaneIsItsDistance) {
  Model m;
  Part& p = m.AddPart("plate", "paint_grey_belly");
  AddBox(&p.mesh, {0.05, 8, 8}, At(7.05, 0, 1.5));  // front face at x = 7.0
  RasterEnvironment env;
  env.clutter_density = 0;
  auto r = MakeRasterizer();
  r->SetModel(m);
  r->SetEnvironment(env);
  const CameraIntrinsics k = raster_test::SmallCamera();
  const RasterFrame f = r->Render(k, LookAt({0, 0, 1.5}, {1, 0, 1.5}));
  const size_t centre = static_cast<size_t>(180) * k.width + 320;
  EXPECT_EQ(f.instance[centre], 1);
  // float32 attribute interpolation: 1 mm is generous and still catches a linearization bug.
  constexpr double kPlaneDepthTolM = 1e-3;
  EXPECT_NEAR(f.depth[centre], 7.0, kPlaneDepthTolM);
  EXPECT_NEAR(f.depth[10 * k.width + 10], 7.0, kPlaneDepthTolM);  // constant z across the plane
}

TEST(RasterGeometry, OcclusionAndBorderCut) {
  // Item "back" partly hidden by item "front" (both items: both drawn in the occlusion pass);
  // its unoccluded count must equal its visible count in a render without the occluder
  // (exactly: same pixels, same pipeline), through the pinhole and through the distortion remap.
  Model both, alone;
  raster_test::OccluderScene(&both, &alone);
  RasterEnvironment env;
  env.clutter_density = 0;
  const Eigen::Isometry3d X_AC = LookAt({0, 0, 1.5}, {10, 0, 1.5});
  auto r = MakeRasterizer();
  r->SetEnvironment(env);
  for (const CameraIntrinsics& k : {raster_test::SmallCamera(), raster_test::DistortedSmallCamera()}) {
    SCOPED_TRACE(k.HasDistortion() ? "distorted" : "pinhole");
    r->SetModel(alone);
    const RasterFrame f_alone = r->Render(k, X_AC);
    r->SetModel(both);
    const RasterFrame f_both = r->Render(k, X_AC);
    const VisibleObject* a = raster_test::FindObject(f_alone.items, "back");
    const VisibleObject* b = raster_test::FindObject(f_both.items, "back");
    const VisibleObject* front = raster_test::FindObject(f_both.items, "front");
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    ASSERT_NE(front, nullptr);
    EXPECT_EQ(a->unoccluded_pixel_count, a->pixel_count);
    EXPECT_EQ(b->unoccluded_pixel_count, a->pixel_count);
    EXPECT_LT(b->pixel_count, a->pixel_count);
    EXPECT_NEAR(b->occluded_fraction, 1.0 - double(b->pixel_count) / a->pixel_count, 1e-12);
    EXPECT_GT(b->occluded_fraction, 0.05);
    EXPECT_EQ(front->unoccluded_pixel_count, front->pixel_count);  // nothing in front of it
    EXPECT_EQ(front->occluded_fraction, 0.0);
    EXPECT_FALSE(b->cut_by_border);
    // Look to the side: the back box leaves the frame.
    const RasterFrame f_cut = r->Render(k, LookAt({0, 0, 1.5}, {10, 5.5, 1.5}));
    const VisibleObject* c = raster_test::FindObject(f_cut.items, "back");
    ASSERT_NE(c, nullptr);
    EXPECT_TRUE(c->cut_by_border);
  }
}

TEST(RasterGeometry, OcclusionOfMoreThanOneBatchOfItems) {
  // 40 items (the coverage pass takes 32 per batch; the first batch in view is drawn while the
  // frame is resampled, the rest after the statistics): a back row of 20 boxes, each partly
  // hidden by one of a front row of 20 smaller boxes. Every item's unoccluded count must equal
  // its visible count when it is rendered alone, whichever batch drew it.
  Model all;
  std::vector<Model> alone(40);
  for (int i = 0; i < 20; ++i) {
    const double y = -4.75 + 0.5 * i;
    // (Named so that the catalog order puts the front row first: some of the hidden back boxes
    // then fall in the second batch.)
    const std::string back = "z_back_" + std::string(i < 10 ? "0" : "") + std::to_string(i);
    const std::string front = "front_" + std::string(i < 10 ? "0" : "") + std::to_string(i);
    for (Model* m : {&all, &alone[i]}) AddBox(&m->AddPart(back, "paint_white", back).mesh, {0.3, 0.4, 0.8}, At(12, y, 1.5));
    for (Model* m : {&all, &alone[20 + i]})
      AddBox(&m->AddPart(front, "decal_red", front).mesh, {0.1, 0.15, 0.3}, At(8, y + 0.12, 1.5 + 0.04 * (i % 5)));
  }
  RasterEnvironment env;
  env.clutter_density = 0;
  const Eigen::Isometry3d X_AC = LookAt({0, 0, 1.5}, {10, 0, 1.5});
  const CameraIntrinsics k = raster_test::DistortedSmallCamera();
  RasterOptions o;
  o.shadow_map_size = 256;  // (41 models: the shadow maps are redrawn per model)
  o.detail_shadow_map_size = 0;
  auto r = MakeRasterizer(o);
  r->SetEnvironment(env);
  r->SetModel(all);
  const RasterFrame f = r->Render(k, X_AC);
  ASSERT_EQ(f.items.size(), 40u);
  int occluded = 0;
  for (int i = 0; i < 40; ++i) {
    const std::string name = alone[i].parts[0].name;
    SCOPED_TRACE(name);
    r->SetModel(alone[i]);
    const RasterFrame fa = r->Render(k, X_AC);
    const VisibleObject* a = raster_test::FindObject(fa.items, name);
    const VisibleObject* b = raster_test::FindObject(f.items, name);
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    EXPECT_EQ(b->unoccluded_pixel_count, a->pixel_count);
    EXPECT_LE(b->pixel_count, a->pixel_count);
    occluded += b->occluded_fraction > 0.02;
  }
  EXPECT_GE(occluded, 15) << "the back row must be partly hidden";
}

}  // namespace
}  // namespace preflight
