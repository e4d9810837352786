// The airframe skin's weathering (render/raster/shaders.cc FuselageSkin): the grime its value
// noise draws on a rendered fuselage keeps its statistics (a guard for any change of the noise,
// e.g. baking it into textures), and a door's weathering does not depend on which other doors
// the rasterizer passed the shader for the view. Frames are written to build/test_pictures/raster_skin_*.png when a test fails
// for inspection.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "render/raster/shaders.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

using raster_test::At;
using raster_test::Dump;
using raster_test::LookAt;
using raster_test::Luma;

// A 30 m cylinder of the A320 section (axis Z 3.9 m, radius 2 m, along X from 0 to 30 m) named
// like the real skin, so the procedural skin of render/raster/shaders.cc applies to it, or not
// ("plain_cylinder": the same geometry and paint without skin detail).
constexpr double kAxisZ = 3.9, kRadius = 2.0;
Model SkinCylinder(const std::string& name) {
  Model m;
  Part& p = m.AddPart(name, "paint_white");
  AddCylinder(&p.mesh, kRadius, 30.0, 720, At(0, 0, kAxisZ), false);
  return m;
}

RasterEnvironment SkinEnvironment() {
  RasterEnvironment env;
  env.clutter_density = 0;
  env.sky = RasterSky::kOvercast;  // soft light: the grime is not lost in highlights or shade
  env.exposure = 0.8;
  return env;
}

Eigen::Vector3d PointAt(const RasterFrame& f, const CameraIntrinsics& k, const Eigen::Isometry3d& X_AC, size_t i) {
  const Eigen::Vector3d ray = k.Ray(Eigen::Vector2d(double(i % f.width), double(i / f.width)));
  return X_AC * (ray * (f.depth[i] / ray.z()));
}

// Grime statistics of a band of the skin between cos(phi) = lo and hi (phi from the crown):
// the skin's luma over the plain paint's luma per pixel (the lighting cancels; what remains is
// the skin detail's albedo factor through the tone curve), averaged over 8 x 8 pixel blocks (the
// 8-bit quantization would otherwise swamp the fine grime), with the panel joints and their
// rivet rows left out. `mean` is the pixels' mean ratio; `std_in_panel` the standard deviation of
// the block means about their panel's mean (the +-3 % per-panel tint is not grime).
struct GrimeStats {
  int n = 0, blocks = 0;
  double mean = 0, std_in_panel = 0;
};
GrimeStats Grime(const RasterFrame& skin, const RasterFrame& plain, const CameraIntrinsics& k,
                 const Eigen::Isometry3d& X_AC, double lo, double hi) {
  using raster_internal::kFrameOriginX;
  using raster_internal::kFramePitchM;
  using raster_internal::kFramesPerPanel;
  const double kLap[4] = {0.47, 1.08, 1.66, 2.28};  // lap joint angles |phi| (shaders.cc)
  const double panel = kFramesPerPanel * kFramePitchM;
  struct Acc {
    double s = 0;
    int n = 0;
  };
  std::map<std::pair<int, int>, std::map<int, Acc>> panels;  // panel -> block -> ratio sum
  GrimeStats g;
  for (size_t i = 0; i < skin.instance.size(); ++i) {
    if (skin.instance[i] != 1 || plain.instance[i] != 1) continue;
    const Eigen::Vector3d p = PointAt(skin, k, X_AC, i);
    const double cphi = (p.z() - kAxisZ) / std::hypot(p.y(), p.z() - kAxisZ);
    if (cphi < lo || cphi > hi) continue;
    const double xf = p.x() - kFrameOriginX;
    const double dbutt = xf - panel * std::floor(xf / panel + 0.5);
    const double a = std::acos(std::clamp(cphi, -1.0, 1.0));
    bool near_joint = std::abs(dbutt) < 0.03;
    int sector = 0;
    for (double l : kLap) {
      near_joint = near_joint || std::abs(a - l) * kRadius < 0.03;
      sector += a > l ? 1 : 0;
    }
    if (p.y() < 0) sector = -sector - 1;  // port side (shaders.cc FuselageSkin)
    const double ref = Luma(plain, i);
    if (near_joint || ref < 20) continue;
    const double r = Luma(skin, i) / ref;
    const int block = static_cast<int>((i / skin.width) / 8 * 1000 + (i % skin.width) / 8);
    Acc& acc = panels[{static_cast<int>(std::floor(xf / panel)), sector}][block];
    acc.s += r, ++acc.n;
    g.mean += r, ++g.n;
  }
  if (g.n > 0) g.mean /= g.n;
  double var = 0;
  for (const auto& [key, blocks] : panels) {
    std::vector<double> means;
    for (const auto& [b, acc] : blocks)
      if (acc.n >= 48) means.push_back(acc.s / acc.n);  // (a block cut by a joint or the band edge: left out)
    if (means.size() < 20) continue;  // a sliver of a panel at the image edge says little
    double m = 0;
    for (double v : means) m += v;
    m /= means.size();
    for (double v : means) var += (v - m) * (v - m);
    g.blocks += static_cast<int>(means.size());
  }
  if (g.blocks > 0) g.std_in_panel = std::sqrt(var / g.blocks);
  return g;
}

