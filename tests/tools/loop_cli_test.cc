// `preflight scan | run | sweep | reproduce` end to end (issues 5 and 6, CLI contract): the files
// a user gets and their formats, byte-identical reruns, thread- and shard-independent sweeps,
// failure records that replay bit for bit, CI gates, and bad input as one line, exit 2, nothing
// written. A scan takes 1–2 s and a closed-loop run a few seconds, so every expensive command
// runs at most once per suite (LoopCli::Once) and the tests share the outputs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "sim/files.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing_cli::CliRun;
using testing_cli::Lines;

CliRun Preflight(const std::string& args) { return testing_cli::Preflight(args, "loop"); }

std::string Example(const std::string& name) { return std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/" + name; }
const std::string kHangar = Example("hangar_skin_scan.yaml");

json ReadJson(const fs::path& p) { return json::parse(ReadFile(p)); }

// Removes every "timings" key, at any depth (the only run-dependent numbers of metrics.json).
void EraseTimings(json& j) {
  if (j.is_object()) {
    j.erase("timings");
    for (auto it = j.begin(); it != j.end(); ++it) EraseTimings(*it);
  } else if (j.is_array()) {
    for (auto& v : j) EraseTimings(v);
  }
}

// Every regular file under `dir` (relative path -> bytes); empty when `dir` does not exist.
std::map<std::string, std::string> FilesUnder(const fs::path& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = ReadFile(e.path());
  return files;
}

std::vector<std::string> Names(const std::map<std::string, std::string>& files) {
  std::vector<std::string> v;
  for (const auto& [k, b] : files) v.push_back(k);
  return v;
}

// The header of a binary PCD: keyword -> rest of the line, and where the data starts.
struct PcdHeader {
  std::map<std::string, std::string> fields;
  size_t data_offset = 0;
};
PcdHeader ReadPcdHeader(const std::string& bytes) {
  PcdHeader h;
  size_t at = 0;
  while (at < bytes.size()) {
    const size_t nl = bytes.find('\n', at);
    if (nl == std::string::npos) break;
    const std::string line = bytes.substr(at, nl - at);
    at = nl + 1;
    if (line.empty() || line[0] == '#') continue;
    const size_t sp = line.find(' ');
    h.fields[line.substr(0, sp)] = sp == std::string::npos ? "" : line.substr(sp + 1);
    if (line.rfind("DATA", 0) == 0) {
      h.data_offset = at;
      break;
    }
  }
  return h;
}

uint64_t Le64(const std::string& s, size_t at) {
  uint64_t v = 0;
  std::memcpy(&v, s.data() + at, 8);  // little-endian host (x86-64)
  return v;
}

// One labels.bin record (render/ray/cloud_io.h EncodeTruth).
struct TruthRecord {
  uint32_t label;
  float true_depth_m;
  float base[3];
  float truth[3];
  int16_t part;
  uint16_t frame;
};
static_assert(sizeof(TruthRecord) == 36, "labels.bin records are 36 bytes");

bool IsPng(const std::string& bytes) { return bytes.size() > 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0; }

bool Contains(const std::string& hay, const std::string& needle) { return hay.find(needle) != std::string::npos; }

// The small sweep of the sweep/shard/reproduce tests: two samples of the hangar scenario, only
// its first scan target (dent depth drawn per sample).
std::string SweepYaml() {
  return "version: 1\n"
         "base: " + kHangar + "\n"
         "seed: 5\n"
         "samples: 2\n"
         "set:\n"
         "  scanner.targets: [{id: S1, patch: {name: forward_left, u_mm: 0, v_mm: 0}}]\n";
}

// Every detected defect's depth error exceeds 0.001 % (it is never exactly 0), so every scan with
// a detection fails and writes a failure record, whatever the inspector's accuracy of the day.
const std::string kStrict = "--depth-limit-pct 0.001";

class LoopCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(testing_cli::TempDir("loop_cli_suite"));
    fs::create_directories(*root_);
    runs_ = new std::map<std::string, CliRun>;
    sweep_ = new std::string((*root_ / "sweep.yaml").string());
    WriteFileAtomic(*sweep_, SweepYaml());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete root_;
    delete runs_;
    delete sweep_;
  }
  static fs::path Out(const std::string& name) { return *root_ / name; }
  // Runs `preflight ARGS --out ROOT/NAME` once per suite (later calls return the first result).
  static const CliRun& Once(const std::string& name, const std::string& args) {
    auto it = runs_->find(name);
    if (it == runs_->end()) it = runs_->emplace(name, Preflight(args + " --out " + Out(name).string())).first;
    return it->second;
  }

  // The shared runs.
  static const CliRun& ScanA() { return Once("scan_a", "scan " + kHangar + " --station S1"); }
  static const CliRun& ScanB() { return Once("scan_b", "scan " + kHangar + " --station S1"); }
  static const CliRun& RunS1() { return Once("run_s1", "run " + kHangar + " --station S1 --no-alpha-study " + kStrict); }
  static const CliRun& SweepJobs1() { return Once("sweep_j1", "sweep " + *sweep_ + " --jobs 1 --all-scans " + kStrict); }
  static const CliRun& SweepJobs2() { return Once("sweep_j2", "sweep " + *sweep_ + " --jobs 2 --all-scans " + kStrict); }

  static fs::path* root_;
  static std::string* sweep_;
  static std::map<std::string, CliRun>* runs_;
};
fs::path* LoopCli::root_ = nullptr;
std::string* LoopCli::sweep_ = nullptr;
std::map<std::string, CliRun>* LoopCli::runs_ = nullptr;

