// The closed loop as CI uses it (issue 6): the hangar acceptance sweep behind a gate, and frozen
// failure records that keep failing until the inspector is fixed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/files.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using testing_cli::CliRun;
using testing_cli::Preflight;
using testing_cli::TempDir;

std::string Src(const std::string& rel) { return (fs::path(PREFLIGHT_SOURCE_DIR) / rel).string(); }

// The issue-6 acceptance goal, the gate of both acceptance sweeps.
constexpr const char* kAcceptanceGoal =
    "fnr<=0,false_defects<=0,features_as_defects<=0,wrong_type<=0,duplicate_reports<=0,depth_err_mean_pct<=3,"
    "depth_err_max_pct<=8";

// The CI gate: every dent and protrusion of the acceptance envelope (0.3–3 mm deep, 15–100 mm
// wide, fuselage and radome, σ = 0.1 mm, one-shot survey at 0.7 m) is found over 100 clouds
// (200 defects), nothing false is reported, and the depth error is within the 3 % mean
// and 8 % worst. The small defects (≤ 40 mm) get there through the E9 close-up re-scan at
// 0.45 m (inspect/cloud/closeup.h): from the survey cloud alone their worst case is ≈ 15 %,
// the noise bound of ≈ 50 points (README, measured numbers), kept here as a regression gate
// on the survey depths (survey_depth_err_max_pct ≤ 16). 100 clouds rather than 20, because a
// worst case over 40 defects says little about the tail.
TEST(ClosedLoopGate, AcceptanceSweepPasses) {
  const fs::path out = TempDir("gate_acceptance");
  const CliRun r = Preflight("sweep " + Src("scenarios/examples/hangar_acceptance_sweep.yaml") +
                                 " --count 50 --jobs 2 --out " + out.string() + " --gate \"" + kAcceptanceGoal +
                                 ",survey_depth_err_max_pct<=16\"",
                             "gate");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("gate passed"), std::string::npos) << r.out;
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["totals"]["clouds"].get<int>(), 100);
  // 2 per cloud, every one scored: the defects sit at fixed offsets from the scan target, inside
  // the footprint, so none may drop out of the scoring unnoticed (issue 25).
  EXPECT_EQ(m["totals"]["defects"].get<int>(), 200);
  // Every small defect was re-scanned and merged (about half of the envelope is ≤ 40 mm).
  EXPECT_GE(m["totals"]["closeups"].get<int>(), 60);
  EXPECT_EQ(m["totals"]["closeups_merged"].get<int>(), m["totals"]["closeups"].get<int>());
  fs::remove_all(out);
}

// The widened acceptance sweep (issue 25): what the README claims, not a fixed layout — random
// positions inside the footprint, dents AND protrusions 15–100 mm, a rivet row crossing the
// footprint near the defects, the scanner's noise off the datasheet by up to ±30 % while the
// inspector assumes the datasheet's. Its seed (2501) was chosen once and never tuned on; the
// gate is the issue-6 goal.
TEST(ClosedLoopGate, WideAcceptanceSweepPasses) {
  const fs::path out = TempDir("gate_wide");
  const CliRun r = Preflight("sweep " + Src("scenarios/examples/hangar_wide_acceptance_sweep.yaml") +
                                 " --jobs 2 --out " + out.string() + " --gate \"" + kAcceptanceGoal + "\"",
                             "gate");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("gate passed"), std::string::npos) << r.out;
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["totals"]["clouds"].get<int>(), 100);
  EXPECT_EQ(m["totals"]["defects"].get<int>(), 200);
  fs::remove_all(out);
}

