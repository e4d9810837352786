// Google Benchmark for the Embree ray-caster and the scanner simulator on the built-in A320
// (BuildA320: 121 parts, ~730k triangles). Issue 5 targets: ≥ 15 Mrays/s primary rays on 2
// threads, one-shot scan ≤ 50 ms including the fine defect geometry, 150-frame sweep ≤ 3 s,
// scene build ≤ 1 s. Times are wall clock (UseRealTime); "CPU" is the whole process's CPU
// time (MeasureProcessCPUTime), i.e. summed over both threads — on a shared, loaded machine
// CPU/threads is the better estimate of the unloaded wall time.
//
//   cmake -S . -B build -DPREFLIGHT_BUILD_BENCH=ON && cmake --build build --target preflight_ray_bench
//   build/bench/preflight_ray_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <cmath>

#include "assets/a320.h"
#include "render/ray/aircraft_scan.h"
#include "render/ray/raycaster.h"
#include "render/ray/scanner_sim.h"
#include "sim/frames.h"

namespace preflight {
namespace {

const Aircraft& SharedAircraft() {
  static const Aircraft a = BuildA320();
  return a;
}

RayCasterOptions TwoThreads(BuildQuality q = BuildQuality::kMedium) {
  RayCasterOptions o;
  o.num_threads = 2;
  o.ground_plane = true;
  o.build_quality = q;
  return o;
}

// Camera ahead of the left wing root looking at the forward fuselage and the left engine,
// 1024 x 1024, 70° field: nearly every pixel hits the aircraft or the ground.
std::vector<Ray> CameraRays(int w, int h) {
  const Eigen::Vector3d eye(2.0, -14.0, 3.0), at(9.0, 0.0, 3.0);
  const Eigen::Vector3d z = (at - eye).normalized(), x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  std::vector<Ray> rays;
  rays.reserve(static_cast<size_t>(w) * h);
  const double f = 0.7 * w;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      Ray r;
      r.origin_A = eye;
      r.dir_A = R * Eigen::Vector3d((u - 0.5 * w) / f, (v - 0.5 * h) / f, 1.0).normalized();
      rays.push_back(r);
    }
  return rays;
}

void BM_SceneBuild(benchmark::State& state) {
  const Model& m = SharedAircraft().model;
  const BuildQuality q = static_cast<BuildQuality>(state.range(0));
  for (auto _ : state) {
    RayCaster rc(m, TwoThreads(q));
    benchmark::DoNotOptimize(rc.triangle_count());
  }
  state.counters["triangles"] = static_cast<double>(m.TriangleCount());
  state.SetLabel(q == BuildQuality::kLow ? "low" : q == BuildQuality::kMedium ? "medium" : "high");
}
BENCHMARK(BM_SceneBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_PrimaryRayDistances(benchmark::State& state) {
  const RayCaster rc(SharedAircraft().model, TwoThreads(static_cast<BuildQuality>(state.range(0))));
  const std::vector<Ray> rays = CameraRays(1024, 1024);
  std::vector<float> t;
  rc.IntersectDistances(rays, &t);  // warm-up (allocation)
  for (auto _ : state) {
    rc.IntersectDistances(rays, &t);
    benchmark::DoNotOptimize(t.data());
  }
  size_t hits = 0;
  for (float v : t) hits += std::isfinite(v);
  state.counters["hit_frac"] = static_cast<double>(hits) / t.size();
  state.counters["Mrays/s"] =
      benchmark::Counter(static_cast<double>(rays.size()) * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PrimaryRayDistances)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_PrimaryRayFullHits(benchmark::State& state) {
  const RayCaster rc(SharedAircraft().model, TwoThreads());
  const std::vector<Ray> rays = CameraRays(1024, 1024);
  std::vector<RayHit> hits;
  rc.IntersectBatch(rays, &hits);  // warm-up: the first call pays for allocating 120 MB of records
  for (auto _ : state) {
    rc.IntersectBatch(rays, &hits);
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["Mrays/s"] =
      benchmark::Counter(static_cast<double>(rays.size()) * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PrimaryRayFullHits)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->MinTime(1.0);

void BM_ShadowRaysOnPatch(benchmark::State& state);

// The forward fuselage, port side aft of the static ports (X = 7.5 m, Z = 3.4 m), 0.7 m standoff,
// with a dent, a scratch and a rivet row in the field.
struct ScanScene {
  std::unique_ptr<AircraftScanner> scanner;
  ScanRequest request;
  ScanScene() {
    RayCasterOptions o = AircraftScanner::DefaultOptions();
    o.num_threads = 2;
    scanner = std::make_unique<AircraftScanner>(SharedAircraft(), o);
    const FuselageShape& shape = scanner->shape();
    const double x = 7.5, phi = shape.PhiAtZ(x, 3.4, true);
    const Eigen::Vector3d p = shape.Point(x, phi), n = shape.Normal(x, phi);
    request.X_AS_true = request.X_AS_believed = ScannerPoseFacing(p, n, 0.7);
    Eigen::Vector3d eu = Eigen::Vector3d::UnitX(), ev = n.cross(eu).normalized();
    SkinDefect dent;
    dent.id = 1;
    dent.size_x_m = 0.06;
    dent.depth_m = 1e-3;
    dent.p_A = p + 0.03 * eu + 0.02 * ev;
    SkinDefect scratch;
    scratch.id = 2;
    scratch.type = SkinFeatureType::kScratch;
    scratch.p_A = p - 0.08 * eu - 0.05 * ev;
    scratch.polyline_m = {{-0.04, 0}, {0.0, 0.01}, {0.05, 0.0}};
    scratch.width_m = 0.5e-3;
    scratch.depth_m = 0.2e-3;
    SkinDefect rivets;
    rivets.id = 3;
    rivets.type = SkinFeatureType::kRivetRow;
    rivets.p_A = p - 0.15 * eu + 0.08 * ev;
    rivets.size_x_m = 0.006;
    rivets.depth_m = 0.5e-3;
    rivets.count = 12;
    rivets.pitch_m = 0.025;
    request.defects = {dent, scratch, rivets};
  }
};

ScanScene& SharedScan() {
  static ScanScene s;
  return s;
}

void BM_OneShotScan(benchmark::State& state) {
  ScanScene& s = SharedScan();
  size_t n = 0;
  for (auto _ : state) {
    const ScanResult r = s.scanner->Scan(s.request);  // includes the fine patch build
    n = r.cloud.size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["points"] = static_cast<double>(n);
}
BENCHMARK(BM_OneShotScan)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

void BM_Sweep150(benchmark::State& state) {
  ScanScene& s = SharedScan();
  ScanRequest req = s.request;
  req.mode = ScanMode::kScanning;  // 150 frames, 10° pan, ≈ 170 000 points
  size_t n = 0;
  for (auto _ : state) {
    const ScanResult r = s.scanner->Scan(req);
    n = r.cloud.size();
    benchmark::DoNotOptimize(n);
  }
  state.counters["points"] = static_cast<double>(n);
}
BENCHMARK(BM_Sweep150)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->Iterations(2);

// Shadow (occlusion) packets on the patch scene: from the skin toward the projector.
void BM_ShadowRaysOnPatch(benchmark::State& state) {
  ScanScene& s = SharedScan();
  DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 1, 1, {});
  s.scanner->PatchFor(s.request, &patch, nullptr);
  const RayCaster rc = s.scanner->caster().WithPatches({patch});
  std::vector<Ray> rays = CameraRays(256, 256);
  const Eigen::Isometry3d& X = s.request.X_AS_true;
  for (size_t k = 0; k < rays.size(); ++k) {  // scanner-lattice-like rays from the skin to the projector
    const double u = (k % 256) / 255.0 - 0.5, v = (k / 256) / 255.0 - 0.5;
    const Eigen::Vector3d q = X * Eigen::Vector3d(0.3 * u, 0.2 * v, 0.7);
    const Eigen::Vector3d p = X * Eigen::Vector3d(0.085, 0, 0);
    rays[k].origin_A = q;
    rays[k].dir_A = (p - q).normalized();
    rays[k].tnear = 1e-4;
    rays[k].tfar = (p - q).norm();
  }
  std::vector<uint8_t> occ;
  for (auto _ : state) {
    rc.OccludedBatch(rays, &occ);
    benchmark::DoNotOptimize(occ.data());
  }
  state.counters["Mrays/s"] =
      benchmark::Counter(static_cast<double>(rays.size()) * state.iterations() / 1e6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ShadowRaysOnPatch)->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();

}  // namespace
}  // namespace preflight

BENCHMARK_MAIN();
