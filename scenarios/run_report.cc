#include "scenarios/run_report.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "render/ray/cloud_io.h"
#include "scenarios/scan_report.h"
#include "sim/error.h"
#include "sim/frames.h"
#include "sim/rng.h"
#include "scenarios/html.h"
#include "scenarios/walkaround_report.h"

namespace preflight {
namespace {
using nlohmann::ordered_json;

std::string F(double v, int prec) {
  if (!std::isfinite(v)) return "–";
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}

// Outlines of the inspector's reports in S: the oriented box (length × width about direction_S
// in the plane of the mean normal), red for defects, dashed magenta for screw/rivet features.
std::vector<CloudPictureMark> VerdictMarks(const CloudInspectionResult& v) {
  std::vector<CloudPictureMark> marks;
  const Eigen::Vector3d n = v.mean_normal_S.normalized();
  int k = 0;
  for (const CloudDefect& d : v.defects) {
    ++k;
    Eigen::Vector3d u = d.direction_S - d.direction_S.dot(n) * n;
    if (u.norm() < 1e-9) u = Eigen::Vector3d::UnitX();
    u.normalize();
    const Eigen::Vector3d w = n.cross(u);
    const double hl = 0.5 * std::max(d.length, 2e-3) + 2e-3, hw = 0.5 * std::max(d.width, 2e-3) + 2e-3;
    CloudPictureMark m;
    m.outline_S = {d.centre_S - hl * u - hw * w, d.centre_S + hl * u - hw * w, d.centre_S + hl * u + hw * w,
                   d.centre_S - hl * u + hw * w};
    const bool feature = d.type == CloudDefectType::kFeature;
    m.rgb = feature ? std::array<uint8_t, 3>{230, 60, 230} : std::array<uint8_t, 3>{235, 30, 30};
    m.dashed = feature;
    m.thickness_px = feature ? 1 : 2;
    m.label = "D" + std::to_string(k) + " " + ToString(d.type) + " " + F(std::abs(d.depth) * 1e3, 2) + " mm";
    marks.push_back(std::move(m));
  }
  return marks;
}

// ---- SVG plots ------------------------------------------------------------------------------

struct PlotPoint {
  double x, y;
  std::string colour, title;
};

std::string SvgScatter(const std::string& title, const std::string& xlabel, const std::string& ylabel,
                       const std::vector<PlotPoint>& pts, const std::vector<std::pair<std::string, std::string>>& legend,
                       bool lines = false, double y_ref = std::nan("")) {
  const int W = 520, H = 300, L = 60, R = 20, T = 30, B = 45;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  bool first = true;
  for (const auto& p : pts) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    if (first) x0 = x1 = p.x, y0 = y1 = p.y, first = false;
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  if (std::isfinite(y_ref)) y0 = std::min(y0, y_ref), y1 = std::max(y1, y_ref);
  if (x1 - x0 < 1e-9) x0 -= 1, x1 += 1;
  if (y1 - y0 < 1e-9) y0 -= 1, y1 += 1;
  const double px = 0.05 * (x1 - x0), py = 0.08 * (y1 - y0);
  x0 -= px, x1 += px, y0 -= py, y1 += py;
  auto X = [&](double x) { return L + (x - x0) / (x1 - x0) * (W - L - R); };
  auto Y = [&](double y) { return H - B - (y - y0) / (y1 - y0) * (H - T - B); };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H
    << "' style='background:#fff;border:1px solid #ccc;margin:4px'>";
  s << "<text x='" << W / 2 << "' y='18' text-anchor='middle' font-size='13' font-weight='bold'>" << HtmlEscape(title)
    << "</text>";
  s << "<line x1='" << L << "' y1='" << H - B << "' x2='" << W - R << "' y2='" << H - B << "' stroke='#333'/>";
  s << "<line x1='" << L << "' y1='" << T << "' x2='" << L << "' y2='" << H - B << "' stroke='#333'/>";
  for (int i = 0; i <= 4; ++i) {
    const double xv = x0 + (x1 - x0) * i / 4, yv = y0 + (y1 - y0) * i / 4;
    s << "<text x='" << X(xv) << "' y='" << H - B + 15 << "' text-anchor='middle' font-size='10'>" << F(xv, 2)
      << "</text>";
    s << "<text x='" << L - 5 << "' y='" << Y(yv) + 3 << "' text-anchor='end' font-size='10'>" << F(yv, 2) << "</text>";
    s << "<line x1='" << L << "' y1='" << Y(yv) << "' x2='" << W - R << "' y2='" << Y(yv) << "' stroke='#eee'/>";
  }
  if (std::isfinite(y_ref))
    s << "<line x1='" << L << "' y1='" << Y(y_ref) << "' x2='" << W - R << "' y2='" << Y(y_ref)
      << "' stroke='#999' stroke-dasharray='4,3'/>";
  s << "<text x='" << (L + W - R) / 2 << "' y='" << H - 8 << "' text-anchor='middle' font-size='11'>"
    << HtmlEscape(xlabel) << "</text>";
  s << "<text x='14' y='" << (T + H - B) / 2 << "' text-anchor='middle' font-size='11' transform='rotate(-90 14 "
    << (T + H - B) / 2 << ")'>" << HtmlEscape(ylabel) << "</text>";
  if (lines) {
    std::map<std::string, std::vector<const PlotPoint*>> series;
    for (const auto& p : pts)
      if (std::isfinite(p.x) && std::isfinite(p.y)) series[p.colour].push_back(&p);
    for (auto& [c, v] : series) {
      s << "<polyline fill='none' stroke='" << c << "' stroke-width='1.5' points='";
      for (const PlotPoint* p : v) s << X(p->x) << "," << Y(p->y) << " ";
      s << "'/>";
    }
  }
  for (const auto& p : pts) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    s << "<circle cx='" << X(p.x) << "' cy='" << Y(p.y) << "' r='3.5' fill='" << p.colour
      << "' fill-opacity='0.8'><title>" << HtmlEscape(p.title) << "</title></circle>";
  }
  int ly = T + 4;
  for (const auto& [name, colour] : legend) {
    s << "<circle cx='" << W - R - 110 << "' cy='" << ly << "' r='4' fill='" << colour << "'/><text x='"
      << W - R - 102 << "' y='" << ly + 4 << "' font-size='10'>" << HtmlEscape(name) << "</text>";
    ly += 14;
  }
  s << "</svg>";
  return s.str();
}

const char* TypeColour(const std::string& type) {
  if (type == "dent") return "#1f77b4";
  if (type == "protrusion") return "#ff7f0e";
  if (type == "scratch") return "#17becf";
  return "#7f7f7f";
}

// A failure record (README "File formats"): format, kind, the record's ids, failures, run
// options, the expected hashes and the whole case, in this key order.
std::string FailureRecordJson(const std::string& kind, const std::string& case_id,
                              const std::vector<std::pair<std::string, std::string>>& ids,
                              const std::vector<std::string>& failures, const std::string& run_options_json,
                              ordered_json expected, const CaseRecord& rec) {
  ordered_json f;
  f["format"] = "preflight-failure/1";
  f["kind"] = kind;
  f["case_id"] = case_id;
  for (const auto& [k, v] : ids) f[k] = v;
  f["failures"] = failures;
  f["run_options"] = ordered_json::parse(run_options_json);
  f["expected"] = std::move(expected);
  f["case"] = ordered_json::parse(CaseToJson(rec));
  return f.dump(2) + "\n";
}


// ---- case rows as bytes (the sweep's resume journal) ------------------------------------------
// Plain little-endian fields; doubles by their bits, so NaN and every value come back exactly.

class Writer {
 public:
  void U(uint64_t v) { s_.append(reinterpret_cast<const char*>(&v), 8); }
  void I(int64_t v) { U(static_cast<uint64_t>(v)); }
  void D(double v) {
    uint64_t b;
    std::memcpy(&b, &v, 8);
    U(b);
  }
  void B(bool v) { s_.push_back(v ? 1 : 0); }
  void S(const std::string& v) {
    U(v.size());
    s_ += v;
  }
  void SV(const std::vector<std::string>& v) {
    U(v.size());
    for (const auto& x : v) S(x);
  }
  std::string& str() { return s_; }

