// Cross-renderer check (issues 4 and 5): on the same view of the A320, the OSMesa rasterizer's
// depth and instance images agree with the Embree ray-caster's per pixel. Both see the same
// mesh; they differ only in how a pixel is sampled, so agreement away from silhouettes must be
// near-exact, and a systematic offset would reveal a projection/convention bug in either.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "render/ray/raycaster.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

// Downscaled intrinsics keep the test fast; the projection conventions are resolution-free.
CameraIntrinsics Scaled(const CameraIntrinsics& K, double s, bool distortion) {
  CameraIntrinsics k = raster_test::Scaled(K, s);
  if (!distortion) k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0;
  return k;
}

struct Agreement {
  double id_agree = 0;       // fraction of pixels with the same id
  double depth_p50 = 0;      // |raster - ray| / ray depth on interior aircraft pixels of the same part
  double depth_p99 = 0;
  size_t interior = 0;
};

Agreement Compare(const RasterFrame& r, const DepthInstanceImage& y) {
  Agreement a;
  const int w = r.width, h = r.height;
  size_t same = 0;
  std::vector<double> rel;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      const uint16_t id = r.instance[i];
      same += id == y.instance[i];
      if (id == 0 || id == kGroundInstanceId || id != y.instance[i] || u == 0 || v == 0 || u == w - 1 || v == h - 1) continue;
      bool uniform = true;  // away from silhouettes and part boundaries
      for (int dv = -1; dv <= 1 && uniform; ++dv)
        for (int du = -1; du <= 1; ++du)
          uniform &= r.instance[i + dv * w + du] == id && y.instance[i + dv * w + du] == id;
      if (!uniform || !std::isfinite(r.depth[i]) || !std::isfinite(y.depth[i])) continue;
      rel.push_back(std::abs(double(r.depth[i]) - double(y.depth[i])) / double(y.depth[i]));
    }
  a.id_agree = static_cast<double>(same) / (static_cast<double>(w) * h);
  a.interior = rel.size();
  if (!rel.empty()) {
    std::sort(rel.begin(), rel.end());
    a.depth_p50 = rel[rel.size() / 2];
    a.depth_p99 = rel[rel.size() * 99 / 100];
  }
  return a;
}

TEST(CrossRenderer, RasterAndRayCastDepthAndIdsAgreeOnTheA320) {
  const Aircraft ac = BuildA320();
  const PtzCameraConfig cam = BuiltinPtzCamera();
  RasterOptions ro;
  ro.msaa_samples = 1;
  ro.compute_occlusion = false;
  // Full detail: the ray-caster intersects the full mesh, and this test pins the conventions
  // to float precision. The levels of detail's own deviation is bounded in raster_lod_test.cc.
  ro.lod_max_error_px = 0;
  auto raster = MakeRasterizer(ro);
  RasterEnvironment env;
  env.clutter_density = 0;  // the ray-caster scene has no clutter
  raster->SetEnvironment(env);
  raster->SetModel(ac.model);
  RayCasterOptions yo;
  yo.ground_plane = true;
  yo.ground_instance_id = kGroundInstanceId;
  yo.ground_half_extent_m = 1000;
  const RayCaster ray(ac.model, yo);

  struct View {
    const char* checkpoint;
    const char* item;
    bool distortion;
  };
  for (const View& view : {View{"P3", "oxygen_bay", false}, View{"P6", "engine_left", true},
                           View{"P7", "tyre_main_left_outer", true}}) {
    const Checkpoint& cp = ac.catalog.GetCheckpoint(view.checkpoint);
    const CatalogItem& it = ac.catalog.Item(view.item);
    const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
    const PtzState s = Command(cam, BlindPoint(cam, X_AR, it.p_AI, it.zoom), nullptr).state;
    const CameraIntrinsics K = Scaled(cam.IntrinsicsAt(s.zoom), 1.0 / 3.0, view.distortion);
    const Eigen::Isometry3d X_AC_ = X_AC(cam, X_AR, s);
    const RasterFrame r = raster->Render(K, X_AC_);
    const DepthInstanceImage y = ray.RenderDepthInstance(K, X_AC_);
    ASSERT_EQ(r.instance.size(), y.instance.size());
    const Agreement a = Compare(r, y);
    SCOPED_TRACE(std::string(view.checkpoint) + " " + view.item + (view.distortion ? " distorted" : ""));
    // Ids differ only along silhouettes (sub-pixel coverage decided differently) and, with
    // distortion, where the rasterizer's nearest-neighbour remap moves an edge by < 1 px.
    EXPECT_GT(a.id_agree, view.distortion ? 0.97 : 0.99);
    EXPECT_GT(a.interior, static_cast<size_t>(K.width * K.height / 8));  // the item's view is mostly aircraft
    // Interior aircraft depth, relative: same surface at the same pixel centre. 1e-3 median
    // covers float interpolation; 1e-2 at the 99th percentile covers the rasterizer's
    // distortion remap (nearest-neighbour near surface changes: up to 0.5 px of depth gradient
    // on slanted skin). The ground is left out: at grazing angles half a pixel is metres of depth.
    EXPECT_LT(a.depth_p50, 1e-3) << "p99 " << a.depth_p99;
    EXPECT_LT(a.depth_p99, 1e-2) << "p50 " << a.depth_p50;
    // Without distortion there is no remap: the two renderers must agree to float precision
    // (measured 2.7e-7), which pins pixel-centre, principal-point and near/far conventions.
    if (!view.distortion) {
      EXPECT_LT(a.depth_p99, 1e-5);
    }
    std::printf("%s %s: ids agree %.4f, relative depth |diff| p50 %.2e p99 %.2e over %zu px\n", view.checkpoint,
                view.item, a.id_agree, a.depth_p50, a.depth_p99, a.interior);
  }
}

}  // namespace
}  // namespace preflight