// ---- scan ---------------------------------------------------------------------------------------

TEST_F(LoopCli, ScanWritesCloudLabelsRecordAndHeightMap) {
  const CliRun& r = ScanA();
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Contains(r.out, "points")) << r.out;
  const fs::path d = Out("scan_a");
  std::vector<std::string> expected = {"cloud.pcd", "cloud.ply", "height.png", "labels.bin", "scan.json"};
  EXPECT_EQ(Names(FilesUnder(d)), expected) << "exactly the five outputs, no staging leftovers";

  const json j = ReadJson(d / "scan.json");
  EXPECT_EQ(j["format"], "preflight-scan/1");
  EXPECT_EQ(j["case_hash"].get<std::string>().size(), 16u);
  EXPECT_EQ(j["seed"].get<uint64_t>(), 3u);  // the scenario's seed
  EXPECT_FALSE(j["preflight_version"].get<std::string>().empty());
  EXPECT_EQ(j["target"]["id"], "S1");
  EXPECT_EQ(j["scan"]["mode"], "one-shot");
  const size_t n = j["scan"]["points"].get<size_t>();
  ASSERT_GT(n, 1000u);

  // cloud.pcd: binary, x y z float32 only (no label: SPEC invariant 1), N points.
  const std::string pcd = ReadFile(d / "cloud.pcd");
  const PcdHeader h = ReadPcdHeader(pcd);
  EXPECT_EQ(h.fields.at("FIELDS"), "x y z");
  EXPECT_EQ(h.fields.at("SIZE"), "4 4 4");
  EXPECT_EQ(h.fields.at("TYPE"), "F F F");
  EXPECT_EQ(h.fields.at("DATA"), "binary");
  EXPECT_EQ(h.fields.at("POINTS"), std::to_string(n));
  EXPECT_EQ(h.fields.at("WIDTH"), std::to_string(n));
  ASSERT_EQ(pcd.size(), h.data_offset + 12 * n);

  // cloud.ply: the same points.
  const std::string ply = ReadFile(d / "cloud.ply");
  EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_TRUE(Contains(ply, "element vertex " + std::to_string(n) + "\n"));
  EXPECT_FALSE(Contains(ply.substr(0, ply.find("end_header")), "label"));

  // labels.bin: "PFTRUTH1", N, N records of 36 bytes, point-aligned with the PCD.
  const std::string lab = ReadFile(d / "labels.bin");
  ASSERT_GE(lab.size(), 16u);
  EXPECT_EQ(lab.substr(0, 8), "PFTRUTH1");
  ASSERT_EQ(Le64(lab, 8), n);
  ASSERT_EQ(lab.size(), 16 + 36 * n);
  std::map<uint32_t, int> per_label;
  double max_noise_m = 0;
  for (size_t i = 0; i < n; ++i) {
    TruthRecord t;
    std::memcpy(&t, lab.data() + 16 + 36 * i, 36);
    ++per_label[t.label];
    float p[3];
    std::memcpy(p, pcd.data() + h.data_offset + 12 * i, 12);
    max_noise_m = std::max(max_noise_m, std::hypot(double(p[0]) - t.truth[0], double(p[1]) - t.truth[1],
                                                   double(p[2]) - t.truth[2]));
    if (t.label == 0) {  // plain skin: the noise-free point is the undisplaced one
      EXPECT_EQ(t.base[0], t.truth[0]);
      EXPECT_EQ(t.base[2], t.truth[2]);
    }
  }
  // σ = 0.1 mm at 0.7 m (scanner.noise_sigma_mm), growing with range² and incidence inside the
  // 0.4–1 m working range: 1 mm is > 4σ at the far edge, and less than the 1.8 mm point spacing,
  // so a labels file shifted by one point against the cloud fails.
  constexpr double kNoiseBoundM = 1e-3;
  EXPECT_LT(max_noise_m, kNoiseBoundM);

  // Defects: true depth and size, point counts that are those of labels.bin, scenario keys.
  std::map<int, std::string> keys;
  for (const auto& k : j["feature_keys"]) keys[k["id"].get<int>()] = k["key"].get<std::string>();
  EXPECT_EQ(keys[1], "skin.dents[0]");
  EXPECT_EQ(keys[2], "skin.dents[1]");
  EXPECT_EQ(keys[4], "skin.protrusions[0]");
  EXPECT_EQ(keys[5], "skin.scratches[0]");
  EXPECT_EQ(keys[6], "skin.fasteners[0]");
  const auto& defects = j["scan"]["defects"];
  ASSERT_EQ(defects.size(), keys.size());
  int labelled = 0;
  for (const auto& df : defects) {
    const int id = df["id"].get<int>();
    EXPECT_TRUE(keys.count(id)) << id;
    EXPECT_EQ(df["points"].get<int>(), per_label[id]) << "defect " << id;
    labelled += per_label[id];
    EXPECT_TRUE(df.contains("depth_m") && df.contains("size_x_m") && df.contains("size_y_m")) << df.dump();
  }
  EXPECT_EQ(labelled + per_label[0], static_cast<int>(n)) << "labels that are no feature id";
  const auto& dent0 = defects[0];
  EXPECT_EQ(dent0["type"], "dent");
  EXPECT_TRUE(dent0["is_defect"].get<bool>());
  const double depth0_mm = -dent0["depth_m"].get<double>() * 1e3;  // inward: negative depth
  EXPECT_GE(depth0_mm, 0.5);  // depth_mm: {uniform: [0.5, 2.0]}
  EXPECT_LE(depth0_mm, 2.0);
  EXPECT_NEAR(dent0["size_x_m"].get<double>(), 0.040, 1e-12);  // diameter_mm: 40
  EXPECT_GT(dent0["points"].get<int>(), 0) << "the dent at the target centre is in the cloud";
  EXPECT_NEAR(defects[1]["depth_m"].get<double>(), -0.8e-3, 1e-12);  // depth_mm: 0.8
  EXPECT_NEAR(defects[1]["size_x_m"].get<double>(), 0.025, 1e-12);

  // Pose error: the scanner pose the robot believes is not the true one, and the record's
  // pose_error is their difference.
  const auto& t = j["scan"]["X_AS_true"];
  const auto& b = j["scan"]["X_AS_believed"];
  ASSERT_EQ(t.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  double dt2 = 0, max_diff = 0;
  for (int r = 0; r < 4; ++r) {
    ASSERT_EQ(t[r].size(), 4u);
    for (int c = 0; c < 4; ++c) max_diff = std::max(max_diff, std::abs(t[r][c].get<double>() - b[r][c].get<double>()));
    if (r < 3) dt2 += std::pow(t[r][3].get<double>() - b[r][3].get<double>(), 2);
  }
  EXPECT_DOUBLE_EQ(t[3][3].get<double>(), 1.0);
  EXPECT_GT(max_diff, 1e-4) << "pose_error disk 0.05 m: true and believed X_AS must differ";
  constexpr double kMmTol = 1e-6;  // the same number computed two ways
  EXPECT_NEAR(std::sqrt(dt2) * 1e3, j["pose_error"]["translation_mm"].get<double>(), kMmTol);

  EXPECT_TRUE(IsPng(ReadFile(d / "height.png")));
}

