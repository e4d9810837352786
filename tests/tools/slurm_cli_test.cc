// Issue 20 through the binary: `preflight sweep --shard i/n --for-merge` + `preflight merge`
// equals the unsharded `preflight sweep` (a real closed loop, with scan folders and failure
// records), with the same exit code; the text of the scripts `preflight slurm sweep|dataset`
// writes; bad arguments refused (exit 2) before anything is written. The job array on a real
// Slurm is tests/slurm/slurm_test.sh.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using testing_cli::Preflight;
using testing_cli::TempDir;

std::map<std::string, std::string> Tree(const fs::path& root) {
  std::map<std::string, std::string> t;
  for (fs::recursive_directory_iterator it(root), end; it != end; ++it) {
    const std::string rel = fs::relative(it->path(), root).generic_string();
    if (rel.rfind("shards", 0) == 0 || rel.rfind("slurm", 0) == 0) continue;
    if (it->is_regular_file()) t[rel] = ReadFile(it->path());
  }
  return t;
}

bool Has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

// A hangar sweep of 5 small cases, every scan failing (a 0.001 % depth limit): scan folders and
// failure records in the output, and a gate that fails.
fs::path TinySweep(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path p = dir / "tiny.yaml";
  WriteFileAtomic(p, "version: 1\nbase: " + std::string(PREFLIGHT_SOURCE_DIR) +
                         "/scenarios/examples/hangar_skin_scan.yaml\nseed: 20\nsamples: 5\nset:\n"
                         "  scanner.points: 6000\n"
                         "  scanner.targets: [{id: S1, patch: {name: forward_left, u_mm: 0, v_mm: 0}}]\n");
  return p;
}

TEST(SlurmCli, ShardsWithForMergeMergeToTheUnshardedSweepAndItsExitCode) {
  ::setenv("PREFLIGHT_ZERO_TIMINGS", "1", 1);
  const fs::path w = TempDir("slurm_cli_merge");
  const fs::path sweep = TinySweep(w);
  const std::string opts = " --no-closeup --depth-limit-pct 0.001 --gate \"fnr<=0,depth_err_max_pct<=0\"";
  fs::create_directories(w / "one");
  fs::current_path(w / "one");
  const auto one = Preflight("sweep " + sweep.string() + opts + " --jobs 2 --out out", "slurm_cli");
  ASSERT_TRUE(one.code == 0 || one.code == 1) << one.err;
  EXPECT_EQ(one.code, 1) << "the gate is meant to fail: " << one.out;
  const auto want = Tree(w / "one" / "out");
  ASSERT_GE(want.size(), 10u);
  ASSERT_TRUE(want.count("failures/case-000000__S1.json"));
  fs::create_directories(w / "two");
  fs::current_path(w / "two");
  for (int i : {1, 0}) {
    const auto s = Preflight("sweep " + sweep.string() + opts + " --for-merge --shard " + std::to_string(i) +
                                 "/2 --out out/shards/" + std::to_string(i),
                             "slurm_cli");
    EXPECT_EQ(s.code, 0) << "a shard's own gate does not fail it: " << s.out << s.err;
    EXPECT_TRUE(Has(s.out, "judges the whole sweep's gate")) << s.out;
  }
  const auto m = Preflight("merge out/shards/1 out/shards/0 --out out", "slurm_cli");
  EXPECT_EQ(m.code, one.code) << m.out << m.err;
  const auto got = Tree(w / "two" / "out");
  EXPECT_EQ(got.size(), want.size());
  for (const auto& [rel, bytes] : want) EXPECT_TRUE(got.count(rel) && got.at(rel) == bytes) << rel;
  // The merge prints the sweep's summary lines.
  EXPECT_EQ(m.out.substr(0, m.out.find("merged ")), one.out) << m.out;
  // An incomplete set: exit 2, the missing shard named, the merged outputs untouched.
  fs::remove_all(w / "two" / "out" / "shards" / "0");
  const auto r = Preflight("merge out/shards/1 --out out", "slurm_cli");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(Has(r.err, "missing shards (no complete folder given for them): 0/2")) << r.err;
  EXPECT_EQ(Tree(w / "two" / "out"), got);
  fs::current_path(fs::temp_directory_path());
  ::unsetenv("PREFLIGHT_ZERO_TIMINGS");
}

