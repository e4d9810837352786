// The baked ground shadow (osmesa_rasterizer.cc BakeGroundShadow, RasterOptions::
// bake_ground_shadow; issue 4): where the global shadow map is the only cascade (wide views),
// the ground reads the sun's visibility from a per-texel bake of the map instead of doing the
// PCF lookups per pixel. A user relies on the shadows on the ground being those of the
// per-pixel lookup (same place, same softness: the inspectors see shadow edges as lines), on
// nothing else in the image changing, and on zoomed views (detail cascade) being untouched.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

RasterFrame RenderA320(const Aircraft& ac, bool bake, const RasterEnvironment& env, const CameraIntrinsics& k,
                       const Eigen::Isometry3d& X_AC) {
  RasterOptions o;
  o.bake_sun_shadows = bake;
  o.compute_occlusion = false;
  auto r = MakeRasterizer(o);
  r->SetModel(ac.model);
  r->SetEnvironment(env);
  return r->Render(k, X_AC);
}

struct GroundDiff {
  int ground = 0;          // ground pixels
  int changed = 0;         // ground pixels that differ at all
  double dark = 0;         // fraction of the ground below 45 % of its 99th percentile luma (per-pixel image)
  double bright = 0;       // ... above 75 % of it
  double mean_abs = 0;     // mean |difference| over the ground (max over channels, DN)
  double over3 = 0;        // fraction of the ground pixels differing by more than 3 DN
  int max_abs = 0;
  int other_changed = 0;   // pixels off the ground and the fuselage skin that differ at all
};

GroundDiff Compare(const RasterFrame& baked, const RasterFrame& direct) {
  GroundDiff d;
  std::vector<uint16_t> skin;  // baked too (the next test)
  for (const char* part : {"fuselage/skin", "fuselage/belly"})
    if (const VisibleObject* o = raster_test::FindObject(direct.parts, part)) skin.push_back(o->instance_id);
  // The ground's brightest: the 99th percentile of its luma (green).
  std::vector<int> luma;
  for (size_t i = 0; i < direct.instance.size(); ++i)
    if (direct.instance[i] == kGroundInstanceId) luma.push_back(direct.rgb[3 * i + 1]);
  if (luma.empty()) return d;
  std::sort(luma.begin(), luma.end());
  const int top = luma[luma.size() * 99 / 100];
  long sum = 0;
  int over3 = 0, dark = 0, bright = 0;
  for (size_t i = 0; i < direct.instance.size(); ++i) {
    int m = 0;
    for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(int(baked.rgb[3 * i + c]) - int(direct.rgb[3 * i + c])));
    if (direct.instance[i] != kGroundInstanceId) {
      if (std::find(skin.begin(), skin.end(), direct.instance[i]) == skin.end()) d.other_changed += m > 0;
      continue;
    }
    ++d.ground;
    dark += direct.rgb[3 * i + 1] < 0.45 * top;
    bright += direct.rgb[3 * i + 1] > 0.75 * top;
    d.changed += m > 0;
    sum += m;
    over3 += m > 3;
    d.max_abs = std::max(d.max_abs, m);
  }
  d.mean_abs = double(sum) / d.ground;
  d.over3 = double(over3) / d.ground;
  d.dark = double(dark) / d.ground;
  d.bright = double(bright) / d.ground;
  return d;
}

// Measured (640x360, the raster bench's wide view, 71886 ground pixels): clear day 590 pixels
// differ, by 0.018 DN on average over the ground, 0.12 % by more than 3 DN, at most 10 DN (the
// shadow edges: the bake's bilinear filtering widens the PCF penumbra by about a texel);
// overcast (soft 3x3 kernel) 90 pixels, at most 1 DN. A bake shifted by one texel (1.3 cm) or
// with the wrong depth would put whole penumbrae (tens of DN) off.
TEST(RasterGroundShadow, BakedShadowMatchesThePerPixelLookupInWideViews) {
  const Aircraft ac = BuildA320();
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d X_AC = raster_test::LookAt({-3.0, -9.0, 1.4}, {10.0, 0.0, 3.0});
  for (RasterSky sky : {RasterSky::kClear, RasterSky::kOvercast}) {
    SCOPED_TRACE(sky == RasterSky::kClear ? "clear" : "overcast");
    RasterEnvironment env;
    env.sky = sky;
    const RasterFrame baked = RenderA320(ac, true, env, k, X_AC);
    const RasterFrame direct = RenderA320(ac, false, env, k, X_AC);
    if (sky == RasterSky::kClear) raster_test::Dump(baked, "raster_ground_shadow_wide");
    const GroundDiff d = Compare(baked, direct);
    std::printf("%s: %d ground px (%.0f %% dark, %.0f %% bright); baked vs per-pixel: %d px differ, mean %.3f DN, "
                "> 3 DN %.2f %%, max %d DN; other pixels changed: %d\n",
                sky == RasterSky::kClear ? "clear" : "overcast", d.ground, 100 * d.dark, 100 * d.bright, d.changed,
                d.mean_abs, 100 * d.over3, d.max_abs, d.other_changed);
    ASSERT_GT(d.ground, 30000);
    EXPECT_GT(d.changed, 20) << "the bake is not in use";
    EXPECT_LT(d.mean_abs, 0.2);
    EXPECT_LT(d.over3, 0.01);
    EXPECT_LE(d.max_abs, 16);
    EXPECT_EQ(d.other_changed, 0);
  }
}