// The robot's full navigation error (SPEC §2: 1 m along X, 0.5 m along Y, ±5°; issue 22): every
// close-up a survey asked for is merged, refuted or explained — none silently kept the survey's
// value. Before the close-up stations were planned from the skin the survey measured, 6 of the
// 25 were scanned from under the scanner's minimum range (empty clouds) and said nothing.
TEST(ClosedLoop, EveryCloseupUnderTheFullNavigationErrorIsMergedOrExplained) {
  const fs::path out = TempDir("nav_error");
  const CliRun r = Preflight("sweep " + Src("scenarios/examples/hangar_navigation_error_sweep.yaml") +
                                 " --jobs 2 --out " + out.string(),
                             "nav");
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.out << r.err;  // 1: the surveys the error put out of range
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  int closeups = 0, merged = 0, refuted = 0, notes = 0;
  for (const auto& c : m["clouds"]) {
    closeups += c["closeups"].get<int>();
    merged += c["closeups_merged"].get<int>();
    refuted += c["closeups_refuted"].get<int>();
    if (c.contains("closeup_notes")) notes += static_cast<int>(c["closeup_notes"].size());
  }
  // A labelled bound, not a goal: the test must still see close-ups. Until the issue 24 re-run the
  // sweep's set: replaced its grid and every case ran box 0.25 m x 0.1 m (25 close-ups); under the
  // full error more surveys miss the skin: 8 close-ups on 54 clouds (2026-12-22).
  EXPECT_GE(closeups, 5);
  EXPECT_EQ(merged + refuted + notes, closeups) << "every close-up is merged, refuted or explained";
  // Issue 22's goals under this error: recall 1.0 over the defects the clouds saw, and no survey
  // without a verdict. Before the survey re-plan (inspect/cloud/survey.h) and the registration to
  // the CAD (E2b) this sweep read 28/41 found with 21 surveys inconclusive (out of range, or the
  // reference undefined with the believed pose 0.2-0.6 m off) (2026-12-22).
  EXPECT_EQ(m["totals"]["inconclusive_clouds"].get<int>(), 0);
  EXPECT_EQ(m["totals"]["detected"].get<int>(), m["totals"]["defects"].get<int>());
  // A LABELLED REGRESSION BOUND, not the goal (0): 3 false defects at the corners of oblique
  // radome clouds that now get a verdict after a retake and a 0.4-0.6 m registration (measured
  // 2026-12-22 on this seed; issue 22 keeps the goal open).
  EXPECT_LE(m["totals"]["false_defects"].get<int>(), 3);
  EXPECT_GT(m["totals"]["survey_retakes"].get<int>(), 0) << "the error puts some surveys off their standoff";
  int retakes = 0;
  for (const auto& c : m["clouds"])
    if (c.value("survey_shots", 1) > 1) {
      retakes += c["survey_shots"].get<int>() - 1;
      ASSERT_TRUE(c.contains("survey_notes"));
      EXPECT_GE(c["survey_notes"].size(), c["survey_shots"].get<size_t>() - 1) << c["survey_notes"];
    }
  EXPECT_EQ(retakes, m["totals"]["survey_retakes"].get<int>());
  fs::remove_all(out);
}

// Defect-free clouds with a row of 0.3 mm screw heads and a repair patch (the non-defects that
// fool the thesis method): nothing is reported as a defect. At the survey's 1.9 mm spacing only
// some heads of the row pass detection, and E1 needs 3 in a row to call it a fastener row; the
// E9 close-up of such a blob sees the row (or sees that the blob was noise).
TEST(ClosedLoopGate, CleanSweepReportsNoDefects) {
  const fs::path out = TempDir("gate_clean");
  const CliRun r = Preflight("sweep " + Src("scenarios/examples/hangar_clean_sweep.yaml") + " --jobs 2 --out " +
                                 out.string() + " --gate \"false_defects<=0,features_as_defects<=0\"",
                             "clean");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["totals"]["clouds"].get<int>(), 20);
  EXPECT_EQ(m["totals"]["clean_clouds"].get<int>(), 20);
  EXPECT_GE(m["totals"]["closeups"].get<int>(), 1);  // the blobs the survey alone would report
  fs::remove_all(out);
}

