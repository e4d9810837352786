// `preflight merge SHARD... --out DIR` (issue 20): joins the n shards of a sweep, each written by
// `preflight sweep … --shard i/n --for-merge`, into exactly the outputs of the unsharded sweep
// (scenarios/merge.h). Exit codes: 0 merged (and the sweep's gate, if any, passed); 1 the gate
// failed; 2 an incomplete or mixed set of shards (every missing, foreign, duplicate or incomplete
// shard named), nothing written; 3 a file could not be written.
#include <chrono>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>

#include "scenarios/merge.h"
#include "tools/cli_util.h"
#include "tools/command.h"

namespace preflight::cli {
namespace {

struct MergeArgs {
  MergeOptions options;
  bool timings = false;
};

int RunMerge(const MergeArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const MergeResult r = MergeShards(a.options);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const std::string& line : SummaryLines(r.summary, a.options.out, a.timings)) PrintOut(line);
  std::ostringstream m;
  m << "merged " << r.shards << " shard(s): " << r.cases << " cases, " << r.files << " case files";
  if (a.timings) m << " in " << std::fixed << std::setprecision(2) << s << " s";
  PrintOut(m.str());
  return r.summary.gate_passed ? 0 : 1;
}

void SetupMerge(CLI::App& root, int* exit_code) {
  auto a = std::make_shared<MergeArgs>();
  CLI::App* cmd = root.add_subcommand(
      "merge", "Join the shards of a sweep (each run with --shard i/n --for-merge) into exactly the unsharded "
               "sweep's outputs; refuses a missing, foreign or duplicate shard; exit 1 when the sweep's gate fails");
  cmd->add_option("SHARD", a->options.shards, "The shard folders, e.g. DIR/shards/* (any order)")->required();
  cmd->add_option("--out", a->options.out, "Output folder (may hold shards/ and slurm/, which are kept)")->required();
  cmd->add_flag("--overwrite", a->options.overwrite,
                "Replace the outputs of another command in --out (default: refused)");
  cmd->add_flag("--timings", a->timings, "Print the per-stage timings of the sweep and the merge's own time");
  cmd->callback([a, exit_code] { *exit_code = RunMerge(*a); });
}

}  // namespace

PREFLIGHT_COMMAND(53, "merge", SetupMerge);

}  // namespace preflight::cli
