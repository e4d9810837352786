// The CI sweep of the tyre (§3.7.2) and wheel chock (§3.7.3) inspectors (issue 18) through the CLI:
// scenarios/examples/walkaround_chock_ci.yaml (P7, clear day, 0.5 m / ±15°; chock removed or in
// place, the outer tyre new or worn to the limit: 8 tyre and 4 chock verdicts).
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "sim/files.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing_cli::CliRun;
using testing_cli::Preflight;
using testing_cli::TempDir;

std::string Src(const std::string& rel) { return (fs::path(PREFLIGHT_SOURCE_DIR) / rel).string(); }

// Gate terms. GOALS of issue 18 that this sweep meets: no worn tyre reported usable
// (tyre.fnr<=0) and no false chock (wheel_chock.removed_in_place.fpr<=0.02). The other
// goals (detection >= 0.98 for both, tyre FPR <= 0.02, chock FNR 0) are NOT met (README "Tyres and
// wheel chocks"); for detection the gate holds LABELLED REGRESSION BOUNDS instead: the rates this
// sweep measured at commit 1dc75ef (tyre 3 of 8, chock 2 of 4), exactly — any lost detection fails.
TEST(WalkaroundTyreChock, CiSweepGate) {
  const fs::path out = TempDir("walk_tyre_chock");
  const std::string goals = "tyre.fnr<=0,wheel_chock.removed_in_place.fpr<=0.02";
  const std::string regression_bounds = "tyre.detection>=0.375,wheel_chock.detection>=0.5";
  const CliRun r = Preflight("sweep " + Src("scenarios/examples/walkaround_chock_ci.yaml") + " --jobs 2 --out " +
                                 out.string() + " --gate \"" + goals + "," + regression_bounds + "\"",
                             "walktc");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("gate passed"), std::string::npos) << r.out;
  const json m = json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["walkaround"]["totals"]["tyre.items"].get<double>(), 8);
  EXPECT_EQ(m["walkaround"]["totals"]["wheel_chock.items"].get<double>(), 4);
  fs::remove_all(out);
}

}  // namespace
}  // namespace preflight