// The radome example (the thesis's stated limitation, strong curvature; CAD reference E2) meets
// the bounds with the close-ups: all 5 found, nothing false, ≤ 3 % mean, ≤ 8 % worst.
// Its 0.3 mm × 15 mm nose dent reads 32 % deep from the survey alone (the frozen failure below).
TEST(ClosedLoop, RadomeExampleMeetsTheDepthBoundsWithCloseups) {
  const fs::path out = TempDir("radome_closeup");
  const CliRun r = Preflight("run " + Src("scenarios/examples/hangar_radome_scan.yaml") + " --no-alpha-study --out " +
                                 out.string() +
                                 " --gate \"fnr<=0,false_defects<=0,features_as_defects<=0,depth_err_mean_pct<=3,"
                                 "depth_err_max_pct<=8\"",
                             "radome");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["totals"]["defects"].get<int>(), 5);
  bool nose = false;
  for (const auto& d : m["defects"]) {
    if (d["truth_id"].get<int>() != 4) continue;
    nose = true;
    EXPECT_TRUE(d["closeup"].get<bool>());
    EXPECT_LE(std::abs(d["depth_error_pct"].get<double>()), 8.0);
    EXPECT_GT(std::abs(d["survey_depth_error_pct"].get<double>()), 10.0);  // as frozen below
  }
  EXPECT_TRUE(nose);
  fs::remove_all(out);
}

// A frozen failure: a 0.3 mm deep, 15 mm wide dent on the nose in a one-shot cloud (1.9 mm point
// spacing, σ = 0.1 mm) is found but its depth is over-read by more than 10 % (25 % when it was
// frozen: the noise maximum over ~50 points; 32 % with the E6 bowl fit, which is noise-limited
// there, see the gate above). The record predates E9, so it replays without close-ups (its
// run_options have no "closeup"): it measures the survey-only characterization, which the
// close-up test above works around rather than fixes. This test asserts the failure is STILL
// there, bit-for-bit (issue 25: a frozen record must replay, exit 0); when the depth assertion
// fails, the survey fit has been fixed — move the record to a passing test. When an inspector
// change legitimately alters the verdict, re-freeze it in the same commit with
//   build/tools/preflight reproduce tests/data/frozen/small_nose_dent_depth.json --out /tmp/r --refreeze
TEST(FrozenFailures, SmallNoseDentDepthIsStillOverRead) {
  const fs::path out = TempDir("frozen_nose");
  const CliRun r = Preflight("reproduce " + Src("tests/data/frozen/small_nose_dent_depth.json") + " --out " + out.string(),
                             "frozen");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("reproduced: cloud"), std::string::npos) << r.out;
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  bool found = false;
  for (const auto& d : m["defects"]) {
    if (d["truth_id"].get<int>() != 4) continue;
    found = true;
    ASSERT_TRUE(d["detected"].get<bool>()) << "the dent is not even detected any more: a regression";
    EXPECT_GT(std::abs(d["depth_error_pct"].get<double>()), 10.0)
        << "FIXED: the small nose dent's depth error is now within 10 %. Move "
           "tests/data/frozen/small_nose_dent_depth.json to a passing regression test.";
  }
  EXPECT_TRUE(found) << "dent #4 is no longer in the cloud";
  fs::remove_all(out);
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {

// A failure record with a wrong type in it is bad input — exit 2, one line, nothing written —
// not an internal error (issue 24: these were exit 4).
TEST(FrozenFailures, MalformedRecordsAreBadInput) {
  namespace fs = std::filesystem;
  const auto rec = nlohmann::json::parse(ReadFile(fs::path(PREFLIGHT_SOURCE_DIR) / "tests/data/frozen/small_nose_dent_depth.json"));
  const fs::path dir = testing_cli::TempDir("malformed");
  fs::create_directories(dir);
  const std::vector<std::pair<std::string, nlohmann::json>> cases = {
      {"case_id", 42}, {"scan_id", nullptr}, {"expected", "abc"}};
  for (const auto& [key, value] : cases) {
    nlohmann::json j = rec;
    j[key] = value;
    const fs::path f = dir / (key + ".json"), out = dir / (key + "_out");
    WriteFileAtomic(f, j.dump());
    const testing_cli::CliRun r = testing_cli::Preflight("reproduce " + f.string() + " --out " + out.string(), "malformed");
    EXPECT_EQ(r.code, 2) << key << ": " << r.err;
    EXPECT_EQ(testing_cli::Lines(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find(key), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << key;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace preflight
