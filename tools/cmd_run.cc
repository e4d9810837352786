// `preflight run | sweep | reproduce` (issue 6): the closed loop — scan simulation, the fuselage
// inspector as the robot runs it, scores against the truth — with metrics.json, junit.xml,
// report.html and one failure record per failing scan (scenarios/run_report.h).
//
// Exit codes: 0 done (and the gate, if any, passed); 1 the gate failed (failing numbers printed);
// 2 bad input; 3 environment failure. `reproduce` exits 1 when the replay differs from the record.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "scenarios/campaign.h"
#include "scenarios/commands.h"
#include "scenarios/json_parse.h"
#include "scenarios/runner.h"
#include "scenarios/sweep.h"
#include "scenarios/walkaround_report.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "sim/resume.h"
#include "sim/version.h"
#include "scenarios/case_record.h"
#include "tools/cli_util.h"
#include "tools/command.h"
#include "scenarios/run_report.h"

namespace preflight::cli {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string F(double v, int prec) {
  if (!std::isfinite(v)) return "undefined";
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}

/// Options shared by the three commands.
struct LoopArgs {
  std::string file;
  std::string out;
  std::string mode;
  std::string reference = "radome";
  double alpha_deg = 0;
  double depth_limit_pct = 10;
  std::string gate;
  bool timings = false;
  bool has_alpha = false;
  // run
  std::string station;
  uint64_t seed = 0;
  bool has_seed = false;
  bool no_alpha_study = false;
  // sweep
  std::string shard = "0/1";
  int jobs = 1;
  std::string count_text;
  bool has_count = false;
  bool overwrite = false, force = false;
  bool all_scans = false;
  bool no_closeup = false;
  double closeup_standoff = CloseupPolicy{}.standoff;
  bool no_walkaround = false, no_refocus = false, no_recentre = false;
  bool refreeze = false;  // reproduce

  void AddCommon(CLI::App* cmd) {
    cmd->add_option("--out", out, "Output folder")->required();
    cmd->add_option("--mode", mode, "one-shot or scanning (default: the scenario's scanner.mode)");
    cmd->add_option("--reference", reference,
                    "CAD reference surface for the inspector: never, radome (default: where the curvature is strong), "
                    "always");
    cmd->add_option("--alpha-deg", alpha_deg, "Angle threshold αth of region growing (default 0.25, thesis §4.6)");
    cmd->add_option("--depth-limit-pct", depth_limit_pct,
                    "A depth error above this is a failure with a case record (default 10)");
    cmd->add_option("--gate", gate, "Pass/fail gate, e.g. \"fnr<=0,depth_err_max_pct<=10\" (exit 1 when it fails)");
    cmd->add_flag("--timings", timings, "Print the per-stage timings");
    cmd->add_flag("--no-closeup", no_closeup,
                  "Characterize every defect from the survey scan alone (default: small dents/protrusions are "
                  "re-scanned from close up, E9)");
    cmd->add_option("--closeup-standoff", closeup_standoff,
                    "Scanner standoff of the close-up re-scans, metres (default 0.45; valid 0.4–1.0)");
    cmd->add_flag("--no-walkaround", no_walkaround, "Skip the walk-around of robot.checkpoints (scans only)");
    cmd->add_flag("--no-refocus", no_refocus,
                  "Walk-around: do not take a blurred image again (the thesis's loop; default: once)");
    cmd->add_flag("--no-recentre", no_recentre,
                  "Walk-around: zoom on the blind pointing without re-centring on the detection first");
  }

