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

// The CI gate: every dent and protrusion of the acceptance envelope (0.3–3 mm deep, 15–100 mm
// wide, fuselage and radome, σ = 0.1 mm, one-shot at 0.7 m) is found over 100 clouds (200
// defects), nothing false is reported, the mean depth error is within the 3 % and the
// worst within 16 %. The 8 % worst case is NOT met: a 0.3–0.6 mm × 15–25 mm defect in a
// one-shot cloud at 1.9 mm spacing has only ≈ 50–150 points, and the depth noise bound σ/√Σg² of
// a fit that knew the shape is already ≈ 3–6 % (1σ); the E6 bowl fit is at 1.6× that bound
// (tests/inspect/profile_fit_test.cc). 16 % is the measured worst (15.1 %) rounded up: a
// regression gate, see the README's measured numbers. 100 clouds rather than 20, because a
// worst case over 40 defects says little about the tail.
TEST(ClosedLoopGate, AcceptanceSweepPasses) {
  const fs::path out = TempDir("gate_acceptance");
  const CliRun r = Preflight("sweep " + Src("scenarios/examples/hangar_acceptance_sweep.yaml") +
                                 " --count 50 --jobs 2 --out " + out.string() +
                                 " --gate \"fnr<=0,false_defects<=0,features_as_defects<=0,depth_err_mean_pct<=3,"
                                 "depth_err_max_pct<=16\"",
                             "gate");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("gate passed"), std::string::npos) << r.out;
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["totals"]["clouds"].get<int>(), 100);
  EXPECT_GE(m["totals"]["defects"].get<int>(), 190);  // 2 per cloud; a few may fall off the cloud edge
  fs::remove_all(out);
}

// A frozen failure: a 0.3 mm deep, 15 mm wide dent on the nose in a one-shot cloud (1.9 mm point
// spacing, σ = 0.1 mm) is found but its depth is over-read by more than 10 % (25 % when it was
// frozen: the noise maximum over ~50 points; 32 % with the E6 bowl fit, which is noise-limited
// there, see the gate above). This test asserts the failure is STILL there; when
// it fails, the inspector has been fixed — move the record to a passing regression test.
TEST(FrozenFailures, SmallNoseDentDepthIsStillOverRead) {
  const fs::path out = TempDir("frozen_nose");
  const CliRun r = Preflight("reproduce " + Src("tests/data/frozen/small_nose_dent_depth.json") + " --out " + out.string(),
                             "frozen");
  ASSERT_EQ(r.code == 0 || r.code == 1, true) << r.err;  // 1: bytes differ from the record (code changed)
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
