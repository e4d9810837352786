// Issue 20: the merge of sweep shards. Outcomes are synthesized (scores of a hangar scan and of a
// walk-around item per case, no pictures) so that the test is about the merge, not the closed
// loop: the unsharded output is what RunSweep (tools/cmd_run.cc) writes — a ResumableDir of the
// sweep's identity, a RunCollector over every case — and each shard is the same over its cases
// with the merge parts. The real sweep + merge (with case files) is tests/tools/slurm_cli_test.cc.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "scenarios/commands.h"
#include "scenarios/merge.h"
#include "scenarios/sweep.h"
#include "sim/error.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;

constexpr int64_t kSamples = 11;
int64_t g_samples = kSamples;  // the scale test's sweep is bigger

fs::path Scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("preflight_merge_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

std::string Key(int64_t k) { return fs::path(CaseFileName(k)).stem().string(); }

// A case's outcome, different per k (detections, depths, a walk-around verdict).
CaseOutcome Outcome(int64_t k) {
  CaseOutcome c;
  c.case_id = Key(k);
  ScanOutcome s;
  s.plan.target.id = "S1";
  s.score.case_id = c.case_id;
  s.score.scan_id = "S1";
  s.score.seed = DeriveSeed(7, static_cast<uint64_t>(k));
  s.score.mode = "one-shot";
  s.score.points = 1000 + static_cast<int>(k);
  s.score.status = "ok";
  s.score.true_defects = 2;
  s.score.detected_defects = 1 + static_cast<int>(k % 2);
  s.score.reported_defects = s.score.detected_defects;
  s.score.false_defects = k == 4 ? 1 : 0;
  s.score.scan_s = 0.01 * static_cast<double>(k);
  if (k == 3) {  // the notes reach the merged metrics.json too (they did not before session 12)
    s.score.closeup_notes = {"survey defect 0 (S1/closeup/0): not covered, too few points"};
    s.score.survey_shots = 2;
    s.score.survey_notes = {"shot 1: range 0.84 m, 0.14 m beyond the commanded 0.70 m: taken again",
                            "shot 2: range 0.70 m (commanded 0.70 m)"};
  }
  for (uint32_t t = 1; t <= 2; ++t) {
    DefectScore d;
    d.case_id = c.case_id;
    d.scan_id = "S1";
    d.truth_id = t;
    d.type = t == 1 ? "dent" : "scratch";
    d.points = 40;
    d.detected = t == 1 || k % 2 == 1;
    d.true_depth_mm = -0.5 - 0.1 * static_cast<double>(k);
    d.true_size_mm = 20 + static_cast<double>(k);
    d.measured_depth_mm = d.detected ? d.true_depth_mm * (1 + 0.01 * static_cast<double>(k % 3)) : 0;
    d.depth_error_pct = d.detected ? 1.0 * static_cast<double>(k % 3) : std::nan("");
    s.defects.push_back(d);
  }
  s.alpha_study = {{0.25, s.score.detected_defects, 2, 0, 1.5}};
  c.scans.push_back(s);
  ItemOutcome it;
  it.checkpoint_id = "P3";
  it.item_id = "oxygen_bay";
  VerdictScore v;
  v.case_id = c.case_id;
  v.checkpoint_id = "P3";
  v.item_id = "oxygen_bay";
  v.item_type = "oxygen_bay";
  v.verification = "closed_open";
  v.true_state = k % 3 == 0 ? "open" : "closed";
  v.truth_irregular = k % 3 == 0;
  v.outcome = "regular";
  v.detection = "detected";
  v.detection_iou = 0.8;
  v.tp = v.truth_irregular && k != 3;
  v.fn = v.truth_irregular && k == 3;
  v.tn = !v.truth_irregular;
  v.images = 2;
  it.scores.push_back(v);
  if (v.fn) it.failures.push_back("missed OPEN");
  it.render_s = 0.1;
  c.items.push_back(it);
  c.not_inspected = {"P3/static_port_left"};
  return c;
}

SweepInputs Inputs(const std::string& shard, bool for_merge) {
  SweepInputs in;
  in.file = "/abs/slurm_small_sweep.yaml";
  in.source_hash = "0123456789abcdef";
  in.seed = 7;
  in.samples = g_samples;
  in.shard = shard;
  in.run_options = RunOptionsJson(RunOptions{});
  in.gate = "fnr<=0.6,walkaround.fnr<=0";
  in.zero_timings = true;
  in.for_merge = for_merge;
  return in;
}

// What RunSweep does for `in` into `out` (the --for-merge parts when in.for_merge).
void Sweep(const SweepInputs& in, const fs::path& out, const std::string& out_as_typed) {
  const Shard shard = Shard::Parse(in.shard);
  ResumableDir dir(out, in.Identity(), false);
  RunOutputOptions ro;
  ro.all_scans = in.all_scans;
  ro.title = SweepTitle(in.file, in.shard);
  ro.command = SweepCommandLine(in.file, out_as_typed, in.shard);
  ro.zero_timings = in.zero_timings;
  RunCollector col(&dir.dir(), ro, RunOptions{});
  std::map<int64_t, std::pair<std::string, std::string>> kept;
  for (const int64_t k : ShardIndices(in.samples, shard)) {
    const RunCollector::Added a = col.Add(k, Outcome(k));
    kept[k] = {Key(k), a.payload};
  }
  col.Finish(SweepProvenance(in, in.shard), ParseGate(in.gate));
  if (in.for_merge) WriteShardParts(dir.dir(), in.Identity(), in, kept);
  dir.Commit();
}

std::map<std::string, std::string> Tree(const fs::path& root, bool skip_kept = true) {
  std::map<std::string, std::string> t;
  for (fs::recursive_directory_iterator it(root), end; it != end; ++it) {
    const std::string rel = fs::relative(it->path(), root).generic_string();
    if (skip_kept && (rel.rfind("shards", 0) == 0 || rel.rfind("slurm", 0) == 0)) continue;
    if (it->is_regular_file()) t[rel] = ReadFile(it->path());
  }
  return t;
}

// n shards of the sweep under root/shards/<i>; returns their paths.
std::vector<std::string> Shards(const fs::path& root, int n) {
  std::vector<std::string> v;
  for (int i = 0; i < n; ++i) {
    const fs::path p = root / "shards" / std::to_string(i);
    Sweep(Inputs(std::to_string(i) + "/" + std::to_string(n), true), p, p.string());
    v.push_back(p.string());
  }
  return v;
}

std::string RefusalOf(const MergeOptions& o) {
  try {
    MergeShards(o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Merge, ShardsMergeToTheUnshardedBytesForOneTwoThreeAndFiveShardsInAnyOrder) {
  const fs::path ref = Scratch("ref");
  Sweep(Inputs("0/1", false), ref / "out", "OUT");
  const auto want = Tree(ref / "out");
  ASSERT_EQ(want.count("metrics.json"), 1u);
  ASSERT_EQ(want.count("command.json"), 1u);
  std::mt19937 shuffle(20);
  for (const int n : {1, 2, 3, 5}) {
    const fs::path root = Scratch("n" + std::to_string(n));
    std::vector<std::string> shards = Shards(root, n);
    for (int order = 0; order < 3; ++order) {
      MergeOptions o;
      o.shards = shards;
      if (order == 1) std::reverse(o.shards.begin(), o.shards.end());
      if (order == 2) std::shuffle(o.shards.begin(), o.shards.end(), shuffle);
      // The merge writes OUT (as typed in the report's command line) = root, which holds shards/.
      fs::current_path(root);
      o.out = "OUT";
      fs::create_directories(root / "OUT");
      fs::rename(root / "shards", root / "OUT" / "shards");
      for (auto& s : o.shards) s = (fs::path("OUT") / fs::path(s).lexically_relative(root)).string();
      const MergeResult r = MergeShards(o);
      EXPECT_EQ(r.cases, kSamples);
      EXPECT_EQ(r.shards, n);
      const auto got = Tree(root / "OUT");
      EXPECT_EQ(got.size(), want.size()) << n << " shards";
      for (const auto& [rel, bytes] : want) EXPECT_TRUE(got.count(rel) && got.at(rel) == bytes) << rel << ", " << n << " shards, order " << order;
      // The shards are kept, and merging again (another order) gives the same bytes.
      EXPECT_TRUE(fs::exists(root / "OUT" / "shards" / "0" / "shard" / "shard.json"));
      fs::rename(root / "OUT" / "shards", root / "shards");
      fs::remove_all(root / "OUT");
      for (auto& s : o.shards) s = (root / fs::path(s).lexically_relative("OUT")).string();
    }
  }
  fs::current_path(fs::temp_directory_path());
}

TEST(Merge, TheGateVerdictIsTheUnshardedOne) {
  // Inputs(): walkaround.fnr<=0 fails (case 3 misses the open door), as it does unsharded.
  const fs::path root = Scratch("gate");
  MergeOptions o;
  o.shards = Shards(root, 3);
  o.out = (root / "merged").string();
  const MergeResult r = MergeShards(o);
  EXPECT_FALSE(r.summary.gate_passed);
  ASSERT_EQ(r.summary.gate.size(), 2u);
  EXPECT_TRUE(r.summary.gate[0].passed) << r.summary.gate[0].value;
  EXPECT_FALSE(r.summary.gate[1].passed) << r.summary.gate[1].value;
}

TEST(Merge, RefusesAMissingShardNamingItAndWritesNothing) {
  const fs::path root = Scratch("missing");
  std::vector<std::string> shards = Shards(root, 5);
  fs::remove_all(shards[3]);
  MergeOptions o;
  o.shards = {shards[0], shards[1], shards[2], shards[4]};
  o.out = (root / "merged").string();
  const std::string msg = RefusalOf(o);
  EXPECT_NE(msg.find("missing shards"), std::string::npos) << msg;
  EXPECT_NE(msg.find("3/5"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("1/5"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(root / "merged"));
}

TEST(Merge, NamesTheStagingFolderOfAKilledShard) {
  const fs::path root = Scratch("killed");
  std::vector<std::string> shards = Shards(root, 3);
  // A task killed mid-way leaves its staging folder beside, not shards/1.
  fs::rename(shards[1], root / "shards" / ".1.staging-999999-0");
  MergeOptions o;
  o.shards = {shards[0], shards[2]};
  o.out = (root / "merged").string();
  const std::string msg = RefusalOf(o);
  EXPECT_NE(msg.find("1/3 (unfinished attempt: "), std::string::npos) << msg;
  EXPECT_NE(msg.find(".1.staging-999999-0"), std::string::npos) << msg;
  // Given explicitly, the staging folder is incomplete (it holds no finished shard).
  o.shards.push_back((root / "shards" / ".1.staging-999999-0").string());
  fs::create_directories(root / "shards" / ".1.staging-999999-0" / ".journal");
  const std::string msg2 = RefusalOf(o);
  EXPECT_NE(msg2.find("incomplete"), std::string::npos) << msg2;
  EXPECT_NE(msg2.find(".1.staging-999999-0"), std::string::npos) << msg2;
}

TEST(Merge, RefusesForeignShardsNamingThemAndWhatDiffers) {
  const fs::path root = Scratch("foreign");
  std::vector<std::string> shards = Shards(root, 3);
  // Shard 1 of another seed, shard 2 of a 4-way split.
  SweepInputs other = Inputs("1/3", true);
  other.seed = 8;
  const fs::path f1 = root / "other" / "1";
  Sweep(other, f1, f1.string());
  const fs::path f2 = root / "other" / "2of4";
  Sweep(Inputs("2/4", true), f2, f2.string());
  MergeOptions o;
  o.shards = {shards[0], shards[1], shards[2], f1.string(), f2.string()};
  o.out = (root / "merged").string();
  const std::string msg = RefusalOf(o);
  EXPECT_NE(msg.find("foreign"), std::string::npos) << msg;
  EXPECT_NE(msg.find(f1.string() + "' (seed 8 (the others: 7))"), std::string::npos) << msg;
  EXPECT_NE(msg.find(f2.string() + "' (a shard of 4 (the others: of 3))"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(root / "merged"));
  // The same refusal whatever the order.
  std::reverse(o.shards.begin(), o.shards.end());
  EXPECT_EQ(RefusalOf(o), msg);
}

TEST(Merge, RefusesADuplicateShardNamingBothFolders) {
  const fs::path root = Scratch("dup");
  std::vector<std::string> shards = Shards(root, 2);
  const fs::path copy = root / "copy_of_1";
  fs::copy(shards[1], copy, fs::copy_options::recursive);
  MergeOptions o;
  o.shards = {shards[0], shards[1], copy.string()};
  o.out = (root / "merged").string();
  const std::string msg = RefusalOf(o);
  EXPECT_NE(msg.find("duplicate shards: 1/2 in"), std::string::npos) << msg;
  EXPECT_NE(msg.find(shards[1]), std::string::npos) << msg;
  EXPECT_NE(msg.find(copy.string()), std::string::npos) << msg;
}

TEST(Merge, RefusesAShardWithoutMergePartsOrDamaged) {
  const fs::path root = Scratch("damaged");
  std::vector<std::string> shards = Shards(root, 2);
  // A plain --shard run (no --for-merge) is not mergeable.
  const fs::path plain = root / "plain";
  Sweep(Inputs("1/2", false), plain, plain.string());
  MergeOptions o;
  o.shards = {shards[0], plain.string()};
  o.out = (root / "merged").string();
  std::string msg = RefusalOf(o);
  EXPECT_NE(msg.find("without --for-merge"), std::string::npos) << msg;
  // A damaged cases.bin is named.
  {
    std::string bin = ReadFile(fs::path(shards[1]) / "shard" / "cases.bin");
    bin[bin.size() / 2] ^= 1;
    WriteFileAtomic(fs::path(shards[1]) / "shard" / "cases.bin", bin);
  }
  o.shards = shards;
  msg = RefusalOf(o);
  EXPECT_NE(msg.find(shards[1] + "' (shard/cases.bin does not match its hash"), std::string::npos) << msg;
}

TEST(Merge, RefusesAnOutThatHoldsSomethingElse) {
  const fs::path root = Scratch("out");
  MergeOptions o;
  o.shards = Shards(root, 2);
  fs::create_directories(root / "merged");
  WriteFileAtomic(root / "merged" / "notes.txt", "mine");
  o.out = (root / "merged").string();
  const std::string msg = RefusalOf(o);
  EXPECT_NE(msg.find("holds 'notes.txt'"), std::string::npos) << msg;
  EXPECT_EQ(ReadFile(root / "merged" / "notes.txt"), "mine");
}

TEST(Merge, ShardCompleteOnlyForAFinishedShardOfThatIdentity) {
  const fs::path root = Scratch("complete");
  std::vector<std::string> shards = Shards(root, 2);
  std::string why;
  EXPECT_TRUE(ShardComplete(shards[1], Inputs("1/2", true).Identity(), &why)) << why;
  EXPECT_FALSE(ShardComplete(shards[1], Inputs("0/2", true).Identity(), &why));
  EXPECT_NE(why.find("another command"), std::string::npos) << why;
  EXPECT_FALSE(ShardComplete((root / "shards" / "7").string(), Inputs("1/2", true).Identity(), &why));
  EXPECT_NE(why.find("no such folder"), std::string::npos) << why;
}

TEST(Merge, SweepInputsRoundTripAndKeepTheOldBytesWithoutForMerge) {
  const SweepInputs a = Inputs("2/5", true);
  const SweepInputs b = SweepInputs::Parse(a.Json(), "test");
  EXPECT_EQ(b.Json(), a.Json());
  EXPECT_EQ(a.Whole().Json().find("for_merge"), std::string::npos);
  EXPECT_NE(a.Json().find("\"for_merge\":true"), std::string::npos);
  EXPECT_EQ(a.Whole().shard, "0/1");
  EXPECT_THROW(SweepInputs::Parse("{\"file\": 1}", "test"), InputError);
}

// README "Scale-out on Slurm": the merge time of 1 000 shards (2 000 cases; synthesized outcomes
// of one scan and one walk-around item each, no case files to copy). The bound is a labelled
// regression bound, not a goal: 100x the 0.6 s measured on the 2-core development machine at
// load 6.
TEST(Merge, AThousandShardsMergeWithinTheRegressionBound) {
  g_samples = 2000;
  const fs::path root = Scratch("thousand");
  const int n = 1000;
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::string> shards = Shards(root, n);
  const auto t1 = std::chrono::steady_clock::now();
  MergeOptions o;
  o.shards = shards;
  o.out = (root / "merged").string();
  const MergeResult r = MergeShards(o);
  const auto t2 = std::chrono::steady_clock::now();
  g_samples = kSamples;
  EXPECT_EQ(r.cases, 2000);
  const double write_s = std::chrono::duration<double>(t1 - t0).count();
  const double merge_s = std::chrono::duration<double>(t2 - t1).count();
  std::printf("1000 shards of 2 cases: synthesized in %.2f s, merged in %.2f s\n", write_s, merge_s);
  RecordProperty("merge_1000_shards_s", std::to_string(merge_s));
  EXPECT_LT(merge_s, 60.0) << "regression bound (100x the measured time)";
}

}  // namespace
}  // namespace preflight
