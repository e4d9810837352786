// `preflight dataset` (issue 19 "Performance"), 1920×1080 frames of scenarios/examples/dataset_small.yaml:
//   BM_DatasetSample: one whole sample written by WriteDataset (4 items of P3 × acquisition and
//     catalog views = 8 frames: model build, render, effects, encode, RLE, write, sha256, manifest);
//     counter frames_per_s is the end-to-end rate (target ≥ 4 frames/s).
//   BM_DatasetRender: one catalog view rendered + effects (aircraft built once, as within a case).
//   BM_DatasetLabels: the COCO masks of that frame (one column-major pass) and their RLE strings.
//   BM_DatasetEncodeWrite: photo PNG + 16-bit instance PNG + float TIFF written (to /dev/shm).
//   BM_DatasetSha256: SHA-256 of the three files' bytes.
//
//   build/bench/preflight_dataset_bench
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "scenarios/coco_rle.h"
#include "scenarios/dataset.h"
#include "scenarios/sweep.h"
#include "scenarios/view.h"
#include "scenarios/world.h"
#include "sim/files.h"
#include "sim/pointing.h"

namespace preflight {
namespace {

// scenarios/examples/dataset_small.yaml without its comments (the bench runs from any folder).
const char* kYaml =
    "version: 1\nseed: 1901\nrobot:\n  checkpoints: [P3]\n"
    "  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 5}\n"
    "environment:\n  site: tarmac\n  time: day\n  sky: clear\n"
    "  sun_elevation_deg: {uniform: [25, 60]}\n  sun_azimuth_deg: {uniform: [0, 360]}\n";

std::string ScenarioFile() {
  static const std::string path = [] {
    const auto p = std::filesystem::temp_directory_path() / "preflight_dataset_bench.yaml";
    WriteFileAtomic(p, kYaml);
    return p.string();
  }();
  return path;
}

struct Frame {
  CaseRecord record;
  ViewRenderer renderer;
  ViewPlan plan;
  RenderedView view;
  Frame() {
    const Sweep sw = LoadSweep(ScenarioFile(), 1);
    record = SampleCase(sw, 0);
    const PtzCameraConfig cam = WorldPtzCamera(record.world);
    const Catalog believed = WorldBelievedCatalog(record.world, record.seed);
    const CatalogItem& item = believed.Item("oxygen_bay");
    const PtzState d = BlindPoint(cam, BelievedPoseOf(FindStation(record.world, "P3")), item.p_AI,
                                  WorldZoom(record.world, cam, item.zoom));
    plan = PlanView(record, cam, "P3", "dataset/oxygen_bay/catalog", d);
    renderer.SetCase(record);
    view = renderer.Render(plan);
  }
};

Frame& TheFrame() {
  static Frame f;
  return f;
}

void BM_DatasetSample(benchmark::State& state) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "preflight_dataset_bench";
  DatasetOptions o;
  o.file = ScenarioFile();
  o.count = 1;
  o.out_dir = out.string();
  o.overwrite = true;
  int64_t frames = 0;
  for (auto _ : state) frames += WriteDataset(o).images;
  std::filesystem::remove_all(out);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DatasetSample)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_DatasetRender(benchmark::State& state) {
  Frame& f = TheFrame();
  for (auto _ : state) benchmark::DoNotOptimize(f.renderer.Render(f.plan).photo.data.data());
}
BENCHMARK(BM_DatasetRender)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DatasetLabels(benchmark::State& state) {
  Frame& f = TheFrame();
  const RasterFrame& fr = f.view.frame;
  const Aircraft& ac = f.renderer.aircraft();
  size_t chars = 0;
  for (auto _ : state) {
    std::vector<int> lut(65536, -1);
    std::vector<std::string> items;
    for (const VisibleObject& o : fr.items) items.push_back(o.item_id.empty() ? o.name : o.item_id);
    for (size_t i = 0; i < ac.model.parts.size(); ++i)
      for (size_t j = 0; j < items.size(); ++j)
        if (ac.model.parts[i].item_id == items[j]) lut[i + 1] = static_cast<int>(j);
    const auto masks = EncodeLabelMasks(fr.instance.data(), fr.width, fr.height, lut, static_cast<int>(items.size()));
    for (const CocoRle& m : masks) chars += RleToString(m.counts).size();
  }
  benchmark::DoNotOptimize(chars);
}
BENCHMARK(BM_DatasetLabels)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DatasetEncodeWrite(benchmark::State& state) {
  Frame& f = TheFrame();
  const RasterFrame& fr = f.view.frame;
  const std::filesystem::path dir = std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
  for (auto _ : state) {
    WriteRasterPng((dir / "pf_bench_image.png").string(), fr.width, fr.height, f.view.photo.data.data(), 3);
    WriteRasterPng16((dir / "pf_bench_instance.png").string(), fr.width, fr.height, fr.instance.data());
    WriteFileAtomic(dir / "pf_bench_depth.tiff", EncodeFloatTiff(fr.width, fr.height, fr.depth));
  }
  for (const char* n : {"pf_bench_image.png", "pf_bench_instance.png", "pf_bench_depth.tiff"}) std::filesystem::remove(dir / n);
}
BENCHMARK(BM_DatasetEncodeWrite)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DatasetSha256(benchmark::State& state) {
  Frame& f = TheFrame();
  const RasterFrame& fr = f.view.frame;
  const std::string depth = EncodeFloatTiff(fr.width, fr.height, fr.depth);
  for (auto _ : state) benchmark::DoNotOptimize(Sha256Hex(depth));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(depth.size()));
}
BENCHMARK(BM_DatasetSha256)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace preflight

BENCHMARK_MAIN();
