#pragma once
/// @file The closed loop (issue 6): a case goes through the harness (scan simulation from the
/// TRUE pose) and the system under test (the fuselage inspector, given only the cloud, the
/// BELIEVED scanner pose and the prior), and the verdicts are scored against the truth.
///
/// Generic shape for later inspectors: a case yields observations (here: one cloud per scan
/// target), each observation is given to its inspector exactly as the robot would, and each
/// verdict is scored into CloudScore / DefectScore rows (scenarios/metrics.h). The walk-around
/// inspectors will add image observations next to the clouds.
///
/// Determinism: a case's clouds, verdicts and scores (timings excepted) are a pure function of
/// the case record and RunOptions, whatever the thread counts.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "inspect/cloud/closeup.h"
#include "inspect/cloud/fuselage_inspector.h"
#include "inspect/cloud/survey.h"
#include "render/ray/aircraft_scan.h"
#include "scenarios/case_record.h"
#include "scenarios/metrics.h"
#include "scenarios/scan_world.h"
#include "scenarios/walkaround.h"

namespace preflight {

/// Where the inspector gets a CAD reference surface (E2) from the prior: the analytic skin of
/// the airframe the robot ASSUMES (assumed height offset), mapped with the believed pose.
enum class ReferencePolicy {
  kNever,
  kRadome,  ///< only where the skin's curvature is strong (nose / radome, x < nose end)
  kAlways,
};
/// "never", "radome", "always".
const char* ReferencePolicyName(ReferencePolicy p);
/// @throws InputError naming the valid values.
ReferencePolicy ParseReferencePolicy(const std::string& text);

struct RunOptions {
  /// Inspector options. Default: OptionsForScanner(BuiltinScannerRig()) — the robot knows its
  /// scanner's datasheet, not the scenario's noise.
  CloudInspectorOptions inspector;
  ReferencePolicy reference = ReferencePolicy::kRadome;
  /// E9: close-up re-scans of the small defects the survey found (inspect/cloud/closeup.h).
  CloseupPolicy closeup;
  /// Issue 22: the survey taken again from the range it measured (inspect/cloud/survey.h).
  SurveyPolicy survey;
  std::optional<ScanMode> mode;       ///< overrides the case's scanner.mode
  /// A detected defect whose |depth error| exceeds this is a failure (case record written).
  double depth_err_limit_pct = 10.0;
  /// Extra inspector runs on the same clouds with these αth (degrees), for the report's
  /// "depth error / detection vs αth" study. Empty: none.
  std::vector<double> alpha_study_deg;
  int scan_threads = 0;               ///< 0 = all hardware threads
  /// The walk-around (thesis ch. 3): every item with an image inspector at every catalog checkpoint
  /// of the case (robot.checkpoints). Off: scans only.
  bool walkaround = true;
  WalkaroundOptions walkaround_options;
  RunOptions();
  /// @return false and a message naming the field when invalid.
  bool IsValid(std::string* error) const;
};

/// One scan of one case, everything the report needs.
struct ScanOutcome {
  ScanPlan plan;
  ScanResult scan;
  CloudInspectionResult verdict;
  CloudScore score;
  std::vector<DefectScore> defects;   ///< one per true feature with points in the cloud
  /// Failures found in this scan, one line each ("missed dent #1 (0.80 mm, 25 mm)", ...).
  std::vector<std::string> failures;
  /// αth study: per αth, the defects detected (is_defect truths) and false reports.
  struct AlphaPoint {
    double alpha_deg = 0;
    int detected = 0, defects = 0, false_reports = 0;
    double depth_err_mean_pct = 0;
  };
  std::vector<AlphaPoint> alpha_study;
  /// E9 close-ups made for this survey, in PlanCloseups order. `verdict` above is the merged
  /// one (what the robot reports: measured, reclassified, refuted reports dropped); each
  /// close-up's own verdict is here.
  struct Closeup {
    int defect_index = -1;          ///< into the survey's verdict.defects before refuted ones were dropped
    ScanPlan plan;
    ScanResult scan;                ///< empty when the rig could not reach the close-up aim
    CloudInspectionResult verdict;
    CloseupOutcome outcome = CloseupOutcome::kNotCovered;
    std::string note;               ///< why it was not scanned (empty otherwise)
  };
  std::vector<Closeup> closeups;
  /// Issue 22: every survey shot of this target, the first planned on the believed pose, each
  /// retake on the skin the last one measured (or searched for); `plan`, `scan` and `verdict`
  /// above are the last shot's.
  std::vector<SurveyShot> survey_shots;
};

struct CaseOutcome {
  std::string case_id;
  CaseRecord record;
  std::vector<ScanOutcome> scans;
  std::vector<ItemOutcome> items;          ///< walk-around: one per (checkpoint, item) inspected
  std::vector<std::string> not_inspected;  ///< "P6/engine_left": items with no image inspector yet
};

/// Builds the aircraft of each case (reusing the previous one when the airframe and item
/// states are the same) and runs its scans. Not thread-safe: one Runner per worker.
class Runner {
 public:
  explicit Runner(RunOptions options);
  ~Runner();
  /// Runs every scan target of the case (a case with no scanner.targets gives no scans), then
  /// the walk-around of its checkpoints (RunOptions::walkaround). `only`: run just this scan
  /// target id, or just this walk-around item "CHECKPOINT/ITEM".
  /// @throws InputError for a world the harness cannot scan (names the key).
  CaseOutcome Run(const CaseRecord& record, const std::string& case_id,
                  const std::string& only = "");
  const RunOptions& options() const { return options_; }

 private:
  void RunScans(const CaseRecord& record, const std::string& case_id, const std::string& only_target, CaseOutcome* out);
  void RunWalkaround(const CaseRecord& record, const std::string& case_id, const std::string& only, CaseOutcome* out);
  struct Cache;
  RunOptions options_;
  std::unique_ptr<Cache> cache_;
};

/// Scores one verdict against the scan's truth (the matching rules are in the .cc: a report
/// matches a true feature when its centre lies within 5 mm of the feature's footprint in S).
void ScoreScan(const std::string& case_id, const ScanPlan& plan, const ScanResult& scan,
               const CloudInspectionResult& verdict, const RunOptions& options, const AircraftScanner* scanner,
               CloudScore* score, std::vector<DefectScore>* defects, std::vector<std::string>* failures);

/// Deterministic JSON of a verdict (no timings): status, reason, options used, counts, defects.
std::string VerdictJson(const CloudInspectionResult& verdict);

}  // namespace preflight
