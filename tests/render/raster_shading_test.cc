// Shading of the rasterizer: shadows, visible state changes, materials, lighting conditions,
// environment clutter. A failing test writes its frames to build/test_pictures/raster_*.png.
#include <gtest/gtest.h>

#include <cmath>

#include "assets/a320.h"
#include "render/raster/environment.h"
#include "sim/error.h"
#include "render/raster/rasterizer.h"
#include "render/raster/shaders.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

using raster_test::At;
using raster_test::Dump;
using raster_test::LookAt;
using raster_test::Luma;

// Point in A seen at output pixel i (from the GT depth and the camera ray).
Eigen::Vector3d PointAt(const RasterFrame& f, const CameraIntrinsics& k, const Eigen::Isometry3d& X_AC, size_t i) {
  const Eigen::Vector3d ray = k.Ray(Eigen::Vector2d(double(i % f.width), double(i / f.width)));
  return X_AC * (ray * (f.depth[i] / ray.z()));
}

// The slab scenes of the two sun tests: a 2 x 2 m slab 3 m above the ground at X 12, sun 60 deg
// up from +X, seen from the port side above.
constexpr double kSlabSunElevation = 60 * kDegToRad;
const Eigen::Isometry3d kSlabView = LookAt({2, -6, 6}, {11, 0, 0});
Model SlabModel() {
  Model m;
  AddBox(&m.AddPart("slab", "paint_white").mesh, {1.0, 1.0, 0.05}, At(12, 0, 3));
  return m;
}
RasterFrame RenderInSun(const Model& m, const char* dump) {
  RasterEnvironment env;
  env.clutter_density = 0;
  env.sun_elevation_rad = kSlabSunElevation;
  env.sun_azimuth_rad = 0;
  auto r = MakeRasterizer();
  r->SetModel(m);
  r->SetEnvironment(env);
  const RasterFrame f = r->Render(raster_test::SmallCamera(), kSlabView);
  Dump(f, dump);
  return f;
}

TEST(RasterShading, OccluderShadowDarkensPredictedGroundRegion) {
  // A 2 x 2 m slab 3 m above the ground; sun 60 deg up from +X: the shadow is the slab shifted
  // by -3 / tan(60 deg) along X.
  const Eigen::Vector3d c(12, 0, 3);  // the slab's centre
  const RasterFrame f = RenderInSun(SlabModel(), "raster_shadow");
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d& X_AC = kSlabView;
  const double shift = -c.z() / std::tan(kSlabSunElevation);
  const Eigen::Vector2d sc(c.x() + shift, c.y());
  double in_sum = 0, out_sum = 0;
  int in_n = 0, out_n = 0;
  for (size_t i = 0; i < f.instance.size(); ++i) {
    if (f.instance[i] != kGroundInstanceId) continue;
    const Eigen::Vector3d p = PointAt(f, k, X_AC, i);
    const double dx = std::abs(p.x() - sc.x()), dy = std::abs(p.y() - sc.y());
    // Margins: PCF penumbra + texel size (~2 cm), well inside 0.2 m.
    if (dx < 0.8 && dy < 0.8) {
      in_sum += Luma(f, i);
      ++in_n;
    } else if (std::max(dx, dy) > 1.3 && std::max(dx, dy) < 2.5) {
      out_sum += Luma(f, i);
      ++out_n;
    }
  }
  ASSERT_GT(in_n, 500);
  ASSERT_GT(out_n, 500);
  const double in_mean = in_sum / in_n, out_mean = out_sum / out_n;
  // Clear day: sun ~4x the sky ambient on the ground, so a real shadow is far below 0.6.
  EXPECT_LT(in_mean, 0.6 * out_mean) << "in " << in_mean << " out " << out_mean;
}