 private:
  std::string s_;
};

class Reader {
 public:
  explicit Reader(const std::string& s) : s_(s) {}
  uint64_t U() {
    Need(8);
    uint64_t v;
    std::memcpy(&v, s_.data() + at_, 8);
    at_ += 8;
    return v;
  }
  int64_t I() { return static_cast<int64_t>(U()); }
  int Int() { return static_cast<int>(I()); }
  double D() {
    const uint64_t b = U();
    double v;
    std::memcpy(&v, &b, 8);
    return v;
  }
  bool B() {
    Need(1);
    return s_[at_++] != 0;
  }
  std::string S() {
    const uint64_t n = U();
    Need(n);
    std::string v = s_.substr(at_, n);
    at_ += n;
    return v;
  }
  std::vector<std::string> SV() {
    std::vector<std::string> v(Count());
    for (auto& x : v) x = S();
    return v;
  }
  size_t Count() {
    const uint64_t n = U();
    Need(n);  // every element takes at least one byte
    return n;
  }
  bool AtEnd() const { return at_ == s_.size(); }

 private:
  void Need(uint64_t n) const {
    if (n > s_.size() - at_) throw InputError("resume journal: a case record is cut short");
  }
  const std::string& s_;
  size_t at_ = 0;
};

constexpr uint64_t kRowsMagic = 0x31574f5246504650ULL;  // "PFPFROW1"

void PutCloud(Writer& w, const CloudScore& c, bool zero) {
  auto T = [zero](double v) { return zero ? 0.0 : v; };
  w.S(c.case_id), w.S(c.scan_id), w.U(c.seed), w.S(c.mode), w.I(c.points), w.S(c.status);
  for (int v : {c.true_defects, c.detected_defects, c.reported_defects, c.false_defects, c.features_as_defects,
                c.wrong_type, c.duplicate_reports})
    w.I(v);
  w.D(c.angle_threshold_deg);
  w.I(c.closeups), w.I(c.closeups_merged), w.I(c.closeups_refuted);
  // The notes too: the merged metrics.json must equal the one-process sweep's.
  w.SV(c.closeup_notes), w.I(c.survey_shots), w.SV(c.survey_notes);
  for (double v : {c.scan_s, c.closeup_s, c.d1_s, c.d2_s, c.d3_s, c.d4_s, c.c1_s, c.c2_s, c.c3_s, c.c4_s, c.inspect_s})
    w.D(T(v));
}
CloudScore GetCloud(Reader& r) {
  CloudScore c;
  c.case_id = r.S(), c.scan_id = r.S(), c.seed = r.U(), c.mode = r.S(), c.points = r.Int(), c.status = r.S();
  for (int* v : {&c.true_defects, &c.detected_defects, &c.reported_defects, &c.false_defects, &c.features_as_defects,
                 &c.wrong_type, &c.duplicate_reports})
    *v = r.Int();
  c.angle_threshold_deg = r.D();
  c.closeups = r.Int(), c.closeups_merged = r.Int(), c.closeups_refuted = r.Int();
  c.closeup_notes = r.SV(), c.survey_shots = r.Int(), c.survey_notes = r.SV();
  for (double* v : {&c.scan_s, &c.closeup_s, &c.d1_s, &c.d2_s, &c.d3_s, &c.d4_s, &c.c1_s, &c.c2_s, &c.c3_s, &c.c4_s,
                    &c.inspect_s})
    *v = r.D();
  return c;
}

void PutDefect(Writer& w, const DefectScore& d) {
  w.S(d.case_id), w.S(d.scan_id), w.U(d.truth_id), w.S(d.type);
  w.B(d.is_defect), w.B(d.detected), w.B(d.reported_as_feature), w.B(d.type_mismatch), w.I(d.reports);
  for (double v : {d.true_depth_mm, d.true_size_mm, d.true_width_mm, d.measured_depth_mm, d.measured_length_mm,
                   d.measured_width_mm, d.depth_error_mm, d.depth_error_pct, d.orientation_error_deg,
                   d.location_error_mm, d.pose_explained_location_error_mm, d.dial_gauge_depth_mm})
    w.D(v);
  w.I(d.points), w.B(d.closeup), w.D(d.survey_depth_mm), w.D(d.survey_depth_error_pct);
}
DefectScore GetDefect(Reader& r) {
  DefectScore d;
  d.case_id = r.S(), d.scan_id = r.S(), d.truth_id = static_cast<uint32_t>(r.U()), d.type = r.S();
  d.is_defect = r.B(), d.detected = r.B(), d.reported_as_feature = r.B(), d.type_mismatch = r.B(), d.reports = r.Int();
  for (double* v : {&d.true_depth_mm, &d.true_size_mm, &d.true_width_mm, &d.measured_depth_mm, &d.measured_length_mm,
                    &d.measured_width_mm, &d.depth_error_mm, &d.depth_error_pct, &d.orientation_error_deg,
                    &d.location_error_mm, &d.pose_explained_location_error_mm, &d.dial_gauge_depth_mm})
    *v = r.D();
  d.points = r.Int(), d.closeup = r.B(), d.survey_depth_mm = r.D(), d.survey_depth_error_pct = r.D();
  return d;
}

void PutVerdictScore(Writer& w, const VerdictScore& s) {
  for (const std::string* v : {&s.case_id, &s.checkpoint_id, &s.item_id, &s.item_type, &s.verification, &s.true_state})
    w.S(*v);
  w.B(s.truth_irregular), w.S(s.outcome), w.S(s.detection), w.D(s.detection_iou);
  w.B(s.tp), w.B(s.fp), w.B(s.tn), w.B(s.fn), w.D(s.score), w.D(s.threshold), w.I(s.images);
  for (double v : {s.believed_translation_err_mm, s.believed_rotation_err_deg, s.pose_translation_err_mm,
                   s.pose_rotation_err_deg})
    w.D(v);
  w.S(s.reason);
}
VerdictScore GetVerdictScore(Reader& r) {
  VerdictScore s;
  for (std::string* v : {&s.case_id, &s.checkpoint_id, &s.item_id, &s.item_type, &s.verification, &s.true_state})
    *v = r.S();
  s.truth_irregular = r.B(), s.outcome = r.S(), s.detection = r.S(), s.detection_iou = r.D();
  s.tp = r.B(), s.fp = r.B(), s.tn = r.B(), s.fn = r.B(), s.score = r.D(), s.threshold = r.D(), s.images = r.Int();
  for (double* v : {&s.believed_translation_err_mm, &s.believed_rotation_err_deg, &s.pose_translation_err_mm,
                    &s.pose_rotation_err_deg})
    *v = r.D();
  s.reason = r.S();
  return s;
}

}  // namespace

