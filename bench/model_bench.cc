// Model generation speed (issue: generate the full model in <= 1 s).
//   ./build/bench/preflight_model_bench
#include <benchmark/benchmark.h>

#include "assets/a320.h"

static void BM_BuildA320(benchmark::State& state) {
  preflight::A320Params p;
  p.tessellation = static_cast<int>(state.range(0));
  size_t tris = 0;
  for (auto _ : state) {
    const preflight::Aircraft ac = preflight::BuildA320(p);
    tris = ac.model.TriangleCount();
    benchmark::DoNotOptimize(tris);
  }
  state.counters["triangles"] = static_cast<double>(tris);
}
BENCHMARK(BM_BuildA320)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(2.0);

static void BM_BuiltinCheckpoints(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(preflight::BuiltinCheckpoints());
}
BENCHMARK(BM_BuiltinCheckpoints);

BENCHMARK_MAIN();