TEST(RasterShading, SunFacingFaceOfAShadowCasterIsLit) {
  // The slab of the test above casts a shadow, and its own top faces the sun: it must be lit,
  // not shadowed by itself. A second slab 2 m lower lies in the first one's shadow: same
  // material, orientation and sky, no sun. (The shadow pass once used the camera's depth
  // convention, which left every caster in its own shadow: both tops read the same.)
  Model m = SlabModel();
  const double shift = 2.0 / std::tan(kSlabSunElevation);  // the shadow's offset 2 m lower
  AddBox(&m.AddPart("low_slab", "paint_white").mesh, {0.3, 0.3, 0.05}, At(12 - shift, 0, 1));
  const RasterFrame f = RenderInSun(m, "raster_caster_lit");
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d& X_AC = kSlabView;
  double sum[2] = {0, 0};
  int n[2] = {0, 0};
  for (size_t i = 0; i < f.instance.size(); ++i) {
    const int id = f.instance[i];
    if (id != 1 && id != 2) continue;
    if (PointAt(f, k, X_AC, i).z() < (id == 1 ? 3.04 : 1.04)) continue;  // top faces only
    sum[id - 1] += Luma(f, i);
    ++n[id - 1];
  }
  ASSERT_GT(n[0], 300);
  ASSERT_GT(n[1], 100);
  const double lit = sum[0] / n[0], shaded = sum[1] / n[1];
  // Sun at 60 deg on white paint: ~4x the sky's irradiance, ~1.5x after the tone curve, which
  // compresses the highlights (self-shadowed, both tops read within 2 %).
  EXPECT_GT(lit, 1.3 * shaded) << "lit " << lit << " shaded " << shaded;
}

TEST(RasterShading, FanInsideTheInletIsDarkerThanTheWingPaint) {
  // Thesis §3.6.4: the fan is seen deep in the inlet, in its shade; only the sky straight ahead
  // reaches it through the throat. (Without inlet occlusion the blades mirrored the open sky
  // and read brighter than the white cowl.)
  const Aircraft ac = BuildA320();
  const PtzCameraConfig cam = BuiltinPtzCamera();
  const Checkpoint& cp = ac.catalog.GetCheckpoint("P6");
  const CatalogItem& it = ac.catalog.Item("engine_left");
  const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
  const PtzState st = Command(cam, BlindPoint(cam, X_AR, it.p_AI, it.zoom), nullptr).state;
  const CameraIntrinsics k = raster_test::Scaled(cam.IntrinsicsAt(st.zoom), 0.5);
  RasterEnvironment env;
  env.clutter_density = 0;
  auto r = MakeRasterizer();
  r->SetModel(ac.model);
  r->SetEnvironment(env);
  const RasterFrame f = r->Render(k, X_AC(cam, X_AR, st));
  Dump(f, "raster_fan");
  auto mean_of = [&](const std::string& part) {
    const auto id = static_cast<uint16_t>(ac.model.FindPart(part) - ac.model.parts.data() + 1);  // part index + 1
    double s = 0;
    int n = 0;
    for (size_t i = 0; i < f.instance.size(); ++i)
      if (f.instance[i] == id) s += Luma(f, i), ++n;
    EXPECT_GT(n, 2000) << part;
    return s / std::max(n, 1);
  };
  // (The wing's white paint is the reference in this view; the cowl hides behind the lip.)
  const double fan = mean_of("engine_left/fan"), wing = mean_of("wing_left");
  EXPECT_LT(fan, 0.5 * wing) << "fan " << fan << " wing " << wing;
}

