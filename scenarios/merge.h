#pragma once
/// @file Sweep shards and their merge (issue 20): `preflight sweep … --shard i/n --for-merge`
/// keeps the per-case outcomes it computed beside its outputs, and `preflight merge` joins n such
/// shards into exactly the folder the unsharded `preflight sweep` writes — by feeding the union
/// of the outcomes to the same RunCollector (scenarios/run_report.h) the sweep itself uses, so
/// there is one code path for the totals, the gate, metrics.json, junit.xml and report.html.
///
/// A shard written with --for-merge holds, besides the sweep's outputs:
///   shard/shard.json   format "preflight-shard/1": the shard's identity (= its command.json),
///                      the cases it holds, the hash of shard/cases.bin, and every case file
///                      (path relative to the shard folder, Hex64 hash, size)
///   shard/cases.bin    per case, in sample order: "<key>\n<length>\n<payload>" — the
///                      RunCollector payload the sweep's resume journal also keeps
/// The whole folder appears at once when the shard's sweep ends (sim/resume.h): a shard killed,
/// timed out or preempted has no folder (only a `.<name>.staging-PID-N` beside it, which the same
/// command resumes), never a partial one.

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "scenarios/run_report.h"
#include "sim/files.h"
#include "sim/resume.h"

namespace preflight {

/// Everything a `preflight sweep` output depends on: the "inputs" of its command.json, in this
/// key order. `for_merge` is written only when true (a sweep without it keeps its old bytes).
struct SweepInputs {
  std::string file;         ///< the sweep path as given
  std::string source_hash;  ///< CombinedSourceHash of the sweep and its bases
  uint64_t seed = 0;
  int64_t samples = 0;
  std::string shard = "0/1";  ///< normalized "i/n"
  std::string run_options;    ///< RunOptionsJson text
  bool all_scans = false;
  std::string gate;
  bool zero_timings = false;
  bool for_merge = false;

  /// The canonical JSON text (CommandIdentity::inputs).
  std::string Json() const;
  CommandIdentity Identity() const { return {"sweep", Json()}; }
  /// Inverse of Json(). @throws InputError naming `source` and the key.
  static SweepInputs Parse(const std::string& json, const std::string& source);
  /// The same sweep unsharded: shard 0/1, no for_merge (what `merge` writes).
  SweepInputs Whole() const;
};

/// The report title and the command line a sweep shows (report.html), from the file and the
/// --out and --shard as given.
std::string SweepTitle(const std::string& file, const std::string& shard);
std::string SweepCommandLine(const std::string& file, const std::string& out, const std::string& shard);

/// The provenance a sweep's metrics.json and report.html show: this preflight, the inputs' file,
/// source hash and seed, and the shard as given.
MetricsProvenance SweepProvenance(const SweepInputs& inputs, const std::string& shard);

/// Folder (inside a shard's output) and file names of the merge parts.
inline constexpr const char* kShardPartsDir = "shard";

/// Writes shard/shard.json and shard/cases.bin into the staging folder of a --for-merge sweep,
/// after RunCollector::Finish and before the commit. `cases`: sample index -> (key, payload) of
/// every case of the shard (run now or restored). Every other file of the staging folder except
/// command.json, metrics.json, junit.xml, report.html and the resume journal is a case file.
void WriteShardParts(StagedDir& dir, const CommandIdentity& identity, const SweepInputs& inputs,
                     const std::map<int64_t, std::pair<std::string, std::string>>& cases);

/// Whether `dir` is a complete --for-merge shard of exactly `identity` (command.json and
/// shard/shard.json agree with it, cases.bin matches its hash). `why` gets the reason when not.
bool ShardComplete(const std::string& dir, const CommandIdentity& identity, std::string* why);

struct MergeOptions {
  std::vector<std::string> shards;  ///< shard folders, any order
  std::string out;
  /// Replace an --out whose command.json is another sweep's (default: refused).
  bool overwrite = false;
};

struct MergeResult {
  RunCollector::Summary summary;
  int64_t cases = 0;
  int shards = 0;
  size_t files = 0;  ///< case files copied
};

/// Checks that `options.shards` are the n complete shards of one sweep (same identity but the
/// shard, same preflight version — this binary's — every index 0..n-1 exactly once, each holding
/// exactly its cases) and writes into `out` what `preflight sweep FILE --out OUT` writes:
/// command.json, metrics.json, junit.xml, report.html and every case file. `out` may hold the
/// shards (`OUT/shards/*`) and the Slurm scripts (`OUT/slurm/`), which are kept; a previous
/// sweep's or merge's outputs in it are replaced. Deterministic and independent of the order of
/// `shards`. @throws InputError (exit 2, nothing written) naming every missing, foreign,
/// duplicate or incomplete shard.
MergeResult MergeShards(const MergeOptions& options);

}  // namespace preflight
