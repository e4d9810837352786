#pragma once
/// @file Scores of the closed loop (issue 6): what the runner records per true defect and per
/// inspected cloud, the totals over a run or sweep, the CI gate ("fnr<=0,depth_err_max_pct<=10"),
/// and the metrics.json / JUnit XML writers.
///
/// Plain data: the runner (scenarios/runner.h) fills DefectScore / CloudScore from the scan's
/// ground truth and the inspector's verdict; everything here is a pure function of them.
/// Units: millimetres and degrees in these records (what a report reader wants), seconds for
/// timings. NaN marks "not applicable" (e.g. orientation of a round dent); JSON writes null.

#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace preflight {

/// One true skin feature (defect or non-defect) of one cloud and what the inspector made of it.
struct DefectScore {
  std::string case_id;          ///< case name (case file stem or scenario stem + seed)
  std::string scan_id;          ///< scan target id
  uint32_t truth_id = 0;        ///< SkinDefect id in the scan
  std::string type;             ///< "dent", "protrusion", "scratch", "hole", "rivet_row", "repair_patch"
  bool is_defect = true;        ///< false for rivet rows / repair patches (non-defects)
  /// A reported defect (not kFeature) matched this one. For a non-defect this is the
  /// "feature reported as a defect" failure.
  bool detected = false;
  bool reported_as_feature = false;   ///< matched only by kFeature reports (E1)
  /// The matched report has another type than the truth (a dent reported as a protrusion, a
  /// scratch as a dent): a failure, counted in CloudScore::wrong_type.
  bool type_mismatch = false;
  int reports = 0;              ///< non-feature reports assigned to this truth (> 1: duplicates)
  /// True depth (signed, mm: < 0 inward/dent/scratch, > 0 outward), size (diameter or scratch
  /// length, mm) and orientation (scratches: direction about the normal, deg).
  double true_depth_mm = 0;
  double true_size_mm = 0;
  double true_width_mm = 0;     ///< minor diameter / scratch width
  /// Measured (NaN when not detected): depth with the same sign convention as true_depth_mm.
  double measured_depth_mm = std::numeric_limits<double>::quiet_NaN();
  double measured_length_mm = std::numeric_limits<double>::quiet_NaN();
  double measured_width_mm = std::numeric_limits<double>::quiet_NaN();
  /// sign(true)·(measured − true) (mm): |measured| − |true| when the signs agree, and the whole
  /// difference against the truth's sense when they do not (a dent reported as a protrusion of
  /// its size is −200 %); its ratio to |true| (%). NaN when not detected.
  double depth_error_mm = std::numeric_limits<double>::quiet_NaN();
  double depth_error_pct = std::numeric_limits<double>::quiet_NaN();
  /// Scratches only: |angle between true and measured long axes| in [0, 90] degrees.
  double orientation_error_deg = std::numeric_limits<double>::quiet_NaN();
  /// Distance in A between the reported centre (located with the BELIEVED pose) and the true
  /// centre (mm), and the part of it the pose error explains: the distance between the true
  /// centre and where the believed pose maps the same scanner-frame point (mm).
  double location_error_mm = std::numeric_limits<double>::quiet_NaN();
  double pose_explained_location_error_mm = std::numeric_limits<double>::quiet_NaN();
  /// The simulated dial gauge (34 mm stand, thesis §4.1.1) on the true geometry (mm, ≥ 0);
  /// NaN for features it cannot measure (holes, scratches narrower than the probe, non-defects).
  double dial_gauge_depth_mm = std::numeric_limits<double>::quiet_NaN();
  int points = 0;               ///< cloud points on it (truth labels)
  /// E9: the measured depth/size come from a close-up scan (inspect/cloud/closeup.h); the
  /// survey scan's own depth and its error are kept (NaN when not detected).
  bool closeup = false;
  double survey_depth_mm = std::numeric_limits<double>::quiet_NaN();
  double survey_depth_error_pct = std::numeric_limits<double>::quiet_NaN();
};

