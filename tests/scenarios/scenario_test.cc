// Scenario loading, validation messages, resolution, distributions, case round trip (issue 3).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "scenarios/case_record.h"
#include "scenarios/commands.h"
#include "scenarios/scenario.h"
#include "scenarios/sweep.h"
#include "sim/error.h"
#include "sim/rng.h"

namespace preflight {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> ExampleFiles() {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(fs::path(PREFLIGHT_SOURCE_DIR) / "scenarios" / "examples"))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

// The message of the InputError thrown by loading `text` as "bad.yaml" ("" if none).
std::string ErrorOf(const std::string& text) {
  try {
    LoadScenarioText(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool StartsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

TEST(Examples, EveryExampleValidatesAndSamples) {
  const auto files = ExampleFiles();
  ASSERT_GE(files.size(), 12u);
  for (const auto& f : files) {
    SCOPED_TRACE(f);
    std::string summary;
    ASSERT_NO_THROW(summary = ValidateFile(f));
    EXPECT_TRUE(StartsWith(summary, "ok: " + f + ": ")) << summary;
    const Sweep sw = LoadSweep(f);
    ASSERT_GE(sw.Count(), 1);
    EXPECT_NO_THROW(SampleCase(sw, sw.Count() - 1));
  }
}

TEST(Examples, SummaryCountsSectionsDistributionsSamples) {
  const std::string f = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/nominal_transit.yaml";
  // height_offset_m, sun_elevation_deg, sun_azimuth_deg are the three distributions.
  EXPECT_EQ(ValidateFile(f), "ok: " + f +
                                 ": scenario; sections: version, description, seed, aircraft, robot, environment, "
                                 "camera; 3 distributions; 1 sample");
  const std::string s = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/pose_robustness_sweep.yaml";
  const Sweep sw = LoadSweep(s);
  EXPECT_EQ(sw.specs.size(), 27u);
  EXPECT_EQ(sw.Count(), 27 * 50);
}

// --- bad input: each gives its specific message with file:line:column and key path ----------

TEST(BadInput, MalformedYaml) {
  const std::string e = ErrorOf("version: 1\ncamera: {bias: [0.3, 0.5}\n");
  EXPECT_TRUE(StartsWith(e, "bad.yaml:2:")) << e;
  EXPECT_NE(e.find("malformed YAML"), std::string::npos) << e;
}

TEST(BadInput, UnknownKey) {
  const std::string e = ErrorOf("version: 1\ncamera:\n  defocus: 3\n");
  EXPECT_TRUE(StartsWith(e, "bad.yaml:3:3: camera.defocus: unknown key 'defocus' (valid: distortion, max_zoom, "
                            "defocus_blur_px,"))
      << e;
  EXPECT_TRUE(StartsWith(ErrorOf("version: 1\ncolour: red\n"),
                         "bad.yaml:2:1: colour: unknown key 'colour' (valid: version, description, aircraft, items,"));
}

TEST(BadInput, WrongType) {
  EXPECT_EQ(ErrorOf("version: 1\ncamera:\n  jpeg_quality: high\n"),
            "bad.yaml:3:17: camera.jpeg_quality: expected an integer or a distribution (uniform: [a, b], normal: "
            "{mean, std}, choice: [...]), got 'high'");
  EXPECT_EQ(ErrorOf("version: 1\ncamera:\n  jpeg_quality: 80.5\n"),
            "bad.yaml:3:17: camera.jpeg_quality: value 80.5 must be an integer");
  EXPECT_EQ(ErrorOf("version: 1\nrobot:\n  poses: {x_m: 1}\n"),
            "bad.yaml:3:10: robot.poses: expected a list, got a mapping");
}

TEST(BadInput, NegativeDepth) {
  EXPECT_EQ(ErrorOf("version: 1\nskin:\n  dents:\n    - {center_A: [5, -2, 3], depth_mm: -1}\n"),
            "bad.yaml:4:40: skin.dents[0].depth_mm: value -1 is out of range (valid: 0.01 .. 50)");
}

TEST(BadInput, OpenAngleBeyondHinge) {
  EXPECT_EQ(ErrorOf("version: 1\nitems:\n  oxygen_bay: {state: open, open_angle_deg: 120}\n"),
            "bad.yaml:3:45: items.oxygen_bay.open_angle_deg: value 120 is out of range (valid: 0.5 .. 90)");
  EXPECT_EQ(ErrorOf("version: 1\nitems:\n  oxygen_bay: {state: open, open_angle_deg: {uniform: [5, 100]}}\n"),
            "bad.yaml:3:55: items.oxygen_bay.open_angle_deg: uniform [5, 100] exceeds the valid range 0.5 .. 90");
}

TEST(BadInput, DistributionMinGreaterThanMax) {
  EXPECT_EQ(ErrorOf("version: 1\ncamera:\n  bias: {uniform: [0.7, 0.3]}\n"),
            "bad.yaml:3:19: camera.bias: uniform [0.7, 0.3] has min > max");
  EXPECT_EQ(ErrorOf("version: 1\ncamera:\n  bias: {normal: {mean: 0.5, std: 0.1, min: 0.6, max: 0.4}}\n"),
            "bad.yaml:3:18: camera.bias: normal min 0.6 > max 0.4");
  EXPECT_EQ(ErrorOf("version: 1\ncamera:\n  bias: {normal: {mean: 0.5, std: -0.1}}\n"),
            "bad.yaml:3:18: camera.bias: normal std -0.1 is negative");
}

TEST(BadInput, UnknownCheckpoint) {
  const std::string e = ErrorOf("version: 1\nrobot:\n  checkpoints: [P3, P99]\n");
  EXPECT_EQ(e, "bad.yaml:3:21: robot.checkpoints[1]: unknown checkpoint 'P99' (valid: P1, P2, P3, P4, P5, P6, P7, "
               "P8, P9, P10, P11, P12, P13, P14; or 'all' instead of the list)");
}

TEST(BadInput, UnknownItemIdStateAndParameter) {
  std::string e = ErrorOf("version: 1\nitems:\n  oxygen_door: open\n");
  EXPECT_TRUE(StartsWith(e, "bad.yaml:3:3: items.oxygen_door: unknown item 'oxygen_door' (valid: radome_latch_left,"))
      << e;
  EXPECT_NE(e.find("all tyres"), std::string::npos) << e;
  EXPECT_EQ(ErrorOf("version: 1\nitems:\n  oxygen_bay: ajar\n"),
            "bad.yaml:3:15: items.oxygen_bay.state: unknown state 'ajar' for oxygen_bay (valid: closed_latched, "
            "closed_unlatched, open)");
  EXPECT_EQ(ErrorOf("version: 1\nitems:\n  all tyres: {state: worn, depth: 3}\n"),
            "bad.yaml:3:28: items.all tyres.depth: unknown parameter 'depth' for state worn of tyre (valid: state, "
            "tread_depth_fraction, wear_start_deg, wear_extent_deg)");
}

TEST(BadInput, MissingFiles) {
  try {
    LoadScenario("/nonexistent/scenario.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot read '/nonexistent/scenario.yaml': No such file or directory");
  }
  const std::string e =
      ErrorOf("version: 1\naircraft:\n  model: meshes/missing.glb\n  catalog: meshes/missing.json\n");
  EXPECT_TRUE(StartsWith(e, "bad.yaml:3:10: aircraft.model: file 'meshes/missing.glb' not found")) << e;
}

TEST(BadInput, SweepOverrideReportedAgainstSweepFile) {
  const fs::path dir = fs::temp_directory_path() / "preflight_scen_sweep_err";
  fs::create_directories(dir);
  std::ofstream(dir / "base.yaml") << "version: 1\nrobot:\n  checkpoints: [P3]\n";
  std::ofstream(dir / "sweep.yaml") << "version: 1\nbase: base.yaml\ngrid:\n  camera.biass: [0.3, 0.4]\n";
  try {
    LoadSweep((dir / "sweep.yaml").string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(StartsWith(e.what(), (dir / "sweep.yaml").string() + ":4:18: camera.biass: unknown key 'biass'"))
        << e.what();
  }
  std::ofstream(dir / "sweep2.yaml") << "version: 1\nbase: nothere.yaml\n";
  try {
    LoadSweep((dir / "sweep2.yaml").string());
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_TRUE(StartsWith(e.what(), (dir / "sweep2.yaml").string() + ":2:7: base: file 'nothere.yaml' not found"))
        << e.what();
  }
  fs::remove_all(dir);
}

// --- resolution -------------------------------------------------------------------------------

TEST(Resolve, NoDistributionLeftAndItemsComplete) {
  const ScenarioSpec s = LoadScenario(std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/all_defects_walkaround.yaml");
  const ResolvedWorld w = Resolve(s, 99);
  EXPECT_EQ(w.items.size(), s.item_ids.size());
  EXPECT_EQ(w.items.at("oxygen_bay").name, "open");
  const double angle = w.items.at("oxygen_bay").params.at("open_angle_deg");
  EXPECT_GE(angle, 2.0);
  EXPECT_LE(angle, 8.0);
  // The id entry overrides `all tyres`.
  EXPECT_EQ(w.items.at("tyre_nose_right").params.at("wear_extent_deg"), 60.0);
  EXPECT_EQ(w.items.at("tyre_main_left_outer").name, "worn");
  EXPECT_EQ(w.items.at("static_port_left_aft").name, "uncovered");  // not listed: nominal
  EXPECT_EQ(w.stations.size(), s.checkpoint_table.size());          // checkpoints: all
}

TEST(Resolve, AddingAParameterDoesNotChangeTheOthersDraws) {
  const std::string a = "version: 1\ncamera:\n  bias: {uniform: [0.3, 0.7]}\n";
  const std::string b = "version: 1\ncamera:\n  gain: {uniform: [0.3, 0.7]}\n  bias: {uniform: [0.3, 0.7]}\n"
                        "  defocus_blur_px: {normal: {mean: 2, std: 1}}\n";
  for (uint64_t seed : {1ull, 2ull, 12345ull}) {
    const ResolvedWorld wa = Resolve(LoadScenarioText(a, "a.yaml"), seed);
    const ResolvedWorld wb = Resolve(LoadScenarioText(b, "b.yaml"), seed);
    EXPECT_EQ(wa.camera.bias, wb.camera.bias);
    EXPECT_NE(wb.camera.gain, wb.camera.bias);
  }
}

TEST(Resolve, StationErrorsFollowThePoseErrorModel) {
  const std::string text =
      "version: 1\nrobot:\n  checkpoints: all\n  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}\n";
  const ScenarioSpec s = LoadScenarioText(text, "p.yaml");
  bool moved = false;
  for (uint64_t seed = 0; seed < 50; ++seed) {
    for (const Station& st : Resolve(s, seed).stations) {
      EXPECT_LE(std::hypot(st.error_dx_m, st.error_dy_m), 1.0 + 1e-12);
      EXPECT_LE(std::abs(st.error_heading_deg), 20.0 + 1e-9);
      const Eigen::Isometry3d X = TruePoseOf(st);
      EXPECT_NEAR(X.translation().x(), st.x_m + st.error_dx_m, 1e-9);
      moved = moved || std::hypot(st.error_dx_m, st.error_dy_m) > 0.1;
    }
  }
  EXPECT_TRUE(moved);
}

// --- distributions ---------------------------------------------------------------------------

// 20000 draws: 5 standard errors of the mean / variance estimates as tolerances.
constexpr int kDraws = 20000;

TEST(Distributions, UniformBoundsAndMoments) {
  Distribution d;
  d.kind = Distribution::Kind::kUniform;
  d.lo = 2;
  d.hi = 5;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < kDraws; ++i) {
    const double x = d.Sample(DeriveSeed(7, static_cast<uint64_t>(i)));
    ASSERT_GE(x, 2.0);
    ASSERT_LT(x, 5.0);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / kDraws, var = sum2 / kDraws - mean * mean;
  EXPECT_NEAR(mean, 3.5, 0.03);   // SE = sqrt(0.75 / n) = 0.006
  EXPECT_NEAR(var, 0.75, 0.025);  // SE ≈ sqrt((81/80 − 0.5625) / n) = 0.0047
}

TEST(Distributions, NormalMomentsAndTruncation) {
  const ScenarioSpec s = LoadScenarioText(
      "version: 1\ncamera:\n  exposure_ev: {normal: {mean: 0.5, std: 1.0}}\n"
      "  bias: {normal: {mean: 0.5, std: 0.3, min: 0.4, max: 0.9}}\n",
      "n.yaml");
  double sum = 0, sum2 = 0;
  for (int i = 0; i < kDraws; ++i) {
    const ResolvedWorld w = Resolve(s, static_cast<uint64_t>(i));
    const double x = w.camera.exposure_ev;
    ASSERT_GE(x, -8.0);  // truncated to the parameter's range
    ASSERT_LE(x, 8.0);
    ASSERT_GE(w.camera.bias, 0.4);
    ASSERT_LE(w.camera.bias, 0.9);
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / kDraws, var = sum2 / kDraws - mean * mean;
  EXPECT_NEAR(mean, 0.5, 0.036);  // SE = 1 / sqrt(n) = 0.007
  EXPECT_NEAR(var, 1.0, 0.05);    // SE = sqrt(2 / n) = 0.01
}

TEST(Distributions, ChoiceAndIntegerUniformCoverEveryValue) {
  const ScenarioSpec s = LoadScenarioText(
      "version: 1\nenvironment:\n  time: {choice: [day, dusk, night]}\n"
      "items:\n  engine_right: {state: missing_blade, blade_index: {uniform: [0, 35]}}\n",
      "c.yaml");
  std::map<std::string, int> times;
  std::map<double, int> blades;
  for (int i = 0; i < 6000; ++i) {
    const ResolvedWorld w = Resolve(s, static_cast<uint64_t>(i));
    times[w.environment.time]++;
    blades[w.items.at("engine_right").params.at("blade_index")]++;
  }
  ASSERT_EQ(times.size(), 3u);
  for (const auto& [t, n] : times) EXPECT_NEAR(n, 2000, 200) << t;  // binomial SE ≈ 36
  ASSERT_EQ(blades.size(), 36u);
  EXPECT_EQ(blades.begin()->first, 0.0);
  EXPECT_EQ(blades.rbegin()->first, 35.0);
}

TEST(Distributions, VectorForms) {
  const ScenarioSpec s = LoadScenarioText(
      "version: 1\nskin:\n  holes:\n"
      "    - {center_A: [{uniform: [5, 6]}, -2.0, 3.0]}\n"
      "    - {center_A: {uniform: [[5, -2, 3], [6, -1, 4]]}}\n"
      "    - {center_A: {choice: [[1, 2, 3], [4, 5, 6]]}}\n",
      "v.yaml");
  EXPECT_EQ(s.CountDistributions(), 3);
  for (uint64_t seed = 0; seed < 200; ++seed) {
    const ResolvedWorld w = Resolve(s, seed);
    const Vec3 a = *w.skin.holes[0].center_A, b = *w.skin.holes[1].center_A, c = *w.skin.holes[2].center_A;
    EXPECT_GE(a[0], 5.0);
    EXPECT_LT(a[0], 6.0);
    EXPECT_EQ(a[1], -2.0);
    const Vec3 lo{5, -2, 3}, hi{6, -1, 4};
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(b[i], lo[i]);
      EXPECT_LE(b[i], hi[i]);
    }
    EXPECT_TRUE((c == Vec3{1, 2, 3}) || (c == Vec3{4, 5, 6}));
  }
}

// --- case round trip -----------------------------------------------------------------------------

TEST(CaseRecord, RoundTripEveryExample) {
  for (const auto& f : ExampleFiles()) {
    SCOPED_TRACE(f);
    const Sweep sw = LoadSweep(f);
    for (int64_t k : {int64_t{0}, sw.Count() / 2, sw.Count() - 1}) {
      const CaseRecord c = SampleCase(sw, k);
      const std::string text = CaseToJson(c);
      const CaseRecord back = CaseFromJson(text, "case.json");
      EXPECT_TRUE(back.world == c.world);
      EXPECT_TRUE(back == c);
      EXPECT_EQ(CaseToJson(back), text);  // stable formatting
    }
  }
}

TEST(CaseRecord, StrictReader) {
  const Sweep sw = LoadSweep(std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/hangar_skin_scan.yaml");
  std::string text = CaseToJson(SampleCase(sw, 0));
  auto error_of = [](const std::string& t) {
    try {
      CaseFromJson(t, "c.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string unknown = text;
  unknown.replace(unknown.find("\"defocus_blur_px\""), 17, "\"defocus_blur\"");
  EXPECT_EQ(error_of(unknown), "c.json: world.camera.defocus_blur_px: missing key");
  std::string extra = text;
  extra.replace(extra.find("\"seed\":"), 7, "\"extra\": 1, \"seed\":");
  EXPECT_EQ(error_of(extra), "c.json: case.extra: unknown key 'extra'");
  std::string bad_state = text;
  bad_state.replace(bad_state.find("\"closed_latched\""), 16, "\"ajar\"");
  EXPECT_TRUE(StartsWith(error_of(bad_state), "c.json: world.items.oxygen_bay: unknown state 'ajar'"));
}

}  // namespace
}  // namespace preflight
