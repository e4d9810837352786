// `preflight sample` throughput (issue 3: a 10 000-sample sweep in <= 2 s).
//   BM_SampleCase:      resolve + case JSON of one sample (no I/O), per sample.
//   BM_SampleToDir/N/J: the whole command for N samples with J threads, files written atomically.
// Run: build-scen/bench/preflight_sample_bench --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <filesystem>

#include "scenarios/commands.h"
#include "scenarios/sweep.h"

namespace {

// bench/ -> repository root (CMake passes absolute source paths, so __FILE__ is absolute).
const std::string kRoot = std::filesystem::path(__FILE__).parent_path().parent_path().string();
// A plain scenario sampled --count times: 14 stations, 3 distributions, 27 items per case.
const std::string kScenario = kRoot + "/scenarios/examples/nominal_transit.yaml";
const std::string kSweep = kRoot + "/scenarios/examples/pose_robustness_sweep.yaml";

void BM_SampleCase(benchmark::State& state) {
  const preflight::Sweep sw = preflight::LoadSweep(kSweep);
  int64_t k = 0;
  for (auto _ : state) {
    const std::string text = preflight::CaseToJson(preflight::SampleCase(sw, k));
    benchmark::DoNotOptimize(text.data());
    k = (k + 1) % sw.Count();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SampleCase);

void BM_SampleToDir(benchmark::State& state) {
  const auto out = std::filesystem::temp_directory_path() / "preflight_sample_bench";
  preflight::SampleOptions o;
  o.file = kScenario;
  o.count = state.range(0);
  o.jobs = static_cast<int>(state.range(1));
  o.out_dir = out.string();
  for (auto _ : state) {
    state.PauseTiming();
    std::filesystem::remove_all(out);
    state.ResumeTiming();
    const auto r = preflight::SampleToDir(o);
    benchmark::DoNotOptimize(r.written);
  }
  std::filesystem::remove_all(out);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SampleToDir)->Args({10000, 1})->Args({10000, 2})->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