/// One inspected cloud.
struct CloudScore {
  std::string case_id;
  std::string scan_id;
  uint64_t seed = 0;
  std::string mode;             ///< "one-shot" / "scanning"
  int points = 0;
  std::string status;           ///< inspector status: "ok", "inconclusive", "invalid_options"
  int true_defects = 0;         ///< is_defect truths with ≥ 1 point in the cloud
  int detected_defects = 0;     ///< of those, detected
  int reported_defects = 0;     ///< reports that are not kFeature
  int false_defects = 0;        ///< reports matching no truth at all
  int features_as_defects = 0;  ///< reports matching only a non-defect (screws, repair patch)
  int wrong_type = 0;           ///< detected defects whose report has another type (DefectScore::type_mismatch)
  int duplicate_reports = 0;    ///< reports beyond the first on one true defect
  double angle_threshold_deg = 0;  ///< αth the inspector used
  int closeups = 0;             ///< close-up scans made for this survey cloud (E9)
  int closeups_merged = 0;      ///< of those, measured there or recognized as a fastener (E9)
  int closeups_refuted = 0;     ///< of those, nothing there: the survey report was dropped
  /// One line per close-up that was neither merged nor refuted: which survey defect, the
  /// outcome and why (issue 22: a close-up that cannot be made says so).
  std::vector<std::string> closeup_notes;
  /// Issue 22: survey shots taken for this cloud (1 = the first was kept; the cloud is the
  /// last one's), and one line per decision when there was more than one shot or the last saw
  /// nothing ("shot 1: 0 points (< 500): searching 0.45 m farther back").
  int survey_shots = 1;
  std::vector<std::string> survey_notes;
  /// Wall time (s): scan simulation, and the inspector's stages.
  double scan_s = 0;
  double closeup_s = 0;         ///< close-up scans + inspections, wall time (s)
  double d1_s = 0, d2_s = 0, d3_s = 0, d4_s = 0, c1_s = 0, c2_s = 0, c3_s = 0, c4_s = 0, inspect_s = 0;
};

/// Totals over a run or sweep. Rates are NaN when their denominator is 0.
struct RunMetrics {
  int cases = 0;
  int clouds = 0;
  int inconclusive_clouds = 0;
  int defects = 0;              ///< true defects (is_defect) with points
  int detected = 0;
  int missed = 0;
  int reported = 0;             ///< reported defects (not kFeature)
  int false_defects = 0;
  int features_as_defects = 0;
  int wrong_type = 0;           ///< detected with the wrong type or sign (a failure)
  int duplicate_reports = 0;    ///< extra reports on a defect already reported (false reports)
  int clean_clouds = 0;                  ///< clouds with no true defect
  int false_defects_in_clean_clouds = 0; ///< false defects + features as defects there
  double recall = std::numeric_limits<double>::quiet_NaN();     ///< detected / defects
  double precision = std::numeric_limits<double>::quiet_NaN();  ///< true detections / reported
  double fnr = std::numeric_limits<double>::quiet_NaN();        ///< missed / defects
  /// (false defects + features as defects) per cloud, over all clouds.
  double fpr_per_cloud = std::numeric_limits<double>::quiet_NaN();
  double depth_err_mean_pct = std::numeric_limits<double>::quiet_NaN();  ///< mean |depth_error_pct|
  double depth_err_max_pct = std::numeric_limits<double>::quiet_NaN();
  double depth_err_mean_mm = std::numeric_limits<double>::quiet_NaN();   ///< mean |depth_error_mm|
  double depth_err_max_mm = std::numeric_limits<double>::quiet_NaN();
  double orientation_err_max_deg = std::numeric_limits<double>::quiet_NaN();  ///< scratches
  double location_err_max_mm = std::numeric_limits<double>::quiet_NaN();
  /// max over detected defects of |location_error − pose_explained_location_error| (mm): the
  /// part of the location error the pose error does not explain.
  double location_unexplained_max_mm = std::numeric_limits<double>::quiet_NaN();
  double dial_gauge_err_mean_pct = std::numeric_limits<double>::quiet_NaN();  ///< gauge vs truth
  /// The depth error of the survey scans alone (before E9 close-ups replaced small defects'
  /// depths): mean and max |survey_depth_error_pct|; the close-ups made and merged.
  double survey_depth_err_mean_pct = std::numeric_limits<double>::quiet_NaN();
  double survey_depth_err_max_pct = std::numeric_limits<double>::quiet_NaN();
  int closeups = 0;
  int closeups_merged = 0;
  int closeups_refuted = 0;
  int survey_retakes = 0;       ///< survey shots beyond the first, over all clouds (issue 22)
  /// Mean wall time per cloud (s) of the scan and of each inspector stage, and the max total.
  double scan_mean_s = 0, inspect_mean_s = 0, inspect_max_s = 0, closeup_mean_s = 0;
  double d1_mean_s = 0, d2_mean_s = 0, d3_mean_s = 0, d4_mean_s = 0;
  double c1_mean_s = 0, c2_mean_s = 0, c3_mean_s = 0, c4_mean_s = 0;
};

