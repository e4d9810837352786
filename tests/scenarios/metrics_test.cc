// Closed-loop scores (issue 6): totals of hand-built scores, the CI gate grammar and its error
// messages, gate evaluation with undefined metrics, metrics.json and JUnit XML.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>

#include "scenarios/metrics.h"
#include "sim/error.h"

namespace preflight {
namespace {

// Sums of a few doubles: exact to a few ulps.
constexpr double kTol = 1e-12;

CloudScore Cloud(const std::string& case_id, const std::string& scan_id, int true_defects, int detected, int reported,
                 int false_defects, int features_as_defects, const std::string& status, double inspect_s) {
  CloudScore c;
  c.case_id = case_id;
  c.scan_id = scan_id;
  c.seed = 7;
  c.mode = "one-shot";
  c.points = 1000;
  c.status = status;
  c.true_defects = true_defects;
  c.detected_defects = detected;
  c.reported_defects = reported;
  c.false_defects = false_defects;
  c.features_as_defects = features_as_defects;
  c.angle_threshold_deg = 4;
  c.scan_s = 0.5 * inspect_s;
  c.d1_s = 0.1 * inspect_s;
  c.c4_s = 0.2 * inspect_s;
  c.inspect_s = inspect_s;
  return c;
}

DefectScore Truth(const std::string& case_id, const std::string& scan_id, uint32_t id, const std::string& type,
                  bool is_defect, bool detected, int points, double true_depth_mm) {
  DefectScore d;
  d.case_id = case_id;
  d.scan_id = scan_id;
  d.truth_id = id;
  d.type = type;
  d.is_defect = is_defect;
  d.detected = detected;
  d.points = points;
  d.true_depth_mm = true_depth_mm;
  d.true_size_mm = 20;
  return d;
}

// Three clouds, two cases: a/s1 (2 true defects, one missed, a false report and a rivet row
// reported as a defect), a/s2 (clean, one false report, inconclusive), b/s1 (a scratch found
// with a 20 % depth error). Case/scan names of b carry XML specials.
struct Fixture {
  std::vector<CloudScore> clouds;
  std::vector<DefectScore> defects;
  Fixture() {
    clouds.push_back(Cloud("a", "s1", 2, 1, 3, 1, 1, "ok", 1.0));
    clouds.push_back(Cloud("a", "s2", 0, 0, 1, 1, 0, "inconclusive", 3.0));
    clouds.push_back(Cloud("b<&>", "s'1\"", 1, 1, 1, 0, 0, "ok", 2.0));
    DefectScore d1 = Truth("a", "s1", 1, "dent", true, true, 50, -0.5);
    d1.measured_depth_mm = -0.55;
    d1.depth_error_mm = 0.05;
    d1.depth_error_pct = 10;
    d1.location_error_mm = 3;
    d1.pose_explained_location_error_mm = 1;
    d1.dial_gauge_depth_mm = 0.48;  // |0.48 − 0.5| / 0.5 = 4 %
    defects.push_back(d1);
    DefectScore d2 = Truth("a", "s1", 2, "dent", true, false, 30, -0.3);
    d2.dial_gauge_depth_mm = 0.3;  // 0 %
    d2.reported_as_feature = true;
    defects.push_back(d2);
    defects.push_back(Truth("a", "s1", 3, "rivet_row", false, true, 100, 0.2));
    DefectScore d4 = Truth("b<&>", "s'1\"", 1, "scratch", true, true, 20, -0.2);
    d4.measured_depth_mm = -0.16;
    d4.depth_error_mm = -0.04;
    d4.depth_error_pct = -20;
    d4.orientation_error_deg = 5;
    d4.location_error_mm = 1;
    d4.pose_explained_location_error_mm = 1.5;  // unexplained |1 − 1.5| = 0.5
    defects.push_back(d4);
    // A true defect outside the cloud (no points): not one of the run's defects.
    DefectScore d5 = Truth("a", "s1", 4, "dent", true, false, 0, -1.0);
    d5.dial_gauge_depth_mm = 5.0;
    defects.push_back(d5);
  }
};

TEST(Metrics, AggregateKnownTotals) {
  const Fixture f;
  const RunMetrics m = Aggregate(f.clouds, f.defects);
  EXPECT_EQ(m.cases, 2);
  EXPECT_EQ(m.clouds, 3);
  EXPECT_EQ(m.inconclusive_clouds, 1);
  EXPECT_EQ(m.defects, 3);
  EXPECT_EQ(m.detected, 2);
  EXPECT_EQ(m.missed, 1);
  EXPECT_EQ(m.reported, 5);
  EXPECT_EQ(m.false_defects, 2);
  EXPECT_EQ(m.features_as_defects, 1);
  EXPECT_EQ(m.clean_clouds, 1);
  EXPECT_EQ(m.false_defects_in_clean_clouds, 1);
  EXPECT_NEAR(m.recall, 2.0 / 3, kTol);
  EXPECT_NEAR(m.fnr, 1.0 / 3, kTol);
  EXPECT_NEAR(m.precision, (5.0 - 2 - 1) / 5, kTol);  // true-positive reports / reported
  EXPECT_NEAR(m.fpr_per_cloud, 3.0 / 3, kTol);
  EXPECT_NEAR(m.depth_err_mean_pct, 15, kTol);
  EXPECT_NEAR(m.depth_err_max_pct, 20, kTol);
  EXPECT_NEAR(m.depth_err_mean_mm, 0.045, kTol);
  EXPECT_NEAR(m.depth_err_max_mm, 0.05, kTol);
  EXPECT_NEAR(m.orientation_err_max_deg, 5, kTol);
  EXPECT_NEAR(m.location_err_max_mm, 3, kTol);
  EXPECT_NEAR(m.location_unexplained_max_mm, 2, kTol);
  EXPECT_NEAR(m.dial_gauge_err_mean_pct, 2, kTol);
  EXPECT_NEAR(m.inspect_mean_s, 2, kTol);
  EXPECT_NEAR(m.inspect_max_s, 3, kTol);
  EXPECT_NEAR(m.scan_mean_s, 1, kTol);
  EXPECT_NEAR(m.d1_mean_s, 0.2, kTol);
  EXPECT_NEAR(m.c4_mean_s, 0.4, kTol);
  EXPECT_EQ(m.d2_mean_s, 0);
}

// E9: the run's depth error is the merged (close-up) one; the survey-only error is kept beside
// it, and the close-ups are counted.
TEST(Metrics, AggregateKeepsTheSurveyDepthErrorBesideTheCloseups) {
  Fixture f;
  f.defects[0].closeup = true;
  f.defects[0].survey_depth_error_pct = -30;  // the close-up's 10 % replaced a 30 % survey error
  f.clouds[0].closeups = 2;
  f.clouds[0].closeups_merged = 1;
  f.clouds[0].closeups_refuted = 1;
  f.clouds[0].closeup_s = 0.6;
  const RunMetrics m = Aggregate(f.clouds, f.defects);
  EXPECT_NEAR(m.depth_err_max_pct, 20, kTol);
  EXPECT_NEAR(m.survey_depth_err_max_pct, 30, kTol);
  EXPECT_NEAR(m.survey_depth_err_mean_pct, 25, kTol);  // |−30| and the scratch's own |−20|
  EXPECT_EQ(m.closeups, 2);
  EXPECT_EQ(m.closeups_merged, 1);
  EXPECT_EQ(m.closeups_refuted, 1);
  EXPECT_NEAR(m.closeup_mean_s, 0.2, kTol);
}

TEST(Metrics, AggregateUndefinedRatesAreNaN) {
  const RunMetrics empty = Aggregate({}, {});
  EXPECT_EQ(empty.clouds, 0);
  for (const char* name : {"recall", "precision", "fnr", "fpr_per_cloud", "depth_err_mean_pct", "depth_err_max_pct",
                           "depth_err_mean_mm", "depth_err_max_mm", "orientation_err_max_deg", "location_err_max_mm",
                           "location_unexplained_max_mm", "dial_gauge_err_mean_pct"})
    EXPECT_TRUE(std::isnan(MetricValue(empty, name))) << name;
  EXPECT_EQ(empty.inspect_mean_s, 0);
  // Clean clouds with nothing reported: recall/precision undefined, false-positive rate 0.
  const RunMetrics clean = Aggregate({Cloud("c", "s", 0, 0, 0, 0, 0, "ok", 1)}, {});
  EXPECT_TRUE(std::isnan(clean.recall));
  EXPECT_TRUE(std::isnan(clean.fnr));
  EXPECT_TRUE(std::isnan(clean.precision));
  EXPECT_EQ(clean.fpr_per_cloud, 0);
  EXPECT_EQ(clean.clean_clouds, 1);
  // Same inputs, same bits.
  const Fixture f;
  const RunMetrics a = Aggregate(f.clouds, f.defects), b = Aggregate(f.clouds, f.defects);
  for (const auto& name : GateMetricNames()) {
    const double va = MetricValue(a, name), vb = MetricValue(b, name);
    EXPECT_TRUE(va == vb || (std::isnan(va) && std::isnan(vb))) << name;
  }
}

TEST(Metrics, MetricValueCoversEveryField) {
  // Every numeric field set to a distinct value; the names are the field names.
  RunMetrics m;
  int v = 1;
  const std::map<std::string, double> want = {
      {"cases", m.cases = v++},
      {"clouds", m.clouds = v++},
      {"inconclusive_clouds", m.inconclusive_clouds = v++},
      {"defects", m.defects = v++},
      {"detected", m.detected = v++},
      {"missed", m.missed = v++},
      {"reported", m.reported = v++},
      {"false_defects", m.false_defects = v++},
      {"features_as_defects", m.features_as_defects = v++},
      {"wrong_type", m.wrong_type = v++},
      {"duplicate_reports", m.duplicate_reports = v++},
      {"clean_clouds", m.clean_clouds = v++},
      {"false_defects_in_clean_clouds", m.false_defects_in_clean_clouds = v++},
      {"recall", m.recall = 0.5 + v++},
      {"precision", m.precision = 0.5 + v++},
      {"fnr", m.fnr = 0.5 + v++},
      {"fpr_per_cloud", m.fpr_per_cloud = 0.5 + v++},
      {"depth_err_mean_pct", m.depth_err_mean_pct = 0.5 + v++},
      {"depth_err_max_pct", m.depth_err_max_pct = 0.5 + v++},
      {"depth_err_mean_mm", m.depth_err_mean_mm = 0.5 + v++},
      {"depth_err_max_mm", m.depth_err_max_mm = 0.5 + v++},
      {"orientation_err_max_deg", m.orientation_err_max_deg = 0.5 + v++},
      {"location_err_max_mm", m.location_err_max_mm = 0.5 + v++},
      {"location_unexplained_max_mm", m.location_unexplained_max_mm = 0.5 + v++},
      {"dial_gauge_err_mean_pct", m.dial_gauge_err_mean_pct = 0.5 + v++},
      {"survey_depth_err_mean_pct", m.survey_depth_err_mean_pct = 0.5 + v++},
      {"survey_depth_err_max_pct", m.survey_depth_err_max_pct = 0.5 + v++},
      {"closeups", m.closeups = v++},
      {"closeups_merged", m.closeups_merged = v++},
      {"closeups_refuted", m.closeups_refuted = v++},
      {"survey_retakes", m.survey_retakes = v++},
      {"scan_mean_s", m.scan_mean_s = 0.5 + v++},
      {"inspect_mean_s", m.inspect_mean_s = 0.5 + v++},
      {"inspect_max_s", m.inspect_max_s = 0.5 + v++},
      {"closeup_mean_s", m.closeup_mean_s = 0.5 + v++},
      {"d1_mean_s", m.d1_mean_s = 0.5 + v++},
      {"d2_mean_s", m.d2_mean_s = 0.5 + v++},
      {"d3_mean_s", m.d3_mean_s = 0.5 + v++},
      {"d4_mean_s", m.d4_mean_s = 0.5 + v++},
      {"c1_mean_s", m.c1_mean_s = 0.5 + v++},
      {"c2_mean_s", m.c2_mean_s = 0.5 + v++},
      {"c3_mean_s", m.c3_mean_s = 0.5 + v++},
      {"c4_mean_s", m.c4_mean_s = 0.5 + v++},
  };
  const auto& names = GateMetricNames();
  ASSERT_EQ(names.size(), want.size());
  EXPECT_EQ(names.front(), "cases");
  EXPECT_EQ(names.back(), "c4_mean_s");
  for (const auto& name : names) {
    ASSERT_TRUE(want.count(name)) << name;
    EXPECT_EQ(MetricValue(m, name), want.at(name)) << name;
  }
  try {
    MetricValue(m, "bogus");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown metric 'bogus' (valid: cases, clouds,"), std::string::npos)
        << e.what();
  }
}

TEST(Metrics, ParseGateTerms) {
  const auto terms = ParseGate("fnr<=0, depth_err_max_pct <= 10");
  ASSERT_EQ(terms.size(), 2u);
  EXPECT_EQ(terms[0].metric, "fnr");
  EXPECT_EQ(terms[0].op, "<=");
  EXPECT_EQ(terms[0].threshold, 0);
  EXPECT_EQ(terms[0].text, "fnr<=0");
  EXPECT_EQ(terms[1].metric, "depth_err_max_pct");
  EXPECT_EQ(terms[1].threshold, 10);
  EXPECT_EQ(terms[1].text, "depth_err_max_pct <= 10");
  const auto ops = ParseGate("recall>=0.9,fnr<0.1,clouds>0,cases==3,precision<=1,fpr_per_cloud<2.5e-1");
  ASSERT_EQ(ops.size(), 6u);
  const std::vector<std::string> want_ops = {">=", "<", ">", "==", "<=", "<"};
  for (size_t i = 0; i < ops.size(); ++i) EXPECT_EQ(ops[i].op, want_ops[i]) << i;
  EXPECT_EQ(ops[5].threshold, 0.25);
  EXPECT_EQ(ops[0].threshold, 0.9);
  EXPECT_TRUE(ParseGate("").empty());
  EXPECT_TRUE(ParseGate("   ").empty());
}

// The message of the InputError ParseGate throws for `gate` ("" when it does not throw).
std::string GateError(const std::string& gate) {
  try {
    ParseGate(gate);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Metrics, ParseGateErrorsNameTheTermAndWhatIsValid) {
  struct Case {
    std::string gate;
    std::vector<std::string> pieces;
  };
  const std::vector<Case> cases = {
      {"fnr<=0,fnrr<=0",
       {"--gate: term 2 'fnrr<=0': unknown metric 'fnrr' (valid: cases, clouds, inconclusive_clouds,", "fnr,",
        "dial_gauge_err_mean_pct", "c4_mean_s, or a walk-around section metric such as oxygen_bay.fnr)"}},
      {"fnr<=0,,recall>=1", {"--gate: term 2 '': empty term", "e.g. fnr<=0"}},
      {"fnr<=0,", {"--gate: term 2 '': empty term"}},
      {"fnr", {"--gate: term 1 'fnr': missing operator (valid: <=, <, >=, >, ==)"}},
      {"fnr=0", {"--gate: term 1 'fnr=0': unknown operator '=' (valid: <=, <, >=, >, ==)"}},
      {"fnr!=0", {"unknown operator '!='"}},
      {"fnr=>0", {"unknown operator '=>'"}},
      {" <= 0", {"--gate: term 1 '<= 0': missing metric name"}},
      {"fnr<=abc", {"--gate: term 1 'fnr<=abc': threshold 'abc' is not a number (expected a finite number)"}},
      {"fnr<=0 1", {"threshold '0 1' is not a number"}},
      {"fnr<=0.1x", {"threshold '0.1x' is not a number"}},
      {"fnr<=", {"--gate: term 1 'fnr<=': missing threshold after '<='"}},
      {"recall>=0.5, fnr<=inf", {"--gate: term 2 'fnr<=inf': threshold 'inf' is not finite"}},
      {"fnr<=nan", {"threshold 'nan' is not finite"}},
      {"fnr<=1e999", {"threshold '1e999' is not finite"}},
  };
  for (const auto& c : cases) {
    const std::string msg = GateError(c.gate);
    ASSERT_FALSE(msg.empty()) << "'" << c.gate << "' parsed";
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;  // one line
    for (const auto& piece : c.pieces) EXPECT_NE(msg.find(piece), std::string::npos) << "'" << piece << "' in: " << msg;
  }
}

TEST(Metrics, EvaluateGatePassFailAndNaN) {
  const Fixture f;
  const RunMetrics m = Aggregate(f.clouds, f.defects);
  const auto results = EvaluateGate(m, ParseGate("fnr<=0,recall>=0.5,cases==2,clouds>3,precision<0.5,fnr<0.34"));
  ASSERT_EQ(results.size(), 6u);
  const std::vector<bool> want = {false, true, true, false, true, true};
  for (size_t i = 0; i < results.size(); ++i) EXPECT_EQ(results[i].passed, want[i]) << results[i].term.text;
  EXPECT_NEAR(results[0].value, 1.0 / 3, kTol);
  EXPECT_EQ(results[2].value, 2);
  // Undefined metrics fail whatever the comparison.
  const auto undefined = EvaluateGate(RunMetrics{}, ParseGate("recall>=0,recall<=1,recall==0,cases==0"));
  EXPECT_FALSE(undefined[0].passed);
  EXPECT_FALSE(undefined[1].passed);
  EXPECT_FALSE(undefined[2].passed);
  EXPECT_TRUE(std::isnan(undefined[0].value));
  EXPECT_TRUE(undefined[3].passed);
  GateTerm bad;
  bad.metric = "nope";
  bad.op = "<=";
  EXPECT_THROW(EvaluateGate(m, {bad}), InputError);
}

TEST(Metrics, MetricsJsonDeterministicParsableNullForNaN) {
  const Fixture f;
  const RunMetrics m = Aggregate(f.clouds, f.defects);
  MetricsProvenance p;
  p.preflight_version = "0.1.0";
  p.input = "scenarios/examples/sweep.yaml";
  p.source_hash = "abc123";
  p.seed = 18446744073709551615ull;
  p.shard = "1/4";
  const auto gate = EvaluateGate(m, ParseGate("fnr<=0,recall>=0.5"));
  const std::string a = MetricsJson(p, m, f.clouds, f.defects, gate);
  EXPECT_EQ(a, MetricsJson(p, m, f.clouds, f.defects, gate));
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a.back(), '\n');
  EXPECT_EQ(a.substr(0, 17), "{\n  \"provenance\":");  // 2-space indent
  EXPECT_FALSE(std::regex_search(a, std::regex(": *-?(nan|NaN|inf|Infinity)")));
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(a);
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"provenance", "totals", "gate", "clouds", "defects"}));
  EXPECT_EQ(j["provenance"]["seed"].get<uint64_t>(), 18446744073709551615ull);
  EXPECT_EQ(j["provenance"]["shard"], "1/4");
  EXPECT_NEAR(j["totals"]["recall"].get<double>(), 2.0 / 3, 0);  // round-trips exactly
  EXPECT_EQ(j["totals"]["cases"], 2);
  EXPECT_NEAR(j["totals"]["timings"]["inspect_mean_s"].get<double>(), 2, kTol);
  // Timings only under "timings".
  for (auto it = j["totals"].begin(); it != j["totals"].end(); ++it)
    EXPECT_FALSE(std::regex_search(it.key(), std::regex("_s$"))) << it.key();
  EXPECT_EQ(j["gate"]["passed"], false);
  ASSERT_EQ(j["gate"]["terms"].size(), 2u);
  EXPECT_EQ(j["gate"]["terms"][0]["term"], "fnr<=0");
  EXPECT_EQ(j["gate"]["terms"][0]["passed"], false);
  EXPECT_EQ(j["gate"]["terms"][1]["passed"], true);
  ASSERT_EQ(j["clouds"].size(), 3u);
  EXPECT_EQ(j["clouds"][2]["case_id"], "b<&>");
  EXPECT_EQ(j["clouds"][0]["timings"]["inspect_s"], 1.0);
  ASSERT_EQ(j["defects"].size(), 5u);
  EXPECT_TRUE(j["defects"][1]["measured_depth_mm"].is_null());
  EXPECT_EQ(j["defects"][1]["reported_as_feature"], true);
  EXPECT_EQ(j["defects"][0]["dial_gauge_depth_mm"], 0.48);
  // NaN totals are null; no gate, no "gate" key.
  const nlohmann::json e = nlohmann::json::parse(MetricsJson(p, RunMetrics{}, {}, {}, {}));
  EXPECT_TRUE(e["totals"]["recall"].is_null());
  EXPECT_TRUE(e["totals"]["dial_gauge_err_mean_pct"].is_null());
  EXPECT_FALSE(e.contains("gate"));
  EXPECT_TRUE(e["clouds"].is_array());
}

