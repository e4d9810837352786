// E9 (inspect/cloud/closeup.h): which survey defects the robot re-scans from close up, and how
// a close-up verdict is merged into the survey's.
#include "inspect/cloud/closeup.h"

#include <gtest/gtest.h>

namespace preflight {
namespace {

CloudDefect Defect(CloudDefectType type, double depth, double length, const Eigen::Vector3d& centre_A) {
  CloudDefect d;
  d.type = type;
  d.depth = depth;
  d.length = length;
  d.width = 0.8 * length;
  d.centre_A = centre_A;
  d.deepest_A = centre_A;
  d.centre_S = Eigen::Vector3d(0.01, 0.02, 0.7);
  d.point_count = 50;
  d.score = 3;
  return d;
}

// A scanner frame whose origin is 0.45 m from p_A along −z_S (the skin spot on the axis).
Eigen::Isometry3d MakeSPose(const Eigen::Vector3d& p_A) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = p_A - Eigen::Vector3d(0, 0, 0.45);
  return X;
}

CloudInspectionResult Ok(std::vector<CloudDefect> defects) {
  CloudInspectionResult r;
  r.status = CloudInspectionStatus::kOk;
  r.defects = std::move(defects);
  return r;
}

TEST(Closeup, DefaultPolicyIsValidAndInsideTheWorkingRange) {
  const CloseupPolicy p;
  std::string err;
  EXPECT_TRUE(p.IsValid(&err)) << err;
  EXPECT_GE(p.standoff, 0.4);  // SPEC §3: working distance 0.4–1.0 m
  CloseupPolicy bad = p;
  bad.standoff = 0.3;
  EXPECT_FALSE(bad.IsValid(&err));
  EXPECT_NE(err.find("0.4"), std::string::npos) << err;
  bad = p;
  bad.max_size = -1;
  EXPECT_FALSE(bad.IsValid(&err));
  EXPECT_NE(err.find("max_size"), std::string::npos) << err;
}

TEST(Closeup, RescansOnlySmallDentsAndProtrusions) {
  const Eigen::Vector3d c(5, -2, 3);
  const CloudInspectionResult survey =
      Ok({Defect(CloudDefectType::kDent, 0.3e-3, 0.015, c),           // small dent: yes
          Defect(CloudDefectType::kDent, 2.0e-3, 0.080, c),           // large dent: no
          Defect(CloudDefectType::kProtrusion, -0.5e-3, 0.040, c),    // at the limit: yes
          Defect(CloudDefectType::kScratch, 0.1e-3, 0.030, c),        // scratch: no
          Defect(CloudDefectType::kFeature, -0.15e-3, 0.005, c)});    // screw row: no
  const auto q = PlanCloseups(survey, CloseupPolicy{});
  ASSERT_EQ(q.size(), 2u);
  EXPECT_EQ(q[0].defect_index, 0);
  EXPECT_EQ(q[1].defect_index, 2);
  EXPECT_TRUE(q[0].target_A.isApprox(c));

  CloseupPolicy off;
  off.enabled = false;
  EXPECT_TRUE(PlanCloseups(survey, off).empty());
  CloudInspectionResult inconclusive = survey;
  inconclusive.status = CloudInspectionStatus::kInconclusive;
  EXPECT_TRUE(PlanCloseups(inconclusive, CloseupPolicy{}).empty());
}

TEST(Closeup, MergeTakesTheNearestSameTypeReportAndKeepsTheSurveyLocation) {
  const Eigen::Vector3d c(5, -2, 3);
  CloudDefect survey = Defect(CloudDefectType::kDent, 0.39e-3, 0.019, c);
  const Eigen::Vector3d centre_S = survey.centre_S;
  const CloudInspectionResult closeup =
      Ok({Defect(CloudDefectType::kProtrusion, -0.3e-3, 0.015, c),                       // wrong type
          Defect(CloudDefectType::kDent, 0.25e-3, 0.012, c + Eigen::Vector3d(0, 0.012, 0)),  // farther
          Defect(CloudDefectType::kDent, 0.301e-3, 0.0152, c + Eigen::Vector3d(0.004, 0, 0))});
  ASSERT_EQ(MergeCloseup(closeup, {}, Eigen::Isometry3d::Identity(), CloseupPolicy{}, &survey),
            CloseupOutcome::kMeasured);
  EXPECT_TRUE(survey.closeup);
  EXPECT_DOUBLE_EQ(survey.depth, 0.301e-3);
  EXPECT_DOUBLE_EQ(survey.length, 0.0152);
  EXPECT_DOUBLE_EQ(survey.survey_depth, 0.39e-3);
  EXPECT_EQ(survey.closeup_point_count, 50);
  EXPECT_TRUE(survey.centre_A.isApprox(c));          // location: the survey's
  EXPECT_TRUE(survey.centre_S.isApprox(centre_S));
}

TEST(Closeup, AFastenerRowSeenCloserTurnsTheSurveyBlobIntoAFeature) {
  const Eigen::Vector3d c(5, -2, 3);
  CloudDefect survey = Defect(CloudDefectType::kProtrusion, -0.35e-3, 0.009, c);
  const CloudInspectionResult closeup = Ok({Defect(CloudDefectType::kFeature, -0.3e-3, 0.008, c),
                                            Defect(CloudDefectType::kDent, 0.3e-3, 0.015, c + Eigen::Vector3d(0, 0.02, 0))});
  ASSERT_EQ(MergeCloseup(closeup, {}, Eigen::Isometry3d::Identity(), CloseupPolicy{}, &survey),
            CloseupOutcome::kFeature);
  EXPECT_EQ(survey.type, CloudDefectType::kFeature);
  EXPECT_DOUBLE_EQ(survey.depth, -0.35e-3);  // the survey's
  // A feature farther than a same-type report does not win.
  CloudDefect dent = Defect(CloudDefectType::kDent, 0.4e-3, 0.015, c);
  ASSERT_EQ(MergeCloseup(Ok({Defect(CloudDefectType::kFeature, -0.3e-3, 0.008, c + Eigen::Vector3d(0.01, 0, 0)),
                             Defect(CloudDefectType::kDent, 0.31e-3, 0.015, c + Eigen::Vector3d(0.002, 0, 0))}),
                         {}, Eigen::Isometry3d::Identity(), CloseupPolicy{}, &dent),
            CloseupOutcome::kMeasured);
  EXPECT_EQ(dent.type, CloudDefectType::kDent);
  EXPECT_DOUBLE_EQ(dent.depth, 0.31e-3);
}

// No report near the survey spot: a close-up that looked there (dense points around the spot)
// refutes the survey blob; one that did not (no points there) leaves the survey's detection.
TEST(Closeup, NoMatchRefutesOnlyWhereTheCloseupLooked) {
  const Eigen::Vector3d c(5, -2, 3);
  const CloudDefect orig = Defect(CloudDefectType::kDent, 0.39e-3, 0.019, c);
  // X_AS: the scanner 0.45 m in front of the spot, looking at it along +z.
  const Eigen::Isometry3d X_AS = MakeSPose(c);
  std::vector<Eigen::Vector3d> grid;  // 1.2 mm grid over ±60 mm on the skin plane z = 0.45
  for (int i = -50; i <= 50; ++i)
    for (int j = -50; j <= 50; ++j) grid.emplace_back(1.2e-3 * i, 1.2e-3 * j, 0.45);
  CloudInspectionResult seen = Ok({Defect(CloudDefectType::kDent, 0.3e-3, 0.015, c + Eigen::Vector3d(0.026, 0, 0))});
  seen.spacing = 1.2e-3;
  // The report 26 mm away is beyond match_radius (15 mm) + half the survey length (9.5 mm).
  CloudDefect survey = orig;
  EXPECT_EQ(MergeCloseup(seen, grid, X_AS, CloseupPolicy{}, &survey), CloseupOutcome::kRefuted);
  EXPECT_FALSE(survey.closeup);
  EXPECT_DOUBLE_EQ(survey.depth, orig.depth);
  // The same verdict, but the cloud has a hole where the survey saw the dent.
  std::vector<Eigen::Vector3d> holed;
  for (const auto& p : grid)
    if (p.head<2>().norm() > 0.03) holed.push_back(p);
  EXPECT_EQ(MergeCloseup(seen, holed, X_AS, CloseupPolicy{}, &survey), CloseupOutcome::kNotCovered);
  EXPECT_DOUBLE_EQ(survey.depth, orig.depth);
  // An inconclusive close-up changes nothing either.
  CloudInspectionResult bad = Ok({Defect(CloudDefectType::kDent, 0.3e-3, 0.015, c)});
  bad.status = CloudInspectionStatus::kInconclusive;
  EXPECT_EQ(MergeCloseup(bad, grid, X_AS, CloseupPolicy{}, &survey), CloseupOutcome::kNoVerdict);
  EXPECT_DOUBLE_EQ(survey.depth, orig.depth);
}

}  // namespace
}  // namespace preflight
