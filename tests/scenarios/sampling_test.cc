// Seeded sampling: reproducible across runs and thread counts, shards partition the sweep, the
// CLI command functions (validate / sample / explain) and "nothing written on error" (issue 3).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "scenarios/commands.h"
#include "scenarios/sweep.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/rng.h"

namespace preflight {
namespace {

namespace fs = std::filesystem;

const std::string kExamples = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/";

// file name -> bytes of every file in a folder.
std::map<std::string, std::string> ReadDir(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir)) m[e.path().filename().string()] = ReadFile(e.path());
  return m;
}

class SampleDirs : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("preflight_scen_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path root_;
};

TEST_F(SampleDirs, ReproducibleAcrossRunsAndThreadCounts) {
  SampleOptions o;
  o.file = kExamples + "lighting_sweep.yaml";  // 3 grid points x 20 samples
  std::map<std::string, std::string> first;
  for (int jobs : {1, 1, 2, 4}) {
    o.jobs = jobs;
    o.out_dir = (root_ / ("out" + std::to_string(jobs) + "_" + std::to_string(first.size()))).string();
    const SampleReport r = SampleToDir(o);
    EXPECT_EQ(r.written, 60);
    const auto files = ReadDir(o.out_dir);
    ASSERT_EQ(files.size(), 62u);  // 60 cases + index.json + command.json (the command's identity, sim/resume.h)
    if (first.empty()) first = files;
    else EXPECT_TRUE(files == first) << "jobs=" << jobs;
  }
  // Sample k draws differ between samples (the seeds are per sample).
  EXPECT_NE(first.at("case-000000.json"), first.at("case-000001.json"));
}

TEST_F(SampleDirs, ShardUnionEqualsTheWholeSweepWithoutDuplicates) {
  const Sweep sw = LoadSweep(kExamples + "pose_robustness_sweep.yaml", 4);  // 27 points x 4
  std::set<int64_t> seen;
  for (int64_t i = 0; i < 5; ++i)
    for (int64_t k : ShardIndices(sw.Count(), Shard{i, 5})) EXPECT_TRUE(seen.insert(k).second) << k;
  EXPECT_EQ(static_cast<int64_t>(seen.size()), sw.Count());
  EXPECT_EQ(*seen.rbegin(), sw.Count() - 1);

  SampleOptions o;
  o.file = kExamples + "pose_robustness_sweep.yaml";
  o.count = 4;
  o.out_dir = (root_ / "all").string();
  SampleToDir(o);
  auto all = ReadDir(o.out_dir);
  all.erase("index.json");
  all.erase("command.json");
  std::map<std::string, std::string> united;
  for (int i = 0; i < 3; ++i) {
    o.shard = std::to_string(i) + "/3";
    o.out_dir = (root_ / ("shard" + std::to_string(i))).string();
    o.jobs = 2;
    SampleToDir(o);
    for (auto& [name, bytes] : ReadDir(o.out_dir)) {
      if (name == "index.json" || name == "command.json") continue;
      EXPECT_TRUE(united.emplace(name, bytes).second) << "duplicate " << name;
    }
  }
  EXPECT_TRUE(united == all);
}

TEST(Shard, ParseAndReject) {
  const Shard s = Shard::Parse("2/7");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 7);
  for (const char* bad : {"7/7", "1", "a/2", "-1/3", "1/0", "/3", "2/"}) {
    try {
      Shard::Parse(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()), "--shard '" + std::string(bad) + "': expected i/n with 0 <= i < n (e.g. 0/4)");
    }
  }
}

TEST_F(SampleDirs, SampleCaseIsIndependentOfWhatElseIsComputed) {
  const Sweep a = LoadSweep(kExamples + "nominal_transit.yaml", 100);
  const Sweep b = LoadSweep(kExamples + "nominal_transit.yaml", 5);
  for (int64_t k = 0; k < 5; ++k) EXPECT_EQ(CaseToJson(SampleCase(a, k)), CaseToJson(SampleCase(b, k)));
}

TEST_F(SampleDirs, IndexListsCasesWithSeedsAndHashes) {
  SampleOptions o;
  o.file = kExamples + "nominal_transit.yaml";
  o.count = 3;
  o.out_dir = (root_ / "idx").string();
  SampleToDir(o);
  const std::string index = ReadFile(root_ / "idx" / "index.json");
  for (const char* name : {"case-000000.json", "case-000001.json", "case-000002.json"}) {
    EXPECT_NE(index.find(name), std::string::npos);
    const CaseRecord c = LoadCase((root_ / "idx" / name).string());
    EXPECT_NE(index.find("\"seed\": " + std::to_string(c.seed)), std::string::npos);
    EXPECT_NE(index.find(Hex64(HashBytes(ReadFile(root_ / "idx" / name)))), std::string::npos);
  }
}

TEST_F(SampleDirs, NothingWrittenOnError) {
  std::ofstream(root_ / "bad.yaml") << "version: 1\ncamera:\n  bias: 2\n";
  SampleOptions o;
  o.file = (root_ / "bad.yaml").string();
  o.out_dir = (root_ / "never").string();
  EXPECT_THROW(SampleToDir(o), InputError);
  o.file = kExamples + "nominal_transit.yaml";
  o.shard = "3/3";
  EXPECT_THROW(SampleToDir(o), InputError);
  EXPECT_FALSE(fs::exists(root_ / "never"));
  // No staging folders left behind either.
  for (const auto& e : fs::directory_iterator(root_)) EXPECT_EQ(e.path().filename().string(), "bad.yaml");
}

TEST_F(SampleDirs, ExplainShowsIrregularItemsAndBelievedVersusTruePose) {
  SampleOptions o;
  o.file = kExamples + "all_defects_walkaround.yaml";
  o.out_dir = (root_ / "ex").string();
  SampleToDir(o);
  const std::string text = ExplainCase(LoadCase((root_ / "ex" / "case-000000.json").string()));
  EXPECT_NE(text.find("Irregular items: "), std::string::npos) << text;
  EXPECT_NE(text.find("oxygen_bay: open:open_angle_deg="), std::string::npos) << text;
  EXPECT_NE(text.find("chock_main_left: in_place"), std::string::npos) << text;
  EXPECT_NE(text.find("station   believed"), std::string::npos) << text;
  EXPECT_NE(text.find("  P3 "), std::string::npos) << text;
  EXPECT_NE(text.find("Lighting: tarmac, day, overcast sky"), std::string::npos) << text;
  EXPECT_NE(text.find("Camera effects:"), std::string::npos) << text;
  EXPECT_EQ(text.find("static_port_left_aft"), std::string::npos) << "nominal items are not listed";
}

}  // namespace
}  // namespace preflight