// The same for the fuselage skin (fuselage/skin, fuselage/belly), baked over its (x, angle)
// chart: both sides of the aircraft, the sun on the right, so the right side is lit with the
// wing's and the tail's shadows on it. Measured (640x360): at most 0.20 % of the skin pixels
// differ by more than 3 DN, 0.02 DN on average; the largest, 40 DN, on a few pixels of the
// pitot probes' small shadows on the nose, which the chart's 9 x 12 mm texels blur. Before the
// chart was restricted to where it does not fold, the upswept tail cone's end read another skin
// point's shadow: 99 DN over a 20-pixel patch.
TEST(RasterGroundShadow, BakedSkinShadowMatchesThePerPixelLookupInWideViews) {
  const Aircraft ac = BuildA320();
  const CameraIntrinsics k = raster_test::SmallCamera();
  const std::vector<std::pair<const char*, Eigen::Isometry3d>> views = {
      {"left, nose", raster_test::LookAt({-3.0, -9.0, 1.4}, {10.0, 0.0, 3.0})},
      {"right, nose", raster_test::LookAt({-3.0, 9.0, 1.4}, {10.0, 0.0, 3.0})},
      {"right, wing root from 25 m", raster_test::LookAt({5.0, 25.0, 1.4}, {15.0, 0.0, 3.0})},
      {"right, tail from 25 m", raster_test::LookAt({20.0, 25.0, 1.4}, {32.0, 0.0, 4.0})},
  };
  RasterEnvironment env;
  int lit_views = 0;
  for (const auto& [name, X_AC] : views) {
    SCOPED_TRACE(name);
    const RasterFrame baked = RenderA320(ac, true, env, k, X_AC);
    const RasterFrame direct = RenderA320(ac, false, env, k, X_AC);
    std::vector<uint16_t> skin;
    for (const char* part : {"fuselage/skin", "fuselage/belly"})
      if (const VisibleObject* o = raster_test::FindObject(direct.parts, part)) skin.push_back(o->instance_id);
    int n = 0, changed = 0, over3 = 0, max_abs = 0, bright = 0;
    long sum = 0;
    for (size_t i = 0; i < direct.instance.size(); ++i) {
      if (std::find(skin.begin(), skin.end(), direct.instance[i]) == skin.end()) continue;
      int m = 0;
      for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(int(baked.rgb[3 * i + c]) - int(direct.rgb[3 * i + c])));
      ++n;
      changed += m > 0;
      over3 += m > 3;
      sum += m;
      max_abs = std::max(max_abs, m);
      bright += direct.rgb[3 * i + 1] > 200;
    }
    std::printf("%s: %d skin px (%d bright); baked vs per-pixel: %d differ, mean %.3f DN, > 3 DN %.2f %%, max %d DN\n",
                name, n, bright, changed, double(sum) / std::max(n, 1), 100.0 * over3 / std::max(n, 1), max_abs);
    ASSERT_GT(n, 20000);
    lit_views += bright > 2000;
    EXPECT_LT(double(sum) / n, 0.3);
    EXPECT_LT(double(over3) / n, 0.01);
    EXPECT_LE(max_abs, 48);
  }
  EXPECT_GE(lit_views, 2) << "the views must see sunlit skin";
}

// A zoomed view near the aircraft fits a detail cascade: the ground keeps the per-pixel lookup
// in both cascades, so the image is the same bytes with or without the bake.
TEST(RasterGroundShadow, ZoomedViewsWithTheDetailCascadeAreUnchanged) {
  const Aircraft ac = BuildA320();
  CameraIntrinsics k = raster_test::SmallCamera();
  k.fx = k.fy = 2400;  // ~15 deg: the detail cascade's texels are far finer than the global map's
  // The left main gear's tyres and their shadows on the ground from P7, 5 m ahead.
  const Eigen::Isometry3d X_AC = raster_test::LookAt({12.7, -4.6, 1.3}, {17.7, -4.6, 0.2});
  RasterEnvironment env;
  const RasterFrame baked = RenderA320(ac, true, env, k, X_AC);
  const RasterFrame direct = RenderA320(ac, false, env, k, X_AC);
  raster_test::Dump(baked, "raster_ground_shadow_zoomed");
  const GroundDiff d = Compare(baked, direct);
  std::printf("zoomed: %d ground px (%.0f %% dark, %.0f %% bright)\n", d.ground, 100 * d.dark, 100 * d.bright);
  ASSERT_GT(d.ground, 20000);
  // Both shadow and sun on the ground (a shadow edge crosses it), so a bake in use would show.
  EXPECT_GT(d.dark, 0.3);
  EXPECT_GT(d.bright, 0.03);
  EXPECT_TRUE(baked.rgb == direct.rgb);
}

}  // namespace
}  // namespace preflight