// Minimal XML well-formedness check: balanced tags, attributes quoted, '&' only in entities,
// no '<' inside attribute values or text.
bool WellFormed(const std::string& xml, std::string* why) {
  std::vector<std::string> stack;
  size_t i = 0;
  if (xml.rfind("<?xml", 0) == 0) i = xml.find("?>") + 2;
  const std::regex entity("^&(amp|lt|gt|quot|apos);");
  while (i < xml.size()) {
    if (xml[i] == '&') {
      if (!std::regex_search(xml.substr(i, 6), entity)) return *why = "bare & at " + std::to_string(i), false;
      ++i;
    } else if (xml[i] == '>') {
      return *why = "bare > at " + std::to_string(i), false;
    } else if (xml[i] == '<') {
      size_t j = i + 1;
      bool in_quote = false;
      for (; j < xml.size(); ++j) {
        if (xml[j] == '"') in_quote = !in_quote;
        if (in_quote && (xml[j] == '<' || xml[j] == '>'))
          return *why = "< or > in attribute at " + std::to_string(j), false;
        if (in_quote && xml[j] == '&' && !std::regex_search(xml.substr(j, 6), entity))
          return *why = "bare & in attribute at " + std::to_string(j), false;
        if (!in_quote && xml[j] == '>') break;
      }
      if (j >= xml.size()) return *why = "unterminated tag", false;
      const std::string tag = xml.substr(i + 1, j - i - 1);
      const std::string name = tag.substr(tag[0] == '/' ? 1 : 0, tag.find_first_of(" />", 1) - (tag[0] == '/' ? 1 : 0));
      if (tag[0] == '/') {
        if (stack.empty() || stack.back() != name) return *why = "mismatched </" + name + ">", false;
        stack.pop_back();
      } else if (tag.back() != '/') {
        stack.push_back(name);
      }
      i = j + 1;
    } else {
      ++i;
    }
  }
  if (!stack.empty()) return *why = "unclosed <" + stack.back() + ">", false;
  return true;
}