TEST_F(LoopCli, ScanTwiceGivesIdenticalBytes) {
  ASSERT_EQ(ScanA().code, 0) << ScanA().err;
  ASSERT_EQ(ScanB().code, 0) << ScanB().err;
  for (const char* f : {"cloud.pcd", "cloud.ply", "labels.bin", "scan.json", "height.png"})
    EXPECT_TRUE(ReadFile(Out("scan_a") / f) == ReadFile(Out("scan_b") / f)) << f << " differs between two scans";
}

TEST_F(LoopCli, ScanningModeGivesMorePoints) {
  ASSERT_EQ(ScanA().code, 0) << ScanA().err;
  const CliRun& r = Once("scan_scanning", "scan " + kHangar + " --station S1 --mode scanning");
  ASSERT_EQ(r.code, 0) << r.err;
  const json one = ReadJson(Out("scan_a") / "scan.json");
  const json sw = ReadJson(Out("scan_scanning") / "scan.json");
  EXPECT_EQ(sw["scan"]["mode"], "scanning");
  EXPECT_GT(sw["scan"]["frames"].get<int>(), 1);
  const size_t n = sw["scan"]["points"].get<size_t>();
  EXPECT_GT(n, one["scan"]["points"].get<size_t>());
  EXPECT_EQ(ReadPcdHeader(ReadFile(Out("scan_scanning") / "cloud.pcd")).fields.at("POINTS"), std::to_string(n));
}

