// Levels of detail of the rasterizer (osmesa_rasterizer.cc, BuildLevels / LodRule; issue 4):
// each chunk of a part is drawn at the coarsest simplified version whose error bound, projected
// at the chunk's nearest depth, is at most RasterOptions::lod_max_error_px. A user relies on
// three things: the image and its ground truth stay those of the full mesh to a fraction of a
// pixel (silhouettes, depth), simplified chunks leave no cracks, and wide views really draw
// fewer triangles. These tests render the catalog views and wide views with LOD on and off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "sim/error.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

using raster_test::View;

struct LodDifference {
  double ids = 0;          // fraction of pixels with another id
  double holes = 0;        // fraction of interior full-detail pixels showing something else
  double shift_p50 = 0;    // surface displacement on interior pixels of one part, pixels
  double shift_p99 = 0;
  double rgb_changed = 0;  // fraction of pixels whose colour changed by more than 24 DN
};

// Interior: the pixel and its 8 neighbours have one id in the full-detail render (away from
// silhouettes and part boundaries). A crack between chunks at different levels would show the
// part behind (another id) in the interior of a surface.
LodDifference Compare(const RasterFrame& lod, const RasterFrame& full, const CameraIntrinsics& K) {
  const double f = std::max(K.fx, K.fy);
  LodDifference d;
  const int w = full.width, h = full.height;
  size_t other = 0, interior = 0, holes = 0, rgb = 0;
  std::vector<double> shift;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      other += lod.instance[i] != full.instance[i];
      int dmax = 0;
      for (int c = 0; c < 3; ++c) dmax = std::max(dmax, std::abs(int(lod.rgb[3 * i + c]) - int(full.rgb[3 * i + c])));
      rgb += dmax > 24;
      const uint16_t id = full.instance[i];
      if (id == 0 || id == kGroundInstanceId || u == 0 || v == 0 || u == w - 1 || v == h - 1) continue;
      bool uniform = true;
      for (int dv = -1; dv <= 1 && uniform; ++dv)
        for (int du = -1; du <= 1; ++du) uniform &= full.instance[i + dv * w + du] == id;
      if (!uniform) continue;
      ++interior;
      if (lod.instance[i] != id) {
        ++holes;
        continue;
      }
      // Displacement along the surface normal, in pixels at the point's depth: the depth change
      // along the ray times the cosine of the incidence (the normal from the full render's
      // neighbours; slanted skin would otherwise magnify a small displacement many times).
      auto point = [&](size_t j, int uu, int vv) {
        const double z = full.depth[j];
        return Eigen::Vector3d((uu - K.cx) / K.fx * z, (vv - K.cy) / K.fy * z, z);
      };
      const Eigen::Vector3d P = point(i, u, v);
      const Eigen::Vector3d du = point(i + 1, u + 1, v) - point(i - 1, u - 1, v);
      const Eigen::Vector3d dv = point(i + w, u, v + 1) - point(i - w, u, v - 1);
      const Eigen::Vector3d nrm = du.cross(dv);
      if (nrm.norm() == 0 || !std::isfinite(nrm.norm())) continue;
      const double cos_inc = std::abs(nrm.dot(P)) / (nrm.norm() * P.norm());
      const double along_ray = std::abs(double(lod.depth[i]) - double(full.depth[i])) * P.norm() / P.z();
      shift.push_back(along_ray * cos_inc * f / P.z());
    }
  const double n = static_cast<double>(w) * h;
  d.ids = other / n;
  d.rgb_changed = rgb / n;
  d.holes = interior ? static_cast<double>(holes) / interior : 0;
  if (!shift.empty()) {
    std::sort(shift.begin(), shift.end());
    d.shift_p50 = shift[shift.size() / 2];
    d.shift_p99 = shift[shift.size() * 99 / 100];
  }
  return d;
}

RasterOptions WithLod(double px) {
  RasterOptions o;
  o.lod_max_error_px = px;
  return o;
}

