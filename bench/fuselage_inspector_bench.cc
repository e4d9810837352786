// Fuselage 3D inspector run time (issue 6: a 30 000-point one-shot cloud with 3–5 defects in
// ≤ 100 ms; a 170 000-point scanning cloud in ≤ 1 s; the thesis: 8–9 s detection + 2–3 s per
// defect for 30 000 points). Counters give the per-stage split in milliseconds (last iteration);
// "CPU" is the process CPU time over all threads (the machine is shared: wall time is noisy).
//   cmake -S . -B build-inspect -DPREFLIGHT_BUILD_BENCH=ON
//   cmake --build build-inspect -j2 --target preflight_fuselage_inspector_bench
//   ./build-inspect/bench/preflight_fuselage_inspector_bench
#include <benchmark/benchmark.h>

#include "inspect/cloud/fuselage_inspector.h"
#include "tests/inspect/cloud_test_clouds.h"

namespace {
using namespace preflight;
using testclouds::Profile;

testclouds::CloudSpec Spec(double spacing) {
  testclouds::CloudSpec c;  // a fuselage patch (R 1.975 m) with 4 defects, σ 0.1 mm
  c.surface = testclouds::Surface::kCylinder;
  c.size_x = 0.26;
  c.size_y = 0.17;
  c.spacing = spacing;
  c.seed = 7;
  c.bumps = {{-0.08, -0.03, 1.0e-3, 30e-3, Profile::kCap},
             {0.0, 0.03, 0.5e-3, 40e-3, Profile::kGauss},
             {0.07, -0.02, -0.8e-3, 25e-3, Profile::kCap}};
  c.grooves = {{-0.02, -0.045, 0.3, 60e-3, 4e-3, 0.5e-3}};
  return c;
}

void Run(benchmark::State& state, double spacing, const CloudInspectorOptions& o) {
  const auto cloud = testclouds::MakeCloud(Spec(spacing));
  const FuselageInspector insp(o);
  CloudInspectionResult r;
  for (auto _ : state) {
    r = insp.Inspect(cloud, Eigen::Isometry3d::Identity());
    benchmark::DoNotOptimize(r.defects.data());
  }
  const CloudStageTimings& t = r.timings;
  state.counters["points"] = static_cast<double>(r.num_points);
  state.counters["defects"] = r.NumDefects();
  state.counters["D1_ms"] = 1e3 * t.d1_smoothing;
  state.counters["D2_ms"] = 1e3 * t.d2_normals;
  state.counters["D3_ms"] = 1e3 * t.d3_segmentation;
  state.counters["D4_ms"] = 1e3 * t.d4_labelling;
  state.counters["C1_ms"] = 1e3 * t.c1_projection;
  state.counters["C2_ms"] = 1e3 * t.c2_preparation;
  state.counters["C3_ms"] = 1e3 * t.c3_reconstruction;
  state.counters["C4_ms"] = 1e3 * t.c4_extraction;
  if (r.NumDefects() != 4) state.SkipWithError(("expected 4 defects: " + r.reason).c_str());
}

// One-shot: ≈ 30 000 points over 260 × 170 mm (1.2 mm spacing, as the thesis's one-shot clouds);
// MLS/PCA radius 5 mm so a neighbourhood holds ≈ 50 points.
void BM_OneShot30k(benchmark::State& state) {
  CloudInspectorOptions o;
  o.mls_radius = o.normal_radius = 5e-3;
  o.backend = state.range(0) ? CloudBackend::kPcl : CloudBackend::kGrid;
  Run(state, 1.2e-3, o);
}
BENCHMARK(BM_OneShot30k)->Arg(0)->Arg(1)->ArgName("pcl")->Unit(benchmark::kMillisecond)->MinTime(1.0)->MeasureProcessCPUTime()->UseRealTime();

// Scanning: ≈ 170 000 points over the same patch (0.51 mm spacing), default options (3 mm).
void BM_Scanning170k(benchmark::State& state) {
  CloudInspectorOptions o;
  o.backend = state.range(0) ? CloudBackend::kPcl : CloudBackend::kGrid;
  Run(state, 0.51e-3, o);
}
BENCHMARK(BM_Scanning170k)->Arg(0)->Arg(1)->ArgName("pcl")->Unit(benchmark::kMillisecond)->MinTime(2.0)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
