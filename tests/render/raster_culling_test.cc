// Back-face culling of the rasterizer (osmesa_rasterizer.cc, MayCullBackFaces; issue 4): the
// outer skins of the A320 and closed parts are drawn without their back faces. The owner's
// rule: a part may be culled if it is the outer skin of a solid seen from outside and culling
// changes (almost) nothing. These tests render every catalog view and a few wide views with
// culling on and off (RasterOptions::cull_back_faces) and bound the pixels that differ, and check on
// single sheets that skins lose their back faces while two-sided parts keep theirs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

using raster_test::LookAt;
using raster_test::View;

// A rasterizer with culling off.
std::unique_ptr<Rasterizer> MakeUnculled(RasterOptions o) {
  o.cull_back_faces = false;
  return MakeRasterizer(o);
}

struct Difference {
  int ids_or_depth = 0;   // pixels whose instance id or depth bytes differ
  int rgb_elsewhere = 0;  // pixels with the same id and depth but another colour (shadows)
  int occlusion_px = 0;   // largest |unoccluded pixel count| difference over the items
};

Difference Compare(const RasterFrame& a, const RasterFrame& b) {
  Difference d;
  for (size_t i = 0; i < a.instance.size(); ++i) {
    if (a.instance[i] != b.instance[i] || std::memcmp(&a.depth[i], &b.depth[i], sizeof(float)) != 0) {
      ++d.ids_or_depth;
    } else if (std::memcmp(&a.rgb[3 * i], &b.rgb[3 * i], 3) != 0) {
      ++d.rgb_elsewhere;
    }
  }
  for (const VisibleObject& o : a.items)
    if (const VisibleObject* p = raster_test::FindObject(b.items, o.name))
      d.occlusion_px = std::max(d.occlusion_px, std::abs(o.unoccluded_pixel_count - p->unoccluded_pixel_count));
  return d;
}

// Downscaled PTZ intrinsics (raster_test::Scaled): the culling rule does not depend on the
// resolution (640 x 360 keeps the 88 renders fast).
constexpr double kScale = 1.0 / 3.0;

// Measured (640x360, 44 views): at most 7 pixels of ids/depth per view (seams where a skin
// meets another part: a back face of a nacelle or a tyre showed through a sub-pixel gap, or
// won a depth tie at its own silhouette), at most 36 more pixels of colour (shadows through
// such seams, mostly the hangar's key light), at most 2 pixels of an item's unoccluded
// coverage. The bounds leave room for model changes; a skin wound inwards changes most of a
// view (the belly flipped: 121686 pixels of the first one).
constexpr int kMaxIdsOrDepthPx = 20;
constexpr int kMaxRgbElsewherePx = 100;
constexpr int kMaxOcclusionPx = 6;

TEST(RasterCulling, CatalogViewsAgreeWithTheUnculledRender) {
  const Aircraft ac = BuildA320();
  RasterOptions o;
  // Full detail: this isolates the culling rule (the levels of detail are bounded against full
  // detail, both culled, in raster_lod_test.cc). With both on, seams between simplified parts
  // let through a few more shadow pixels: at most 136 here, P6 engine_left.
  o.lod_max_error_px = 0;
  auto culled = MakeRasterizer(o);
  auto unculled = MakeUnculled(o);
  Difference worst;
  raster_test::ForEachCatalogViewPair(ac, kScale, culled.get(), unculled.get(),
                                      [&](const View&, const RasterFrame& a, const RasterFrame& b) {
    ASSERT_EQ(a.items.size(), b.items.size());
    const Difference d = Compare(a, b);
    EXPECT_LE(d.ids_or_depth, kMaxIdsOrDepthPx);
    EXPECT_LE(d.rgb_elsewhere, kMaxRgbElsewherePx);
    EXPECT_LE(d.occlusion_px, kMaxOcclusionPx);
    worst.ids_or_depth = std::max(worst.ids_or_depth, d.ids_or_depth);
    worst.rgb_elsewhere = std::max(worst.rgb_elsewhere, d.rgb_elsewhere);
    worst.occlusion_px = std::max(worst.occlusion_px, d.occlusion_px);
  });
  std::printf("culled vs unculled, worst view: ids/depth %d px, colour elsewhere %d px, occlusion %d px\n",
              worst.ids_or_depth, worst.rgb_elsewhere, worst.occlusion_px);
}