// ---- run options ------------------------------------------------------------------------------

std::string RunOptionsJson(const RunOptions& o) {
  ordered_json j;
  j["mode"] = o.mode ? ordered_json(ScanModeName(*o.mode)) : ordered_json(nullptr);
  j["reference"] = ReferencePolicyName(o.reference);
  j["angle_threshold_deg"] = o.inspector.angle_threshold / kDegToRad;
  j["depth_err_limit_pct"] = o.depth_err_limit_pct;
  j["alpha_study_deg"] = o.alpha_study_deg;
  j["closeup"] = {{"enabled", o.closeup.enabled},
                  {"standoff_m", o.closeup.standoff},
                  {"max_size_m", o.closeup.max_size},
                  {"match_radius_m", o.closeup.match_radius}};
  j["survey"] = {{"enabled", o.survey.enabled},
                 {"max_shots", o.survey.max_shots},
                 {"range_tolerance_m", o.survey.range_tolerance},
                 {"min_points", o.survey.min_points},
                 {"search_step_m", o.survey.search_step}};
  const AcquisitionOptions& w = o.walkaround_options.acquisition;
  j["walkaround"] = {{"enabled", o.walkaround},
                     {"wide_zoom", w.wide_zoom},
                     {"recentre", w.recentre},
                     {"max_images", w.max_images},
                     {"refocus_retries", w.refocus_retries},
                     {"min_sharpness", w.min_sharpness},
                     {"pose_error_m", w.pose_error_m},
                     {"heading_error_deg", w.heading_error_rad / kDegToRad},
                     {"reacquire_pan_deg", w.reacquire_pan_rad / kDegToRad},
                     {"max_reacquisitions", w.max_reacquisitions}};
  return j.dump();
}

namespace {

// The optional block `name` of a record's run_options: nullptr when absent; else checked to be an
// object with only `keys`, every one present when `all_required` (InputError naming the key).
const ordered_json* OptionsBlock(const ordered_json& j, const std::string& name, const std::vector<std::string>& keys,
                                 bool all_required, const std::string& source) {
  if (!j.contains(name)) return nullptr;
  const ordered_json& b = j[name];
  std::string valid;
  for (const auto& k : keys) valid += (valid.empty() ? "" : ", ") + k;
  if (!b.is_object()) throw InputError(source + ": run_options." + name + ": not an object (keys: " + valid + ")");
  for (auto it = b.begin(); it != b.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end())
      throw InputError(source + ": run_options." + name + "." + it.key() + ": unknown key (valid: " + valid + ")");
  if (all_required)
    for (const auto& k : keys)
      if (!b.contains(k)) throw InputError(source + ": run_options." + name + "." + k + ": missing");
  return &b;
}

}  // namespace

