// Determinism of the rasterizer: identical bytes twice in one process, and across llvmpipe
// thread counts (LP_NUM_THREADS=1 vs 2, each in a child process because llvmpipe reads the
// variable once per process).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <unistd.h>
#include <fstream>
#include <sstream>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"
#include "sim/rng.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

using raster_test::At;
using raster_test::LookAt;

uint64_t HashFrame(const RasterFrame& f) {
  std::string bytes(reinterpret_cast<const char*>(f.rgb.data()), f.rgb.size());
  bytes.append(reinterpret_cast<const char*>(f.instance.data()), f.instance.size() * 2);
  bytes.append(reinterpret_cast<const char*>(f.depth.data()), f.depth.size() * 4);
  for (const auto& o : f.items) bytes += o.name + std::to_string(o.pixel_count) + std::to_string(o.unoccluded_pixel_count);
  return HashBytes(bytes);
}

RasterFrame RenderScene() {
  Model m = raster_test::DoorScene(0.6);
  Part& tyre = m.AddPart("tyre", "rubber_black", "tyre");
  AddCylinder(&tyre.mesh, 0.5, 0.4, 64, At(5, -1.2, 0.5));
  RasterEnvironment env;
  env.clutter_density = 1.5;
  env.seed = 11;
  env.sun_elevation_rad = 0.5;
  env.sun_azimuth_rad = 2.8;
  CameraIntrinsics k = raster_test::SmallCamera();
  k.k1 = -0.1;  // include the distortion remap
  auto r = MakeRasterizer();
  r->SetModel(m);
  r->SetEnvironment(env);
  return r->Render(k, LookAt({2.5, -1.8, 1.5}, {6, 0, 1.4}));
}

// The full A320 on the tarmac at 1920×1080 with shadows, clutter and distortion, as the walk-around
// renders it: the oxygen bay at its catalog zoom from P3 (issue 25: the full frame across threads).
RasterFrame RenderA320() {
  const Aircraft ac = BuildA320();
  const PtzCameraConfig cam = BuiltinPtzCamera();
  const CatalogItem& it = ac.catalog.Item("oxygen_bay");
  const Checkpoint& cp = ac.catalog.GetCheckpoint("P3");
  const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
  const PtzState s = Command(cam, BlindPoint(cam, X_AR, it.p_AI, 1.0), nullptr).state;
  RasterEnvironment env;
  env.seed = 5;
  auto r = MakeRasterizer();
  r->SetModel(ac.model);
  r->SetEnvironment(env);
  return r->Render(cam.IntrinsicsAt(s.zoom), X_AC(cam, X_AR, s));
}

RasterFrame RenderSelected() {
  const char* scene = std::getenv("PREFLIGHT_RASTER_SCENE");
  return scene && std::string(scene) == "a320" ? RenderA320() : RenderScene();
}

TEST(RasterDeterminism, IdenticalBytesTwiceInOneProcess) {
  const RasterFrame a = RenderScene(), b = RenderScene();
  EXPECT_TRUE(a.rgb == b.rgb);
  EXPECT_TRUE(a.instance == b.instance);
  EXPECT_EQ(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * 4), 0);
  EXPECT_EQ(HashFrame(a), HashFrame(b));
}

// Child mode: writes the frame hash to $PREFLIGHT_RASTER_HASH_OUT (skipped otherwise).
TEST(RasterDeterminism, ChildWritesHash) {
  const char* out = std::getenv("PREFLIGHT_RASTER_HASH_OUT");
  if (!out) GTEST_SKIP() << "child mode only";
  std::ofstream(out) << Hex64(HashFrame(RenderSelected()));
}

std::string RunChild(int threads, const std::string& scene = "small") {
  const std::string out = std::string(PREFLIGHT_BINARY_DIR) + "/raster_hash_" + scene + "_" + std::to_string(threads) +
                          "_" + std::to_string(getpid());
  std::remove(out.c_str());
  const std::string cmd = "PREFLIGHT_RASTER_SCENE=" + scene + " LP_NUM_THREADS=" + std::to_string(threads) +
                          " PREFLIGHT_RASTER_HASH_OUT=" + out +
                          " /proc/" + std::to_string(getpid()) + "/exe --gtest_filter=RasterDeterminism.ChildWritesHash > /dev/null 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  std::remove(out.c_str());
  return ss.str();
}

TEST(RasterDeterminism, IdenticalBytesAcrossThreadCounts) {
  if (std::getenv("PREFLIGHT_RASTER_HASH_OUT")) GTEST_SKIP() << "already a child";
  const std::string one = RunChild(1), two = RunChild(2);
  ASSERT_EQ(one.size(), 16u);
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, Hex64(HashFrame(RenderScene())));  // and equal to this process (default threads)
}
TEST(RasterDeterminism, FullA320FrameIdenticalAcrossThreadCounts) {
  if (std::getenv("PREFLIGHT_RASTER_HASH_OUT")) GTEST_SKIP() << "already a child";
  const std::string one = RunChild(1, "a320"), two = RunChild(2, "a320");
  ASSERT_EQ(one.size(), 16u);
  EXPECT_EQ(one, two);
}

}  // namespace
}  // namespace preflight
