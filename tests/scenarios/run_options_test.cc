// Run options as a failure record keeps them (scenarios/run_report.h): every option that changes
// a result round-trips, a block a record predates replays as it ran, a bad block names its key.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "scenarios/run_report.h"
#include "sim/error.h"

namespace preflight {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    RunOptionsFromJson(text, "rec.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(RunOptionsRecord, TheSurveyPolicyRoundTrips) {
  RunOptions o;
  o.survey.max_shots = 2;
  o.survey.range_tolerance = 0.05;
  o.survey.min_points = 800;
  o.survey.search_step = 0.3;
  const RunOptions back = RunOptionsFromJson(RunOptionsJson(o), "rec.json");
  EXPECT_TRUE(back.survey.enabled);
  EXPECT_EQ(back.survey.max_shots, 2);
  EXPECT_EQ(back.survey.range_tolerance, 0.05);
  EXPECT_EQ(back.survey.min_points, 800);
  EXPECT_EQ(back.survey.search_step, 0.3);
  o.survey.enabled = false;
  EXPECT_FALSE(RunOptionsFromJson(RunOptionsJson(o), "rec.json").survey.enabled);
}

TEST(RunOptionsRecord, ARecordWithoutTheSurveyBlockReplaysWithTheFirstShotOnly) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(RunOptionsJson(RunOptions{}));
  j.erase("survey");
  EXPECT_FALSE(RunOptionsFromJson(j.dump(), "rec.json").survey.enabled);
}

TEST(RunOptionsRecord, ABadBlockNamesItsKey) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(RunOptionsJson(RunOptions{}));
  j["survey"]["shots"] = 3;
  EXPECT_NE(ErrorOf(j.dump()).find("rec.json: run_options.survey.shots: unknown key (valid: enabled, max_shots"),
            std::string::npos)
      << ErrorOf(j.dump());
  j["survey"].erase("shots");
  j["survey"].erase("min_points");
  EXPECT_NE(ErrorOf(j.dump()).find("run_options.survey.min_points: missing"), std::string::npos) << ErrorOf(j.dump());
  j = nlohmann::ordered_json::parse(RunOptionsJson(RunOptions{}));
  j["survey"]["max_shots"] = 0;
  EXPECT_NE(ErrorOf(j.dump()).find("survey.max_shots must be in [1, 10]"), std::string::npos) << ErrorOf(j.dump());
  j = nlohmann::ordered_json::parse(RunOptionsJson(RunOptions{}));
  j["closeup"] = 3;
  EXPECT_NE(ErrorOf(j.dump()).find("run_options.closeup: not an object"), std::string::npos) << ErrorOf(j.dump());
  j = nlohmann::ordered_json::parse(RunOptionsJson(RunOptions{}));
  j["walkaround"]["zoom"] = 1;
  EXPECT_NE(ErrorOf(j.dump()).find("run_options.walkaround.zoom: unknown key"), std::string::npos) << ErrorOf(j.dump());
}

}  // namespace
}  // namespace preflight
