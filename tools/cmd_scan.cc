// `preflight scan` (issue 5, "CLI contract"): one structured-light scan of the skin for a case or
// scenario, with per-point ground truth. The robot aims the pantograph + PTU rig at the target
// from its BELIEVED pose; the cloud is simulated from the TRUE pose (scenarios/scan_world.h).
//
// Outputs (written atomically through StagedDir; nothing is written when an argument is bad):
//   DIR/cloud.pcd    binary PCD v0.7, x y z float32 in the scanner frame S (metres): what the
//                    inspector gets (no labels: SPEC invariant 1)
//   DIR/cloud.ply    the same points, binary little-endian PLY
//   DIR/labels.bin   per-point truth (render/ray/cloud_io.h EncodeTruth: label, true depth,
//                    undisplaced and noise-free points, part, frame)
//   DIR/scan.json    X_AS true and believed, scanner parameters, defects with true depth/size/
//                    orientation and the scenario key of each, seed, case hash, version
//   DIR/height.png   height map of the cloud (residual from a smooth fit) with the true
//                    defects outlined
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <optional>
#include <sstream>

#include "assets/a320.h"
#include "render/ray/aircraft_scan.h"
#include "render/ray/cloud_io.h"
#include "scenarios/scan_report.h"
#include "scenarios/scan_world.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/version.h"
#include "scenarios/case_record.h"
#include "tools/cli_util.h"
#include "tools/command.h"

namespace preflight::cli {
namespace {
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::string Fixed(double v, int prec) {
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}

struct ScanArgs {
  std::string file;
  std::string station;
  std::string target;
  std::string mode;
  uint64_t seed = 0;
  bool has_seed = false;
  std::string out;
  bool timings = false;
};

Eigen::Vector3d ParseTarget(const std::string& text) {
  std::stringstream ss(text);
  std::string tok;
  std::vector<double> v;
  while (std::getline(ss, tok, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) v.clear(), v.resize(4);
    } catch (const std::exception&) {
      v.resize(4);
    }
  }
  if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
    throw InputError("--target '" + text + "' is not a point (valid: X,Y,Z in metres in the aircraft frame A)");
  return {v[0], v[1], v[2]};
}

int RunScan(const ScanArgs& a) {
  CheckOutFolder(a.out, a.file);
  if (!a.station.empty() && !a.target.empty())
    throw InputError("--station " + a.station + " and --target " + a.target + " are exclusive (valid: one of them)");
  std::optional<ScanMode> mode;
  if (!a.mode.empty()) mode = ParseScanMode(a.mode);
  std::optional<Eigen::Vector3d> p_target;
  if (!a.target.empty()) p_target = ParseTarget(a.target);

  const CaseRecord rec = LoadCaseOrScenario(a.file, a.has_seed ? std::optional<uint64_t>(a.seed) : std::nullopt);
  const ResolvedWorld& world = rec.world;
  WorldScanTarget target;
  if (p_target) {
    target = ScanTargetAt(world, *p_target);
  } else if (!a.station.empty()) {
    target = FindScanTarget(world, a.station);
  } else {
    const auto all = WorldScanTargets(world);
    if (all.empty())
      throw InputError("'" + a.file + "' has no scanner.targets (valid: give --target X,Y,Z)");
    target = all.front();
  }
  const ScanPlan plan = PlanScan(world, rec.seed, target, mode);

  auto t0 = Clock::now();
  const Aircraft ac = BuildA320(WorldA320Params(world), world.items);
  const double model_ms = MsSince(t0);
  t0 = Clock::now();
  const AircraftScanner scanner(ac);
  const double scene_ms = MsSince(t0);
  t0 = Clock::now();
  const ScanResult scan = scanner.Scan(plan.request);
  const double scan_ms = MsSince(t0);

  t0 = Clock::now();
  const std::string json = ScanRecordJson(rec, plan, scan, a.file);
  const std::string png = ScanHeightMapPng(plan, scan, "scan " + plan.target.id + " (" + ScanModeName(plan.request.mode) + ")");
  {
    StagedDir dir(a.out);
    WritePcd(dir.Path("cloud.pcd"), scan.cloud, /*with_labels=*/false);
    WritePly(dir.Path("cloud.ply"), scan.cloud, /*with_labels=*/false);
    WriteTruth(dir.Path("labels.bin"), scan.cloud);
    dir.Write("scan.json", json);
    dir.Write("height.png", png);
    dir.Commit();
  }
  const double write_ms = MsSince(t0);

  size_t rendered = 0, on_cloud = 0;
  for (const auto& d : scan.metadata.defects) rendered += d.rendered, on_cloud += d.points > 0;
  std::string msg = "wrote " + a.out + " (" + std::to_string(scan.cloud.size()) + " points, " +
                    ScanModeName(plan.request.mode) + ", target " + plan.target.id +
                    (plan.station_id.empty() ? "" : " from " + plan.station_id) + ", " + std::to_string(on_cloud) +
                    " of " + std::to_string(scan.metadata.defects.size()) + " skin features in the cloud" +
                    (plan.aim.reachable ? "" : ", rig aim: " + plan.aim.reason) + ")";
  if (a.timings)
    msg += "\ntimings: model " + Fixed(model_ms, 1) + " ms, scene " + Fixed(scene_ms, 1) + " ms, scan " +
           Fixed(scan_ms, 1) + " ms, write " + Fixed(write_ms, 1) + " ms";
  PrintOut(msg);
  return 0;
}

void SetupScan(CLI::App& root, int* exit_code) {
  auto a = std::make_shared<ScanArgs>();
  CLI::App* cmd = root.add_subcommand(
      "scan",
      "Simulate one structured-light scan of the skin with per-point truth: DIR/cloud.pcd, DIR/cloud.ply (x y z in "
      "the scanner frame S, m), DIR/labels.bin, DIR/scan.json, DIR/height.png");
  cmd->add_option("CASE_OR_SCENARIO", a->file, "Case JSON (used as is) or scenario YAML (resolved with --seed)")
      ->required();
  cmd->add_option("--station", a->station, "Scan target id of the scenario's scanner.targets (default: the first)");
  cmd->add_option("--target", a->target, "Scan this skin point instead: X,Y,Z in the aircraft frame A (metres)");
  cmd->add_option("--mode", a->mode, "one-shot or scanning (default: the scenario's scanner.mode)");
  auto* seed = cmd->add_option("--seed", a->seed, "Seed for resolving a scenario (default: the scenario's seed)")
                   ->check(SeedValidator());
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_flag("--timings", a->timings, "Print model / scene / scan / write times");
  cmd->callback([a, seed, exit_code] {
    a->has_seed = seed->count() > 0;
    *exit_code = RunScan(*a);
  });
}

}  // namespace

PREFLIGHT_COMMAND(41, "scan", SetupScan);

}  // namespace preflight::cli