TEST(RasterSkinNoise, GrimeOnTheFuselageKeepsItsMeanAndContrast) {
  const CameraIntrinsics k = raster_test::SmallCamera();
  auto skin = MakeRasterizer(), plain = MakeRasterizer();
  skin->SetModel(SkinCylinder("fuselage/skin"));
  plain->SetModel(SkinCylinder("plain_cylinder"));
  skin->SetEnvironment(SkinEnvironment());
  plain->SetEnvironment(SkinEnvironment());
  // Mid side (no belly grime: cos(phi) > -0.15) and lower side (belly grime and streaks), pooled
  // over eight views along both sides (one view holds only a few grime cells: 1.3 m fBm, 5 m
  // streaks). Each 6 m from the side, looking up at the lower half: ~1 cm per pixel (rivets
  // faded out, grime and streaks resolved).
  GrimeStats mid, low;
  double mid_var = 0, low_var = 0;
  for (double side : {-1.0, 1.0}) {
    for (double x : {6.0, 12.0, 18.0, 24.0}) {
      const Eigen::Isometry3d X_AC = LookAt({x, 6 * side, 1.4}, {x, 0, 3.2});
      const RasterFrame fs = skin->Render(k, X_AC), fp = plain->Render(k, X_AC);
      if (x == 12.0 && side < 0) {
        Dump(fs, "raster_skin_noise");
        Dump(fp, "raster_skin_noise_plain");
      }
      for (auto [band, var, lo, hi] :
           {std::tuple{&mid, &mid_var, -0.1, 0.4}, std::tuple{&low, &low_var, -0.95, -0.6}}) {
        const GrimeStats g = Grime(fs, fp, k, X_AC, lo, hi);
        band->mean += g.mean * g.n;
        band->n += g.n;
        *var += g.std_in_panel * g.std_in_panel * g.blocks;
        band->blocks += g.blocks;
      }
    }
  }
  ASSERT_GT(mid.n, 40000);
  ASSERT_GT(low.n, 40000);
  ASSERT_GT(mid.blocks, 600);
  ASSERT_GT(low.blocks, 600);
  mid.mean /= mid.n, low.mean /= low.n;
  mid.std_in_panel = std::sqrt(mid_var / mid.blocks), low.std_in_panel = std::sqrt(low_var / low.blocks);
  std::printf("mid: n %d blocks %d mean %.4f std %.4f; low: n %d blocks %d mean %.4f std %.4f\n", mid.n,
              mid.blocks, mid.mean, mid.std_in_panel, low.n, low.blocks, low.mean, low.std_in_panel);
  // Bands around the value noise's numbers (measured: mid mean 0.9990, std 0.0016; low mean
  // 0.9424, std 0.0256), wide enough for another pattern with the same statistics: these views
  // hold few grime cells, and a noise baked into tiling textures (same mean, contrast and
  // scale; not kept, it was slower on llvmpipe) moved the low mean over 0.930..0.946 and its std
  // over 0.022..0.029 as its streaks were shifted by a few cells. Out of band (measured, the
  // noise lookups replaced by constants): all 0 (mid mean 1.007, low mean 0.991), all 1 (0.990,
  // 0.848), the noise's mean (mid std 0.0009, low std 0.006).
  EXPECT_GT(mid.mean, 0.995);
  EXPECT_LT(mid.mean, 1.003);
  EXPECT_GT(mid.std_in_panel, 0.0012);
  EXPECT_LT(mid.std_in_panel, 0.0024);
  EXPECT_GT(low.mean, 0.925);
  EXPECT_LT(low.mean, 0.960);
  EXPECT_GT(low.std_in_panel, 0.018);
  EXPECT_LT(low.std_in_panel, 0.034);
}