TEST_F(LoopCli, ScanAtAPointOfTheSkin) {
  ASSERT_EQ(ScanA().code, 0) << ScanA().err;
  const json a = ReadJson(Out("scan_a") / "scan.json");
  const auto& p = a["target"]["p_A"];
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.9f,%.9f,%.9f", p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
  const CliRun& r = Once("scan_target", "scan " + kHangar + " --target " + buf);
  ASSERT_EQ(r.code, 0) << r.err;
  const json j = ReadJson(Out("scan_target") / "scan.json");
  constexpr double kOnSkinTolM = 1e-6;  // S1's target already lies on the assumed skin
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(j["target"]["p_A"][i].get<double>(), p[i].get<double>(), kOnSkinTolM) << i;
  EXPECT_GT(j["scan"]["points"].get<int>(), 1000);
  EXPECT_GT(j["scan"]["defects"][0]["points"].get<int>(), 0) << "the dent under the target is in the cloud";
  EXPECT_TRUE(fs::exists(Out("scan_target") / "cloud.pcd"));
}

// ---- bad input ----------------------------------------------------------------------------------

struct BadCase {
  std::string args;                    // without --out
  std::vector<std::string> expected;   // substrings of the one stderr line
};

TEST_F(LoopCli, BadInputIsOneLineExitTwoNothingWritten) {
  const std::string nominal = Example("nominal_transit.yaml");
  // Startup alone costs ~0.4 s CPU per invocation: one case per distinct check.
  const std::vector<BadCase> cases = {
      {"scan " + kHangar + " --station S9", {"'S9'", "valid: S1, S2"}},
      {"scan " + kHangar + " --station S1 --target 7.5,-1.7,2.9", {"--station S1", "--target", "exclusive"}},
      {"scan " + kHangar + " --target 1,2", {"'1,2'", "X,Y,Z"}},
      {"scan " + kHangar + " --target 100,0,0", {"from the skin", "valid: within"}},
      {"scan " + kHangar + " --mode bogus", {"'bogus'", "one-shot, scanning"}},
      {"scan " + nominal, {"nominal_transit.yaml", "no scanner.targets", "--target"}},
      {"scan /nonexistent/loop_scan.yaml", {"/nonexistent/loop_scan.yaml"}},
      {"run " + nominal + " --no-alpha-study --no-walkaround", {"nominal_transit.yaml", "no scanner.targets"}},
      {"run " + kHangar + " --station S9", {"'S9'", "valid: S1, S2"}},
      {"run " + kHangar + " --gate 'fnrr<=0'", {"'fnrr'", "valid: ", "fnr", "recall", "depth_err_max_pct"}},
      {"sweep " + *sweep_ + " --shard 2/2", {"'2/2'", "0 <= i < n"}},
      {"reproduce /nonexistent/loop_failure.json", {"/nonexistent/loop_failure.json"}},
  };
  int k = 0;
  for (const BadCase& c : cases) {
    const fs::path out = Out("bad_" + std::to_string(k++));
    const CliRun r = Preflight(c.args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1u) << c.args << "\n" << r.err;
    for (const std::string& e : c.expected)
      EXPECT_TRUE(Contains(r.err, e)) << c.args << ": '" << e << "' not in: " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.args << ": wrote " << out;
  }
}