TEST(RasterShading, OpenDoorDiffersFromClosedInsideItsMask) {
  RasterEnvironment env;
  env.clutter_density = 0;
  env.sun_elevation_rad = 35 * kDegToRad;
  env.sun_azimuth_rad = M_PI + 0.6;  // sun behind the camera, to the side: the door shadows the bay
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d X_AC = LookAt({3.2, -0.8, 1.4}, {6.0, 0.0, 1.5});
  auto r = MakeRasterizer();
  r->SetEnvironment(env);
  r->SetModel(raster_test::DoorScene(0.0));
  const RasterFrame closed = r->Render(k, X_AC);
  r->SetModel(raster_test::DoorScene(75 * kDegToRad));
  const RasterFrame open = r->Render(k, X_AC);
  Dump(closed, "raster_door_closed");
  Dump(open, "raster_door_open");
  // Door part is index 2 -> id 3 (wall 1, cavity 2).
  double diff = 0;
  int n = 0;
  for (size_t i = 0; i < closed.instance.size(); ++i)
    if (closed.instance[i] == 3) {
      diff += std::abs(Luma(closed, i) - Luma(open, i));
      ++n;
    }
  ASSERT_GT(n, 2000);
  // Open: the dark cavity (albedo 0.04) replaces white paint (0.8): a huge luminance change.
  EXPECT_GT(diff / n, 60.0);
  const VisibleObject* bay = raster_test::FindObject(open.items, "bay");
  ASSERT_NE(bay, nullptr);
  EXPECT_GT(bay->pixel_count, n / 2);
}

TEST(RasterShading, RedMaterialChangesHueStatistics) {
  RasterEnvironment env;
  env.clutter_density = 0;
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d X_AC = LookAt({0, -2, 2}, {6, 0, 1});
  double red_fraction[2];
  for (int red = 0; red < 2; ++red) {
    Model m;
    Part& p = m.AddPart("probe_cover", red ? "cover_red" : "paint_white", "cover");
    AddCylinder(&p.mesh, 0.3, 1.2, 32, At(5.4, 0, 1.0));
    auto r = MakeRasterizer();
    r->SetModel(m);
    r->SetEnvironment(env);
    const RasterFrame f = r->Render(k, X_AC);
    Dump(f, red ? "raster_red" : "raster_white");
    int n = 0, reddish = 0;
    for (size_t i = 0; i < f.instance.size(); ++i)
      if (f.instance[i] == 1) {
        ++n;
        const int R = f.rgb[3 * i], G = f.rgb[3 * i + 1], B = f.rgb[3 * i + 2];
        reddish += (R > 1.6 * G + 10 && R > 1.6 * B + 10) ? 1 : 0;
      }
    ASSERT_GT(n, 1000);
    red_fraction[red] = double(reddish) / n;
  }
  EXPECT_LT(red_fraction[0], 0.02);
  EXPECT_GT(red_fraction[1], 0.8);
}

TEST(RasterShading, NightSpotSaturatesPaintAndDayIsBrighter) {
  Model m;
  Part& p = m.AddPart("panel", "paint_white");
  AddBox(&p.mesh, {0.1, 2, 1.5}, At(6, 0, 1.6));
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d X_AC = LookAt({0, 0, 1.5}, {6, 0, 1.5});
  auto mean_and_saturated = [&](const RasterEnvironment& env, const char* name, double* mean, double* sat) {
    auto r = MakeRasterizer();
    r->SetModel(m);
    r->SetEnvironment(env);
    const RasterFrame f = r->Render(k, X_AC);
    Dump(f, name);
    double s = 0;
    int n = 0, saturated = 0;
    for (size_t i = 0; i < f.instance.size(); ++i)
      if (f.instance[i] == 1) {
        s += Luma(f, i);
        ++n;
        saturated += f.rgb[3 * i] == 255 && f.rgb[3 * i + 1] >= 250 ? 1 : 0;
      }
    *mean = s / std::max(n, 1);
    *sat = double(saturated) / std::max(n, 1);
  };
  RasterEnvironment day;
  day.clutter_density = 0;
  day.sun_azimuth_rad = M_PI;  // sun behind the camera
  RasterEnvironment night = day;
  night.time = RasterTime::kNight;
  double day_mean, day_sat, night_mean, night_sat, spot_mean, spot_sat;
  mean_and_saturated(day, "raster_day", &day_mean, &day_sat);
  mean_and_saturated(night, "raster_night", &night_mean, &night_sat);
  SpotLight lamp;  // a lamp 1 m from the panel, like the robot's torch at a static port
  lamp.p_A = {4.9, 0.3, 1.7};
  lamp.direction_A = {1, 0, 0};
  lamp.cone_half_angle_rad = 0.35;
  lamp.intensity = 60;
  night.spots.push_back(lamp);
  mean_and_saturated(night, "raster_night_spot", &spot_mean, &spot_sat);
  EXPECT_GT(day_mean, 1.5 * night_mean);
  EXPECT_LT(night_sat, 0.001);
  EXPECT_GT(spot_sat, 0.02);  // the lamp's hot spot clips
}

