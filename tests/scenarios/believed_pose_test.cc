// The runner hands the inspector the BELIEVED scanner pose (issue 25): with a known pose error,
// every located centre follows the believed pose exactly, and not the true one the cloud was
// simulated from.
#include <gtest/gtest.h>

#include "scenarios/case_record.h"
#include "scenarios/runner.h"

namespace preflight {
namespace {

TEST(BelievedPose, LocatedDefectsFollowTheBelievedScannerPose) {
  CaseRecord rec = LoadCaseOrScenario(std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/hangar_skin_scan.yaml");
  RunOptions o;
  o.closeup.enabled = false;
  Runner runner(o);
  const CaseOutcome out = runner.Run(rec, "believed");
  ASSERT_FALSE(out.scans.empty());
  int checked = 0;
  for (const ScanOutcome& s : out.scans) {
    const Eigen::Isometry3d& believed = s.plan.request.X_AS_believed;
    const Eigen::Isometry3d& truth = s.scan.metadata.X_AS_true;
    // The scenario's pose error is not zero (else this test could not tell them apart).
    ASSERT_GT((believed.translation() - truth.translation()).norm(), 5e-3) << s.plan.target.id;
    for (const CloudDefect& d : s.verdict.defects) {
      EXPECT_LT((d.centre_A - believed * d.centre_S).norm(), 1e-9) << s.plan.target.id;
      EXPECT_LT((d.deepest_A - believed * d.deepest_S).norm(), 1e-9) << s.plan.target.id;
      EXPECT_GT((d.centre_A - truth * d.centre_S).norm(), 5e-3) << s.plan.target.id;
      ++checked;
    }
  }
  EXPECT_GE(checked, 3);
}

}  // namespace
}  // namespace preflight
