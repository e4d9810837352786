// Rasterizer frame time: 1920x1080, sun shadows, environment clutter, ~1M triangles.
// Scene: the built-in A320 when BuildA320() works, else a synthetic ~1M-triangle stand-in
// (fuselage grid + wing slabs + wheels), reported in the "a320" counter (1 = real aircraft).
//
//   cmake -S . -B build-raster -DCMAKE_BUILD_TYPE=Release -DPREFLIGHT_BUILD_BENCH=ON
//   cmake --build build-raster -j2 --target preflight_raster_bench
//   build-raster/bench/preflight_raster_bench
// BM_RasterItemView: a zoomed walk-around frame of one catalog item.
#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "assets/a320.h"
#include "assets/mesh_builder.h"
#include "render/raster/rasterizer.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"

namespace preflight {
namespace {

Model SyntheticAircraft() {
  Model m;
  // Fuselage: 37.6 m long, radius ~2 m, 1000 x 480 grid = 960k triangles.
  Part& fus = m.AddPart("fuselage", "paint_white");
  AddGrid(&fus.mesh, 1000, 480, [](double u, double v) {
    const double x = 37.6 * u;
    const double r = 2.0 * std::sqrt(std::max(0.0, std::min(1.0, x / 4.0))) * std::min(1.0, (37.6 - x) / 10 + 0.15);
    const double a = 2 * M_PI * v;
    return Eigen::Vector3d(x, r * std::cos(a), 3.9 + r * std::sin(a));
  }, false, true);
  for (int side : {-1, 1}) {
    Part& wing = m.AddPart(side < 0 ? "wing_left" : "wing_right", "paint_white");
    AddGrid(&wing.mesh, 120, 60, [side](double u, double v) {
      const double y = side * (2 + 15 * u), x = 12.4 + 6 * u + 5 * (1 - u) * v;
      return Eigen::Vector3d(x, y, 2.6 + 1.3 * u + 0.15 * std::sin(M_PI * v));
    }, false, false);
    Part& tyre = m.AddPart(side < 0 ? "tyre_left" : "tyre_right", "rubber_black", "tyre");
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(17.7, side * 3.8 - 0.2, 0.584);
    T.linear() = RotZ(M_PI / 2);
    AddCylinder(&tyre.mesh, 0.584, 0.43, 256, T);
  }
  Part& door = m.AddPart("oxygen_bay/door", "paint_white", "oxygen_bay");
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  D.translation() = Eigen::Vector3d(4.7, -1.95, 2.9);
  AddBox(&door.mesh, {0.25, 0.02, 0.2}, D);
  return m;
}

struct Scene {
  Model model;
  bool a320 = false;
};

const Scene& GetScene() {
  static const Scene scene = [] {
    Scene s;
    try {
      s.model = BuildA320().model;
      s.a320 = true;
    } catch (const std::exception&) {
      s.model = SyntheticAircraft();
    }
    return s;
  }();
  return scene;
}

CameraIntrinsics WideCamera() {
  CameraIntrinsics k;  // 1920x1080, ~56 deg HFOV (PTZ wide end), mild barrel distortion
  k.fx = k.fy = 1800;
  k.k1 = -0.05;
  return k;
}

Eigen::Isometry3d View() {
  // Robot on the left of the nose looking aft along the fuselage (a walk-around checkpoint).
  const Eigen::Vector3d eye(-3.0, -9.0, 1.4), target(10.0, 0.0, 3.0);
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  return MakePose(R, eye);
}

double ProcessCpuMs() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return 1e3 * (u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-3 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void FrameBench(benchmark::State& state, double lod_max_error_px) {
  const Scene& scene = GetScene();
  RasterOptions opt;
  opt.msaa_samples = static_cast<int>(state.range(0));
  opt.lod_max_error_px = lod_max_error_px;
  auto r = MakeRasterizer(opt);
  r->SetModel(scene.model);
  RasterEnvironment env;
  env.seed = 3;
  r->SetEnvironment(env);
  const CameraIntrinsics k = WideCamera();
  const RasterFrame first = r->Render(k, View());  // includes the cached global shadow map
  // PREFLIGHT_BENCH_DUMP=DIR writes the benchmark frame (DIR/raster_rgb.png, raster_ids.png) to
  // look at what is being timed.
  if (const char* dir = std::getenv("PREFLIGHT_BENCH_DUMP")) {
    WriteRasterPng(std::string(dir) + "/raster_rgb.png", first.width, first.height, first.rgb.data(), 3);
    WriteRasterPng16(std::string(dir) + "/raster_ids.png", first.width, first.height, first.instance.data());
  }
  double render = 0, gt = 0;
  int n = 0;
  state.counters["drawn_triangles"] = static_cast<double>(first.triangles);
  const double cpu0 = ProcessCpuMs();
  for (auto _ : state) {
    const RasterFrame f = r->Render(k, View());
    benchmark::DoNotOptimize(f.rgb.data());
    render += f.render_ms;
    gt += f.ground_truth_ms;
    ++n;
  }
  // CPU time of the whole process (all llvmpipe and OpenCV threads) per frame: less sensitive
  // to other load on the machine than the wall time.
  state.counters["process_cpu_ms"] = (ProcessCpuMs() - cpu0) / n;
  state.counters["first_frame_ms"] = first.render_ms + first.ground_truth_ms;
  state.counters["render_ms"] = render / n;
  state.counters["ground_truth_ms"] = gt / n;
  state.counters["triangles"] = static_cast<double>(scene.model.TriangleCount() + r->EnvironmentModel().TriangleCount());
  state.counters["a320"] = scene.a320 ? 1 : 0;
}
void BM_RasterFrame(benchmark::State& state) { FrameBench(state, RasterOptions{}.lod_max_error_px); }
BENCHMARK(BM_RasterFrame)->Arg(4)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(8);
// The same frame with every triangle at full detail (RasterOptions::lod_max_error_px = 0).
void BM_RasterFrameFullDetail(benchmark::State& state) { FrameBench(state, 0.0); }
BENCHMARK(BM_RasterFrameFullDetail)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(8);

// A walk-around frame: the P3 oxygen bay, blind-pointed from the checkpoint at the item's zoom
// (the PTZ camera's 1920x1080 intrinsics and distortion). Unlike the wide view, the view-fitted
// detail shadow cascade is redrawn every frame here.
void BM_RasterItemView(benchmark::State& state) {
  static const Aircraft ac = BuildA320();
  const PtzCameraConfig cam = BuiltinPtzCamera();
  const Checkpoint& cp = ac.catalog.GetCheckpoint("P3");
  const CatalogItem& it = ac.catalog.Item("oxygen_bay");
  const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
  const PtzState s = Command(cam, BlindPoint(cam, X_AR, it.p_AI, it.zoom), nullptr).state;
  const CameraIntrinsics k = cam.IntrinsicsAt(s.zoom);
  const Eigen::Isometry3d X_AC_ = X_AC(cam, X_AR, s);
  auto r = MakeRasterizer();
  r->SetModel(ac.model);
  RasterEnvironment env;
  env.seed = 3;
  r->SetEnvironment(env);
  r->Render(k, X_AC_);  // the cached global shadow map
  double render = 0, gt = 0;
  int n = 0;
  const double cpu0 = ProcessCpuMs();
  for (auto _ : state) {
    const RasterFrame f = r->Render(k, X_AC_);
    benchmark::DoNotOptimize(f.rgb.data());
    render += f.render_ms;
    gt += f.ground_truth_ms;
    ++n;
  }
  state.counters["process_cpu_ms"] = (ProcessCpuMs() - cpu0) / n;
  state.counters["render_ms"] = render / n;
  state.counters["ground_truth_ms"] = gt / n;
}
BENCHMARK(BM_RasterItemView)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(8);

}  // namespace
}  // namespace preflight

BENCHMARK_MAIN();