TEST(RasterShading, OvercastHasSofterShadowsThanClearSky) {
  Model m;
  Part& slab = m.AddPart("slab", "paint_white");
  AddBox(&slab.mesh, {1.0, 1.0, 0.05}, At(12, 0, 3));
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d X_AC = LookAt({2, -6, 6}, {11, 0, 0});
  double contrast[2];
  for (int overcast = 0; overcast < 2; ++overcast) {
    RasterEnvironment env;
    env.clutter_density = 0;
    env.sun_elevation_rad = 60 * kDegToRad;
    env.sun_azimuth_rad = 0;
    env.sky = overcast ? RasterSky::kOvercast : RasterSky::kClear;
    auto r = MakeRasterizer();
    r->SetModel(m);
    r->SetEnvironment(env);
    const RasterFrame f = r->Render(k, X_AC);
    Dump(f, overcast ? "raster_overcast" : "raster_clear");
    double in = 0, out = 0;
    int ni = 0, no = 0;
    for (size_t i = 0; i < f.instance.size(); ++i) {
      if (f.instance[i] != kGroundInstanceId) continue;
      const Eigen::Vector3d p = PointAt(f, k, X_AC, i);
      const double d = std::max(std::abs(p.x() - (12 - 3 / std::tan(env.sun_elevation_rad))), std::abs(p.y()));
      if (d < 0.8) in += Luma(f, i), ++ni;
      if (d > 1.3 && d < 2.5) out += Luma(f, i), ++no;
    }
    contrast[overcast] = (out / no) / std::max(1e-9, in / ni);
  }
  EXPECT_GT(contrast[0], 1.8);
  EXPECT_LT(contrast[1], 0.8 * contrast[0]);
}

// A 30 m cylinder of the A320 section (axis Z 3.9 m, radius 2 m) named like the real skin, so
// the procedural panel lines / rivets / weathering of render/raster/shaders.cc apply to it.
Model SkinCylinder(const std::string& name) {
  Model m;
  Part& p = m.AddPart(name, "paint_white");
  AddCylinder(&p.mesh, 2.0, 30.0, 720, At(0, 0, 3.9), false);
  return m;
}

RasterEnvironment SkinEnvironment() {
  RasterEnvironment env;
  env.clutter_density = 0;
  env.sun_elevation_rad = 40 * kDegToRad;
  env.sun_azimuth_rad = M_PI + 0.9;  // behind the camera, port side: the skin is sunlit
  return env;
}