// Measured (640x360, 44 views, the default lod_max_error_px = 0.5), worst view: 0.17 % of the
// pixels change id (silhouettes), 0.005 % of the interior pixels show another part, the
// displacement along the normal is 0.120 px at the median and 0.571 px at the 99th percentile
// (the simplifier's error is an estimate, not a strict bound), 1.2 % of the pixels change
// colour by more than 24 DN (re-triangulated curved shiny parts at the P14 tyres). (At 0.25:
// 0.08 %, 0.004 %, 0.056 px, 0.255 px, 0.34 %.) The bounds leave a margin over those; a crack
// between chunks or a level chosen at the wrong depth would exceed them. (Lens distortion is
// left out of the normal estimate: it changes the cosine by a few percent.)
TEST(RasterLod, ViewsStayWithinTheErrorBoundAndHaveNoCracks) {
  const Aircraft ac = BuildA320();
  const double px = RasterOptions{}.lod_max_error_px;  // the default, what users get
  auto lod = MakeRasterizer(WithLod(px));
  auto full = MakeRasterizer(WithLod(0));
  LodDifference worst;
  raster_test::ForEachCatalogViewPair(ac, 1.0 / 3.0, lod.get(), full.get(),
                                      [&](const View& v, const RasterFrame& a, const RasterFrame& b) {
    ASSERT_EQ(a.instance.size(), b.instance.size());
    EXPECT_LE(a.triangles, b.triangles);
    const LodDifference d = Compare(a, b, v.K);
    EXPECT_LT(d.ids, 3e-3);
    EXPECT_LT(d.holes, 2e-4);
    EXPECT_LT(d.shift_p50, 0.3 * px);
    EXPECT_LT(d.shift_p99, 1.3 * px);
    EXPECT_LT(d.rgb_changed, 2e-2);
    worst.ids = std::max(worst.ids, d.ids);
    worst.holes = std::max(worst.holes, d.holes);
    worst.shift_p50 = std::max(worst.shift_p50, d.shift_p50);
    worst.shift_p99 = std::max(worst.shift_p99, d.shift_p99);
    worst.rgb_changed = std::max(worst.rgb_changed, d.rgb_changed);
  });
  std::printf("LOD vs full detail, worst view: ids %.2e, interior holes %.2e, depth shift p50 %.3f px p99 %.3f px, "
              "colour > 24 DN %.2e\n",
              worst.ids, worst.holes, worst.shift_p50, worst.shift_p99, worst.rgb_changed);
}

// The point of the levels: a wide view of the whole aircraft at the PTZ's full resolution
// (the raster bench's view) draws a fraction of the triangles.
TEST(RasterLod, WideViewDrawsFarFewerTriangles) {
  const Aircraft ac = BuildA320();
  const PtzCameraConfig cam = BuiltinPtzCamera();
  const CameraIntrinsics K = cam.IntrinsicsAt(1.0);
  const Eigen::Isometry3d X_AC = raster_test::LookAt({-3.0, -9.0, 1.4}, {10.0, 0.0, 3.0});
  size_t tris[2] = {0, 0};
  for (int on = 0; on < 2; ++on) {
    RasterOptions o = WithLod(on ? RasterOptions{}.lod_max_error_px : 0.0);
    o.compute_occlusion = false;
    auto r = MakeRasterizer(o);
    r->SetModel(ac.model);
    tris[on] = r->Render(K, X_AC).triangles;
  }
  std::printf("wide view: %zu triangles at full detail, %zu with LOD\n", tris[0], tris[1]);
  EXPECT_GT(tris[0], 500000u);
  EXPECT_LT(tris[1], tris[0] / 2);
}

TEST(RasterLod, ErrorOutsideItsRangeIsAnInputError) {
  for (double px : {-0.1, 17.0, std::nan("")}) {
    try {
      MakeRasterizer(WithLod(px));
      ADD_FAILURE() << "accepted lod_max_error_px = " << px;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("lod_max_error_px"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace preflight
