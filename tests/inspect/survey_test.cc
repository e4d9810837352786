// The survey's own re-plan (issue 22, inspect/cloud/survey.h): from the range measured in the
// cloud it got, the robot takes the survey again from the measured skin; with no point it
// searches back, then in; it stops when the range is right or the shots are spent.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "inspect/cloud/survey.h"

namespace preflight {
namespace {

std::vector<Eigen::Vector3d> Plane(double z, int n) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(0.001 * (i % 100), 0.001 * (i / 100), z + 1e-4 * ((i * 7) % 5));
  return p;
}

SurveyShot Shot(const std::vector<Eigen::Vector3d>& pts, double commanded, double offset) {
  SurveyShot s;
  s.points = static_cast<int>(pts.size());
  s.commanded_standoff = commanded;
  s.measured_range = MedianRange(pts);
  s.skin_offset = offset;
  return s;
}

TEST(SurveyRetake, MedianRangeIgnoresNonFinitePointsAndIsZeroForNone) {
  std::vector<Eigen::Vector3d> p = Plane(0.9, 1000);
  p.emplace_back(0, 0, std::nan(""));
  EXPECT_NEAR(MedianRange(p), 0.9, 1e-3);
  EXPECT_EQ(MedianRange({}), 0.0);
}

TEST(SurveyRetake, ARangeWithinToleranceIsKept) {
  const SurveyPolicy pol;
  const SurveyDecision d = NextSurveyShot({Shot(Plane(0.75, 5000), 0.70, 0)}, 1.0, pol);
  EXPECT_FALSE(d.retake) << d.reason;
  EXPECT_NE(d.reason.find("0.75 m"), std::string::npos) << d.reason;
}

TEST(SurveyRetake, ASkinFartherThanAssumedIsTakenAgainFromTheMeasuredSkin) {
  const SurveyPolicy pol;
  // Commanded 0.70 m, measured 0.95 m at 30° incidence: the skin is 0.25·cos30° farther in.
  const double c = std::cos(30.0 * M_PI / 180.0);
  const SurveyDecision d = NextSurveyShot({Shot(Plane(0.95, 5000), 0.70, 0)}, c, pol);
  ASSERT_TRUE(d.retake) << d.reason;
  EXPECT_NEAR(d.skin_offset, -0.25 * c, 2e-3);
  EXPECT_NE(d.reason.find("beyond"), std::string::npos) << d.reason;
  // Nearer than assumed: a positive offset (toward the robot), relative to the shot's own.
  const SurveyDecision e = NextSurveyShot({Shot(Plane(0.50, 5000), 0.70, 0.1)}, 1.0, pol);
  ASSERT_TRUE(e.retake);
  EXPECT_NEAR(e.skin_offset, 0.1 + 0.2, 2e-3);
}

TEST(SurveyRetake, AnEmptyCloudSearchesBackThenInThenStops) {
  SurveyPolicy pol;
  pol.max_shots = 4;
  std::vector<SurveyShot> shots{Shot({}, 0.70, 0)};
  SurveyDecision d = NextSurveyShot(shots, 1.0, pol);
  ASSERT_TRUE(d.retake);
  EXPECT_NEAR(d.skin_offset, pol.search_step, 1e-12);
  EXPECT_NE(d.reason.find("farther back"), std::string::npos) << d.reason;
  shots.push_back(Shot(Plane(0.7, 10), 0.70, d.skin_offset));  // 10 points: still nothing to measure
  d = NextSurveyShot(shots, 1.0, pol);
  ASSERT_TRUE(d.retake);
  EXPECT_NEAR(d.skin_offset, -pol.search_step, 1e-12);
  shots.push_back(Shot({}, 0.70, d.skin_offset));
  d = NextSurveyShot(shots, 1.0, pol);
  EXPECT_FALSE(d.retake);
  EXPECT_NE(d.reason.find("searched both ways"), std::string::npos) << d.reason;
}

TEST(SurveyRetake, TheShotBudgetAndTheSwitchAreHonoured) {
  SurveyPolicy pol;
  pol.max_shots = 1;
  EXPECT_FALSE(NextSurveyShot({Shot({}, 0.70, 0)}, 1.0, pol).retake);
  EXPECT_FALSE(NextSurveyShot({Shot(Plane(0.95, 5000), 0.70, 0)}, 1.0, pol).retake);
  pol = SurveyPolicy{};
  pol.enabled = false;
  const SurveyDecision d = NextSurveyShot({Shot(Plane(0.95, 5000), 0.70, 0)}, 1.0, pol);
  EXPECT_FALSE(d.retake);
  EXPECT_NE(d.reason.find("kept"), std::string::npos) << d.reason;
}

TEST(SurveyRetake, InvalidPoliciesNameTheirField) {
  std::string err;
  SurveyPolicy p;
  EXPECT_TRUE(p.IsValid(&err));
  p.max_shots = 0;
  EXPECT_FALSE(p.IsValid(&err));
  EXPECT_NE(err.find("max_shots"), std::string::npos);
  p = SurveyPolicy{};
  p.search_step = -1;
  EXPECT_FALSE(p.IsValid(&err));
  EXPECT_NE(err.find("search_step"), std::string::npos);
}

}  // namespace
}  // namespace preflight
