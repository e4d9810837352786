// The hangar loop's judge on its own (issue 25): ScoreScan over hand-built truths and verdicts on
// a flat skin patch, S = A, the skin the plane z = 0, the outward normal +z. Each test asserts the
// exact counts and errors, so a tolerance slip (5 mm → 50 mm), a unit slip, sign or type handling
// and duplicate reports show up here rather than as a quietly better gate.
#include <gtest/gtest.h>

#include <cmath>

#include "scenarios/runner.h"

namespace preflight {
namespace {

constexpr double kMm = 1e-3;

struct Bench {
  ScanPlan plan;
  ScanResult scan;
  std::vector<CloudDefect> reports;

  // A 120 × 120 mm cloud at 2 mm spacing around the origin (the base points are the truth's
  // undisplaced surface, which the coverage check uses).
  Bench() {
    plan.target.id = "T1";
    for (int i = -30; i <= 30; ++i)
      for (int j = -30; j <= 30; ++j) {
        const Eigen::Vector3f p(2e-3f * i, 2e-3f * j, 0.f);
        scan.cloud.points_S.push_back(p);
        scan.cloud.base_points_S.push_back(p);
      }
  }
  // A round dent (depth_mm > 0 inward) or protrusion of diameter size_mm at (x_mm, y_mm).
  void AddBump(uint32_t id, SkinFeatureType type, double x_mm, double y_mm, double size_mm, double depth_mm,
               size_t points = 50) {
    SkinDefect d;
    d.id = id;
    d.type = type;
    d.p_A = Eigen::Vector3d(x_mm * kMm, y_mm * kMm, 0);
    d.size_x_m = size_mm * kMm;
    d.depth_m = depth_mm * kMm;
    plan.request.defects.push_back(d);
    ScanDefectRecord r;
    r.id = id;
    r.type = type == SkinFeatureType::kDent ? "dent" : type == SkinFeatureType::kProtrusion ? "protrusion" : "rivet_row";
    r.is_defect = d.IsDefect();
    r.rendered = true;
    r.p_A = d.p_A;
    r.normal_A = Eigen::Vector3d::UnitZ();
    r.depth_m = (type == SkinFeatureType::kDent ? -1 : 1) * depth_mm * kMm;
    r.size_x_m = r.size_y_m = size_mm * kMm;
    r.points = points;
    scan.metadata.defects.push_back(r);
  }
  // A report at (x_mm, y_mm) of `depth_mm` (the inspector's sign: > 0 dent, < 0 protrusion).
  void Report(CloudDefectType type, double x_mm, double y_mm, double depth_mm, double size_mm = 20) {
    CloudDefect c;
    c.type = type;
    c.depth = depth_mm * kMm;
    c.length = c.width = size_mm * kMm;
    c.centre_S = c.deepest_S = Eigen::Vector3d(x_mm * kMm, y_mm * kMm, 0);
    reports.push_back(c);
  }
  struct Out {
    CloudScore score;
    std::vector<DefectScore> defects;
    std::vector<std::string> failures;
  };
  Out Score() const {
    CloudInspectionResult v;
    v.defects = reports;
    Out o;
    ScoreScan("case", plan, scan, v, RunOptions{}, nullptr, &o.score, &o.defects, &o.failures);
    return o;
  }
};

TEST(ScoreScan, ExactMatchIsDetectedWithItsDepthError) {
  Bench b;
  b.AddBump(1, SkinFeatureType::kDent, 0, 0, 20, 0.5);
  b.Report(CloudDefectType::kDent, 1, 0, 0.54);  // 8 % too deep (under the 10 % failure limit)
  const auto o = b.Score();
  EXPECT_EQ(o.score.true_defects, 1);
  EXPECT_EQ(o.score.detected_defects, 1);
  EXPECT_EQ(o.score.false_defects, 0);
  EXPECT_EQ(o.score.wrong_type, 0);
  EXPECT_EQ(o.score.duplicate_reports, 0);
  ASSERT_EQ(o.defects.size(), 1u);
  EXPECT_TRUE(o.defects[0].detected);
  EXPECT_NEAR(o.defects[0].measured_depth_mm, -0.54, 1e-12);
  EXPECT_NEAR(o.defects[0].depth_error_mm, 0.04, 1e-12);
  EXPECT_NEAR(o.defects[0].depth_error_pct, 8.0, 1e-9);
  EXPECT_TRUE(o.failures.empty());
  // 12 % over the 10 % limit: a failure with the numbers.
  Bench c;
  c.AddBump(1, SkinFeatureType::kDent, 0, 0, 20, 0.5);
  c.Report(CloudDefectType::kDent, 1, 0, 0.56);
  const auto p = c.Score();
  ASSERT_EQ(p.failures.size(), 1u);
  EXPECT_NE(p.failures[0].find("depth error 12 % on dent #1"), std::string::npos) << p.failures[0];
}

// The match tolerance is 5 mm from the footprint (a 20 mm dent: radius 10 mm): 14.9 mm from the
// centre matches, 15.1 mm is a false defect and a miss, 50 mm (a unit or tolerance slip) too.
TEST(ScoreScan, MatchToleranceIsFiveMillimetresFromTheFootprint) {
  for (const auto& [x_mm, matches] : std::vector<std::pair<double, bool>>{{14.9, true}, {15.1, false}, {50, false}}) {
    Bench b;
    b.AddBump(1, SkinFeatureType::kDent, 0, 0, 20, 0.5);
    b.Report(CloudDefectType::kDent, x_mm, 0, 0.5);
    const auto o = b.Score();
    EXPECT_EQ(o.score.detected_defects, matches ? 1 : 0) << x_mm;
    EXPECT_EQ(o.score.false_defects, matches ? 0 : 1) << x_mm;
    EXPECT_EQ(o.failures.size(), matches ? 0u : 2u) << x_mm;  // false defect + missed dent
  }
}

TEST(ScoreScan, WrongTypeOrSignIsAFailureAndItsDepthErrorCountsTheSense) {
  Bench b;
  b.AddBump(1, SkinFeatureType::kDent, 0, 0, 20, 0.5);
  b.Report(CloudDefectType::kProtrusion, 0, 0, -0.5);  // the right size, the wrong sense
  const auto o = b.Score();
  EXPECT_EQ(o.score.detected_defects, 1);
  EXPECT_EQ(o.score.wrong_type, 1);
  ASSERT_EQ(o.defects.size(), 1u);
  EXPECT_TRUE(o.defects[0].type_mismatch);
  EXPECT_NEAR(o.defects[0].depth_error_pct, -200.0, 1e-9);  // not 0 %
  ASSERT_EQ(o.failures.size(), 2u);  // the wrong type, and the depth error of −200 % over the limit
  EXPECT_NE(o.failures[0].find("dent #1 reported as a protrusion"), std::string::npos) << o.failures[0];
  EXPECT_NE(o.failures[1].find("depth error -200 %"), std::string::npos) << o.failures[1];
}

TEST(ScoreScan, SeveralReportsOnOneDefectAreDuplicates) {
  Bench b;
  b.AddBump(1, SkinFeatureType::kDent, 0, 0, 20, 0.5);
  b.Report(CloudDefectType::kDent, 0, 0, 0.5);
  b.Report(CloudDefectType::kDent, 6, 0, 0.3);
  b.Report(CloudDefectType::kDent, -6, 0, 0.3);
  const auto o = b.Score();
  EXPECT_EQ(o.score.detected_defects, 1);
  EXPECT_EQ(o.score.duplicate_reports, 2);
  EXPECT_EQ(o.score.false_defects, 0);
  ASSERT_EQ(o.defects.size(), 1u);
  EXPECT_EQ(o.defects[0].reports, 3);
  EXPECT_NEAR(o.defects[0].measured_depth_mm, -0.5, 1e-12);  // the best (nearest deepest point) is kept
  ASSERT_EQ(o.failures.size(), 1u);
  EXPECT_NE(o.failures[0].find("3 reports on dent #1"), std::string::npos) << o.failures[0];
}

TEST(ScoreScan, ADefectOutsideTheCloudIsNotScored) {
  Bench b;
  b.AddBump(1, SkinFeatureType::kDent, 200, 0, 20, 0.5);  // 200 mm away: no point of the cloud near it
  const auto o = b.Score();
  EXPECT_EQ(o.score.true_defects, 0);
  EXPECT_TRUE(o.defects.empty());
  EXPECT_TRUE(o.failures.empty());
}

TEST(ScoreScan, AFeatureReportedAsADefectAndAMissAreCountedApart) {
  Bench b;
  SkinDefect row;  // a row of 3 screw heads along x from (-30, 20) mm, 25 mm pitch
  row.id = 7;
  row.type = SkinFeatureType::kRivetRow;
  row.p_A = Eigen::Vector3d(-30 * kMm, 20 * kMm, 0);
  row.size_x_m = 6 * kMm;
  row.count = 3;
  row.pitch_m = 25 * kMm;
  row.depth_m = 0.3 * kMm;
  b.plan.request.defects.push_back(row);
  ScanDefectRecord r;
  r.id = 7;
  r.type = "rivet_row";
  r.is_defect = false;
  r.rendered = true;
  r.p_A = row.p_A;
  r.normal_A = Eigen::Vector3d::UnitZ();
  r.depth_m = 0.3 * kMm;
  r.size_x_m = r.size_y_m = 6 * kMm;
  r.points = 20;
  b.scan.metadata.defects.push_back(r);
  b.AddBump(1, SkinFeatureType::kDent, 0, -20, 20, 0.5);
  b.Report(CloudDefectType::kProtrusion, -5, 20, -0.3);  // the middle screw head, as a defect
  const auto o = b.Score();
  EXPECT_EQ(o.score.features_as_defects, 1);
  EXPECT_EQ(o.score.false_defects, 0);
  EXPECT_EQ(o.score.true_defects, 1);
  EXPECT_EQ(o.score.detected_defects, 0);  // the dent was missed
  ASSERT_EQ(o.failures.size(), 2u);
}

}  // namespace
}  // namespace preflight