// ---- run ----------------------------------------------------------------------------------------

TEST_F(LoopCli, RunWritesMetricsJUnitReportAndScans) {
  const CliRun& r = RunS1();
  ASSERT_EQ(r.code, 0) << r.err;  // no gate: exit 0 even with failures
  EXPECT_TRUE(Contains(r.out, "1 clouds")) << r.out;
  const fs::path d = Out("run_s1");
  const json m = ReadJson(d / "metrics.json");
  EXPECT_EQ(m["provenance"]["seed"].get<uint64_t>(), 3u);
  EXPECT_EQ(m["provenance"]["shard"], "0/1");
  EXPECT_EQ(m["provenance"]["source_hash"].get<std::string>().size(), 16u);
  const auto& t = m["totals"];
  for (const char* k : {"cases", "clouds", "defects", "detected", "missed", "false_defects", "features_as_defects",
                        "recall", "precision", "fnr", "depth_err_max_pct"})
    EXPECT_TRUE(t.contains(k)) << k;
  EXPECT_EQ(t["cases"].get<int>(), 1);
  EXPECT_EQ(t["clouds"].get<int>(), 1);  // --station S1: one scan target
  const int defects = t["defects"].get<int>(), detected = t["detected"].get<int>();
  EXPECT_GT(defects, 0);
  EXPECT_EQ(detected + t["missed"].get<int>(), defects);
  EXPECT_DOUBLE_EQ(t["recall"].get<double>(), double(detected) / defects);
  ASSERT_EQ(m["clouds"].size(), 1u);
  EXPECT_EQ(m["clouds"][0]["scan_id"], "S1");
  EXPECT_EQ(m["clouds"][0]["case_id"], "hangar_skin_scan");
  EXPECT_FALSE(m.contains("gate"));

  const std::string junit = ReadFile(d / "junit.xml");
  EXPECT_TRUE(Contains(junit, "<testsuite name=\"preflight\"")) << junit.substr(0, 300);
  EXPECT_TRUE(Contains(junit, "<testcase classname=\"hangar_skin_scan\" name=\"S1\""));

  const std::string html = ReadFile(d / "report.html");
  EXPECT_TRUE(Contains(html, "Table 4.1"));
  EXPECT_TRUE(Contains(html, "<svg"));

  const fs::path scan = d / "scans" / "hangar_skin_scan" / "S1";
  for (const char* f : {"cloud.pcd", "labels.bin", "scan.json", "verdict.json", "height.png"})
    EXPECT_TRUE(fs::exists(scan / f)) << f;
  EXPECT_TRUE(IsPng(ReadFile(scan / "height.png")));
  const json v = ReadJson(scan / "verdict.json");
  EXPECT_EQ(v["status"], "ok");
  EXPECT_EQ(v["num_points"].get<int>(), m["clouds"][0]["points"].get<int>());
  EXPECT_EQ(ReadPcdHeader(ReadFile(scan / "cloud.pcd")).fields.at("POINTS"),
            std::to_string(m["clouds"][0]["points"].get<int>()));
}