RunOptions RunOptionsFromJson(const std::string& text, const std::string& source) {
  RunOptions o;
  ordered_json j;
  try {
    j = ordered_json::parse(text);
  } catch (const std::exception& e) {
    throw InputError(source + ": run_options: not JSON: " + e.what());
  }
  const std::vector<std::string> keys = {"mode", "reference", "angle_threshold_deg", "depth_err_limit_pct",
                                         "alpha_study_deg"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end() && it.key() != "closeup" &&
        it.key() != "walkaround" && it.key() != "survey")
      throw InputError(source + ": run_options." + it.key() +
                       ": unknown key (valid: mode, reference, angle_threshold_deg, depth_err_limit_pct, "
                       "alpha_study_deg, closeup, survey, walkaround)");
  // "survey" is optional: a record written before the survey retakes (issue 22) has none and
  // replays with the first shot only, as it ran.
  o.survey.enabled = false;
  if (const ordered_json* sb = OptionsBlock(
          j, "survey", {"enabled", "max_shots", "range_tolerance_m", "min_points", "search_step_m"}, true, source)) {
    const ordered_json& c = *sb;
    try {
      o.survey.enabled = c["enabled"].get<bool>();
      o.survey.max_shots = c["max_shots"].get<int>();
      o.survey.range_tolerance = c["range_tolerance_m"].get<double>();
      o.survey.min_points = c["min_points"].get<int>();
      o.survey.search_step = c["search_step_m"].get<double>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError(source + ": run_options.survey: wrong type: " + e.what());
    }
    std::string err;
    if (!o.survey.IsValid(&err)) throw InputError(source + ": run_options." + err);
  }
  // "walkaround" is optional: a record written before the walk-around replays with its defaults.
  if (const ordered_json* wb = OptionsBlock(j, "walkaround",
                                            {"enabled", "wide_zoom", "recentre", "max_images", "refocus_retries",
                                             "min_sharpness", "pose_error_m", "heading_error_deg", "reacquire_pan_deg",
                                             "max_reacquisitions"},
                                            false, source)) {
    const ordered_json& w = *wb;
    // Keys absent from a record take their defaults (keys were added to the block over time).
    try {
      AcquisitionOptions& a = o.walkaround_options.acquisition;
      if (w.contains("enabled")) o.walkaround = w["enabled"].get<bool>();
      if (w.contains("wide_zoom")) a.wide_zoom = w["wide_zoom"].get<double>();
      if (w.contains("recentre")) a.recentre = w["recentre"].get<bool>();
      if (w.contains("max_images")) a.max_images = w["max_images"].get<int>();
      if (w.contains("refocus_retries")) a.refocus_retries = w["refocus_retries"].get<int>();
      if (w.contains("min_sharpness")) a.min_sharpness = w["min_sharpness"].get<double>();
      if (w.contains("pose_error_m")) a.pose_error_m = w["pose_error_m"].get<double>();
      if (w.contains("heading_error_deg")) a.heading_error_rad = w["heading_error_deg"].get<double>() * kDegToRad;
      if (w.contains("reacquire_pan_deg")) a.reacquire_pan_rad = w["reacquire_pan_deg"].get<double>() * kDegToRad;
      if (w.contains("max_reacquisitions")) a.max_reacquisitions = w["max_reacquisitions"].get<int>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError(source + ": run_options.walkaround: wrong type: " + e.what());
    }
  }
  // "closeup" is optional: a record written before E9 has none, and replays without close-ups,
  // as it ran.
  o.closeup.enabled = false;
  if (const ordered_json* cb =
          OptionsBlock(j, "closeup", {"enabled", "standoff_m", "max_size_m", "match_radius_m"}, true, source)) {
    const ordered_json& c = *cb;
    try {
      o.closeup.enabled = c["enabled"].get<bool>();
      o.closeup.standoff = c["standoff_m"].get<double>();
      o.closeup.max_size = c["max_size_m"].get<double>();
      o.closeup.match_radius = c["match_radius_m"].get<double>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError(source + ": run_options.closeup: wrong type: " + e.what());
    }
  }
  try {
    for (const auto& k : keys)
      if (!j.contains(k)) throw InputError(source + ": run_options." + k + ": missing");
    if (!j["mode"].is_null()) o.mode = ParseScanMode(j["mode"].get<std::string>());
    o.reference = ParseReferencePolicy(j["reference"].get<std::string>());
    o.inspector.angle_threshold = j["angle_threshold_deg"].get<double>() * kDegToRad;
    o.depth_err_limit_pct = j["depth_err_limit_pct"].get<double>();
    o.alpha_study_deg = j["alpha_study_deg"].get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": run_options: wrong type: " + e.what());
  }
  std::string err;
  if (!o.IsValid(&err)) throw InputError(source + ": run_options: " + err);
  return o;
}

ScanHashes HashesOf(const ScanOutcome& s) {
  return {Hex64(HashBytes(EncodePcd(s.scan.cloud, false))), Hex64(HashBytes(VerdictJson(s.verdict)))};
}

// ---- collector --------------------------------------------------------------------------------

struct RunCollector::CaseRow {
  std::string case_id, scan_id;
  CloudScore score;
  std::vector<DefectScore> defects;
  std::vector<std::string> failures;
  std::vector<ScanOutcome::AlphaPoint> alpha;
  std::string picture;        // relative path, empty if none
  std::string failure_record; // relative path, empty if none
  std::string station;
  double pose_error_mm = 0, pose_error_deg = 0;
  bool aim_reachable = true;
  std::string aim_reason;
};

struct RunCollector::ItemRow {
  std::string case_id;
  ItemOutcome item;                   // photos dropped once written
  std::vector<std::string> pictures;  // overlay paths, relative
  std::string failure_record;
};

RunCollector::RunCollector(StagedDir* dir, RunOutputOptions options, RunOptions run_options)
    : dir_(dir), options_(std::move(options)), run_options_(std::move(run_options)) {}

RunCollector::~RunCollector() = default;