// One quad at x = 5 facing +X (away from a camera at the origin looking along +X), under a
// part name; returns its pixel count with culling on or off.
int PixelsOfSheetSeenFromBehind(const std::string& part_name, bool cull) {
  Model m;
  Part& p = m.AddPart(part_name, "paint_white");
  const Eigen::Vector3d n(1, 0, 0);
  p.mesh.AddVertex({5, -1, 0.5}, n);
  p.mesh.AddVertex({5, 1, 0.5}, n);
  p.mesh.AddVertex({5, 1, 2.5}, n);
  p.mesh.AddVertex({5, -1, 2.5}, n);
  p.mesh.AddTriangle(0, 1, 2);  // counter-clockwise seen from +X
  p.mesh.AddTriangle(0, 2, 3);
  RasterEnvironment env;
  env.clutter_density = 0;
  env.draw_ground = false;
  auto r = cull ? MakeRasterizer() : MakeUnculled({});
  r->SetModel(m);
  r->SetEnvironment(env);
  const RasterFrame f = r->Render(raster_test::SmallCamera(), LookAt({0, 0, 1.5}, {5, 0, 1.5}));
  int n_px = 0;
  for (uint16_t id : f.instance) n_px += id == 1;
  return n_px;
}

TEST(RasterCulling, OuterSkinsLoseTheirBackFacesTwoSidedPartsKeepThem) {
  // The quad covers ~220 x 220 px of the 640 x 360 frame.
  constexpr int kVisiblePx = 20000;
  EXPECT_GT(PixelsOfSheetSeenFromBehind("fuselage/skin", false), kVisiblePx);
  EXPECT_EQ(PixelsOfSheetSeenFromBehind("fuselage/skin", true), 0);
  EXPECT_EQ(PixelsOfSheetSeenFromBehind("tyre_main_left_outer/tyre", true), 0);
  // Single sheets seen from both sides (door panels, fan blades, flags) are never culled.
  EXPECT_GT(PixelsOfSheetSeenFromBehind("door_1l/panel", true), kVisiblePx);
  EXPECT_GT(PixelsOfSheetSeenFromBehind("engine_left/fan", true), kVisiblePx);
  EXPECT_GT(PixelsOfSheetSeenFromBehind("static_port_left_fwd/flag", true), kVisiblePx);
}

TEST(RasterCulling, ClosedPartsRenderTheSameBytes) {
  // A closed box hides its own back faces: culling them changes no byte, shadows included.
  Model m;
  Part& box = m.AddPart("crate", "paint_white", "crate");
  AddBox(&box.mesh, {0.8, 1.1, 0.6}, raster_test::At(9.0, 0.7, 1.6));
  RasterEnvironment env;
  env.clutter_density = 0;
  const Eigen::Isometry3d X_AC = LookAt({2.0, -3.0, 2.5}, {9.0, 0.7, 1.6});
  RasterFrame f[2];
  for (int cull = 0; cull < 2; ++cull) {
    auto r = cull ? MakeRasterizer() : MakeUnculled({});
    r->SetModel(m);
    r->SetEnvironment(env);
    f[cull] = r->Render(raster_test::SmallCamera(), X_AC);
  }
  ASSERT_GT(raster_test::FindObject(f[1].items, "crate")->pixel_count, 1000);
  EXPECT_TRUE(f[0].rgb == f[1].rgb);
  EXPECT_TRUE(f[0].instance == f[1].instance);
  EXPECT_EQ(std::memcmp(f[0].depth.data(), f[1].depth.data(), f[0].depth.size() * sizeof(float)), 0);
  EXPECT_EQ(raster_test::FindObject(f[0].items, "crate")->unoccluded_pixel_count,
            raster_test::FindObject(f[1].items, "crate")->unoccluded_pixel_count);
}

}  // namespace
}  // namespace preflight
