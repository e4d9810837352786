// Input that used to be accepted silently or blamed on the wrong key (issue 24): a repeated
// top-level key of a sweep, two scan targets with one id, case records outside the scenario's
// ranges, numbers beyond double, a distribution's extra key, sweep keys without a base.
// Each is an error naming the file, line and key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

#include "scenarios/case_record.h"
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
  EXPECT_NE(e.find("t.yaml:5:7: scanner.targets[1]: target id 'T1' is already used by another target (at "
                   "scanner.targets[0] (line 4))"),
            std::string::npos)
      << e;
}

// An invalid UTF-8 byte anywhere in a YAML file is the file's error, located (a fuzzed grid value
// "0.5<0xFF> 1.0" used to reach a case record).
TEST(Reliability, InvalidUtf8IsLocated) {
  const std::string e = ErrorOf([] { LoadScenarioText("version: 1\nseed: 4\xff\n", "u.yaml"); });
  EXPECT_NE(e.find("u.yaml:2:8: byte 0xFF is not valid UTF-8"), std::string::npos) << e;
}

// A checkpoint listed twice, and a pose reusing a checkpoint's id: both places named.
TEST(Reliability, RepeatedStationIdsNameBothPlaces) {
  const std::string c = ErrorOf([] {
    LoadScenarioText("version: 1\nrobot:\n  checkpoints: [P1, P3,\n    P1]\n", "c.yaml");
  });
  EXPECT_NE(c.find("c.yaml:4:5: robot.checkpoints[2]: checkpoint 'P1' listed twice (first at robot.checkpoints[0] (line 3))"),
            std::string::npos)
      << c;
  // A pose named like a LISTED checkpoint stands in for it (issue 18: a field failure seen from
  // elsewhere, failure_tyre_backlight.yaml): one station P3, at the pose. Two poses with one id
  // are still an error naming both places.
  const ResolvedWorld w = Resolve(
      LoadScenarioText("version: 1\nrobot:\n  checkpoints: [P3]\n  poses:\n    - {id: P3, x_m: 1, y_m: 2}\n", "s.yaml"), 1);
  int p3 = 0;
  for (const Station& st : w.stations)
    if (st.id == "P3") {
      ++p3;
      EXPECT_EQ(st.x_m, 1.0);
      EXPECT_EQ(st.y_m, 2.0);
    }
  EXPECT_EQ(p3, 1);
  const std::string p = ErrorOf([] {
    LoadScenarioText("version: 1\nrobot:\n  checkpoints: [P3]\n  poses:\n    - {id: P3, x_m: 1, y_m: 2}\n"
                     "    - {id: P3, x_m: 2, y_m: 2}\n", "p.yaml");
  });
  EXPECT_NE(p.find("p.yaml:6:7: robot.poses[1]: pose id 'P3' is already used by a station (at robot.poses[0] (line 5))"),
            std::string::npos)
      << p;
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {

// A case record as `preflight sample` writes it, as JSON to edit.
nlohmann::ordered_json SampledCase(const std::string& example) {
  const Sweep sw = LoadSweep(std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/" + example);
  return nlohmann::ordered_json::parse(CaseToJson(SampleCase(sw, 0)));
}

std::string CaseError(const std::string& text) {
  try {
    CaseFromJson(text, "edited.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// Issue 24: a case record gets the scenario's range checks, in the file's keys and units.
TEST(Reliability, CaseRecordValuesOutOfTheScenariosRangeAreErrors) {
  const auto hangar = SampledCase("hangar_skin_scan.yaml");
  ASSERT_EQ(CaseError(hangar.dump()), "no error");
  struct Edit {
    std::function<void(nlohmann::ordered_json&)> apply;
    std::string expected;
  };
  const std::vector<Edit> edits = {
      {[](auto& j) { j["world"]["skin"]["dents"][0]["depth_mm"] = -1.0; },
       "edited.json: world.skin.dents[0].depth_mm: value -1 is out of range (valid: 0.01 .. 50)"},
      {[](auto& j) { j["world"]["scanner"]["points"] = 1000000000; },
       "edited.json: world.scanner.points: value 1000000000 is out of range (valid: "},
      {[](auto& j) { j["world"]["environment"]["sun_elevation_deg"] = 1e308; },
       "edited.json: world.environment.sun_elevation_deg: value 1e+308 is out of range (valid: -90 .. 90)"},
      {[](auto& j) { j["world"]["environment"]["sky"] = "purple"; },
       "edited.json: world.environment.sky: invalid value 'purple' (valid: "},
  };
  for (const Edit& e : edits) {
    nlohmann::ordered_json j = hangar;
    e.apply(j);
    const std::string err = CaseError(j.dump(2));
    EXPECT_EQ(err.rfind(e.expected, 0), 0u) << err;
  }
}

// Issue 24: a number beyond double in a case JSON is bad input naming the file, line and key (it
// used to escape as an internal error, exit 4).
TEST(Reliability, NumberOverflowInACaseNamesFileLineAndKey) {
  std::string text = SampledCase("hangar_skin_scan.yaml").dump(2);
  const std::string key = "\"sun_elevation_deg\": ";
  const size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  const size_t end = text.find_first_of(",\n", at + key.size());
  text.replace(at + key.size(), end - at - key.size(), "1e999");
  const size_t line = static_cast<size_t>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n')) + 1;
  const std::string err = CaseError(text);
  EXPECT_EQ(err.rfind("edited.json:" + std::to_string(line) + ": world.environment.sun_elevation_deg: number overflow "
                      "parsing '1e999' (valid: a finite number",
                      0),
            0u)
      << err;
}

std::string LoadError(const std::string& yaml) {
  const fs::path dir = fs::temp_directory_path() / ("preflight_rel2_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "base.yaml") << "version: 1\n";
  std::ofstream(dir / "f.yaml") << yaml;
  std::string e = ErrorOf([&] { LoadSweep((dir / "f.yaml").string()); });
  fs::remove_all(dir);
  const size_t slash = e.find("f.yaml");
  return slash == std::string::npos ? e : e.substr(slash);
}

// Issue 24 §10: the key a user got wrong is the one named.
TEST(Reliability, TheWrongKeyIsNamed) {
  EXPECT_EQ(LoadError("version: 1\ncamera:\n  bias: {uniform: [0.3, 0.4], skew: 1}\n"),
            "f.yaml:3:31: camera.bias: unknown key 'skew' beside 'uniform' (a distribution has one key: uniform, "
            "normal or choice)");
  EXPECT_EQ(LoadError("version: 1\nseed: 3\nsamples: 4\n").rfind(
                "f.yaml:3:1: samples: 'samples' belongs to a sweep, which needs 'base: SCENARIO.yaml'", 0),
            0u);
  EXPECT_EQ(LoadError("version: 1\nbase: f.yaml\n"),
            "f.yaml:2:7: base: the sweep names itself as its base (valid: the path of a scenario file)");
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {

// Issue 24: the grid's values go into the points as copies (validation linear in the points);
// a bad value on any point is still reported at its line and column in the sweep file, and every
// point gets its own value (not the previous point's).
TEST(Reliability, GridValuesAreLocatedAndPerPoint) {
  const fs::path dir = fs::temp_directory_path() / ("preflight_rel3_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "base.yaml") << "version: 1\ncamera:\n  bias: 0.5\n";
  std::ofstream(dir / "bad.yaml") << "version: 1\nbase: base.yaml\ngrid:\n  camera.gain: [0.4, 0.6]\n"
                                  << "  camera.bias: [0.3, 0.4, 7]\n";
  const std::string e = ErrorOf([&] { LoadSweep((dir / "bad.yaml").string()); });
  EXPECT_NE(e.find("bad.yaml:5:27: camera.bias: value 7 is out of range (valid: 0.01 .. 0.99)"), std::string::npos) << e;
  std::ofstream(dir / "good.yaml") << "version: 1\nbase: base.yaml\nset:\n  camera.exposure_ev: 0.5\ngrid:\n"
                                   << "  camera.gain: [0.4, 0.6]\n  camera.bias: [0.3, 0.4, 0.7]\n";
  const Sweep sw = LoadSweep((dir / "good.yaml").string());
  ASSERT_EQ(sw.Count(), 6);
  ASSERT_EQ(sw.specs.size(), 6u);
  const double kBias[] = {0.3, 0.4, 0.7};
  for (int64_t k = 0; k < 6; ++k) {
    const CaseRecord c = SampleCase(sw, k);
    EXPECT_DOUBLE_EQ(c.world.camera.gain, k < 3 ? 0.4 : 0.6) << k;
    EXPECT_DOUBLE_EQ(c.world.camera.bias, kBias[k % 3]) << k;
    EXPECT_DOUBLE_EQ(c.world.camera.exposure_ev, 0.5) << k;
  }
  // Validation keeps one spec, whatever the grid.
  const Sweep v = LoadSweep((dir / "good.yaml").string(), std::nullopt, /*keep_specs=*/false);
  EXPECT_EQ(v.Count(), 6);
  EXPECT_EQ(v.specs.size(), 1u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {

// Issue 24 §10: a case records its sources by file name and hash, not by the path as typed, so
// the same sweep reached by two paths gives the same case bytes.
TEST(Reliability, TheSameFileByTwoPathsGivesTheSameCase) {
  const std::string a = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/lighting_sweep.yaml";
  const std::string b = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/../scenarios/examples/./lighting_sweep.yaml";
  const CaseRecord ca = SampleCase(LoadSweep(a), 3), cb = SampleCase(LoadSweep(b), 3);
  EXPECT_EQ(CaseToJson(ca), CaseToJson(cb));
  ASSERT_FALSE(ca.sources.empty());
  EXPECT_EQ(ca.sources.front().path, "lighting_sweep.yaml");
  const CaseRecord sa = CaseFromSpec(LoadScenario(std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/nominal_transit.yaml"), 1);
  EXPECT_EQ(sa.sources.front().path, "nominal_transit.yaml");
}

}  // namespace
}  // namespace preflight