RunCollector::Added RunCollector::Add(int64_t order, const CaseOutcome& c) {
  Added added;
  // Every file under a folder this case wrote (scan and view folders are the case's own).
  auto list = [&](const std::string& rel) {
    std::error_code ec;
    const std::filesystem::path root = dir_->staging() / rel;
    std::vector<std::string> found;
    for (std::filesystem::recursive_directory_iterator it(root, ec), end; !ec && it != end; it.increment(ec))
      if (it->is_regular_file()) found.push_back(std::filesystem::relative(it->path(), dir_->staging()).string());
    std::sort(found.begin(), found.end());
    added.files.insert(added.files.end(), found.begin(), found.end());
  };
  std::vector<CaseRow> rows;
  for (const ScanOutcome& s : c.scans) {
    CaseRow r;
    r.case_id = c.case_id;
    r.scan_id = s.plan.target.id;
    r.score = s.score;
    r.defects = s.defects;
    r.failures = s.failures;
    r.alpha = s.alpha_study;
    r.station = s.plan.station_id;
    r.pose_error_mm = s.plan.pose_error.translation().norm() * 1e3;
    r.pose_error_deg = Eigen::AngleAxisd(s.plan.pose_error.linear()).angle() / kDegToRad;
    r.aim_reachable = s.plan.aim.reachable;
    r.aim_reason = s.plan.aim.reason;
    const bool failed = !s.failures.empty();
    const std::string rel = "scans/" + SafePathComponent(c.case_id) + "/" + SafePathComponent(r.scan_id);
    const std::string& px = options_.prefix;
    if (options_.all_scans || failed) {
      WritePcd(dir_->Path(px + rel + "/cloud.pcd"), s.scan.cloud, false);
      WriteTruth(dir_->Path(px + rel + "/labels.bin"), s.scan.cloud);
      dir_->Write(px + rel + "/scan.json", ScanRecordJson(c.record, s.plan, s.scan, c.case_id));
      dir_->Write(px + rel + "/verdict.json", VerdictJson(s.verdict));
      const std::string title = c.case_id + " / " + r.scan_id + ": " + std::to_string(s.score.detected_defects) + "/" +
                                std::to_string(s.score.true_defects) + " found, " +
                                std::to_string(s.score.false_defects + s.score.features_as_defects) + " false";
      dir_->Write(px + rel + "/height.png", ScanHeightMapPng(s.plan, s.scan, title, VerdictMarks(s.verdict)));
      r.picture = rel + "/height.png";
      // E9 close-ups: closeup/<k>/ with the same files (no cloud when the rig could not aim).
      for (size_t k = 0; k < s.closeups.size(); ++k) {
        const ScanOutcome::Closeup& cu = s.closeups[k];
        const std::string crel = rel + "/closeup/" + std::to_string(k);
        if (cu.scan.cloud.size() == 0) continue;
        WritePcd(dir_->Path(px + crel + "/cloud.pcd"), cu.scan.cloud, false);
        WriteTruth(dir_->Path(px + crel + "/labels.bin"), cu.scan.cloud);
        dir_->Write(px + crel + "/scan.json", ScanRecordJson(c.record, cu.plan, cu.scan, c.case_id));
        dir_->Write(px + crel + "/verdict.json", VerdictJson(cu.verdict));
        const std::string ct = c.case_id + " / " + cu.plan.target.id + " (survey defect " +
                               std::to_string(cu.defect_index) + ": " + ToString(cu.outcome) + ")";
        dir_->Write(px + crel + "/height.png", ScanHeightMapPng(cu.plan, cu.scan, ct, VerdictMarks(cu.verdict)));
      }
      list(px + rel);
    }
    if (failed) {
      const ScanHashes h = HashesOf(s);
      r.failure_record = "failures/" + SafePathComponent(c.case_id) + "__" + SafePathComponent(r.scan_id) + ".json";
      dir_->Write(px + r.failure_record,
                  FailureRecordJson("scan", c.case_id, {{"scan_id", r.scan_id}}, s.failures, RunOptionsJson(run_options_),
                                    {{"cloud_pcd_hash", h.cloud}, {"verdict_hash", h.verdict}}, c.record));
      added.files.push_back(px + r.failure_record);
    }
    rows.push_back(std::move(r));
  }
  std::vector<ItemRow> items;
  for (const ItemOutcome& it : c.items) {
    ItemRow r;
    r.case_id = c.case_id;
    r.item = it;
    const bool failed = !it.failures.empty();
    const std::string& px = options_.prefix;
    const bool have_photos = !it.images.empty() && !it.images.front().photo.data.empty();
    if ((options_.all_scans || failed) && have_photos) {
      const std::string rel = WriteItemFolder(dir_, px, c.case_id, it);
      list(px + rel);
      for (size_t k = 0; k < it.images.size(); ++k) r.pictures.push_back(rel + "/overlay_" + std::to_string(k) + ".jpg");
    }
    if (failed) {
      const ViewHashes h = HashesOf(it);
      r.failure_record = "failures/" + SafePathComponent(c.case_id) + "__" + SafePathComponent(it.checkpoint_id) + "__" +
                         SafePathComponent(it.item_id) + ".json";
      dir_->Write(px + r.failure_record,
                  FailureRecordJson("view", c.case_id, {{"checkpoint", it.checkpoint_id}, {"item_id", it.item_id}},
                                    it.failures, RunOptionsJson(run_options_),
                                    {{"image_hashes", h.images}, {"verdict_hash", h.verdict}}, c.record));
      added.files.push_back(px + r.failure_record);
    }
    for (WalkImage& w : r.item.images) w.photo = Image8{};
    items.push_back(std::move(r));
  }
  added.payload = Encode(order, rows, items, c.not_inspected);
  Keep(added.payload);
  return added;
}

void RunCollector::Restore(const std::string& payload) { Keep(payload); }

std::string RunCollector::Encode(int64_t order, const std::vector<CaseRow>& rows, const std::vector<ItemRow>& items,
                                 const std::vector<std::string>& not_inspected) const {
  const bool zero = options_.zero_timings;
  Writer w;
  w.U(kRowsMagic);
  w.I(order);
  w.U(rows.size());
  for (const CaseRow& r : rows) {
    w.S(r.case_id), w.S(r.scan_id);
    PutCloud(w, r.score, zero);
    w.U(r.defects.size());
    for (const DefectScore& d : r.defects) PutDefect(w, d);
    w.SV(r.failures);
    w.U(r.alpha.size());
    for (const auto& a : r.alpha) w.D(a.alpha_deg), w.I(a.detected), w.I(a.defects), w.I(a.false_reports), w.D(a.depth_err_mean_pct);
    w.S(r.picture), w.S(r.failure_record), w.S(r.station), w.D(r.pose_error_mm), w.D(r.pose_error_deg);
    w.B(r.aim_reachable), w.S(r.aim_reason);
  }
  // Walk-around items: what Finish reads of an ItemOutcome (ids, type, scores, failures, image
  // count, wall times); the photos and the robot's full record are in the view folders.
  w.U(items.size());
  for (const ItemRow& r : items) {
    const ItemOutcome& it = r.item;
    w.S(r.case_id), w.SV(r.pictures), w.S(r.failure_record);
    w.S(it.checkpoint_id), w.S(it.item_id), w.I(static_cast<int64_t>(it.type));
    w.U(it.scores.size());
    for (const VerdictScore& v : it.scores) PutVerdictScore(w, v);
    w.SV(it.failures);
    w.U(it.images.size());
    w.D(zero ? 0.0 : it.render_s), w.D(zero ? 0.0 : it.inspect_s);
    w.U(it.result.images.size());
    for (const ImageRecord& im : it.result.images) {
      w.U(im.timings_s.size());
      for (const auto& [k, v] : im.timings_s) w.S(k), w.D(zero ? 0.0 : v);
    }
  }
  w.SV(not_inspected);
  return std::move(w.str());
}

