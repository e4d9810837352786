// The walk-around loop (issue 16 "Performance"):
//   BM_WalkaroundItemEndToEnd: one item at its checkpoint, everything the harness and the robot do
//     for it — every image the robot asks for rendered (1920×1080, shadows, effects), its
//     acquisition, detection, pose re-estimation and inspection, the scores. Target ≤ 0.5 s.
//     The aircraft and the rasterizer are built once (SetCase), as in a sweep.
//   BM_WalkaroundRobotSide: the robot's side alone on the same images, rendered once in set-up
//     (the acquisition replayed from the recorded images). Its counters give the per-image
//     inspector time (target ≤ 50 ms per 1920×1080 image) and the per-stage split.
//
//   BM_EngineRobotSide: the same for the engine at P6 (thesis §3.6.4; arg 0 clear, 1 missing
//     blade): Hough circle, centre refinement, the concentric circles and their DFT / sector tests.
//
//   build/bench/preflight_walkaround_bench
#include <benchmark/benchmark.h>

#include <map>
#include <string>
#include <vector>

#include "scenarios/case_record.h"
#include "scenarios/scenario.h"
#include "scenarios/view.h"
#include "scenarios/walkaround.h"
#include "scenarios/world.h"
#include "sim/rng.h"

namespace preflight {
namespace {

CaseRecord ItemCase(const std::string& checkpoint, const std::string& item, const std::string& state) {
  const std::string yaml = "version: 1\nseed: 3\nrobot:\n  checkpoints: [" + checkpoint + "]\n" +
                           "  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 5}\n" + "items:\n  " +
                           item + ": " + state + "\nenvironment: {site: tarmac, time: day, sky: clear}\n";
  return CaseFromSpec(LoadScenarioText(yaml, "bench.yaml"), 3);
}

RasterOptions LoopRasterOptions() {  // as the runner renders the walk-around (scenarios/runner.cc)
  RasterOptions o;
  o.compute_occlusion = false;
  return o;
}

struct Fixture {
  CaseRecord record;
  RobotPrior prior;
  PtzCameraConfig camera;
  ViewRenderer renderer{LoopRasterOptions()};
  std::string checkpoint, item;
  Fixture(const std::string& state, const std::string& cp = "P3", const std::string& id = "oxygen_bay")
      : record(ItemCase(cp, id, state)), prior(MakeRobotPrior(record)), checkpoint(cp), item(id) {
    camera = WorldPtzCamera(record.world);
    renderer.SetCase(record);
  }
};

void BM_WalkaroundItemEndToEnd(benchmark::State& state) {
  Fixture f(state.range(0) ? "{state: open, open_angle_deg: 5}" : "closed_latched");
  WalkaroundOptions o;
  int images = 0, n = 0;
  for (auto _ : state) {
    const ItemOutcome it = RunItem(f.renderer, f.record, "bench", f.prior.View(), f.camera, "P3", "oxygen_bay", o);
    images += static_cast<int>(it.images.size());
    ++n;
    benchmark::DoNotOptimize(it.scores.size());
  }
  state.counters["images"] = n ? static_cast<double>(images) / n : 0;
}
BENCHMARK(BM_WalkaroundItemEndToEnd)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

// The robot's side replayed on the images of one recorded RunItem (the acquisition fed the same
// photos); counters: images, wall seconds per image, per-stage milliseconds per image.
void ReplayRobotSide(benchmark::State& state, const RobotPrior& prior, const CaseRecord& record,
                     const std::string& station, const std::string& item, const ItemOutcome& rec,
                     const AcquisitionOptions& acquisition) {
  std::map<std::string, double> stages;
  int images = 0, n = 0;
  for (auto _ : state) {
    ItemAcquisition acq(prior.View(), BelievedPoseOf(FindStation(record.world, station)), station, item, acquisition);
    ItemAcquisition::ImageRequest r = acq.Next(nullptr);
    size_t k = 0;
    while (!r.done && k < rec.images.size()) r = acq.Next(&rec.images[k++].photo);
    for (const ImageRecord& ir : acq.result().images)
      for (const auto& [name, s] : ir.timings_s) stages[name] += s;
    images += static_cast<int>(k);
    ++n;
  }
  state.counters["images"] = n ? static_cast<double>(images) / n : 0;
  // Wall seconds per image (the loop's total time over the images it took).
  state.counters["s_per_image"] = benchmark::Counter(images, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  for (const auto& [name, s] : stages) state.counters[name + "_ms"] = images ? 1e3 * s / images : 0;
}

void BM_WalkaroundRobotSide(benchmark::State& state) {
  Fixture f(state.range(0) ? "{state: open, open_angle_deg: 5}" : "closed_latched");
  WalkaroundOptions o;
  o.keep_images = true;
  const ItemOutcome rec = RunItem(f.renderer, f.record, "bench", f.prior.View(), f.camera, "P3", "oxygen_bay", o);
  ReplayRobotSide(state, f.prior, f.record, "P3", "oxygen_bay", rec, o.acquisition);
}
BENCHMARK(BM_WalkaroundRobotSide)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The static port inspector (thesis §3.7.1, issue 18): the robot's side alone, as
// BM_WalkaroundRobotSide, on the left forward port at P4 (Arg 0 uncovered, 1 covered by a type-1
// pad), clear day, believed pose within 0.5 m / 5°.
void BM_StaticPortRobotSide(benchmark::State& state) {
  const std::string yaml = std::string("version: 1\nseed: 3\nrobot:\n  checkpoints: [P4]\n"
                                       "  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 5}\n"
                                       "items:\n  static_port_left_fwd: ") +
                           (state.range(0) ? "covered_type1" : "uncovered") +
                           "\nenvironment: {site: tarmac, time: day, sky: clear}\n";
  const CaseRecord record = CaseFromSpec(LoadScenarioText(yaml, "bench.yaml"), 3);
  const RobotPrior prior = MakeRobotPrior(record);
  const PtzCameraConfig camera = WorldPtzCamera(record.world);
  ViewRenderer renderer{LoopRasterOptions()};
  renderer.SetCase(record);
  WalkaroundOptions o;
  o.keep_images = true;
  const ItemOutcome rec = RunItem(renderer, record, "bench", prior.View(), camera, "P4", "static_port_left_fwd", o);
  ReplayRobotSide(state, prior, record, "P4", "static_port_left_fwd", rec, o.acquisition);
}
BENCHMARK(BM_StaticPortRobotSide)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The robot's side alone on `item` at `checkpoint` in `item_state` (a Fixture): the item is run
// once through the loop to render its images, then only the robot's side is timed on them.
void ItemRobotSide(benchmark::State& state, const std::string& item_state, const char* checkpoint, const char* item) {
  Fixture f(item_state, checkpoint, item);
  WalkaroundOptions o;
  o.keep_images = true;
  const ItemOutcome rec = RunItem(f.renderer, f.record, "bench", f.prior.View(), f.camera, f.checkpoint, f.item, o);
  ReplayRobotSide(state, f.prior, f.record, f.checkpoint, f.item, rec, o.acquisition);
}

// The engine inspector (thesis §3.6.4, issue 17): the robot's side alone on the left engine at P6
// (Arg 0 clear, 1 a missing blade), clear day, believed pose within 0.5 m / 5°.
void BM_EngineRobotSide(benchmark::State& state) {
  ItemRobotSide(state, state.range(0) ? "{state: missing_blade, blade_index: 5}" : "clear", "P6", "engine_left");
}
BENCHMARK(BM_EngineRobotSide)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The tyre inspector (thesis §3.7.2, issue 18): the robot's side alone on the left outer main tyre
// at P7 (Arg 0 new, 1 worn: grooves gone), clear day, believed pose within 0.5 m / 5°. Stages
// per image: grey, tyre_match (bilateral + NCC + regions), tyre_grabcut (GrabCut on the ROI at
// 120 px tyre height + clean-up), chock_lines (the precondition), frangi, profile.
void BM_TyreRobotSide(benchmark::State& state) {
  ItemRobotSide(state, state.range(0) ? "{state: worn, tread_depth_fraction: 0}" : "new", "P7", "tyre_main_left_outer");
}
BENCHMARK(BM_TyreRobotSide)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The wheel chock inspector (thesis §3.7.3, issue 18): the robot's side alone on the left main
// chock at P7 (Arg 0 removed, 1 in place), clear day, believed pose within 0.5 m / 5°.
void BM_ChockRobotSide(benchmark::State& state) {
  ItemRobotSide(state, state.range(0) ? "in_place" : "removed", "P7", "chock_main_left");
}
BENCHMARK(BM_ChockRobotSide)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The air inlet vent inspector (thesis §3.6.3, issue 17): the robot's side alone on the left vent
// at P4 (Arg 0 closed, 1 open 5°), clear day, believed pose within 0.5 m / 5°.
void BM_VentRobotSide(benchmark::State& state) {
  ItemRobotSide(state, state.range(0) ? "{state: open, open_angle_deg: 5}" : "closed", "P4", "air_inlet_vent_left");
}
BENCHMARK(BM_VentRobotSide)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The oxygen discharge indicator inspector (issue 17): the robot's side alone at P3 (Arg 0 intact,
// 1 discharged), clear day, believed pose within 0.5 m / 5°.
void BM_O2IndicatorRobotSide(benchmark::State& state) {
  ItemRobotSide(state, state.range(0) ? "discharged" : "intact", "P3", "oxygen_indicator");
}
BENCHMARK(BM_O2IndicatorRobotSide)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The Pitot probe inspector (thesis §3.6.5 / §3.6.6, issue 17): the robot's side alone on the left
// forward probe at P2 (Arg 0 intact, 1 covered, 2 broken at half its tube), clear day, believed
// pose within 0.5 m / 5°.
void BM_PitotRobotSide(benchmark::State& state) {
  const char* st[] = {"intact", "covered", "{state: broken, broken_fraction: 0.5, bend_deg: 0}"};
  ItemRobotSide(state, st[state.range(0)], "P2", "pitot_left_fwd");
}
BENCHMARK(BM_PitotRobotSide)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

}  // namespace
}  // namespace preflight

BENCHMARK_MAIN();