TEST_F(LoopCli, RunWritesAFailureRecordPerFailingScan) {
  const CliRun& r = RunS1();
  ASSERT_EQ(r.code, 0) << r.err;
  const auto failures = FilesUnder(Out("run_s1") / "failures");
  // kStrict: S1's detected dents fail the depth limit. The reproduce tests rely on this record.
  ASSERT_EQ(Names(failures), std::vector<std::string>{"hangar_skin_scan__S1.json"}) << r.out;
  const json f = json::parse(failures.begin()->second);
  EXPECT_EQ(f["format"], "preflight-failure/1");
  EXPECT_EQ(f["case_id"], "hangar_skin_scan");
  EXPECT_EQ(f["scan_id"], "S1");
  ASSERT_FALSE(f["failures"].empty());
  EXPECT_EQ(f["expected"]["cloud_pcd_hash"].get<std::string>().size(), 16u);
  EXPECT_EQ(f["case"]["format"], "preflight-case/1");
  EXPECT_DOUBLE_EQ(f["run_options"]["angle_threshold_deg"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(f["run_options"]["depth_err_limit_pct"].get<double>(), 0.001);  // replayed as run
  // E9 close-ups are part of the run options, so reproduce re-makes them.
  EXPECT_TRUE(f["run_options"]["closeup"]["enabled"].get<bool>());
  EXPECT_DOUBLE_EQ(f["run_options"]["closeup"]["standoff_m"].get<double>(), 0.45);
  // Each failure is a JUnit failure and is listed in the report with its replay command.
  const std::string junit = ReadFile(Out("run_s1") / "junit.xml");
  EXPECT_TRUE(Contains(junit, "<failure"));
  const std::string html = ReadFile(Out("run_s1") / "report.html");
  EXPECT_TRUE(Contains(html, "preflight reproduce failures/hangar_skin_scan__S1.json"));
}

TEST_F(LoopCli, GatePassesWithTheAlphaStudy) {
  // S2 (one dent, measured: found) with the default αth study.
  const CliRun& r = Once("run_s2_gate", "run " + kHangar + " --station S2 --gate 'fnr<=0'");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(Contains(r.out, "gate passed")) << r.out;
  const json m = ReadJson(Out("run_s2_gate") / "metrics.json");
  EXPECT_TRUE(m["gate"]["passed"].get<bool>());
  EXPECT_EQ(m["gate"]["terms"][0]["term"], "fnr<=0");
  const std::string html = ReadFile(Out("run_s2_gate") / "report.html");
  EXPECT_TRUE(Contains(html, "Detection vs angle threshold")) << "the αth study plot";
  EXPECT_TRUE(Contains(ReadFile(Out("run_s2_gate") / "junit.xml"), "classname=\"gate\" name=\"fnr&lt;=0\""));
}

TEST_F(LoopCli, ImpossibleGateFailsWithExitOneAndTheFailingTerm) {
  const CliRun& r = Once("run_s2_fail", "run " + kHangar + " --station S2 --no-alpha-study --gate 'recall>1, fnr<=0'");
  ASSERT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(Contains(r.out, "gate FAILED")) << r.out;
  EXPECT_TRUE(Contains(r.out, "recall>1 (value 1.0000)")) << r.out;  // S2's one dent is found
  EXPECT_FALSE(Contains(r.out, "fnr<=0 (value")) << "a passing term is not listed as failing: " << r.out;
  // The outputs are written all the same, with the gate in them.
  const json m = ReadJson(Out("run_s2_fail") / "metrics.json");
  EXPECT_FALSE(m["gate"]["passed"].get<bool>());
  ASSERT_EQ(m["gate"]["terms"].size(), 2u);
  EXPECT_FALSE(m["gate"]["terms"][0]["passed"].get<bool>());
  EXPECT_TRUE(m["gate"]["terms"][1]["passed"].get<bool>());
  EXPECT_TRUE(Contains(ReadFile(Out("run_s2_fail") / "junit.xml"), "type=\"gate\""));
}

// ---- sweep --------------------------------------------------------------------------------------

TEST_F(LoopCli, SweepOutputsDoNotDependOnJobs) {
  const CliRun& a = SweepJobs1();
  const CliRun& b = SweepJobs2();
  ASSERT_EQ(a.code, 0) << a.err;
  ASSERT_EQ(b.code, 0) << b.err;
  json ma = ReadJson(Out("sweep_j1") / "metrics.json"), mb = ReadJson(Out("sweep_j2") / "metrics.json");
  EXPECT_EQ(ma["totals"]["cases"].get<int>(), 2);
  EXPECT_EQ(ma["totals"]["clouds"].get<int>(), 2);
  EXPECT_EQ(ma["provenance"]["seed"].get<uint64_t>(), 5u);
  EXPECT_TRUE(ma["totals"].contains("timings")) << "timings are kept apart under 'timings'";
  EraseTimings(ma);
  EraseTimings(mb);
  EXPECT_EQ(ma, mb) << "metrics.json differs beyond timings between --jobs 1 and --jobs 2";
  for (const char* sub : {"failures", "scans"}) {
    const auto fa = FilesUnder(Out("sweep_j1") / sub), fb = FilesUnder(Out("sweep_j2") / sub);
    EXPECT_EQ(Names(fa), Names(fb)) << sub;
    for (const auto& [name, bytes] : fa)
      EXPECT_TRUE(fb.count(name) && fb.at(name) == bytes) << sub << "/" << name << " differs between --jobs 1 and 2";
  }
  // --all-scans: every sample's scan folder.
  EXPECT_TRUE(fs::exists(Out("sweep_j1") / "scans" / "case-000000" / "S1" / "cloud.pcd"));
  EXPECT_TRUE(fs::exists(Out("sweep_j1") / "scans" / "case-000001" / "S1" / "cloud.pcd"));
  // kStrict: both samples fail, so the comparison above covers failure records.
  EXPECT_FALSE(FilesUnder(Out("sweep_j1") / "failures").empty());
}

TEST_F(LoopCli, ShardsPartitionTheSweep) {
  ASSERT_EQ(SweepJobs1().code, 0) << SweepJobs1().err;
  const CliRun& s0 = Once("shard0", "sweep " + *sweep_ + " --shard 0/2 " + kStrict);
  const CliRun& s1 = Once("shard1", "sweep " + *sweep_ + " --shard 1/2 " + kStrict);
  ASSERT_EQ(s0.code, 0) << s0.err;
  ASSERT_EQ(s1.code, 0) << s1.err;
  const json all = ReadJson(Out("sweep_j1") / "metrics.json");
  const json m0 = ReadJson(Out("shard0") / "metrics.json"), m1 = ReadJson(Out("shard1") / "metrics.json");
  EXPECT_EQ(m0["provenance"]["shard"], "0/2");
  EXPECT_EQ(m1["provenance"]["shard"], "1/2");
  for (const char* k : {"cases", "clouds", "defects", "detected", "false_defects", "features_as_defects"})
    EXPECT_EQ(m0["totals"][k].get<int>() + m1["totals"][k].get<int>(), all["totals"][k].get<int>()) << k;
  EXPECT_EQ(m0["totals"]["clouds"].get<int>(), 1);
  // The failure records of the shards are those of the whole sweep, byte for byte.
  auto f = FilesUnder(Out("shard0") / "failures");
  for (const auto& [n, b] : FilesUnder(Out("shard1") / "failures")) EXPECT_TRUE(f.emplace(n, b).second) << n;
  const auto fa = FilesUnder(Out("sweep_j1") / "failures");
  EXPECT_EQ(Names(f), Names(fa));
  for (const auto& [name, bytes] : f) EXPECT_TRUE(fa.count(name) && fa.at(name) == bytes) << name;
}

// ---- reproduce ----------------------------------------------------------------------------------

TEST_F(LoopCli, ReproduceAFailureRecordBitForBit) {
  ASSERT_EQ(RunS1().code, 0) << RunS1().err;
  const fs::path record = Out("run_s1") / "failures" / "hangar_skin_scan__S1.json";
  ASSERT_TRUE(fs::exists(record));
  const CliRun& r = Once("reproduce_s1", "reproduce " + record.string());
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_TRUE(Contains(r.out, "reproduced:")) << r.out;
  EXPECT_TRUE(Contains(r.out, "identical")) << r.out;
  EXPECT_FALSE(Contains(r.out, "NOT reproduced")) << r.out;
  const fs::path a = Out("run_s1") / "scans" / "hangar_skin_scan" / "S1";
  const fs::path b = Out("reproduce_s1") / "scans" / "hangar_skin_scan" / "S1";
  for (const char* f : {"cloud.pcd", "verdict.json", "labels.bin"})
    EXPECT_TRUE(fs::exists(b / f) && ReadFile(a / f) == ReadFile(b / f)) << f << " differs from the original run";
  // The replay fails the same way: the same failure record.
  EXPECT_TRUE(ReadFile(record) == ReadFile(Out("reproduce_s1") / "failures" / "hangar_skin_scan__S1.json"));
}

TEST_F(LoopCli, TamperedRecordIsNotReproduced) {
  ASSERT_EQ(SweepJobs1().code, 0) << SweepJobs1().err;
  const auto failures = FilesUnder(Out("sweep_j1") / "failures");
  ASSERT_FALSE(failures.empty());
  json f = json::parse(failures.begin()->second);
  const std::string cloud = f["expected"]["cloud_pcd_hash"], verdict = f["expected"]["verdict_hash"];
  const std::string fake = cloud == "0000000000000000" ? "1111111111111111" : "0000000000000000";
  f["expected"]["cloud_pcd_hash"] = fake;
  const fs::path tampered = Out("tampered.json");
  WriteFileAtomic(tampered, f.dump(2) + "\n");
  const CliRun& r = Once("reproduce_tampered", "reproduce " + tampered.string());
  EXPECT_EQ(r.code, 1) << r.out << r.err;
  EXPECT_TRUE(Contains(r.out, "NOT reproduced")) << r.out;
  // The sweep's record itself replays: the cloud is the recorded one, only the fake hash differs.
  EXPECT_TRUE(Contains(r.out, "cloud " + cloud + " (recorded " + fake + ")")) << r.out;
  EXPECT_TRUE(Contains(r.out, "verdict " + verdict + " (recorded " + verdict + ")")) << r.out;
}

TEST_F(LoopCli, RecordWithABadCloseupKeyIsRejected) {
  ASSERT_EQ(SweepJobs1().code, 0) << SweepJobs1().err;
  const auto failures = FilesUnder(Out("sweep_j1") / "failures");
  ASSERT_FALSE(failures.empty());
  json f = json::parse(failures.begin()->second);
  f["run_options"]["closeup"]["standof_m"] = 0.5;
  const fs::path bad = Out("bad_closeup.json");
  WriteFileAtomic(bad, f.dump(2) + "\n");
  const CliRun& r = Once("reproduce_bad_closeup", "reproduce " + bad.string());
  EXPECT_EQ(r.code, 2) << r.out << r.err;
  EXPECT_TRUE(Contains(r.err, "run_options.closeup.standof_m: unknown key")) << r.err;
  EXPECT_TRUE(Contains(r.err, "standoff_m")) << r.err;
  f["run_options"]["closeup"].erase("standof_m");
  f["run_options"]["closeup"]["standoff_m"] = 0.2;
  WriteFileAtomic(bad, f.dump(2) + "\n");
  const CliRun& r2 = Once("reproduce_bad_closeup2", "reproduce " + bad.string());
  EXPECT_EQ(r2.code, 2) << r2.out << r2.err;
  EXPECT_TRUE(Contains(r2.err, "working range 0.4")) << r2.err;
}

TEST_F(LoopCli, ReproduceAPlainCaseJson) {
  ASSERT_EQ(SweepJobs1().code, 0) << SweepJobs1().err;
  const CliRun& s = Once("cases", "sample " + *sweep_);
  ASSERT_EQ(s.code, 0) << s.err;
  const fs::path c = Out("cases") / "case-000000.json";
  ASSERT_TRUE(fs::exists(c));
  const CliRun& r = Once("reproduce_case", "reproduce " + c.string());
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_FALSE(Contains(r.out, "NOT reproduced")) << r.out;
  // Sample 0 of the sweep, replayed from its case record: the sweep's scan, byte for byte.
  const fs::path a = Out("sweep_j1") / "scans" / "case-000000" / "S1";
  const fs::path b = Out("reproduce_case") / "scans" / "case-000000" / "S1";
  for (const char* f : {"cloud.pcd", "verdict.json", "labels.bin", "scan.json"})
    EXPECT_TRUE(fs::exists(b / f) && ReadFile(a / f) == ReadFile(b / f)) << f << " differs from the sweep's";
}

}  // namespace
}  // namespace preflight
