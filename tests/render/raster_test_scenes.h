#pragma once
// Small analytic scenes and helpers for the rasterizer tests (tests/render/raster_*_test.cc).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "assets/mesh_builder.h"
#include "render/raster/rasterizer.h"
#include "sim/camera.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"

namespace preflight::raster_test {

/// Camera optical frame C at `eye` looking at `target` (up = +Z_A): X_AC.
inline Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY().cross(z);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return MakePose(R, eye);
}

/// A small PTZ-like camera (fast tests): 640x360, ~60 deg horizontal FOV.
inline CameraIntrinsics SmallCamera() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 360;
  k.fx = k.fy = 550;
  k.cx = 319.5;
  k.cy = 179.5;
  return k;
}

/// SmallCamera with barrel distortion strong enough that the remap maps are far from the
/// identity (margins of tens of pixels at 640 x 360) and a tangential term breaking the symmetry.
inline CameraIntrinsics DistortedSmallCamera() {
  CameraIntrinsics k = SmallCamera();
  k.k1 = -0.14;
  k.k2 = 0.02;
  k.p1 = 0.0015;
  k.cx += 0.3;
  return k;
}

/// K for an image scaled by s (fast tests; the projection conventions are resolution-free).
/// Pixel centres stay at integers: c' = (c + 0.5) s - 0.5.
inline CameraIntrinsics Scaled(CameraIntrinsics K, double s) {
  K.width = static_cast<int>(std::lround(K.width * s));
  K.height = static_cast<int>(std::lround(K.height * s));
  K.fx *= s;
  K.fy *= s;
  K.skew *= s;
  K.cx = (K.cx + 0.5) * s - 0.5;
  K.cy = (K.cy + 0.5) * s - 0.5;
  return K;
}

inline Eigen::Isometry3d At(double x, double y, double z) {
  return Eigen::Isometry3d(Eigen::Translation3d(x, y, z));
}

/// Door-in-a-wall test object: a wall plate (YZ plane, facing -X) at x = wall_x with a
/// 0.6 x 0.6 m opening around (y, z) = (0, 1.5), a dark cavity box 0.35 m deep behind it and a
/// door panel hinged on its +Y edge, opened by `open_rad` (0 = flush, closed).
inline Model DoorScene(double open_rad, double wall_x = 6.0) {
  Model m;
  const double t = 0.04;  // wall thickness
  const double hw = 0.3;  // opening half width
  Part& wall = m.AddPart("wall", "paint_white");
  // Four plates framing the opening (wall is 3 m wide, 3 m high from z = 0).
  AddBox(&wall.mesh, {t, 1.5, 0.5 * (1.5 - hw)}, At(wall_x, 0, 0.5 * (1.5 - hw)));
  AddBox(&wall.mesh, {t, 1.5, 0.5 * (1.5 - hw)}, At(wall_x, 0, 3.0 - 0.5 * (1.5 - hw)));
  AddBox(&wall.mesh, {t, 0.5 * (1.5 - hw), hw}, At(wall_x, -0.5 * (1.5 + hw), 1.5));
  AddBox(&wall.mesh, {t, 0.5 * (1.5 - hw), hw}, At(wall_x, 0.5 * (1.5 + hw), 1.5));
  Part& cavity = m.AddPart("bay/cavity", "cavity_dark", "bay");
  // Back and side walls of the cavity (open towards -X).
  AddBox(&cavity.mesh, {0.01, hw, hw}, At(wall_x + 0.35, 0, 1.5));
  AddBox(&cavity.mesh, {0.175, 0.01, hw}, At(wall_x + 0.175, -hw, 1.5));
  AddBox(&cavity.mesh, {0.175, 0.01, hw}, At(wall_x + 0.175, hw, 1.5));
  AddBox(&cavity.mesh, {0.175, hw, 0.01}, At(wall_x + 0.175, 0, 1.5 - hw));
  AddBox(&cavity.mesh, {0.175, hw, 0.01}, At(wall_x + 0.175, 0, 1.5 + hw));
  Part& door = m.AddPart("bay/door", "paint_white", "bay");
  // Hinge line: x = wall_x - t, y = +hw; the panel swings outwards (towards -X).
  Eigen::Isometry3d X = At(wall_x - t, hw, 1.5) * Eigen::AngleAxisd(-open_rad, Eigen::Vector3d::UnitZ()) *
                        Eigen::Translation3d(0.0, -hw + 0.005, 0.0);
  AddBox(&door.mesh, {0.012, hw - 0.006, hw - 0.006}, X);
  return m;
}

/// Pixel luminance (Rec. 601) of an RGB frame at index i.
inline double Luma(const RasterFrame& f, size_t i) {
  return 0.299 * f.rgb[3 * i] + 0.587 * f.rgb[3 * i + 1] + 0.114 * f.rgb[3 * i + 2];
}

/// Item "back" (a white box 10 m ahead of a camera at (0, 0, 1.5) looking along +X) partly
/// hidden by item "front" (a red box at 6 m) in `both`; `alone` has "back" only.
inline void OccluderScene(Model* both, Model* alone) {
  for (Model* m : {both, alone}) {
    Part& b = m->AddPart("back", "paint_white", "back");
    AddBox(&b.mesh, {0.5, 1.0, 1.0}, At(10, 0, 1.5));
  }
  Part& fr = both->AddPart("front", "decal_red", "front");
  AddBox(&fr.mesh, {0.2, 0.4, 0.4}, At(6, 0.3, 1.5));
}