TEST(SlurmCli, SweepScriptsAreAJobArrayOfTheShardsAndAMergeJob) {
  const fs::path w = TempDir("slurm_cli_scripts");
  const fs::path sweep = TinySweep(w);
  const std::string out = (w / "run").string();
  const auto r = Preflight("slurm sweep " + sweep.string() + " --tasks 3 --out " + out +
                               " --partition cpu --time 1:30:00 --cpus-per-task 2 --mem 4G --sbatch-arg=--account=lab "
                               "--sbatch-arg=--qos=low -- --count 7 --no-closeup",
                           "slurm_cli");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(Has(r.out, "wrote " + out + "/slurm/sweep.sbatch (array 0-2, 2 CPU(s) per task)")) << r.out;
  EXPECT_TRUE(Has(r.out, "sbatch --parsable --dependency=afterok:$id " + out + "/slurm/merge.sbatch")) << r.out;
  const std::string a = ReadFile(out + "/slurm/sweep.sbatch");
  const std::string m = ReadFile(out + "/slurm/merge.sbatch");
  const std::string exe = fs::canonical(std::string(PREFLIGHT_BINARY_DIR) + "/tools/preflight").string();
  for (const std::string& line : std::vector<std::string>{"#!/bin/bash\n", "#SBATCH --array=0-2\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --partition=cpu\n",
        "#SBATCH --time=1:30:00\n", "#SBATCH --mem=4G\n", "#SBATCH --account=lab\n", "#SBATCH --qos=low\n",
        "#SBATCH --output=" + out + "/slurm/logs/sweep-%A_%a.out\n"})
    EXPECT_TRUE(Has(a, line)) << line << "\n" << a;
  EXPECT_TRUE(Has(a, "exec " + exe + " sweep " + sweep.string() + " --count 7 --no-closeup --for-merge \\\n"
                     "    --shard \"$SLURM_ARRAY_TASK_ID/3\" --out " + out + "/shards/\"$SLURM_ARRAY_TASK_ID\" \\\n"
                     "    --jobs \"${SLURM_CPUS_PER_TASK:-1}\"\n"))
      << a;
  EXPECT_TRUE(Has(m, "exec " + exe + " merge " + out + "/shards/* --out " + out + "\n")) << m;
  EXPECT_TRUE(Has(m, "#SBATCH --account=lab\n")) << m;
  EXPECT_FALSE(Has(m, "--array")) << m;
  // Both are valid bash.
  EXPECT_EQ(std::system(("bash -n " + out + "/slurm/sweep.sbatch && bash -n " + out + "/slurm/merge.sbatch").c_str()), 0);
  // Again without --resume over existing shards: refused.
  fs::create_directories(out + "/shards/0");
  const auto again = Preflight("slurm sweep " + sweep.string() + " --tasks 3 --out " + out, "slurm_cli");
  EXPECT_EQ(again.code, 2);
  EXPECT_TRUE(Has(again.err, "already holds shards; continue them with --resume")) << again.err;
  // --resume (not submitted): every shard is incomplete, all are to run again.
  const auto res = Preflight("slurm sweep " + sweep.string() + " --tasks 3 --out " + out + " --resume -- --count 7 --no-closeup", "slurm_cli");
  EXPECT_EQ(res.code, 0) << res.err;
  EXPECT_TRUE(Has(res.out, "to run again: shard 0: ")) << res.out;
  EXPECT_TRUE(Has(res.out, "--array=0-2 ")) << res.out;
}

TEST(SlurmCli, DatasetScriptsWrapTheDatasetCommandAndItsMerge) {
  // The dataset command is not in this binary yet: only the scripts' text is tested here.
  const fs::path w = TempDir("slurm_cli_dataset");
  const fs::path sweep = TinySweep(w);
  const std::string out = (w / "ds").string();
  const auto r = Preflight("slurm dataset " + sweep.string() + " --tasks 4 --out " + out + " -- --count 100 --clouds", "slurm_cli");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string a = ReadFile(out + "/slurm/dataset.sbatch");
  const std::string m = ReadFile(out + "/slurm/merge.sbatch");
  EXPECT_TRUE(Has(a, "#SBATCH --array=0-3\n")) << a;
  EXPECT_TRUE(Has(a, " dataset " + sweep.string() + " --count 100 --clouds \\\n    --shard \"$SLURM_ARRAY_TASK_ID/4\" --out " +
                     out + "/shards/\"$SLURM_ARRAY_TASK_ID\""))
      << a;
  EXPECT_TRUE(Has(m, " dataset merge " + out + "/shards/* --out " + out + "\n")) << m;
}

TEST(SlurmCli, BadArgumentsAreRefusedBeforeAnythingIsWritten) {
  const fs::path w = TempDir("slurm_cli_bad");
  const fs::path sweep = TinySweep(w);
  const std::string out = (w / "bad").string();
  const std::string base = "slurm sweep " + sweep.string() + " --out " + out;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {" --tasks 0", "--tasks 0 is out of range"},
      {" --tasks 2 --time 1h", "--time '1h': not a Slurm time"},
      {" --tasks 2 --mem lots", "--mem 'lots': not a Slurm memory size"},
      {" --tasks 2 --sbatch-arg=account", "--sbatch-arg 'account': expected one sbatch option"},
      {" --tasks 2 -- --shard 1/2", "'--shard': set by the job script itself"},
      {" --tasks 2 -- --bogus", "sweep arguments: "},
      {" --tasks 2 -- --gate 'nonsense<=1'", "nonsense"},
      {" --tasks 2 --cpus-per-task 0", "--cpus-per-task 0 is out of range"},
  };
  for (const auto& [args, msg] : cases) {
    const auto r = Preflight(base + args, "slurm_cli");
    EXPECT_EQ(r.code, 2) << args << ": " << r.out << r.err;
    EXPECT_TRUE(Has(r.err, msg)) << args << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  const auto missing = Preflight("slurm sweep /no/such.yaml --tasks 2 --out " + out, "slurm_cli");
  EXPECT_EQ(missing.code, 2);
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace preflight