TEST(RasterShading, FuselagePanelJointIsDarkerThanThePanelBesideIt) {
  using raster_internal::kFrameOriginX;
  using raster_internal::kFramePitchM;
  using raster_internal::kFramesPerPanel;
  using raster_internal::kJointHalfWidthM;
  const double xj = kFrameOriginX + 4 * kFramesPerPanel * kFramePitchM;  // a butt joint station
  const CameraIntrinsics k = raster_test::SmallCamera();
  auto r = MakeRasterizer();
  r->SetModel(SkinCylinder("fuselage/skin"));
  r->SetEnvironment(SkinEnvironment());
  // 0.5 m from the port skin at Z 4.3 (between the window-belt lap joints): ~1 mm per pixel.
  const Eigen::Isometry3d X_AC = LookAt({xj + 0.02, -2.45, 4.3}, {xj, -1.95, 4.3});
  const RasterFrame f = r->Render(k, X_AC);
  Dump(f, "raster_skin_joint");
  double on = 0, off = 0;
  int n_on = 0, n_off = 0;
  for (size_t i = 0; i < f.instance.size(); ++i) {
    if (f.instance[i] != 1) continue;
    const double dx = std::abs(PointAt(f, k, X_AC, i).x() - xj);
    if (dx < 0.5 * kJointHalfWidthM) on += Luma(f, i), ++n_on;
    // Beside the joint: clear of its halo (6 mm) and rivet rows (16 mm), inside the panel.
    if (dx > 0.04 && dx < 0.2) off += Luma(f, i), ++n_off;
  }
  ASSERT_GT(n_on, 50);
  ASSERT_GT(n_off, 5000);
  // The joint is painted over: visibly (>= 10 %) darker but not a black groove (> 35 %). (In
  // full sun the tone curve's shoulder compresses the contrast: measured 12 % here, 45 % less
  // albedo at the joint's core.)
  EXPECT_LT(on / n_on, 0.90 * off / n_off) << "joint " << on / n_on << " panel " << off / n_off;
  EXPECT_GT(on / n_on, 0.35 * off / n_off);
}

TEST(RasterShading, SkinDetailFadesAtDistanceAndKeepsTheMeanColour) {
  const CameraIntrinsics k = raster_test::SmallCamera();
  // 14 m from the port side looking at the upper-mid section (the belly grime is below view):
  // ~2.5 cm per pixel, joints are 1.6 mm wide.
  const Eigen::Isometry3d X_AC = LookAt({15, -16, 4.6}, {15, 0, 4.6});
  double mean[2][3] = {{0, 0, 0}, {0, 0, 0}};
  std::vector<double> col_luma[2];
  for (int detail = 0; detail < 2; ++detail) {
    auto r = MakeRasterizer();
    r->SetModel(SkinCylinder(detail ? "fuselage/skin" : "plain_cylinder"));
    r->SetEnvironment(SkinEnvironment());
    const RasterFrame f = r->Render(k, X_AC);
    Dump(f, detail ? "raster_skin_far" : "raster_skin_far_plain");
    int n = 0;
    col_luma[detail].assign(f.width, 0.0);
    std::vector<int> col_n(f.width, 0);
    for (size_t i = 0; i < f.instance.size(); ++i) {
      if (f.instance[i] != 1) continue;
      const size_t v = i / f.width;
      if (v < 150 || v > 200) continue;  // rows seeing Z ~4.1..5.4 m (sides above the belly)
      for (int c = 0; c < 3; ++c) mean[detail][c] += f.rgb[3 * i + c];
      ++n;
      col_luma[detail][i % f.width] += Luma(f, i);
      ++col_n[i % f.width];
    }
    ASSERT_GT(n, 20000);
    for (int c = 0; c < 3; ++c) mean[detail][c] /= n;
    for (int u = 0; u < f.width; ++u) col_luma[detail][u] /= std::max(col_n[u], 1);
  }
  // Weathering and panel tints are (nearly) zero-mean away from the belly, doors and APU:
  // 4 % of the plain paint per channel.
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(mean[1][c], mean[0][c], 0.04 * mean[0][c]) << "channel " << c;
  // Sub-pixel joints fade instead of aliasing: no column is more than 5 % darker than its
  // neighbours 3 px away (an aliased 1-pixel-wide line at ~45 % darkness would be).
  int dark_columns = 0;
  for (int u = 3; u + 3 < k.width; ++u) {
    const double ref = 0.5 * (col_luma[1][u - 3] + col_luma[1][u + 3]);
    if (ref > 20 && col_luma[1][u] < 0.95 * ref) ++dark_columns;
  }
  EXPECT_EQ(dark_columns, 0);
}

