#include "scenarios/metrics.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "assets/a320.h"
#include "sim/error.h"

namespace preflight {
namespace {

using Json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One numeric RunMetrics field: exactly one of the two member pointers is set.
struct MetricField {
  const char* name;
  int RunMetrics::*i;
  double RunMetrics::*d;
};

#define PREFLIGHT_INT(f) MetricField{#f, &RunMetrics::f, nullptr}
#define PREFLIGHT_DBL(f) MetricField{#f, nullptr, &RunMetrics::f}
// Declaration order of RunMetrics (metrics.h). Timing fields last.
const std::vector<MetricField>& Fields() {
  static const std::vector<MetricField> fields = {
      PREFLIGHT_INT(cases),
      PREFLIGHT_INT(clouds),
      PREFLIGHT_INT(inconclusive_clouds),
      PREFLIGHT_INT(defects),
      PREFLIGHT_INT(detected),
      PREFLIGHT_INT(missed),
      PREFLIGHT_INT(reported),
      PREFLIGHT_INT(false_defects),
      PREFLIGHT_INT(features_as_defects),
      PREFLIGHT_INT(wrong_type),
      PREFLIGHT_INT(duplicate_reports),
      PREFLIGHT_INT(clean_clouds),
      PREFLIGHT_INT(false_defects_in_clean_clouds),
      PREFLIGHT_DBL(recall),
      PREFLIGHT_DBL(precision),
      PREFLIGHT_DBL(fnr),
      PREFLIGHT_DBL(fpr_per_cloud),
      PREFLIGHT_DBL(depth_err_mean_pct),
      PREFLIGHT_DBL(depth_err_max_pct),
      PREFLIGHT_DBL(depth_err_mean_mm),
      PREFLIGHT_DBL(depth_err_max_mm),
      PREFLIGHT_DBL(orientation_err_max_deg),
      PREFLIGHT_DBL(location_err_max_mm),
      PREFLIGHT_DBL(location_unexplained_max_mm),
      PREFLIGHT_DBL(dial_gauge_err_mean_pct),
      PREFLIGHT_DBL(survey_depth_err_mean_pct),
      PREFLIGHT_DBL(survey_depth_err_max_pct),
      PREFLIGHT_INT(closeups),
      PREFLIGHT_INT(closeups_merged),
      PREFLIGHT_INT(closeups_refuted),
      PREFLIGHT_INT(survey_retakes),
      PREFLIGHT_DBL(scan_mean_s),
      PREFLIGHT_DBL(inspect_mean_s),
      PREFLIGHT_DBL(inspect_max_s),
      PREFLIGHT_DBL(closeup_mean_s),
      PREFLIGHT_DBL(d1_mean_s),
      PREFLIGHT_DBL(d2_mean_s),
      PREFLIGHT_DBL(d3_mean_s),
      PREFLIGHT_DBL(d4_mean_s),
      PREFLIGHT_DBL(c1_mean_s),
      PREFLIGHT_DBL(c2_mean_s),
      PREFLIGHT_DBL(c3_mean_s),
      PREFLIGHT_DBL(c4_mean_s),
  };
  return fields;
}
#undef PREFLIGHT_INT
#undef PREFLIGHT_DBL

// Timing fields (run-dependent): written under "timings" only.
bool IsTiming(const std::string& name) { return name.size() > 2 && name.compare(name.size() - 2, 2, "_s") == 0; }

double FieldValue(const RunMetrics& m, const MetricField& f) { return f.i ? double(m.*(f.i)) : m.*(f.d); }

const std::vector<std::string> kOps = {"<=", "<", ">=", ">", "=="};

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string Trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// Short, locale-independent (%g uses '.' in the "C" locale the CLI runs in) numbers for
// messages and XML attributes.
std::string Fmt(double v, const char* format = "%.6g") {
  if (std::isnan(v)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

Json Num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// Mean and max of |v| over the finite values; NaN when there are none.
struct AbsStats {
  double sum = 0, max = kNaN;
  int n = 0;
  void Add(double v) {
    if (!std::isfinite(v)) return;
    v = std::abs(v);
    sum += v;
    max = n == 0 ? v : std::max(max, v);
    ++n;
  }
  double Mean() const { return n > 0 ? sum / n : kNaN; }
};

bool Compare(double v, const std::string& op, double t) {
  if (op == "<=") return v <= t;
  if (op == "<") return v < t;
  if (op == ">=") return v >= t;
  if (op == ">") return v > t;
  return v == t;  // "=="
}

std::string XmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (const char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        // Control characters other than tab/newline/CR are not allowed in XML 1.0.
        if (c < 0x20 && ch != '\t' && ch != '\n' && ch != '\r')
          out += '?';
        else
          out += ch;
    }
  }
  return out;
}

std::string DefectLabel(const DefectScore& d) { return d.type + " #" + std::to_string(d.truth_id); }

std::string GateFailure(const GateResult& r) {
  if (std::isnan(r.value))
    return r.term.metric + " is undefined (NaN), required " + r.term.op + " " + Fmt(r.term.threshold, "%.10g");
  return r.term.metric + " = " + Fmt(r.value, "%.10g") + ", required " + r.term.op + " " +
         Fmt(r.term.threshold, "%.10g");
}

}  // namespace

RunMetrics Aggregate(const std::vector<CloudScore>& clouds, const std::vector<DefectScore>& defects) {
  RunMetrics m;
  std::set<std::string> cases;
  for (const auto& c : clouds) cases.insert(c.case_id);
  for (const auto& d : defects) cases.insert(d.case_id);
  m.cases = static_cast<int>(cases.size());
  m.clouds = static_cast<int>(clouds.size());

  double scan = 0, inspect = 0, closeup = 0, d1 = 0, d2 = 0, d3 = 0, d4 = 0, c1 = 0, c2 = 0, c3 = 0, c4 = 0;
  for (const auto& c : clouds) {
    // "inconclusive" and "invalid_options" alike: no verdict was given on that cloud.
    if (c.status != "ok") ++m.inconclusive_clouds;
    m.reported += c.reported_defects;
    m.false_defects += c.false_defects;
    m.features_as_defects += c.features_as_defects;
    m.wrong_type += c.wrong_type;
    m.duplicate_reports += c.duplicate_reports;
    if (c.true_defects == 0) {
      ++m.clean_clouds;
      m.false_defects_in_clean_clouds += c.false_defects + c.features_as_defects;
    }
    scan += c.scan_s;
    inspect += c.inspect_s;
    closeup += c.closeup_s;
    m.closeups += c.closeups;
    m.closeups_merged += c.closeups_merged;
    m.closeups_refuted += c.closeups_refuted;
    m.survey_retakes += c.survey_shots - 1;
    d1 += c.d1_s, d2 += c.d2_s, d3 += c.d3_s, d4 += c.d4_s;
    c1 += c.c1_s, c2 += c.c2_s, c3 += c.c3_s, c4 += c.c4_s;
    m.inspect_max_s = std::max(m.inspect_max_s, c.inspect_s);
  }
  if (!clouds.empty()) {
    const double n = static_cast<double>(clouds.size());
    m.scan_mean_s = scan / n;
    m.inspect_mean_s = inspect / n;
    m.closeup_mean_s = closeup / n;
    m.d1_mean_s = d1 / n, m.d2_mean_s = d2 / n, m.d3_mean_s = d3 / n, m.d4_mean_s = d4 / n;
    m.c1_mean_s = c1 / n, m.c2_mean_s = c2 / n, m.c3_mean_s = c3 / n, m.c4_mean_s = c4 / n;
  }

  AbsStats depth_pct, depth_mm, survey_pct, orientation, location, unexplained;
  double gauge_sum = 0;
  int gauge_n = 0;
  for (const auto& d : defects) {
    // The defects of the run: true defects with points in their cloud (CloudScore::true_defects).
    if (!d.is_defect || d.points <= 0) continue;
    ++m.defects;
    if (std::isfinite(d.dial_gauge_depth_mm) && std::isfinite(d.true_depth_mm) && d.true_depth_mm != 0) {
      gauge_sum += std::abs(d.dial_gauge_depth_mm - std::abs(d.true_depth_mm)) / std::abs(d.true_depth_mm) * 100.0;
      ++gauge_n;
    }
    if (!d.detected) continue;
    ++m.detected;
    if (std::isfinite(d.depth_error_pct)) {
      depth_pct.Add(d.depth_error_pct);
      depth_mm.Add(d.depth_error_mm);
      survey_pct.Add(d.closeup ? d.survey_depth_error_pct : d.depth_error_pct);
    }
    orientation.Add(d.orientation_error_deg);
    location.Add(d.location_error_mm);
    if (std::isfinite(d.location_error_mm) && std::isfinite(d.pose_explained_location_error_mm))
      unexplained.Add(d.location_error_mm - d.pose_explained_location_error_mm);
  }
  m.missed = m.defects - m.detected;
  if (m.defects > 0) {
    m.recall = double(m.detected) / m.defects;
    m.fnr = double(m.missed) / m.defects;
  }
  // True-positive reports: the reported defects that matched a true defect.
  if (m.reported > 0) m.precision = double(m.reported - m.false_defects - m.features_as_defects) / m.reported;
  if (m.clouds > 0) m.fpr_per_cloud = double(m.false_defects + m.features_as_defects) / m.clouds;
  m.depth_err_mean_pct = depth_pct.Mean();
  m.depth_err_max_pct = depth_pct.max;
  m.depth_err_mean_mm = depth_mm.Mean();
  m.depth_err_max_mm = depth_mm.max;
  m.survey_depth_err_mean_pct = survey_pct.Mean();
  m.survey_depth_err_max_pct = survey_pct.max;
  m.orientation_err_max_deg = orientation.max;
  m.location_err_max_mm = location.max;
  m.location_unexplained_max_mm = unexplained.max;
  if (gauge_n > 0) m.dial_gauge_err_mean_pct = gauge_sum / gauge_n;
  return m;
}

const std::vector<std::string>& GateMetricNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& f : Fields()) v.push_back(f.name);
    return v;
  }();
  return names;
}