  RunOptions Options() const {
    RunOptions o;
    if (!mode.empty()) o.mode = ParseScanMode(mode);
    o.reference = ParseReferencePolicy(reference);
    if (has_alpha) {
      if (!(alpha_deg > 0 && alpha_deg < 90))
        throw InputError("--alpha-deg " + F(alpha_deg, 4) + " is out of range (valid: 0 < αth < 90 degrees)");
      o.inspector.angle_threshold = alpha_deg * kDegToRad;
    }
    if (!(depth_limit_pct > 0 && std::isfinite(depth_limit_pct)))
      throw InputError("--depth-limit-pct " + F(depth_limit_pct, 3) + " must be > 0");
    o.depth_err_limit_pct = depth_limit_pct;
    o.closeup.enabled = !no_closeup;
    o.walkaround = !no_walkaround;
    if (no_refocus) o.walkaround_options.acquisition.refocus_retries = 0;
    if (no_recentre) o.walkaround_options.acquisition.recentre = false;
    o.closeup.standoff = closeup_standoff;
    std::string err;
    if (!o.closeup.IsValid(&err)) throw InputError("--closeup-standoff: " + err);
    return o;
  }
};

std::string CaseIdOf(const std::string& path) { return fs::path(path).stem().string(); }

// PREFLIGHT_ZERO_TIMINGS=1: every wall time written as 0 (whole output trees compare byte for byte).
bool ZeroTimings() {
  const char* v = std::getenv("PREFLIGHT_ZERO_TIMINGS");
  return v && std::string(v) == "1";
}

int Report(const RunCollector::Summary& s, const std::string& out, bool timings) {
  const RunMetrics& m = s.metrics;
  std::string msg = "wrote " + out + ":";
  const bool clouds = m.clouds > 0 || s.items == 0;
  if (clouds)
    msg += " " + std::to_string(m.clouds) + " clouds, " + std::to_string(m.detected) + "/" + std::to_string(m.defects) +
           " defects found, " + std::to_string(m.false_defects) + " false defects, " +
           std::to_string(m.features_as_defects) + " features as defects, depth error " + F(m.depth_err_mean_pct, 2) +
           " % mean / " + F(m.depth_err_max_pct, 2) + " % max, " + std::to_string(s.failing_scans) + " failing scan(s)";
  if (s.items > 0) {
    auto v = [&s](const std::string& k) {
      const auto it = s.walkaround.find(k);
      return it == s.walkaround.end() ? std::nan("") : it->second;
    };
    msg += std::string(clouds ? "\n" : " ") + "walk-around: " + std::to_string(s.items) + " items, detection " + F(100 * v("walkaround.detection"), 1) +
           " %, TP " + F(v("walkaround.tp"), 0) + " FP " + F(v("walkaround.fp"), 0) + " TN " + F(v("walkaround.tn"), 0) +
           " FN " + F(v("walkaround.fn"), 0) + ", " + std::to_string(s.failing_items) + " failing item(s)";
    if (!s.not_inspected.empty())
      msg += "; " + std::to_string(s.not_inspected.size()) + " item(s) without an image inspector yet";
  }
  if (timings && clouds)
    msg += "\ntimings per cloud: scan " + F(m.scan_mean_s * 1e3, 1) + " ms, inspect " + F(m.inspect_mean_s * 1e3, 1) +
           " ms (D1 " + F(m.d1_mean_s * 1e3, 1) + ", D2 " + F(m.d2_mean_s * 1e3, 1) + ", D3 " + F(m.d3_mean_s * 1e3, 1) +
           ", D4 " + F(m.d4_mean_s * 1e3, 1) + ", C1 " + F(m.c1_mean_s * 1e3, 1) + ", C2 " + F(m.c2_mean_s * 1e3, 1) +
           ", C3 " + F(m.c3_mean_s * 1e3, 1) + ", C4 " + F(m.c4_mean_s * 1e3, 1) + "), close-ups " +
           F(m.closeup_mean_s * 1e3, 1) + " ms (" + std::to_string(m.closeups) + " in all: " +
           std::to_string(m.closeups_merged) + " merged, " + std::to_string(m.closeups_refuted) + " refuted)";
  if (timings && s.items > 0) {
    msg += "\ntimings per walk-around item (" + F(s.item_images_mean, 1) + " images): render " +
           F(s.item_render_mean_s * 1e3, 1) + " ms, robot " + F(s.item_inspect_mean_s * 1e3, 1) + " ms (";
    bool first = true;
    for (const auto& [k, v] : s.item_stage_mean_s) {
      msg += std::string(first ? "" : ", ") + k + " " + F(v * 1e3, 1);
      first = false;
    }
    msg += ")";
  }
  PrintOut(msg);
  if (!s.gate_passed) {
    std::string g = "gate FAILED:";
    for (const GateResult& r : s.gate)
      if (!r.passed) g += " " + r.term.text + " (value " + F(r.value, 4) + ")";
    PrintOut(g);
    return 1;
  }
  if (!s.gate.empty()) PrintOut("gate passed");
  return 0;
}

int RunRun(const LoopArgs& a) {
  CheckOutFolder(a.out);
  RunOptions o = a.Options();
  if (!a.no_alpha_study) o.alpha_study_deg = {0.1, 0.15, 0.25, 0.5, 1.0};
  const std::vector<GateTerm> gate = a.gate.empty() ? std::vector<GateTerm>{} : ParseGate(a.gate);
  const CaseRecord rec = LoadCaseOrScenario(a.file, a.has_seed ? std::optional<uint64_t>(a.seed) : std::nullopt);
  Runner runner(o);
  const CaseOutcome outcome = runner.Run(rec, CaseIdOf(a.file), a.station);
  if (outcome.scans.empty() && outcome.items.empty())
    throw InputError("'" + a.file + "' has no scanner.targets and no walk-around item with an image inspector at its "
                     "robot.checkpoints: nothing to run (valid: a hangar scenario, or robot.checkpoints with the oxygen "
                     "bay's P3 or the static ports' P4 / P12)");
  StagedDir dir(a.out);
  RunOutputOptions ro;
  ro.title = "preflight run: " + CaseIdOf(a.file);
  ro.command = "preflight run " + a.file + " --out " + a.out;
  RunCollector col(&dir, ro, o);
  col.Add(0, outcome);
  MetricsProvenance prov;
  prov.preflight_version = VersionString();
  prov.input = a.file;
  prov.source_hash = rec.source_hash;
  prov.seed = rec.seed;
  const auto sum = col.Finish(prov, gate);
  dir.Commit();
  return Report(sum, a.out, a.timings);
}

int RunSweep(const LoopArgs& a) {
  const RunOptions o = a.Options();
  if (a.jobs < 1 || a.jobs > 64) throw InputError("--jobs " + std::to_string(a.jobs) + " is out of range (valid: 1 .. 64)");
  const std::vector<GateTerm> gate = a.gate.empty() ? std::vector<GateTerm>{} : ParseGate(a.gate);
  const Shard shard = Shard::Parse(a.shard);
  const Sweep sw = LoadSweep(a.file, a.has_count ? std::optional<int64_t>(ParseCount(a.count_text)) : std::nullopt);
  const std::vector<int64_t> ks = ShardIndices(sw.Count(), shard);
  RunOutputOptions ro;
  ro.all_scans = a.all_scans;
  ro.title = "preflight sweep: " + CaseIdOf(a.file) + " (shard " + a.shard + ")";
  ro.command = "preflight sweep " + a.file + " --out " + a.out + " --shard " + a.shard;
  ro.zero_timings = ZeroTimings();
  // The command's identity (sim/resume.h): everything the output bytes depend on.
  nlohmann::ordered_json id;
  id["file"] = a.file;
  id["source_hash"] = CombinedSourceHash(sw.sources);
  id["seed"] = sw.seed;
  id["samples"] = sw.Count();
  id["shard"] = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  id["run_options"] = nlohmann::ordered_json::parse(RunOptionsJson(o));
  id["all_scans"] = a.all_scans;
  id["gate"] = a.gate;
  id["zero_timings"] = ro.zero_timings;
  ResumableDir dir(a.out, CommandIdentity{"sweep", id.dump()}, a.overwrite);
  RunCollector col(&dir.dir(), ro, o);
  std::vector<int64_t> todo;
  for (const int64_t k : ks) {
    const std::string key = fs::path(CaseFileName(k)).stem().string();
    const auto it = dir.finished().find(key);
    if (it == dir.finished().end()) todo.push_back(k);
    else col.Restore(it->second);
  }
  ProgressMeter progress("sweep", static_cast<int64_t>(ks.size()), static_cast<int64_t>(ks.size() - todo.size()),
                         a.out, a.force);
  auto sink = [&](int64_t order, const CaseOutcome& outcome) {
    const RunCollector::Added added = col.Add(order, outcome);
    std::vector<std::pair<std::string, std::string>> files;
    for (const auto& f : added.files) files.emplace_back(f, "");
    progress.Done(dir.FinishCase(outcome.case_id, files, added.payload));
  };
  auto make = [&](size_t i) {
    return CampaignCase{todo[i], fs::path(CaseFileName(todo[i])).stem().string(), SampleCase(sw, todo[i])};
  };
  // The first case alone, so the estimate (and the disk check) comes before the rest is started.
  const size_t first = todo.empty() ? 0 : 1;
  RunCampaign(first, make, o, 1, sink);
  RunCampaign(
      todo.size() - first, [&](size_t i) { return make(i + first); }, o, a.jobs, sink);
  MetricsProvenance prov;
  prov.preflight_version = VersionString();
  prov.input = a.file;
  prov.source_hash = CombinedSourceHash(sw.sources);
  prov.seed = sw.seed;
  prov.shard = a.shard;
  const auto sum = col.Finish(prov, gate);
  dir.Commit();
  return Report(sum, a.out, a.timings);
}

int RunReproduce(const LoopArgs& a) {
  CheckOutFolder(a.out);
  std::error_code ec;
  if (!fs::is_regular_file(a.file, ec))
    throw InputError("cannot read '" + a.file + "': no such file (valid: a failure record or a case .json)");
  const std::string text = ReadFile(a.file);
  nlohmann::ordered_json j = ParseJsonText(text, a.file);
  CaseRecord rec;
  RunOptions o = a.Options();
  std::string case_id = CaseIdOf(a.file), scan_id;
  std::optional<ScanHashes> expected;
  std::optional<ViewHashes> expected_view;
  if (j.is_object() && j.value("format", "") == "preflight-failure/1" && j.value("kind", "scan") == "view") {
    for (const char* k : {"case_id", "checkpoint", "item_id", "run_options", "expected", "case"})
      if (!j.contains(k)) throw InputError(a.file + ": " + k + ": missing (a preflight-failure/1 view record)");
    rec = CaseFromJson(j["case"].dump(), a.file + ": case");
    o = RunOptionsFromJson(j["run_options"].dump(), a.file);
    try {
      case_id = j["case_id"].get<std::string>();
      scan_id = j["checkpoint"].get<std::string>() + "/" + j["item_id"].get<std::string>();
      expected_view = ViewHashes{j["expected"].at("image_hashes").get<std::vector<std::string>>(),
                                 j["expected"].at("verdict_hash").get<std::string>()};
    } catch (const nlohmann::json::exception& e) {
      throw InputError(a.file + ": wrong type or missing key in a view record: " + e.what());
    }
  } else if (j.is_object() && j.value("format", "") == "preflight-failure/1") {
    for (const char* k : {"case_id", "scan_id", "run_options", "expected", "case"})
      if (!j.contains(k)) throw InputError(a.file + ": " + k + ": missing (a preflight-failure/1 record)");
    rec = CaseFromJson(j["case"].dump(), a.file + ": case");
    o = RunOptionsFromJson(j["run_options"].dump(), a.file);
    // Wrong types are bad input (exit 2), not an internal error (issue 24).
    for (const char* k : {"case_id", "scan_id"})
      if (!j[k].is_string()) throw InputError(a.file + ": " + k + ": expected a string, got " + j[k].dump());
    const auto& e = j["expected"];
    if (!e.is_object() || !e.contains("cloud_pcd_hash") || !e["cloud_pcd_hash"].is_string() ||
        !e.contains("verdict_hash") || !e["verdict_hash"].is_string())
      throw InputError(a.file + ": expected: expected {\"cloud_pcd_hash\": \"…\", \"verdict_hash\": \"…\"}, got " +
                       e.dump());
    case_id = j["case_id"].get<std::string>();
    scan_id = j["scan_id"].get<std::string>();
    expected = ScanHashes{e["cloud_pcd_hash"].get<std::string>(), e["verdict_hash"].get<std::string>()};
  } else {
    rec = CaseFromJson(text, a.file);
  }
  Runner runner(o);
  const CaseOutcome outcome = runner.Run(rec, case_id, scan_id);
  StagedDir dir(a.out);
  RunOutputOptions ro;
  ro.title = "preflight reproduce: " + case_id + (scan_id.empty() ? "" : " / " + scan_id);
  ro.command = "preflight reproduce " + a.file + " --out " + a.out;
  RunCollector col(&dir, ro, o);
  col.Add(0, outcome);
  MetricsProvenance prov;
  prov.preflight_version = VersionString();
  prov.input = a.file;
  prov.source_hash = rec.source_hash;
  prov.seed = rec.seed;
  const auto sum = col.Finish(prov, {});
  dir.Commit();
  int code = Report(sum, a.out, a.timings);
  if (expected && !outcome.scans.empty()) {
    const ScanHashes got = HashesOf(outcome.scans.front());
    const bool same = got.cloud == expected->cloud && got.verdict == expected->verdict;
    PrintOut(same ? "reproduced: cloud " + got.cloud + " and verdict " + got.verdict + " are identical to the record"
                  : "NOT reproduced: cloud " + got.cloud + " (recorded " + expected->cloud + "), verdict " + got.verdict +
                        " (recorded " + expected->verdict + ")");
    if (!same) code = 1;
  }
  if (a.refreeze) {
    if (!expected && !expected_view)
      throw InputError("--refreeze: '" + a.file + "' is not a failure record (valid: a failures/*.json record)");
    nlohmann::ordered_json f = j;
    f["run_options"] = nlohmann::ordered_json::parse(RunOptionsJson(o));
    if (expected && !outcome.scans.empty()) {
      const ScanHashes got = HashesOf(outcome.scans.front());
      f["expected"] = {{"cloud_pcd_hash", got.cloud}, {"verdict_hash", got.verdict}};
      f["failures"] = outcome.scans.front().failures;
      if (!f.contains("kind")) f["kind"] = "scan";
    }
    if (expected_view && !outcome.items.empty()) {
      const ViewHashes got = HashesOf(outcome.items.front());
      f["expected"] = {{"image_hashes", got.images}, {"verdict_hash", got.verdict}};
      f["failures"] = outcome.items.front().failures;
    }
    // Key order of a freshly written record: format, kind, then the rest as they were.
    nlohmann::ordered_json g;
    g["format"] = f["format"];
    g["kind"] = f["kind"];
    for (auto it = f.begin(); it != f.end(); ++it)
      if (it.key() != "format" && it.key() != "kind") g[it.key()] = it.value();
    WriteFileAtomic(a.file, g.dump(2) + "\n");
    PrintOut("re-frozen: " + a.file);
    return 0;
  }
  if (expected_view && !outcome.items.empty()) {
    const ViewHashes got = HashesOf(outcome.items.front());
    const bool same = got.images == expected_view->images && got.verdict == expected_view->verdict;
    std::string imgs;
    for (const auto& h : got.images) imgs += (imgs.empty() ? "" : ",") + h;
    PrintOut(same ? "reproduced: " + std::to_string(got.images.size()) + " images and verdict " + got.verdict +
                        " are identical to the record"
                  : "NOT reproduced: images " + imgs + ", verdict " + got.verdict + " (recorded " +
                        expected_view->verdict + ")");
    if (!same) code = 1;
  }
  return code;
}

void SetupRun(CLI::App& root, int* exit_code) {
  auto a = std::make_shared<LoopArgs>();
  CLI::App* cmd = root.add_subcommand(
      "run", "Closed loop on one case or scenario: scan every target and walk around every checkpoint (PTZ "
             "acquisition and item inspectors), score; DIR/metrics.json, junit.xml, report.html, scans/, views/, "
             "failures/");
  cmd->add_option("CASE_OR_SCENARIO", a->file, "Case JSON or scenario YAML")->required();
  cmd->add_option("--station", a->station, "Run only this scan target id, or only this walk-around item CHECKPOINT/ITEM");
  auto* seed = cmd->add_option("--seed", a->seed, "Seed for resolving a scenario (default: the scenario's seed)")
                   ->check(SeedValidator());
  a->AddCommon(cmd);
  auto* alpha = cmd->get_option("--alpha-deg");
  cmd->add_flag("--no-alpha-study", a->no_alpha_study, "Skip the report's αth study (5 extra inspector runs per cloud)");
  cmd->callback([a, seed, alpha, exit_code] {
    a->has_seed = seed->count() > 0;
    a->has_alpha = alpha->count() > 0;
    *exit_code = RunRun(*a);
  });
}

void SetupSweep(CLI::App& root, int* exit_code) {
  auto a = std::make_shared<LoopArgs>();
  CLI::App* cmd = root.add_subcommand(
      "sweep", "Closed loop over a sweep (or a scenario with --count): metrics, JUnit, report, failure records; "
               "--gate fails the exit code");
  cmd->add_option("SWEEP", a->file, "Sweep or scenario YAML")->required();
  cmd->add_option("--shard", a->shard, "i/n: run the samples k with k mod n == i (default 0/1)");
  cmd->add_option("--jobs", a->jobs, "Cases in parallel (outputs do not depend on it; default 1)");
  auto* count = cmd->add_option("--count", a->count_text, "Samples (overrides the sweep's samples:)");
  cmd->add_flag("--overwrite", a->overwrite,
                "Replace an --out folder written by another command whole (default: refused; the same command "
                "resumes a killed run)");
  cmd->add_flag("--force", a->force, "Run even when the estimated output does not fit on the disk");
  cmd->add_flag("--all-scans", a->all_scans, "Write scans/ for every scan (default: failing scans only)");
  a->AddCommon(cmd);
  auto* alpha = cmd->get_option("--alpha-deg");
  cmd->callback([a, count, alpha, exit_code] {
    a->has_count = count->count() > 0;
    a->has_alpha = alpha->count() > 0;
    *exit_code = RunSweep(*a);
  });
}

void SetupReproduce(CLI::App& root, int* exit_code) {
  auto a = std::make_shared<LoopArgs>();
  CLI::App* cmd = root.add_subcommand(
      "reproduce", "Replay a failure record (failures/*.json: a scan or a walk-around view) or a case bit-for-bit: "
                   "same cloud or images, same verdict");
  cmd->add_option("CASE", a->file, "Failure record or case JSON")->required();
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_flag("--timings", a->timings, "Print the per-stage timings");
  cmd->add_flag("--refreeze", a->refreeze,
                "Rewrite the failure record's expected hashes (and its run options) with this replay's, atomically: "
                "the documented way to re-freeze a record when an inspector change legitimately alters a verdict");
  cmd->callback([a, exit_code] { *exit_code = RunReproduce(*a); });
}

}  // namespace

PREFLIGHT_COMMAND(50, "run", SetupRun);
PREFLIGHT_COMMAND(51, "sweep", SetupSweep);
PREFLIGHT_COMMAND(52, "reproduce", SetupReproduce);

}  // namespace preflight::cli