TEST(RasterEnvironmentClutter, SeededAndScaledByDensity) {
  const Eigen::AlignedBox3d box(Eigen::Vector3d(0, -17, 0), Eigen::Vector3d(38, 17, 12));
  RasterEnvironment e;
  e.seed = 42;
  const Model a = BuildEnvironmentClutter(e, box), b = BuildEnvironmentClutter(e, box);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].name, b.parts[i].name);
    ASSERT_EQ(a.parts[i].mesh.positions.size(), b.parts[i].mesh.positions.size());
    EXPECT_TRUE(a.parts[i].mesh.positions == b.parts[i].mesh.positions);
  }
  e.seed = 43;
  const Model c = BuildEnvironmentClutter(e, box);
  EXPECT_FALSE(c.parts.size() == a.parts.size() && c.Bounds().isApprox(a.Bounds()));
  e.clutter_density = 0;
  EXPECT_TRUE(BuildEnvironmentClutter(e, box).parts.empty());
  e.clutter_density = 2;
  EXPECT_GT(BuildEnvironmentClutter(e, box).parts.size(), a.parts.size());
  // Nothing lies in the ground plane (it would fight the ground's depth): bottoms are sunk.
  for (const RasterSite site : {RasterSite::kTarmac, RasterSite::kHangar}) {
    RasterEnvironment g = e;
    g.site = site;
    for (const Part& p : BuildEnvironmentClutter(g, box).parts)
      for (const Eigen::Vector3f& v : p.mesh.positions) ASSERT_GT(std::abs(v.z()), 5e-4f) << p.name;
  }
  // Nothing movable intrudes into the robot lane around the aircraft.
  e.clutter_density = 3;
  for (const Part& p : BuildEnvironmentClutter(e, box).parts) {
    if (p.name.find("building") != std::string::npos || p.name.find("cone") != std::string::npos) continue;
    const Eigen::AlignedBox3d pb = p.mesh.Bounds();
    const Eigen::Vector3d cc = pb.center();
    EXPECT_FALSE(cc.x() > -8 && cc.x() < 46 && cc.y() > -25 && cc.y() < 25) << p.name;
  }
  e.site = RasterSite::kHangar;
  e.clutter_density = 0;
  const Model h = BuildEnvironmentClutter(e, box);
  EXPECT_NE(h.FindPart("env/hangar_0/walls"), nullptr);
  EXPECT_EQ(SiteLights(e, box).size(), 12u);
  e.clutter_density = -1;
  try {
    BuildEnvironmentClutter(e, box);
    FAIL() << "negative density accepted";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("clutter_density"), std::string::npos);
  }
}

TEST(RasterShading, HangarAndTarmacScenesRender) {
  // A mock aircraft nose for eyeballing both sites: fuselage cylinder, dark windows, red decal,
  // black tyre, with environment clutter.
  Model m;
  Part& fus = m.AddPart("fuselage", "paint_white");
  AddRevolution(&fus.mesh, {{0, 0}, {0.3, 0.9}, {1.5, 1.8}, {3.5, 2.0}, {20, 2.0}, {20, 0}}, 64,
                At(0, 0, 3.9));
  Part& belly = m.AddPart("belly", "paint_grey_belly");
  AddBox(&belly.mesh, {8, 1.2, 0.2}, At(11, 0, 2.05));
  Part& win = m.AddPart("cockpit_window", "glass_dark");
  AddBox(&win.mesh, {0.4, 0.05, 0.25}, At(3.2, -1.98, 4.7));
  Part& decal = m.AddPart("static_port/frame", "decal_red", "static_port");
  AddBox(&decal.mesh, {0.15, 0.02, 0.15}, At(6.0, -1.99, 3.3));
  Part& tyre = m.AddPart("nose_tyre", "rubber_black", "tyre");
  Eigen::Isometry3d T = At(5.07, -0.36, 0.381);
  T.linear() = RotZ(M_PI / 2);
  AddCylinder(&tyre.mesh, 0.381, 0.22, 48, T);
  Part& leg = m.AddPart("nose_leg", "gear_grey");
  Eigen::Isometry3d L = At(5.07, 0, 0.38);
  L.linear() = RotY(-M_PI / 2);
  AddCylinder(&leg.mesh, 0.09, 1.8, 24, L);
  const CameraIntrinsics k = raster_test::SmallCamera();
  const Eigen::Isometry3d X_AC = LookAt({-2.5, -7.5, 1.4}, {6, 0, 2.5});
  for (int site = 0; site < 2; ++site) {
    RasterEnvironment env;
    env.site = site ? RasterSite::kHangar : RasterSite::kTarmac;
    env.sun_azimuth_rad = -2.2;
    env.seed = 5;
    env.clutter_density = 2;
    auto r = MakeRasterizer();
    r->SetModel(m);
    r->SetEnvironment(env);
    const RasterFrame f = r->Render(k, X_AC);
    Dump(f, site ? "raster_hangar" : "raster_tarmac");
    EXPECT_NE(raster_test::FindObject(f.items, "static_port"), nullptr);
    EXPECT_NE(raster_test::FindObject(f.items, "tyre"), nullptr);
    int clutter = 0;
    for (const auto& p : f.parts) clutter += p.instance_id >= kClutterInstanceIdBase && p.instance_id != kGroundInstanceId;
    EXPECT_GT(clutter, 0) << "no background clutter in view";
  }
}