/// A named view of the A320 (tests that compare two renders over many views).
struct View {
  std::string name;
  CameraIntrinsics K;
  Eigen::Isometry3d X_AC;
  bool hangar = false;
};

/// Every catalog item from each of its checkpoints, blind pointed (as the robot would), plus
/// wide views of the whole aircraft on the tarmac and in the hangar; the PTZ intrinsics scaled
/// by `scale` (Scaled).
inline std::vector<View> CatalogViews(const Aircraft& ac, double scale) {
  const PtzCameraConfig cam = BuiltinPtzCamera();
  std::vector<View> views;
  for (const CatalogItem& it : ac.catalog.items)
    for (const std::string& cp_id : it.checkpoints) {
      const Checkpoint& cp = ac.catalog.GetCheckpoint(cp_id);
      const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
      const PtzState s = Command(cam, BlindPoint(cam, X_AR, it.p_AI, it.zoom), nullptr).state;
      views.push_back({cp_id + " " + it.id, Scaled(cam.IntrinsicsAt(s.zoom), scale), X_AC(cam, X_AR, s)});
    }
  const CameraIntrinsics wide = Scaled(cam.IntrinsicsAt(1.0), scale);
  const struct {
    const char* name;
    Eigen::Vector3d eye, target;
  } wides[] = {{"nose left", {-3.0, -9.0, 1.4}, {10.0, 0.0, 3.0}},  // the raster bench's view
               {"tail right", {45.0, 12.0, 1.6}, {20.0, 0.0, 3.0}},
               {"under the wing", {16.0, -9.0, 0.8}, {14.0, 0.0, 2.0}},
               {"front", {-14.0, 0.0, 2.0}, {10.0, 0.0, 3.0}}};
  for (bool hangar : {false, true})
    for (const auto& w : wides)
      views.push_back({std::string(hangar ? "hangar " : "tarmac ") + w.name, wide, LookAt(w.eye, w.target), hangar});
  return views;
}

/// Renders every CatalogViews(ac, scale) view with both rasterizers (the A320 on the tarmac, the
/// hangar views in the hangar) and calls f(view, frame_a, frame_b) under a trace of the view's
/// name; stops at the first fatal failure.
template <typename F>
void ForEachCatalogViewPair(const Aircraft& ac, double scale, Rasterizer* a, Rasterizer* b, F&& f) {
  RasterEnvironment tarmac, hangar;
  hangar.site = RasterSite::kHangar;
  bool env_hangar = false;
  for (Rasterizer* r : {a, b}) {
    r->SetModel(ac.model);
    r->SetEnvironment(tarmac);
  }
  for (const View& v : CatalogViews(ac, scale)) {
    if (v.hangar != env_hangar) {
      env_hangar = v.hangar;
      for (Rasterizer* r : {a, b}) r->SetEnvironment(env_hangar ? hangar : tarmac);
    }
    SCOPED_TRACE(v.name);
    f(v, a->Render(v.K, v.X_AC), b->Render(v.K, v.X_AC));
    if (::testing::Test::HasFatalFailure()) return;
  }
}

inline const VisibleObject* FindObject(const std::vector<VisibleObject>& v, const std::string& name) {
  for (const auto& o : v)
    if (o.name == name) return &o;
  return nullptr;
}

/// Pictures of a test's frames for eyeballing, written only when the test fails (issue 21: tests
/// write pictures on failure only, into the build tree): build/test_pictures/<stem>.png and
/// <stem>_ids.png (false-colour instance ids). Frames are kept until the test ends.
struct PendingDump {
  std::string stem;
  RasterFrame frame;
};
inline std::vector<PendingDump>& PendingDumps() {
  static std::vector<PendingDump> v;
  return v;
}
class DumpOnFailure : public ::testing::EmptyTestEventListener {
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (info.result() && info.result()->Failed()) {
      const std::string dir = std::string(PREFLIGHT_BINARY_DIR) + "/test_pictures/";
      std::filesystem::create_directories(dir);
      for (const PendingDump& d : PendingDumps()) {
        const RasterFrame& f = d.frame;
        WriteRasterPng(dir + d.stem + ".png", f.width, f.height, f.rgb.data(), 3);
        std::vector<uint8_t> ids(f.rgb.size());
        for (size_t i = 0; i < f.instance.size(); ++i) {
          const uint32_t h = f.instance[i] * 2654435761u;
          ids[3 * i] = f.instance[i] ? 60 + (h >> 24) % 196 : 0;
          ids[3 * i + 1] = f.instance[i] ? 60 + (h >> 16) % 196 : 0;
          ids[3 * i + 2] = f.instance[i] ? 60 + (h >> 8) % 196 : 0;
        }
        WriteRasterPng(dir + d.stem + "_ids.png", f.width, f.height, ids.data(), 3);
        std::fprintf(stderr, "picture: %s%s.png\n", dir.c_str(), d.stem.c_str());
      }
    }
    PendingDumps().clear();
  }
};
inline const bool kDumpListenerRegistered = [] {
  ::testing::UnitTest::GetInstance()->listeners().Append(new DumpOnFailure);
  return true;
}();

/// Keeps the frame's RGB and instance ids to write if the test fails (see PendingDump).
inline void Dump(const RasterFrame& f, const std::string& stem) {
  PendingDump d;
  d.stem = stem;
  d.frame.width = f.width;
  d.frame.height = f.height;
  d.frame.rgb = f.rgb;
  d.frame.instance = f.instance;
  PendingDumps().push_back(std::move(d));
}

}  // namespace preflight::raster_test