// The skin cylinder with two passenger doors on the port side (panels named like the A320's,
// so render/raster/shaders.cc ComputeSkinLayout finds them): door 1 at X 5-5.8 m, door 2 at
// X 12-12.8 m, sills at Z 3.4 m.
constexpr double kDoor2HiX = 12.8, kDoorLoZ = 3.4;
Model SkinCylinderWithDoors() {
  Model m = SkinCylinder("fuselage/skin");
  for (const auto& [name, x] : {std::pair{"door_1l/panel", 5.4}, std::pair{"door_2l/panel", 12.4}})
    AddBox(&m.AddPart(name, "paint_white", "door").mesh, {0.4, 0.02, 0.9}, At(x, -kRadius + 0.01, kDoorLoZ + 0.9));
  return m;
}

TEST(RasterSkinNoise, DoorWeatheringDoesNotDependOnWhatElseIsInView) {
  // The rasterizer passes the shader only the doors whose weathering reaches into the view
  // (osmesa_rasterizer.cc CullSkinDoors). Each view A below is compared with B, A widened to the
  // left by 2000 columns (the same rays for A's pixels), which takes in door 1 and door 2's
  // panel: A's pixels must come out the same. View 0, 0.6 m from the skin beside door 2's
  // placards (X 12.9-13.2 m, Z 4.35-4.4 m), does not reach door 1's weathering (X < 10.3 m): the
  // placards are seeded by the door, not by its place in the list of doors in view. View 1
  // looks at the streaks 2 m aft of door 2's sill (Z ~3.1 m), narrowly, not at the door itself:
  // the door's weathering reaches 4.5 m aft of it.
  RasterEnvironment env;
  env.clutter_density = 0;
  env.sun_elevation_rad = -1;  // no sun: the view-fitted shadow cascade differs between A and B
  constexpr int kWiden = 2000;
  auto r = MakeRasterizer();
  r->SetModel(SkinCylinderWithDoors());
  r->SetEnvironment(env);
  const Eigen::Isometry3d views[2] = {LookAt({13.2, -2.6, 4.3}, {13.2, 0, 4.3}),
                                      LookAt({14.8, -2.6, 3.1}, {14.8, 0, 3.1})};
  for (int view = 0; view < 2; ++view) {
    const Eigen::Isometry3d& X_AC = views[view];
    CameraIntrinsics ka = raster_test::SmallCamera();
    if (view == 1) ka.fx = ka.fy = 1500;  // +-12 deg: the frustum stays clear of door 2's panel
    CameraIntrinsics kb = ka;
    kb.width += kWiden;
    kb.cx += kWiden;
    const RasterFrame a = r->Render(ka, X_AC);
    const RasterFrame b = r->Render(kb, X_AC);
    Dump(a, "raster_skin_doors_" + std::to_string(view));
    int placard = 0, differ = 0, differ_much = 0;
    for (int v = 0; v < a.height; ++v)
      for (int u = 0; u < a.width; ++u) {
        const size_t i = static_cast<size_t>(v) * a.width + u, j = static_cast<size_t>(v) * b.width + u + kWiden;
        const Eigen::Vector3d p = PointAt(a, ka, X_AC, i);
        // Placard bars: albedo 0.06 against white paint, in their region.
        if (a.instance[i] == 1 && p.x() > kDoor2HiX + 0.1 && p.x() < kDoor2HiX + 0.42 &&
            p.z() > kDoorLoZ + 0.95 && p.z() < kDoorLoZ + 0.995 && Luma(a, i) < 60)
          ++placard;
        int d = a.instance[i] != b.instance[j] ? 255 : 0;
        for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(a.rgb[3 * i + c]) - int(b.rgb[3 * j + c])));
        differ += d > 0;
        differ_much += d > 2;
      }
    if (view == 0) {
      EXPECT_GT(placard, 200);
    }
    // Same, but for rounding: the two cameras' pixel rays are equal only up to float rounding
    // (measured: <= 5 pixels 1 level apart, at joint and rivet edges). Placards drawn from
    // another seed, or door 2's streaks missing, change hundreds of pixels by tens of levels.
    EXPECT_EQ(differ_much, 0) << "view " << view << ", of " << a.width * a.height << " pixels";
    EXPECT_LT(differ, 50) << "view " << view << ", of " << a.width * a.height << " pixels";
  }
  // Nor on what was drawn before: a fresh rasterizer that first rendered a view without any
  // door's reach (another specialization of the fuselage shader) draws view 0 alike.
  auto fresh = MakeRasterizer();
  fresh->SetModel(SkinCylinderWithDoors());
  fresh->SetEnvironment(env);
  const CameraIntrinsics k = raster_test::SmallCamera();
  fresh->Render(k, LookAt({28, -2.6, 4.3}, {28, 0, 4.3}));
  EXPECT_TRUE(fresh->Render(k, views[0]).rgb == r->Render(k, views[0]).rgb);
}

