// The CI sweeps of the air inlet vent and the oxygen discharge indicator (issue 17): small
// rendered sweeps through the CLI behind the goals as gate terms (detection ≥ 98 %,
// FPR ≤ 2 %, FNR 0). The full measurements are in the README.
#include <gtest/gtest.h>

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

void ExpectGatePasses(const std::string& sweep, const std::string& section, const std::string& verification,
                      double items) {
  const fs::path out = TempDir("ci_" + section);
  const std::string gate = section + ".fnr<=0," + section + "." + verification + ".fpr<=0.02," + section +
                           ".detection>=0.98";
  const CliRun r = Preflight("sweep " + Src(sweep) + " --jobs 2 --out " + out.string() + " --gate \"" + gate + "\"",
                             "ci_" + section);
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("gate passed"), std::string::npos) << r.out;
  const auto m = nlohmann::json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["walkaround"]["totals"][section + ".items"].get<double>(), items);
  fs::remove_all(out);
}

TEST(WalkaroundVentGate, CiSweepMeetsTheGoals) {
  ExpectGatePasses("scenarios/examples/walkaround_vent_ci.yaml", "air_inlet_vent", "closed_open", 6);
}

TEST(WalkaroundO2IndicatorGate, CiSweepMeetsTheGoals) {
  ExpectGatePasses("scenarios/examples/walkaround_o2_indicator_ci.yaml", "oxygen_indicator", "intact_broken", 6);
}

}  // namespace
}  // namespace preflight