TEST(Metrics, JUnitXmlFailuresAndEscapes) {
  const Fixture f;
  const RunMetrics m = Aggregate(f.clouds, f.defects);
  const auto gate = EvaluateGate(m, ParseGate("fnr<=0,recall>=0.5"));
  const std::string xml = JUnitXml(m, f.clouds, f.defects, gate, 15.0);
  EXPECT_EQ(xml, JUnitXml(m, f.clouds, f.defects, gate, 15.0));
  std::string why;
  EXPECT_TRUE(WellFormed(xml, &why)) << why << "\n" << xml;
  // 3 clouds + 2 gate terms; failing: a/s1, a/s2, b/s1 (depth error 20 % > 15 %), gate fnr<=0.
  EXPECT_NE(xml.find("<testsuite name=\"preflight\" tests=\"5\" failures=\"4\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("<testcase classname=\"a\" name=\"s1\" time=\"1.000000\">"), std::string::npos) << xml;
  EXPECT_NE(xml.find("missed dent #2 (true depth -0.300 mm, size 20.0 mm, 30 points, reported as a feature)"),
            std::string::npos)
      << xml;
  EXPECT_NE(xml.find("1 false defect (reports matching no true feature)"), std::string::npos);
  EXPECT_NE(xml.find("rivet_row #3 (a non-defect) reported as a defect"), std::string::npos);
  EXPECT_EQ(xml.find("dent #1 depth error"), std::string::npos);  // 10 % ≤ 15 %
  EXPECT_EQ(xml.find("dent #4"), std::string::npos);              // no points: not this cloud's
  EXPECT_NE(xml.find("scratch #1 depth error 20.00 % &gt; 15 % (measured -0.160 mm, true -0.200 mm)"),
            std::string::npos)
      << xml;
  // Escaped ids.
  EXPECT_NE(xml.find("classname=\"b&lt;&amp;&gt;\" name=\"s&apos;1&quot;\" time=\"2.000000\""), std::string::npos)
      << xml;
  // Totals as properties.
  EXPECT_NE(xml.find("<properties>"), std::string::npos);
  EXPECT_NE(xml.find("<property name=\"recall\" value=\"0.6666666667\"/>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<property name=\"defects\" value=\"3\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<property name=\"location_unexplained_max_mm\" value=\"2\"/>"), std::string::npos);
  // Gate terms.
  EXPECT_NE(xml.find("<testcase classname=\"gate\" name=\"fnr&lt;=0\" time=\"0\">"), std::string::npos) << xml;
  EXPECT_NE(xml.find("fnr = 0.3333333333, required &lt;= 0"), std::string::npos) << xml;
  EXPECT_NE(xml.find("<testcase classname=\"gate\" name=\"recall&gt;=0.5\" time=\"0\">\n  </testcase>"),
            std::string::npos)
      << xml;
  // An undefined metric fails its term with a readable message; no limit on depth: no depth failure.
  const std::string empty = JUnitXml(RunMetrics{}, f.clouds, f.defects,
                                     EvaluateGate(RunMetrics{}, ParseGate("recall>=0.9")),
                                     std::numeric_limits<double>::infinity());
  EXPECT_NE(empty.find("recall is undefined (NaN), required &gt;= 0.9"), std::string::npos) << empty;
  EXPECT_EQ(empty.find("depth error"), std::string::npos);
  EXPECT_NE(empty.find("<property name=\"recall\" value=\"NaN\"/>"), std::string::npos);
  EXPECT_TRUE(WellFormed(empty, &why)) << why;
}

}  // namespace
}  // namespace preflight