void RunCollector::Keep(const std::string& payload) {
  Reader r(payload);
  if (r.U() != kRowsMagic) throw InputError("resume journal: not a case record of this preflight");
  const int64_t order = r.I();
  std::vector<CaseRow> rows(r.Count());
  for (CaseRow& c : rows) {
    c.case_id = r.S(), c.scan_id = r.S();
    c.score = GetCloud(r);
    c.defects.resize(r.Count());
    for (DefectScore& d : c.defects) d = GetDefect(r);
    c.failures = r.SV();
    c.alpha.resize(r.Count());
    for (auto& a : c.alpha)
      a.alpha_deg = r.D(), a.detected = r.Int(), a.defects = r.Int(), a.false_reports = r.Int(), a.depth_err_mean_pct = r.D();
    c.picture = r.S(), c.failure_record = r.S(), c.station = r.S(), c.pose_error_mm = r.D(), c.pose_error_deg = r.D();
    c.aim_reachable = r.B(), c.aim_reason = r.S();
  }
  std::vector<ItemRow> items(r.Count());
  for (ItemRow& ir : items) {
    ItemOutcome& it = ir.item;
    ir.case_id = r.S(), ir.pictures = r.SV(), ir.failure_record = r.S();
    it.checkpoint_id = r.S(), it.item_id = r.S(), it.type = static_cast<ItemType>(r.I());
    it.scores.resize(r.Count());
    for (VerdictScore& v : it.scores) v = GetVerdictScore(r);
    it.failures = r.SV();
    const uint64_t n_images = r.U();
    if (n_images > 100000) throw InputError("resume journal: a case record is damaged");
    it.images.resize(n_images);
    it.render_s = r.D(), it.inspect_s = r.D();
    it.result.images.resize(r.Count());
    for (ImageRecord& im : it.result.images) {
      const size_t n = r.Count();
      for (size_t k = 0; k < n; ++k) {
        const std::string key = r.S();
        im.timings_s[key] = r.D();
      }
    }
  }
  std::vector<std::string> not_inspected = r.SV();
  if (!r.AtEnd()) throw InputError("resume journal: a case record has trailing bytes");
  std::lock_guard<std::mutex> lock(mutex_);
  rows_[order] = std::move(rows);
  if (!items.empty()) items_[order] = std::move(items);
  if (!not_inspected.empty()) not_inspected_[order] = std::move(not_inspected);
}

