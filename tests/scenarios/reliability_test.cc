// Input that used to be accepted silently (issue 24): a repeated top-level key of a sweep, two
// scan targets with one id. Each is an error naming the file, line and key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>

#include "scenarios/scenario.h"
#include "scenarios/sweep.h"
#include "sim/error.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Reliability, RepeatedSweepKeyIsAnError) {
  const fs::path dir = fs::temp_directory_path() / ("preflight_rel_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "base.yaml") << "version: 1\n";
  std::ofstream(dir / "sweep.yaml") << "version: 1\nbase: base.yaml\nseed: 3\nset:\n  camera.bias: 0.4\nset:\n  camera.bias: 0.6\n";
  const std::string e = ErrorOf([&] { LoadSweep((dir / "sweep.yaml").string()); });
  EXPECT_NE(e.find("sweep.yaml:6:1: set: duplicate key 'set'"), std::string::npos) << e;
  fs::remove_all(dir);
}

TEST(Reliability, TwoScanTargetsWithOneIdAreAnError) {
  const std::string e = ErrorOf([] {
    LoadScenarioText("version: 1\nscanner:\n  targets:\n    - {id: T1, center_A: [7.5, -1.7, 2.9]}\n"
                     "    - {id: T1, center_A: [7.6, -1.7, 2.9]}\n",
                     "t.yaml");
  });
  EXPECT_NE(e.find("t.yaml:5:7: scanner.targets[1]: target id 'T1' is already used"), std::string::npos) << e;
}

}  // namespace
}  // namespace preflight