double MetricValue(const RunMetrics& metrics, const std::string& name) {
  for (const auto& f : Fields())
    if (name == f.name) return FieldValue(metrics, f);
  throw InputError("unknown metric '" + name + "' (valid: " + Join(GateMetricNames()) + ")");
}

const std::vector<std::string>& SectionMetricNames() {
  static const std::vector<std::string> names = {
      "items", "detection", "false_detection", "not_found", "tp", "fp", "tn", "fn", "fpr", "fnr",
      "pose_translation_err_max_mm", "pose_rotation_err_max_deg", "images_mean"};
  return names;
}

bool IsSectionMetricName(const std::string& name, std::string* why) {
  static const std::map<std::string, std::vector<std::string>> verifs = [] {
    std::map<std::string, std::vector<std::string>> m;
    m["walkaround"] = {};
    for (const CatalogItem& it : BuildA320Catalog().items) {
      auto& v = m[ToString(it.type)];
      for (Verification x : it.verifications) {
        const std::string slug = VerificationSlug(x);
        if (std::find(v.begin(), v.end(), slug) == v.end()) v.push_back(slug);
        auto& all = m["walkaround"];
        if (std::find(all.begin(), all.end(), slug) == all.end()) all.push_back(slug);
      }
    }
    return m;
  }();
  auto fail = [why](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  const size_t dot = name.find('.');
  if (dot == std::string::npos) return fail("not a section name");
  const std::string section = name.substr(0, dot), rest = name.substr(dot + 1);
  std::vector<std::string> sections;
  for (const auto& [k, v] : verifs) sections.push_back(k);
  const auto it = verifs.find(section);
  if (it == verifs.end()) return fail("unknown section '" + section + "' (valid: " + Join(sections) + ")");
  const auto& metrics = SectionMetricNames();
  const size_t dot2 = rest.find('.');
  if (dot2 == std::string::npos) {
    if (std::find(metrics.begin(), metrics.end(), rest) != metrics.end()) return true;
    return fail("unknown metric '" + rest + "' of section '" + section + "' (valid: " + Join(metrics) + ", or " +
                "<verification>.<tp|fp|tn|fn|fpr|fnr> with verification one of " + Join(it->second) + ")");
  }
  const std::string verif = rest.substr(0, dot2), m = rest.substr(dot2 + 1);
  if (std::find(it->second.begin(), it->second.end(), verif) == it->second.end())
    return fail("'" + section + "' has no verification '" + verif + "' (valid: " + Join(it->second) + ")");
  static const std::vector<std::string> vm = {"tp", "fp", "tn", "fn", "fpr", "fnr"};
  if (std::find(vm.begin(), vm.end(), m) == vm.end())
    return fail("unknown metric '" + m + "' of '" + section + "." + verif + "' (valid: " + Join(vm) + ")");
  return true;
}

std::vector<GateTerm> ParseGate(const std::string& text) {
  std::vector<GateTerm> terms;
  if (Trim(text).empty()) return terms;  // no gate
  size_t start = 0;
  for (int index = 1;; ++index) {
    const size_t comma = text.find(',', start);
    const std::string term = Trim(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    const std::string where = "--gate: term " + std::to_string(index) + " '" + term + "': ";
    const std::string form = " (expected <metric><op><number>, e.g. fnr<=0)";
    if (term.empty()) throw InputError(where + "empty term" + form);
    const size_t op_pos = term.find_first_of("<>=!");
    if (op_pos == std::string::npos)
      throw InputError(where + "missing operator (valid: " + Join(kOps) + ")");
    GateTerm t;
    t.text = term;
    t.metric = Trim(term.substr(0, op_pos));
    // Longest operator at op_pos ("<=" before "<").
    for (const auto& op : kOps)
      if (term.compare(op_pos, op.size(), op) == 0 && op.size() > t.op.size()) t.op = op;
    if (t.op.empty()) {
      const size_t op_end = term.find_first_not_of("<>=!", op_pos);
      throw InputError(where + "unknown operator '" + term.substr(op_pos, op_end - op_pos) + "' (valid: " +
                       Join(kOps) + ")");
    }
    if (t.metric.empty()) throw InputError(where + "missing metric name" + form);
    const auto& names = GateMetricNames();
    if (t.metric.find('.') != std::string::npos) {
      std::string why;
      if (!IsSectionMetricName(t.metric, &why)) throw InputError(where + why);
    } else if (std::find(names.begin(), names.end(), t.metric) == names.end()) {
      throw InputError(where + "unknown metric '" + t.metric + "' (valid: " + Join(names) +
                       ", or a walk-around section metric such as oxygen_bay.fnr)");
    }
    const std::string number = Trim(term.substr(op_pos + t.op.size()));
    if (number.empty()) throw InputError(where + "missing threshold after '" + t.op + "' (expected a finite number)");
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(number.c_str(), &end);
    if (end == number.c_str() || *end != '\0')
      throw InputError(where + "threshold '" + number + "' is not a number (expected a finite number)");
    if (!std::isfinite(v))
      throw InputError(where + "threshold '" + number + "' is not finite (expected a finite number)");
    t.threshold = v;
    terms.push_back(std::move(t));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return terms;
}

std::vector<GateResult> EvaluateGate(const RunMetrics& metrics, const std::vector<GateTerm>& terms,
                                     const std::map<std::string, double>& sections) {
  std::vector<GateResult> results;
  for (const auto& t : terms) {
    GateResult r;
    r.term = t;
    if (t.metric.find('.') != std::string::npos) {
      const auto it = sections.find(t.metric);
      r.value = it == sections.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
    } else {
      r.value = MetricValue(metrics, t.metric);
    }
    r.passed = !std::isnan(r.value) && Compare(r.value, t.op, t.threshold);
    results.push_back(std::move(r));
  }
  return results;
}

std::string MetricsJson(const MetricsProvenance& provenance, const RunMetrics& metrics,
                        const std::vector<CloudScore>& clouds, const std::vector<DefectScore>& defects,
                        const std::vector<GateResult>& gate, const std::string& walkaround_json) {
  Json j;
  j["provenance"] = {{"preflight_version", provenance.preflight_version},
                     {"input", provenance.input},
                     {"source_hash", provenance.source_hash},
                     {"seed", provenance.seed},
                     {"shard", provenance.shard}};
  Json totals = Json::object(), timings = Json::object();
  for (const auto& f : Fields()) {
    Json& target = IsTiming(f.name) ? timings : totals;
    if (f.i)
      target[f.name] = metrics.*(f.i);
    else
      target[f.name] = Num(metrics.*(f.d));
  }
  totals["timings"] = std::move(timings);
  j["totals"] = std::move(totals);
  if (!gate.empty()) {
    Json terms = Json::array();
    bool all = true;
    for (const auto& r : gate) {
      all = all && r.passed;
      terms.push_back({{"term", r.term.text},
                       {"metric", r.term.metric},
                       {"op", r.term.op},
                       {"threshold", Num(r.term.threshold)},
                       {"value", Num(r.value)},
                       {"passed", r.passed}});
    }
    j["gate"] = {{"passed", all}, {"terms", std::move(terms)}};
  }
  Json cs = Json::array();
  for (const auto& c : clouds) {
    cs.push_back({{"case_id", c.case_id},
                  {"scan_id", c.scan_id},
                  {"seed", c.seed},
                  {"mode", c.mode},
                  {"points", c.points},
                  {"status", c.status},
                  {"true_defects", c.true_defects},
                  {"detected_defects", c.detected_defects},
                  {"reported_defects", c.reported_defects},
                  {"false_defects", c.false_defects},
                  {"features_as_defects", c.features_as_defects},
                  {"wrong_type", c.wrong_type},
                  {"duplicate_reports", c.duplicate_reports},
                  {"angle_threshold_deg", Num(c.angle_threshold_deg)},
                  {"closeups", c.closeups},
                  {"closeups_merged", c.closeups_merged},
                  {"closeups_refuted", c.closeups_refuted},
                  {"timings",
                   {{"scan_s", Num(c.scan_s)},
                    {"closeup_s", Num(c.closeup_s)},
                    {"d1_s", Num(c.d1_s)},
                    {"d2_s", Num(c.d2_s)},
                    {"d3_s", Num(c.d3_s)},
                    {"d4_s", Num(c.d4_s)},
                    {"c1_s", Num(c.c1_s)},
                    {"c2_s", Num(c.c2_s)},
                    {"c3_s", Num(c.c3_s)},
                    {"c4_s", Num(c.c4_s)},
                    {"inspect_s", Num(c.inspect_s)}}}});
    // Only when a close-up went unmerged, so the clouds of earlier outputs keep their bytes.
    if (!c.closeup_notes.empty()) cs.back()["closeup_notes"] = c.closeup_notes;
    // Likewise only for a survey taken again or that saw nothing (issue 22).
    if (c.survey_shots != 1) cs.back()["survey_shots"] = c.survey_shots;
    if (!c.survey_notes.empty()) cs.back()["survey_notes"] = c.survey_notes;
  }
  j["clouds"] = std::move(cs);
  Json ds = Json::array();
  for (const auto& d : defects) {
    ds.push_back({{"case_id", d.case_id},
                  {"scan_id", d.scan_id},
                  {"truth_id", d.truth_id},
                  {"type", d.type},
                  {"is_defect", d.is_defect},
                  {"detected", d.detected},
                  {"reported_as_feature", d.reported_as_feature},
                  {"type_mismatch", d.type_mismatch},
                  {"reports", d.reports},
                  {"true_depth_mm", Num(d.true_depth_mm)},
                  {"true_size_mm", Num(d.true_size_mm)},
                  {"true_width_mm", Num(d.true_width_mm)},
                  {"measured_depth_mm", Num(d.measured_depth_mm)},
                  {"measured_length_mm", Num(d.measured_length_mm)},
                  {"measured_width_mm", Num(d.measured_width_mm)},
                  {"depth_error_mm", Num(d.depth_error_mm)},
                  {"depth_error_pct", Num(d.depth_error_pct)},
                  {"orientation_error_deg", Num(d.orientation_error_deg)},
                  {"location_error_mm", Num(d.location_error_mm)},
                  {"pose_explained_location_error_mm", Num(d.pose_explained_location_error_mm)},
                  {"dial_gauge_depth_mm", Num(d.dial_gauge_depth_mm)},
                  {"points", d.points},
                  {"closeup", d.closeup},
                  {"survey_depth_mm", Num(d.survey_depth_mm)},
                  {"survey_depth_error_pct", Num(d.survey_depth_error_pct)}});
  }
  j["defects"] = std::move(ds);
  if (!walkaround_json.empty()) j["walkaround"] = Json::parse(walkaround_json);
  // Invalid UTF-8 in ids (file names) is replaced rather than thrown on.
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

std::string JUnitXml(const RunMetrics& metrics, const std::vector<CloudScore>& clouds,
                     const std::vector<DefectScore>& defects, const std::vector<GateResult>& gate,
                     double depth_err_limit_pct, const std::vector<JUnitCase>& extra) {
  // Defect scores per (case, scan), in input order.
  std::map<std::pair<std::string, std::string>, std::vector<const DefectScore*>> by_cloud;
  for (const auto& d : defects) by_cloud[{d.case_id, d.scan_id}].push_back(&d);

  std::string cases_xml;
  int failures = 0;
  double total_time = 0;
  for (const auto& c : clouds) {
    std::vector<std::string> problems;
    const auto it = by_cloud.find({c.case_id, c.scan_id});
    std::vector<std::string> features_as_defects;
    if (it != by_cloud.end()) {
      for (const DefectScore* d : it->second) {
        if (d->is_defect && d->points > 0 && !d->detected) {
          problems.push_back("missed " + DefectLabel(*d) + " (true depth " + Fmt(d->true_depth_mm, "%.3f") +
                             " mm, size " + Fmt(d->true_size_mm, "%.1f") + " mm, " + std::to_string(d->points) +
                             " points" + (d->reported_as_feature ? ", reported as a feature" : "") + ")");
        } else if (d->is_defect && d->detected && std::isfinite(d->depth_error_pct) &&
                   std::abs(d->depth_error_pct) > depth_err_limit_pct) {
          problems.push_back(DefectLabel(*d) + " depth error " + Fmt(std::abs(d->depth_error_pct), "%.2f") +
                             " % > " + Fmt(depth_err_limit_pct) + " % (measured " +
                             Fmt(d->measured_depth_mm, "%.3f") + " mm, true " + Fmt(d->true_depth_mm, "%.3f") +
                             " mm)");
        } else if (!d->is_defect && d->detected) {
          features_as_defects.push_back(DefectLabel(*d) + " (a non-defect) reported as a defect");
        }
        if (d->is_defect && d->detected && d->type_mismatch)
          problems.push_back(DefectLabel(*d) + " reported with the wrong type or sign (measured depth " +
                             Fmt(d->measured_depth_mm, "%.3f") + " mm, true " + Fmt(d->true_depth_mm, "%.3f") + " mm)");
        if (d->is_defect && d->reports > 1)
          problems.push_back(std::to_string(d->reports) + " reports on " + DefectLabel(*d) + " (one expected)");
      }
    }
    if (c.false_defects > 0)
      problems.push_back(std::to_string(c.false_defects) + " false defect" + (c.false_defects > 1 ? "s" : "") +
                         " (reports matching no true feature)");
    if (!features_as_defects.empty())
      problems.insert(problems.end(), features_as_defects.begin(), features_as_defects.end());
    else if (c.features_as_defects > 0)
      problems.push_back(std::to_string(c.features_as_defects) + " report" + (c.features_as_defects > 1 ? "s" : "") +
                         " matching only a non-defect");
    total_time += c.inspect_s;
    cases_xml += "  <testcase classname=\"" + XmlEscape(c.case_id) + "\" name=\"" + XmlEscape(c.scan_id) +
                 "\" time=\"" + Fmt(c.inspect_s, "%.6f") + "\">\n";
    if (!problems.empty()) {
      ++failures;
      std::string body;
      for (const auto& p : problems) body += p + "\n";
      const std::string summary = std::to_string(problems.size()) + " problem" + (problems.size() > 1 ? "s" : "") +
                                  ": " + problems.front() + (problems.size() > 1 ? "; ..." : "");
      cases_xml += "    <failure message=\"" + XmlEscape(summary) + "\" type=\"inspection\">" + XmlEscape(body) +
                   "</failure>\n";
    }
    cases_xml += "    <system-out>" +
                 XmlEscape("status " + c.status + ", mode " + c.mode + ", seed " + std::to_string(c.seed) + ", " +
                           std::to_string(c.points) + " points, " + std::to_string(c.true_defects) +
                           " true defects, " + std::to_string(c.detected_defects) + " detected, " +
                           std::to_string(c.reported_defects) + " reported, angle threshold " +
                           Fmt(c.angle_threshold_deg) + " deg") +
                 "</system-out>\n";
    cases_xml += "  </testcase>\n";
  }
  for (const JUnitCase& c : extra) {
    total_time += c.time_s;
    cases_xml += "  <testcase classname=\"" + XmlEscape(c.classname) + "\" name=\"" + XmlEscape(c.name) +
                 "\" time=\"" + Fmt(c.time_s, "%.6f") + "\">\n";
    if (!c.failures.empty()) {
      ++failures;
      std::string body;
      for (const auto& p : c.failures) body += p + "\n";
      const std::string summary = std::to_string(c.failures.size()) + " problem" + (c.failures.size() > 1 ? "s" : "") +
                                  ": " + c.failures.front() + (c.failures.size() > 1 ? "; ..." : "");
      cases_xml += "    <failure message=\"" + XmlEscape(summary) + "\" type=\"inspection\">" + XmlEscape(body) +
                   "</failure>\n";
    }
    if (!c.system_out.empty()) cases_xml += "    <system-out>" + XmlEscape(c.system_out) + "</system-out>\n";
    cases_xml += "  </testcase>\n";
  }
  for (const auto& r : gate) {
    cases_xml += "  <testcase classname=\"gate\" name=\"" + XmlEscape(r.term.text) + "\" time=\"0\">\n";
    if (!r.passed) {
      ++failures;
      const std::string msg = GateFailure(r);
      cases_xml += "    <failure message=\"" + XmlEscape(msg) + "\" type=\"gate\">" + XmlEscape(msg) + "</failure>\n";
    }
    cases_xml += "  </testcase>\n";
  }

  std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  xml += "<testsuite name=\"preflight\" tests=\"" + std::to_string(clouds.size() + extra.size() + gate.size()) + "\" failures=\"" +
         std::to_string(failures) + "\" errors=\"0\" skipped=\"0\" time=\"" + Fmt(total_time, "%.6f") + "\">\n";
  xml += "  <properties>\n";
  for (const auto& f : Fields()) {
    const std::string value = f.i ? std::to_string(metrics.*(f.i)) : Fmt(metrics.*(f.d), "%.10g");
    xml += "    <property name=\"" + std::string(f.name) + "\" value=\"" + XmlEscape(value) + "\"/>\n";
  }
  xml += "  </properties>\n";
  xml += cases_xml;
  xml += "</testsuite>\n";
  return xml;
}

}  // namespace preflight