/// Totals of the scores (a pure function: same inputs, same bits).
RunMetrics Aggregate(const std::vector<CloudScore>& clouds, const std::vector<DefectScore>& defects);

/// One term of a gate: metric name, comparison, threshold.
struct GateTerm {
  std::string metric;   ///< a RunMetrics field name (GateMetricNames())
  std::string op;       ///< "<=", "<", ">=", ">", "=="
  double threshold = 0;
  std::string text;     ///< the term as written
};

/// Metric names a gate may use (the numeric RunMetrics fields, in declaration order).
const std::vector<std::string>& GateMetricNames();

/// Named values of the walk-around section (issue 16): "<section>.<metric>" and
/// "<section>.<verification>.<metric>", section "walkaround" (all items) or an item type
/// ("oxygen_bay"), verification a slug of that type's verifications ("closed_open").
/// Metrics: SectionMetricNames(); per verification: tp, fp, tn, fn, fpr, fnr.
const std::vector<std::string>& SectionMetricNames();
/// True when `name` is a valid section metric name (the section an item type or "walkaround",
/// the verification one that type has).
bool IsSectionMetricName(const std::string& name, std::string* why = nullptr);

/// Parses "fnr<=0,depth_err_max_pct<=10" (terms separated by commas, spaces allowed).
/// @throws InputError naming the bad term, its position and what is valid (metric names,
/// operators, a finite number).
std::vector<GateTerm> ParseGate(const std::string& text);

struct GateResult {
  GateTerm term;
  double value = 0;    ///< the metric's value (NaN when undefined)
  bool passed = false; ///< a NaN value fails ("undefined" is not a pass)
};

/// Evaluates every term. Section names ("oxygen_bay.fnr") are looked up in `sections`; a name
/// absent there (no such item in the run) is undefined, and fails.
std::vector<GateResult> EvaluateGate(const RunMetrics& metrics, const std::vector<GateTerm>& terms,
                                     const std::map<std::string, double>& sections = {});

/// The value of a metric by name. @throws InputError for an unknown name.
double MetricValue(const RunMetrics& metrics, const std::string& name);

/// Header of metrics.json (what produced the numbers).
struct MetricsProvenance {
  std::string preflight_version;
  std::string input;          ///< the scenario / sweep / case path given
  std::string source_hash;    ///< combined hash of the sources
  uint64_t seed = 0;          ///< sweep (or scenario) seed
  std::string shard = "0/1";
};

/// Deterministic JSON (2-space indent, trailing newline): provenance, totals, gate results (if
/// any), then every cloud and defect score. No timestamps; timings are the only run-dependent
/// numbers and are written under "timings" keys only.
/// `walkaround_json` (a JSON object, or empty for none) is written as the "walkaround" section.
std::string MetricsJson(const MetricsProvenance& provenance, const RunMetrics& metrics,
                        const std::vector<CloudScore>& clouds, const std::vector<DefectScore>& defects,
                        const std::vector<GateResult>& gate, const std::string& walkaround_json = "");

/// A JUnit testcase of another modality (a walk-around item): failing when `failures` is not empty.
struct JUnitCase {
  std::string classname, name;
  double time_s = 0;
  std::vector<std::string> failures;
  std::string system_out;
};

/// JUnit XML: one <testsuite name="preflight"> with one <testcase> per cloud
/// (classname = case_id, name = scan_id) failing with a message per missed defect, false defect,
/// feature reported as defect or depth error above `depth_err_limit_pct`; plus one testcase per
/// gate term. XML-escaped.
std::string JUnitXml(const RunMetrics& metrics, const std::vector<CloudScore>& clouds,
                     const std::vector<DefectScore>& defects, const std::vector<GateResult>& gate,
                     double depth_err_limit_pct, const std::vector<JUnitCase>& extra = {});

}  // namespace preflight