// The deferred shading passes draw each shader variant over the screen rectangles of its parts'
// chunks only (and the sky where nothing was drawn): a rectangle that misses some of a part's
// pixels would leave them at the clear colour, black. No lit surface of the A320 or its
// surroundings is pure black by day (the darkest, tyre rubber in shade, keeps the sky's
// ambient), so every drawn pixel must differ from (0, 0, 0): in every catalog view and the wide
// views, on the tarmac and in the hangar, at the PTZ's intrinsics. The one exception is the
// walls low in a new tyre groove in shade (render/raster TyreSkin: 5 % rubber seeing ~0.2 of
// the sky through the slot, crushed to 0 by the tone curve's toe): at most 2 % of the groove
// pixels of a view may be black (a missed rectangle would blacken all of them).
TEST(RasterShading, EveryDrawnPixelIsShaded) {
  const Aircraft ac = BuildA320();
  RasterOptions options;
  options.compute_occlusion = false;
  auto r = MakeRasterizer(options);
  r->SetModel(ac.model);
  RasterEnvironment tarmac, hangar;
  hangar.site = RasterSite::kHangar;
  bool in_hangar = false;
  r->SetEnvironment(tarmac);
  int views = 0;
  for (const raster_test::View& v : raster_test::CatalogViews(ac, 1.0 / 3.0)) {
    if (v.hangar != in_hangar) r->SetEnvironment((in_hangar = v.hangar) ? hangar : tarmac);
    SCOPED_TRACE(v.name);
    const RasterFrame f = r->Render(v.K, v.X_AC);
    size_t drawn = 0, black = 0, groove = 0, groove_black = 0;
    for (size_t i = 0; i < f.instance.size(); ++i) {
      if (!f.instance[i]) continue;
      ++drawn;
      const bool b = f.rgb[3 * i] == 0 && f.rgb[3 * i + 1] == 0 && f.rgb[3 * i + 2] == 0;
      const uint16_t id = f.instance[i];
      const bool in_groove = id >= 1 && id <= ac.model.parts.size() &&
                             ac.model.parts[id - 1].name.size() > 8 &&
                             ac.model.parts[id - 1].name.compare(ac.model.parts[id - 1].name.size() - 8, 8, "/grooves") == 0;
      groove += in_groove;
      groove_black += in_groove && b;
      black += !in_groove && b;
    }
    EXPECT_GT(drawn, f.instance.size() / 20);
    EXPECT_EQ(black, 0u);
    EXPECT_LE(groove_black, groove / 50) << groove_black << " of " << groove << " groove pixels black";
    ++views;
  }
  EXPECT_GT(views, 40);
}

}  // namespace
}  // namespace preflight