// The fuselage is shaded per chunk with only the skin features that reach it
// (RasterOptions::skin_feature_variants): a region test too tight would drop a door streak, a
// placard, a drain plume, the APU soot or the rivets near the camera from some chunk. Every
// catalog view (tarmac and hangar), a close look at the nose (rivets), the tail cone (soot) and
// the belly behind the gear (plumes) must be the same bytes as with the whole skin shader.
TEST(RasterSkinNoise, FeatureVariantsDrawTheSameImageAsTheWholeSkin) {
  const Aircraft ac = BuildA320();
  RasterOptions split_options, whole_options;
  whole_options.skin_feature_variants = false;
  split_options.compute_occlusion = whole_options.compute_occlusion = false;
  // (The skin's baked shadow is read through the feature variants only; its own test is
  // raster_ground_shadow_test.cc.)
  split_options.bake_sun_shadows = whole_options.bake_sun_shadows = false;
  auto split = MakeRasterizer(split_options);
  auto whole = MakeRasterizer(whole_options);
  int views = 0;
  raster_test::ForEachCatalogViewPair(ac, 1.0 / 3.0, split.get(), whole.get(),
                                      [&](const raster_test::View&, const RasterFrame& a, const RasterFrame& b) {
    EXPECT_TRUE(a.rgb == b.rgb);
    ++views;
  });
  EXPECT_GT(views, 30);
  RasterEnvironment env;
  for (Rasterizer* r : {split.get(), whole.get()}) r->SetEnvironment(env);
  const CameraIntrinsics k = raster_test::SmallCamera();
  const std::vector<std::pair<const char*, Eigen::Isometry3d>> close = {
      {"forward fuselage side at 0.9 m (rivets)", LookAt({6.0, -2.9, 3.2}, {6.0, 0.0, 3.2})},
      {"tail cone (APU soot)", LookAt({30.0, -6.0, 4.0}, {37.0, 0.0, 4.6})},
      {"belly behind the nose gear (drain plume)", LookAt({8.0, -4.0, 0.6}, {13.0, 0.0, 2.0})},
      {"aft belly (drain plume)", LookAt({20.0, -4.5, 0.6}, {26.0, 0.0, 2.2})},
  };
  for (size_t i = 0; i < close.size(); ++i) {
    SCOPED_TRACE(close[i].first);
    const RasterFrame a = split->Render(k, close[i].second), b = whole->Render(k, close[i].second);
    Dump(a, "raster_skin_features_" + std::to_string(i));
    EXPECT_TRUE(a.rgb == b.rgb);
  }
}

}  // namespace
}  // namespace preflight