RunCollector::Summary RunCollector::Finish(const MetricsProvenance& prov, const std::vector<GateTerm>& gate) {
  std::vector<CloudScore> clouds;
  std::vector<DefectScore> defects;
  std::vector<const CaseRow*> all;
  int cases = 0;
  for (const auto& [order, rows] : rows_) {
    ++cases;
    for (const CaseRow& r : rows) {
      clouds.push_back(r.score);
      defects.insert(defects.end(), r.defects.begin(), r.defects.end());
      all.push_back(&r);
    }
  }
  Summary sum;
  sum.metrics = Aggregate(clouds, defects);
  sum.metrics.cases = cases;
  // Walk-around items, in case order.
  std::vector<const ItemOutcome*> items;
  std::vector<std::pair<std::string, const ItemOutcome*>> named_items;
  std::vector<std::vector<std::string>> item_pictures;
  std::vector<std::string> item_records;
  for (const auto& [order, rows] : items_)
    for (const ItemRow& r : rows) {
      items.push_back(&r.item);
      named_items.emplace_back(r.case_id, &r.item);
      item_records.push_back(r.failure_record);
      const bool show = !r.item.failures.empty() || static_cast<int>(item_pictures.size()) < options_.max_pictures;
      item_pictures.push_back(show ? r.pictures : std::vector<std::string>{});
      sum.failing_items += !r.item.failures.empty();
    }
  for (const auto& [order, v] : not_inspected_) sum.not_inspected.insert(sum.not_inspected.end(), v.begin(), v.end());
  std::sort(sum.not_inspected.begin(), sum.not_inspected.end());
  sum.not_inspected.erase(std::unique(sum.not_inspected.begin(), sum.not_inspected.end()), sum.not_inspected.end());
  sum.items = static_cast<int>(items.size());
  for (const ItemOutcome* it : items) {
    sum.item_render_mean_s += it->render_s / items.size();
    sum.item_inspect_mean_s += it->inspect_s / items.size();
    sum.item_images_mean += static_cast<double>(it->images.size()) / items.size();
    for (const ImageRecord& r : it->result.images)
      for (const auto& [k, v] : r.timings_s) sum.item_stage_mean_s[k] += v / items.size();
  }
  if (!items.empty()) {
    sum.walkaround = WalkaroundValues(items);
  }
  sum.gate = EvaluateGate(sum.metrics, gate, sum.walkaround);
  for (const GateResult& g : sum.gate) sum.gate_passed &= g.passed;
  sum.scans = static_cast<int>(all.size());
  for (const CaseRow* r : all) sum.failing_scans += !r->failures.empty();

  const std::string walk_json = items.empty() ? "" : WalkaroundJson(sum.walkaround, items, sum.not_inspected);
  dir_->Write(options_.prefix + "metrics.json", MetricsJson(prov, sum.metrics, clouds, defects, sum.gate, walk_json));
  dir_->Write(options_.prefix + "junit.xml", JUnitXml(sum.metrics, clouds, defects, sum.gate,
                                                      run_options_.depth_err_limit_pct, WalkaroundJUnit(named_items)));

  // ---- report.html ----
  const RunMetrics& m = sum.metrics;
  std::ostringstream b;
  // (HtmlPage writes the title as the page's h1.)
  b << "<p>preflight " << HtmlEscape(prov.preflight_version) << " · input <code>" << HtmlEscape(prov.input)
    << "</code> · source hash <code>" << HtmlEscape(prov.source_hash) << "</code> · seed " << prov.seed << " · shard "
    << HtmlEscape(prov.shard) << "</p>";
  if (!options_.command.empty()) b << "<p>Command: <code>" << HtmlEscape(options_.command) << "</code></p>";
  const bool cloud_sections = !clouds.empty() || items.empty();
  if (cloud_sections) {
  b << "<p>The fuselage inspector (thesis §4.5) sees only the cloud in the scanner frame, the robot's "
       "<em>believed</em> scanner pose and the scanner datasheet"
    << (run_options_.reference == ReferencePolicy::kNever ? "" : " (and the CAD skin as reference surface, policy '" +
                                                                      std::string(ReferencePolicyName(run_options_.reference)) + "')")
    << "; the harness scores it against the simulation's truth. αth = "
    << F(run_options_.inspector.angle_threshold / kDegToRad, 3) << "°, cth = " << F(run_options_.inspector.curvature_threshold, 2)
    << ".</p>";

  b << "<h2>Totals</h2>";
  b << HtmlTable({"cases", "clouds", "true defects", "detected", "missed", "false defects", "features as defects",
                  "recall", "precision", "FNR", "false / cloud"},
                 {{std::to_string(m.cases), std::to_string(m.clouds), std::to_string(m.defects),
                   std::to_string(m.detected), std::to_string(m.missed), std::to_string(m.false_defects),
                   std::to_string(m.features_as_defects), F(m.recall, 3), F(m.precision, 3), F(m.fnr, 3),
                   F(m.fpr_per_cloud, 3)}});
  b << HtmlTable({"depth err mean %", "depth err max %", "depth err mean mm", "depth err max mm",
                  "scratch orientation err max °", "location err max mm", "not explained by pose, max mm",
                  "dial gauge vs truth, mean %"},
                 {{F(m.depth_err_mean_pct, 2), F(m.depth_err_max_pct, 2), F(m.depth_err_mean_mm, 3),
                   F(m.depth_err_max_mm, 3), F(m.orientation_err_max_deg, 2), F(m.location_err_max_mm, 1),
                   F(m.location_unexplained_max_mm, 1), F(m.dial_gauge_err_mean_pct, 1)}});
  b << "<p>Mean time per cloud: scan simulation " << F(m.scan_mean_s * 1e3, 1) << " ms; inspector "
    << F(m.inspect_mean_s * 1e3, 1) << " ms (max " << F(m.inspect_max_s * 1e3, 1) << " ms) = D1 smoothing "
    << F(m.d1_mean_s * 1e3, 1) << " + D2 normals " << F(m.d2_mean_s * 1e3, 1) << " + D3 segmentation "
    << F(m.d3_mean_s * 1e3, 1) << " + D4 labelling " << F(m.d4_mean_s * 1e3, 1) << " + C1 " << F(m.c1_mean_s * 1e3, 1)
    << " + C2 " << F(m.c2_mean_s * 1e3, 1) << " + C3 " << F(m.c3_mean_s * 1e3, 1) << " + C4 " << F(m.c4_mean_s * 1e3, 1)
    << " ms. (Thesis: 8–9 s detection + 2–3 s per defect.)</p>";

  }
  if (!sum.gate.empty()) {
    b << "<h2>Gate: " << (sum.gate_passed ? "<span style='color:#080'>passed</span>" : "<span style='color:#c00'>FAILED</span>")
      << "</h2>";
    std::vector<std::vector<std::string>> rows;
    for (const GateResult& g : sum.gate)
      rows.push_back({g.term.text, F(g.value, 4), g.passed ? "pass" : "FAIL"});
    b << HtmlTable({"term", "value", "result"}, rows);
  }

  if (!items.empty()) b << WalkaroundHtml(sum.walkaround, named_items, item_pictures, item_records, sum.not_inspected);
  if (cloud_sections) {
  // Table 4.1 analogue.
  b << "<h2>Defects: measured vs truth vs dial gauge (cf. thesis Table 4.1)</h2>";
  b << "<p>E9: small dents and protrusions (≤ " << F(run_options_.closeup.max_size * 1e3, 0)
    << " mm) found by the survey are re-scanned from " << F(run_options_.closeup.standoff, 2)
    << " m and measured there (" << m.closeups_merged << " of " << m.closeups
    << " close-ups merged); 'survey alone' is the survey cloud's own depth. Survey-only depth error: "
    << F(m.survey_depth_err_mean_pct, 2) << " % mean, " << F(m.survey_depth_err_max_pct, 2) << " % max"
    << (run_options_.closeup.enabled ? "" : " (close-ups off)") << ".</p>";
  {  // Each close-up that was neither merged nor refuted, and why (issue 22).
    std::vector<std::string> notes;
    for (const CloudScore& c : clouds)
      for (const std::string& n : c.closeup_notes) notes.push_back(c.case_id + " / " + c.scan_id + ": " + n);
    if (!notes.empty()) {
      b << "<p>Close-ups not merged (the survey's measurement is kept):</p><ul>";
      for (const std::string& n : notes) b << "<li>" << HtmlEscape(n) << "</li>";
      b << "</ul>";
    }
  }
  b << "<p>Depths in mm, positive magnitudes. The simulated dial gauge has the AIRBUS 34 mm measuring stand "
       "(thesis §4.1.1): on defects wider than the stand it sinks in and under-reads.</p>";
  {
    std::vector<std::vector<std::string>> rows;
    for (const DefectScore& d : defects) {
      if (!d.is_defect) continue;
      rows.push_back({d.case_id, d.scan_id, "#" + std::to_string(d.truth_id), d.type, F(d.true_size_mm, 1),
                      F(std::abs(d.true_depth_mm), 3), d.detected ? F(std::abs(d.measured_depth_mm), 3) : "missed",
                      F(d.depth_error_pct, 1),
                      d.closeup ? F(std::abs(d.survey_depth_mm), 3) + " (" + F(d.survey_depth_error_pct, 1) + " %)"
                                : "–",
                      F(d.dial_gauge_depth_mm, 3),
                      std::isfinite(d.dial_gauge_depth_mm) && d.true_depth_mm != 0
                          ? F(100.0 * (d.dial_gauge_depth_mm - std::abs(d.true_depth_mm)) / std::abs(d.true_depth_mm), 1)
                          : "–",
                      F(d.orientation_error_deg, 1), F(d.location_error_mm, 1),
                      F(d.pose_explained_location_error_mm, 1)});
    }
    b << HtmlTable({"case", "scan", "truth", "type", "size mm", "true depth", "measured", "err %",
                    "survey alone (err %)", "dial gauge",
                    "gauge err %", "orient. err °", "loc. err mm", "pose-explained mm"},
                   rows);
    std::vector<std::vector<std::string>> frows;
    for (const DefectScore& d : defects)
      if (!d.is_defect)
        frows.push_back({d.case_id, d.scan_id, "#" + std::to_string(d.truth_id), d.type, F(d.true_size_mm, 1),
                         F(d.true_depth_mm, 3), d.detected ? "REPORTED AS DEFECT" : (d.reported_as_feature ? "feature" : "ignored")});
    if (!frows.empty()) {
      b << "<h3>Non-defects (screws, rivets, repair patches)</h3>";
      b << HtmlTable({"case", "scan", "truth", "type", "size mm", "height mm", "inspector"}, frows);
    }
  }

  // Plots.
  {
    std::vector<PlotPoint> pts, gauge;
    for (const DefectScore& d : defects) {
      if (!d.is_defect || !d.detected) continue;
      pts.push_back({d.true_size_mm, d.depth_error_pct, TypeColour(d.type),
                     d.case_id + "/" + d.scan_id + " #" + std::to_string(d.truth_id) + " " + d.type});
      if (std::isfinite(d.dial_gauge_depth_mm) && d.true_depth_mm != 0)
        gauge.push_back({d.true_size_mm, 100.0 * (d.dial_gauge_depth_mm - std::abs(d.true_depth_mm)) / std::abs(d.true_depth_mm),
                         "#2ca02c", "gauge " + d.case_id + " #" + std::to_string(d.truth_id)});
    }
    auto both = pts;
    both.insert(both.end(), gauge.begin(), gauge.end());
    b << "<h2>Plots</h2>";
    b << SvgScatter("Depth error vs defect size", "defect size (mm)", "depth error (%)", both,
                    {{"dent", TypeColour("dent")}, {"protrusion", TypeColour("protrusion")},
                     {"scratch", TypeColour("scratch")}, {"dial gauge", "#2ca02c"}},
                    false, 0.0);
    std::map<double, std::array<double, 4>> alpha;  // detected, defects, false, err sum (n)
    std::map<double, int> alpha_n;
    for (const CaseRow* r : all)
      for (const auto& a : r->alpha) {
        auto& v = alpha[a.alpha_deg];
        v[0] += a.detected, v[1] += a.defects, v[2] += a.false_reports;
        if (std::isfinite(a.depth_err_mean_pct)) v[3] += a.depth_err_mean_pct, ++alpha_n[a.alpha_deg];
      }
    if (!alpha.empty()) {
      std::vector<PlotPoint> ap, ef;
      for (const auto& [a, v] : alpha) {
        ap.push_back({a, v[1] > 0 ? 100.0 * v[0] / v[1] : std::nan(""), "#1f77b4", "recall at αth " + F(a, 2)});
        ap.push_back({a, all.empty() ? 0.0 : v[2] / static_cast<double>(all.size()), "#d62728",
                      "false reports per cloud at αth " + F(a, 2)});
        ef.push_back({a, alpha_n[a] ? v[3] / alpha_n[a] : std::nan(""), "#9467bd", "mean |depth err| at αth " + F(a, 2)});
      }
      b << SvgScatter("Detection vs angle threshold αth", "αth (deg)", "recall % (blue), false/cloud (red)", ap,
                      {{"recall %", "#1f77b4"}, {"false per cloud", "#d62728"}}, true);
      b << SvgScatter("Depth error vs angle threshold αth", "αth (deg)", "mean |depth error| (%)", ef,
                      {{"mean |err| %", "#9467bd"}}, true);
    }
  }

  // Clouds.
  b << "<h2>Clouds</h2>";
  b << "<p>Height maps: residual from a smooth fit, blue = inward, red = outward. Truth outlines: green dents, "
       "orange protrusions, cyan scratches, dashed yellow screws/rivets/repair patches. Inspector reports: red boxes "
       "(defects), dashed magenta (screw/rivet features).</p>";
  {
    std::vector<std::vector<std::string>> rows;
    for (const CaseRow* r : all)
      rows.push_back({r->case_id, r->scan_id, r->station.empty() ? "bench" : r->station, r->score.mode,
                      std::to_string(r->score.points), r->score.status,
                      std::to_string(r->score.detected_defects) + "/" + std::to_string(r->score.true_defects),
                      std::to_string(r->score.false_defects), std::to_string(r->score.features_as_defects),
                      F(r->pose_error_mm, 0) + " mm / " + F(r->pose_error_deg, 2) + "°",
                      r->aim_reachable ? "yes" : r->aim_reason, F(r->score.inspect_s * 1e3, 0),
                      r->failures.empty() ? "" : std::to_string(r->failures.size()) + " failure(s)"});
    b << HtmlTable({"case", "scan", "station", "mode", "points", "status", "found", "false", "features as defects",
                    "pose error", "rig reach", "inspect ms", ""},
                   rows);
  }
  int shown = 0;
  for (const CaseRow* r : all) {
    if (r->picture.empty() || shown >= options_.max_pictures) continue;
    ++shown;
    b << "<div style='display:inline-block;vertical-align:top;margin:6px;max-width:660px'><img src='"
      << HtmlEscape(r->picture) << "' width='640'><br><b>" << HtmlEscape(r->case_id + " / " + r->scan_id) << "</b>";
    for (const auto& f : r->failures) b << "<br><span style='color:#c00'>" << HtmlEscape(f) << "</span>";
    if (!r->failure_record.empty())
      b << "<br>replay: <code>preflight reproduce " << HtmlEscape(r->failure_record) << " --out DIR</code>";
    b << "</div>";
  }
  if (sum.failing_scans > 0) {
    b << "<h2>Failures</h2><ul>";
    for (const CaseRow* r : all)
      for (const auto& f : r->failures)
        b << "<li>" << HtmlEscape(r->case_id + " / " + r->scan_id + ": " + f) << " — <code>"
          << HtmlEscape(r->failure_record) << "</code></li>";
    b << "</ul>";
  }
  }  // cloud_sections
  dir_->Write(options_.prefix + "report.html", HtmlPage(options_.title, b.str()));
  return sum;
}

std::vector<std::string> SummaryLines(const RunCollector::Summary& s, const std::string& out, bool timings) {
  // Numbers as the CLI prints them ("undefined" where the report shows "–").
  auto F = [](double v, int prec) {
    if (!std::isfinite(v)) return std::string("undefined");
    std::ostringstream ss;
    ss << std::fixed << std::setprecision(prec) << v;
    return ss.str();
  };
  std::vector<std::string> lines;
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
  lines.push_back(msg);
  if (!s.gate_passed) {
    std::string g = "gate FAILED:";
    for (const GateResult& r : s.gate)
      if (!r.passed) g += " " + r.term.text + " (value " + F(r.value, 4) + ")";
    lines.push_back(g);
  } else if (!s.gate.empty()) {
    lines.push_back("gate passed");
  }
  return lines;
}


}  // namespace preflight
