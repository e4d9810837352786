// `preflight run | sweep | reproduce` (issue 6): the closed loop — scan simulation, the fuselage
// inspector as the robot runs it, scores against the truth — with metrics.json, junit.xml,
// report.html and one failure record per failing scan (scenarios/run_report.h).
//
// Exit codes: 0 done (and the gate, if any, passed); 1 the gate failed (failing numbers printed);
// 2 bad input; 3 environment failure. `reproduce` exits 1 when the replay differs from the record.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>

#include "scenarios/campaign.h"
#include "scenarios/commands.h"
#include "scenarios/json_parse.h"
#include "scenarios/merge.h"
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
  bool for_merge = false;
  bool no_closeup = false;
  bool no_survey_retake = false;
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
    cmd->add_flag("--no-survey-retake", no_survey_retake,
                  "Inspect the first survey shot whatever range it measured (default: a survey that saw nothing "
                  "or sits off its standoff is taken again from the measured skin, issue 22)");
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
    o.survey.enabled = !no_survey_retake;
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
  for (const std::string& line : SummaryLines(s, out, timings)) PrintOut(line);
  return s.gate_passed ? 0 : 1;
}

int RunRun(const LoopArgs& a) {
  CheckOutFolder(a.out, a.file);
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

// The identity inputs of `sweep` (sim/resume.h): everything the output bytes depend on.
SweepInputs InputsOf(const LoopArgs& a, const Sweep& sw, const RunOptions& o, const Shard& shard) {
  SweepInputs in;
  in.file = a.file;
  in.source_hash = CombinedSourceHash(sw.sources);
  in.seed = sw.seed;
  in.samples = sw.Count();
  in.shard = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  in.run_options = RunOptionsJson(o);
  in.all_scans = a.all_scans;
  in.gate = a.gate;
  in.zero_timings = ZeroTimings();
  in.for_merge = a.for_merge;
  return in;
}

void CheckJobs(int jobs) {
  if (jobs < 1 || jobs > 64) throw InputError("--jobs " + std::to_string(jobs) + " is out of range (valid: 1 .. 64)");
}

int RunSweep(const LoopArgs& a) {
  CheckOutFolder(a.out, a.file);
  const RunOptions o = a.Options();
  CheckJobs(a.jobs);
  const std::vector<GateTerm> gate = a.gate.empty() ? std::vector<GateTerm>{} : ParseGate(a.gate);
  const Shard shard = Shard::Parse(a.shard);
  const Sweep sw = LoadSweep(a.file, a.has_count ? std::optional<int64_t>(ParseCount(a.count_text)) : std::nullopt);
  const std::vector<int64_t> ks = ShardIndices(sw.Count(), shard);
  const SweepInputs inputs = InputsOf(a, sw, o, shard);
  RunOutputOptions ro;
  ro.all_scans = a.all_scans;
  ro.title = SweepTitle(a.file, a.shard);
  ro.command = SweepCommandLine(a.file, a.out, a.shard);
  ro.zero_timings = inputs.zero_timings;
  ResumableDir dir(a.out, inputs.Identity(), a.overwrite);
  RunCollector col(&dir.dir(), ro, o);
  // Every case's outcome as bytes (sample index -> key, payload), for the merge parts.
  std::map<int64_t, std::pair<std::string, std::string>> kept;
  std::mutex kept_mutex;
  std::vector<int64_t> todo;
  for (const int64_t k : ks) {
    const std::string key = fs::path(CaseFileName(k)).stem().string();
    const auto it = dir.finished().find(key);
    if (it == dir.finished().end()) {
      todo.push_back(k);
    } else {
      col.Restore(it->second);
      if (a.for_merge) kept[k] = {key, it->second};
    }
  }
  ProgressMeter progress("sweep", static_cast<int64_t>(ks.size()), static_cast<int64_t>(ks.size() - todo.size()),
                         a.out, a.force);
  auto sink = [&](int64_t order, const CaseOutcome& outcome) {
    const RunCollector::Added added = col.Add(order, outcome);
    std::vector<std::pair<std::string, std::string>> files;
    for (const auto& f : added.files) files.emplace_back(f, "");
    progress.Done(dir.FinishCase(outcome.case_id, files, added.payload));
    if (a.for_merge) {
      std::lock_guard<std::mutex> lock(kept_mutex);
      kept[order] = {outcome.case_id, added.payload};
    }
  };
  auto make = [&](size_t i) {
    return CampaignCase{todo[i], fs::path(CaseFileName(todo[i])).stem().string(), SampleCase(sw, todo[i])};
  };
  // The first case alone, so the estimate (and the disk check) comes before the rest is started.
  const size_t first = todo.empty() ? 0 : 1;
  RunCampaign(first, make, o, 1, sink);
  RunCampaign(
      todo.size() - first, [&](size_t i) { return make(i + first); }, o, a.jobs, sink);
  const auto sum = col.Finish(SweepProvenance(inputs, a.shard), gate);
  if (a.for_merge) WriteShardParts(dir.dir(), inputs.Identity(), inputs, kept);
  dir.Commit();
  const int code = Report(sum, a.out, a.timings);
  if (a.for_merge && code == 1) {
    // A shard's gate covers only its own cases: the sweep's verdict is the merge's (issue 20).
    PrintOut("(--for-merge: the gate of this shard alone; `preflight merge` judges the whole sweep's gate)");
    return 0;
  }
  return code;
}

int RunReproduce(const LoopArgs& a) {
  CheckOutFolder(a.out, a.file);
  std::error_code ec;
  if (!fs::is_regular_file(a.file, ec))
    throw InputError("cannot read '" + a.file + "': no such file (valid: a failure record or a case .json)");
  const std::string text = ReadFile(a.file);
  nlohmann::ordered_json j = ParseJsonText(text, a.file);
  // `format: 5` or `kind: 5` were "malformed JSON value: type must be string" without file or key.
  for (const char* k : {"format", "kind"})
    if (j.is_object() && j.contains(k) && !j[k].is_string())
      throw InputError(a.file + ": " + k + ": expected a string, got " + j[k].dump());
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

// The sweep's options on `cmd` (the command, and the parser of `preflight slurm sweep … -- ARGS`).
void AddSweepOptions(CLI::App* cmd, LoopArgs* a) {
  cmd->add_option("SWEEP", a->file, "Sweep or scenario YAML")->required();
  cmd->add_option("--shard", a->shard, "i/n: run the samples k with k mod n == i (default 0/1)");
  cmd->add_option("--jobs", a->jobs, "Cases in parallel (outputs do not depend on it; default 1)");
  cmd->add_option("--count", a->count_text, "Samples (overrides the sweep's samples:)");
  cmd->add_flag("--overwrite", a->overwrite,
                "Replace an --out folder written by another command whole (default: refused; the same command "
                "resumes a killed run)");
  cmd->add_flag("--force", a->force, "Run even when the estimated output does not fit on the disk");
  cmd->add_flag("--all-scans", a->all_scans, "Write scans/ for every scan (default: failing scans only)");
  cmd->add_flag("--for-merge", a->for_merge,
                "Also keep every case's outcome (DIR/shard/) so that `preflight merge` can join this shard with the "
                "others into the unsharded sweep's outputs; the exit code then ignores the gate (merge judges it)");
  a->AddCommon(cmd);
}

// After parsing: which of the options were given.
void NoteGiven(CLI::App* cmd, LoopArgs* a) {
  a->has_count = cmd->get_option("--count")->count() > 0;
  a->has_alpha = cmd->get_option("--alpha-deg")->count() > 0;
}

void SetupSweep(CLI::App& root, int* exit_code) {
  auto a = std::make_shared<LoopArgs>();
  CLI::App* cmd = root.add_subcommand(
      "sweep", "Closed loop over a sweep (or a scenario with --count): metrics, JUnit, report, failure records; "
               "--gate fails the exit code");
  AddSweepOptions(cmd, a.get());
  cmd->callback([a, cmd, exit_code] {
    NoteGiven(cmd, a.get());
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

// Declared in tools/cmd_slurm.cc (its only user).
SweepInputs SweepShardInputs(const std::string& file, const std::vector<std::string>& args, const std::string& shard) {
  for (const std::string& x : args)
    for (const char* own : {"--shard", "--out", "--jobs", "--for-merge", "--overwrite"})
      if (x == own || x.rfind(std::string(own) + "=", 0) == 0)
        throw InputError(std::string("sweep argument '") + x + "': set by the job script itself (valid after --: the "
                         "sweep's other options, e.g. --count N --gate EXPR --all-scans)");
  CLI::App app("preflight sweep");
  LoopArgs a;
  AddSweepOptions(&app, &a);
  std::vector<std::string> argv = {file};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--out", "unused", "--shard", shard, "--for-merge"});
  std::reverse(argv.begin(), argv.end());  // CLI11 takes them last first
  try {
    app.parse(argv);
  } catch (const CLI::ParseError& e) {
    throw InputError(std::string("sweep arguments: ") + e.what() + " (valid: the options of `preflight sweep --help`)");
  }
  NoteGiven(&app, &a);
  const RunOptions o = a.Options();
  if (!a.gate.empty()) ParseGate(a.gate);
  const Sweep sw = LoadSweep(a.file, a.has_count ? std::optional<int64_t>(ParseCount(a.count_text)) : std::nullopt, false);
  return InputsOf(a, sw, o, Shard::Parse(shard));
}

PREFLIGHT_COMMAND(50, "run", SetupRun);
PREFLIGHT_COMMAND(51, "sweep", SetupSweep);
PREFLIGHT_COMMAND(52, "reproduce", SetupReproduce);

}  // namespace preflight::cli
