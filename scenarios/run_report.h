#pragma once
/// @file Outputs of the closed loop (`preflight run | sweep | reproduce`, the demo's hangar part):
/// metrics.json, junit.xml, report.html, per-scan folders and one failure record per failing
/// scan, all written into a StagedDir (nothing is visible until the caller commits).
///
/// Layout of DIR:
///   metrics.json, junit.xml, report.html
///   scans/<case>/<scan>/{cloud.pcd, labels.bin, scan.json, verdict.json, height.png}
///   failures/<case>__<scan>.json   (format "preflight-failure/1": what failed, the run options,
///                                   the expected cloud/verdict hashes and the whole case)
///   views/<case>/<checkpoint>/<item>/{image_<k>.png, overlay_<k>.jpg, item.json}  (walk-around)
///   failures/<case>__<checkpoint>__<item>.json  (kind "view": expected image and verdict hashes)

#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "scenarios/metrics.h"
#include "scenarios/runner.h"
#include "sim/files.h"

namespace preflight {

struct RunOutputOptions {
  /// Write scans/<case>/<scan>/ for every scan (run, reproduce) or only for failing ones (sweep).
  bool all_scans = true;
  int max_pictures = 24;        ///< height maps embedded in report.html
  std::string title = "preflight run";
  std::string command;          ///< the command line, shown in the report
  /// Sub-folder of the StagedDir everything goes into ("hangar/" for the demo; "" = top).
  std::string prefix;
  /// Write every wall time as 0 (environment PREFLIGHT_ZERO_TIMINGS=1), so whole output trees
  /// compare byte for byte (the resume test).
  bool zero_timings = false;
};

/// The run options a failure record stores (everything `reproduce` needs besides the case).
std::string RunOptionsJson(const RunOptions& options);
/// Inverse of RunOptionsJson (for reproduce). @throws InputError naming the key.
RunOptions RunOptionsFromJson(const std::string& text, const std::string& source);

/// SHA-like identity of the bytes `reproduce` compares: Hex64 of the PCD bytes and of the
/// verdict JSON.
struct ScanHashes {
  std::string cloud;
  std::string verdict;
};
ScanHashes HashesOf(const ScanOutcome& scan);

/// Collects case outcomes (in any order, from any thread) and writes the outputs.
class RunCollector {
 public:
  RunCollector(StagedDir* dir, RunOutputOptions options, RunOptions run_options);
  ~RunCollector();

  /// What Add wrote for one case: its files (relative to the StagedDir) and the case's rows as
  /// bytes, which Restore() takes back (the resume journal of a sweep, sim/resume.h).
  struct Added {
    std::vector<std::string> files;
    std::string payload;
  };
  /// Writes the case's scan folders and failure records and keeps its scores. `order` sorts
  /// the cases in the totals and the report (the sample index). Thread-safe. The scores kept
  /// are those decoded from the payload, so a restored case and a run one give the same bytes.
  Added Add(int64_t order, const CaseOutcome& outcome);
  /// Keeps the scores of a case finished by an earlier, killed run (Added::payload; its files
  /// are already in the StagedDir). @throws InputError for a damaged payload.
  void Restore(const std::string& payload);

  struct Summary {
    RunMetrics metrics;
    std::map<std::string, double> walkaround;  ///< WalkaroundValues (empty without walk-around items)
    std::vector<GateResult> gate;
    bool gate_passed = true;
    int failing_scans = 0;
    int scans = 0;
    int failing_items = 0;
    int items = 0;
    std::vector<std::string> not_inspected;
    /// Walk-around wall times per item (s): rendering, the robot's side, and its stages summed
    /// over the item's images (ImageRecord::timings_s).
    double item_render_mean_s = 0, item_inspect_mean_s = 0, item_images_mean = 0;
    std::map<std::string, double> item_stage_mean_s;
  };
  /// Writes metrics.json, junit.xml and report.html. Call once, after every Add.
  Summary Finish(const MetricsProvenance& provenance, const std::vector<GateTerm>& gate);

 private:
  struct CaseRow;
  struct ItemRow;
  std::string Encode(int64_t order, const std::vector<CaseRow>& rows, const std::vector<ItemRow>& items,
                     const std::vector<std::string>& not_inspected) const;
  void Keep(const std::string& payload);
  StagedDir* dir_;
  RunOutputOptions options_;
  RunOptions run_options_;
  std::mutex mutex_;
  std::map<int64_t, std::vector<CaseRow>> rows_;
  std::map<int64_t, std::vector<ItemRow>> items_;
  std::map<int64_t, std::vector<std::string>> not_inspected_;
};

/// What `run`, `sweep`, `reproduce` and `merge` print on stdout for a finished run written to
/// `out`: the totals (and the per-stage timings when `timings`), then "gate FAILED: …" with the
/// failing values or "gate passed" when there is a gate.
std::vector<std::string> SummaryLines(const RunCollector::Summary& summary, const std::string& out, bool timings);

}  // namespace preflight
