#include "scenarios/merge.h"

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "scenarios/commands.h"
#include "scenarios/metrics.h"
#include "scenarios/sweep.h"
#include "sim/error.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using nlohmann::ordered_json;

constexpr const char* kShardFormat = "preflight-shard/1";
constexpr const char* kShardJson = "shard/shard.json";
constexpr const char* kCasesBin = "shard/cases.bin";
/// What a sweep writes at the top of its folder besides the case folders.
const std::set<std::string> kAggregateFiles = {"command.json", "metrics.json", "junit.xml", "report.html"};
/// Every top-level name a sweep output can have (merge replaces exactly these in --out).
const std::set<std::string> kSweepNames = {"command.json", "metrics.json", "junit.xml", "report.html",
                                           "scans",        "views",        "failures"};
/// What else a merge --out may hold: the shards and the Slurm scripts and logs (cmd_slurm.cc).
const std::set<std::string> kKeptNames = {"shards", "slurm"};

std::string Top(const fs::path& rel) { return rel.begin()->string(); }

struct FileEntry {
  std::string rel, hash;
  uint64_t size = 0;
};

// One shard folder as read, or why it is not a complete shard.
struct ShardDir {
  std::string path;     // as given
  std::string problem;  // non-empty: incomplete / unreadable / not a shard
  std::string version;  // preflight_version of its command.json
  std::string command_json;
  SweepInputs inputs;
  Shard shard;
  std::vector<std::pair<std::string, std::string>> cases;  // key, payload (sample order)
  std::vector<FileEntry> files;
  std::string group;  // version, shard count and the whole sweep's identity
};

ordered_json ParseJson(const fs::path& p) {
  try {
    return ordered_json::parse(ReadFile(p));
  } catch (const nlohmann::json::exception& e) {
    throw InputError("'" + p.string() + "': not JSON: " + e.what());
  }
}

std::vector<std::pair<std::string, std::string>> DecodeCases(const std::string& bin) {
  std::vector<std::pair<std::string, std::string>> out;
  size_t at = 0;
  while (at < bin.size()) {
    const size_t a = bin.find('\n', at);
    if (a == std::string::npos) throw InputError("cases.bin is cut short");
    const size_t b = bin.find('\n', a + 1);
    if (b == std::string::npos) throw InputError("cases.bin is cut short");
    const std::string len = bin.substr(a + 1, b - a - 1);
    if (len.empty() || len.size() > 15 || len.find_first_not_of("0123456789") != std::string::npos)
      throw InputError("cases.bin is damaged");
    const size_t n = std::stoull(len);
    if (n > bin.size() - b - 1) throw InputError("cases.bin is cut short");
    out.emplace_back(bin.substr(at, a - at), bin.substr(b + 1, n));
    at = b + 1 + n;
  }
  return out;
}

// Reads `path` as a --for-merge shard; problems go into ShardDir::problem, not exceptions.
ShardDir ReadShard(const std::string& path) {
  ShardDir s;
  s.path = path;
  const fs::path dir(path);
  std::error_code ec;
  try {
    if (!fs::is_directory(dir, ec)) throw InputError("no such folder");
    if (!fs::is_regular_file(dir / "command.json", ec))
      throw InputError("no command.json (not a sweep output, or a staging folder of a killed or running shard)");
    if (fs::exists(dir / ".journal", ec)) throw InputError("holds a resume journal (a staging folder, not a finished shard)");
    const ordered_json cmd = ParseJson(dir / "command.json");
    s.command_json = cmd.dump(2) + "\n";
    if (cmd.value("format", "") != "preflight-command/1" || cmd.value("command", "") != "sweep" ||
        !cmd.contains("inputs") || !cmd.contains("identity") || !cmd.contains("preflight_version"))
      throw InputError("command.json is not a preflight sweep's");
    s.version = cmd["preflight_version"].get<std::string>();
    s.inputs = SweepInputs::Parse(cmd["inputs"].dump(), path + "/command.json");
    if (!s.inputs.for_merge)
      throw InputError("written without --for-merge (no per-case outcomes to merge; run the shard's sweep again "
                       "with --for-merge)");
    s.shard = Shard::Parse(s.inputs.shard);
    s.group = s.version + "\n" + std::to_string(s.shard.count) + "\n" + s.inputs.Whole().Json();
    if (s.version != VersionString()) return s;  // foreign (another preflight): named by the caller
    const std::string identity = cmd["identity"].get<std::string>();
    if (identity != s.inputs.Identity().Hash()) throw InputError("command.json's identity does not match its inputs");
    if (!fs::is_regular_file(dir / kShardJson, ec))
      throw InputError(std::string("no ") + kShardJson + " (the shard's sweep did not finish)");
    const ordered_json man = ParseJson(dir / kShardJson);
    if (man.value("format", "") != kShardFormat || man.value("identity", "") != identity)
      throw InputError(std::string(kShardJson) + " does not belong to its command.json");
    const std::string bin = ReadFile(dir / kCasesBin);
    if (Hex64(HashBytes(bin)) != man.at("cases_bin").at("hash").get<std::string>())
      throw InputError(std::string(kCasesBin) + " does not match its hash in shard.json (damaged)");
    s.cases = DecodeCases(bin);
    for (const auto& f : man.at("files")) s.files.push_back({f.at(0).get<std::string>(), f.at(1).get<std::string>(), f.at(2).get<uint64_t>()});
    // Exactly the cases of shard i/n.
    const std::vector<int64_t> ks = ShardIndices(s.inputs.samples, s.shard);
    bool same = ks.size() == s.cases.size();
    for (size_t i = 0; same && i < ks.size(); ++i) same = s.cases[i].first == fs::path(CaseFileName(ks[i])).stem().string();
    if (!same)
      throw InputError("holds " + std::to_string(s.cases.size()) + " cases, not the " + std::to_string(ks.size()) +
                       " of shard " + s.inputs.shard + " of " + std::to_string(s.inputs.samples) + " samples");
    for (const FileEntry& f : s.files) {
      const fs::path rel = fs::path(f.rel).lexically_normal();
      if (rel.empty() || rel.is_absolute() || *rel.begin() == ".." || !kSweepNames.count(Top(rel)) ||
          kAggregateFiles.count(rel.string()))
        throw InputError(std::string(kShardJson) + " names a file outside the case folders: '" + f.rel + "'");
    }
  } catch (const InputError& e) {
    s.problem = e.what();
  } catch (const nlohmann::json::exception& e) {
    s.problem = std::string("damaged shard manifest: ") + e.what();
  }
  return s;
}

// What differs between a foreign shard and the reference (first differing fields, readable).
std::string Difference(const ShardDir& s, const ShardDir& ref) {
  std::vector<std::string> d;
  if (s.version != ref.version) d.push_back("preflight " + s.version + " (the others: " + ref.version + ")");
  if (s.shard.count != ref.shard.count)
    d.push_back("a shard of " + std::to_string(s.shard.count) + " (the others: of " + std::to_string(ref.shard.count) + ")");
  const SweepInputs &a = s.inputs, &b = ref.inputs;
  auto cmp = [&d](const char* key, const std::string& x, const std::string& y) {
    if (x != y) d.push_back(std::string(key) + " " + x + " (the others: " + y + ")");
  };
  cmp("file", a.file, b.file);
  cmp("source_hash", a.source_hash, b.source_hash);
  cmp("seed", std::to_string(a.seed), std::to_string(b.seed));
  cmp("samples", std::to_string(a.samples), std::to_string(b.samples));
  cmp("run_options", a.run_options, b.run_options);
  cmp("all_scans", a.all_scans ? "true" : "false", b.all_scans ? "true" : "false");
  cmp("gate", "'" + a.gate + "'", "'" + b.gate + "'");
  cmp("zero_timings", a.zero_timings ? "true" : "false", b.zero_timings ? "true" : "false");
  std::string out;
  for (const auto& x : d) out += (out.empty() ? "" : ", ") + x;
  return out;
}

std::string Quote(const std::string& p) { return "'" + p + "'"; }

// The --out of a merge: missing, or holding only sweep outputs, shards/ and slurm/.
void CheckMergeOut(const fs::path& out, const std::vector<ShardDir>& shards, const std::string& whole_identity,
                   bool overwrite) {
  std::error_code ec;
  if (!fs::exists(out, ec)) return;
  if (!fs::is_directory(out, ec))
    throw InputError("--out '" + out.string() + "' exists and is not a folder (valid: a new folder, or the folder "
                     "holding shards/)");
  for (fs::directory_iterator it(out, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!kSweepNames.count(name) && !kKeptNames.count(name) && name.rfind('.', 0) != 0)
      throw InputError("--out '" + out.string() + "' holds '" + name +
                       "', which is not a sweep output (valid: a new folder, or one holding only a sweep's outputs, "
                       "shards/ and slurm/)");
  }
  const fs::path canon_out = fs::weakly_canonical(out, ec);
  for (const ShardDir& s : shards) {
    const fs::path c = fs::weakly_canonical(s.path, ec);
    const fs::path rel = c.lexically_relative(canon_out);
    if (!rel.empty() && *rel.begin() != ".." && (rel == "." || kSweepNames.count(Top(rel))))
      throw InputError("--out '" + out.string() + "' would replace the shard '" + s.path +
                       "' (valid: shards under --out/shards/, or another --out)");
  }
  if (fs::is_regular_file(out / "command.json", ec) && !overwrite) {
    std::string theirs;
    try {
      theirs = ParseJson(out / "command.json").at("identity").get<std::string>();
    } catch (const std::exception&) {
    }
    if (theirs != whole_identity)
      throw InputError("--out '" + out.string() + "' holds the outputs of another command (identity " +
                       (theirs.empty() ? std::string("unreadable") : theirs) + ", this sweep is " + whole_identity +
                       "); use another --out, or --overwrite to replace them");
  }
}

}  // namespace

std::string SweepInputs::Json() const {
  ordered_json id;
  id["file"] = file;
  id["source_hash"] = source_hash;
  id["seed"] = seed;
  id["samples"] = samples;
  id["shard"] = shard;
  id["run_options"] = ordered_json::parse(run_options);
  id["all_scans"] = all_scans;
  id["gate"] = gate;
  id["zero_timings"] = zero_timings;
  if (for_merge) id["for_merge"] = true;
  return id.dump();
}

SweepInputs SweepInputs::Parse(const std::string& json, const std::string& source) {
  SweepInputs s;
  ordered_json j;
  try {
    j = ordered_json::parse(json);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": inputs: not JSON: " + e.what());
  }
  static const std::vector<std::string> keys = {"file", "source_hash", "seed", "samples", "shard", "run_options",
                                                "all_scans", "gate", "zero_timings"};
  if (!j.is_object()) throw InputError(source + ": inputs: not an object");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end() && it.key() != "for_merge")
      throw InputError(source + ": inputs." + it.key() + ": unknown key");
  for (const auto& k : keys)
    if (!j.contains(k)) throw InputError(source + ": inputs." + k + ": missing");
  try {
    s.file = j["file"].get<std::string>();
    s.source_hash = j["source_hash"].get<std::string>();
    s.seed = j["seed"].get<uint64_t>();
    s.samples = j["samples"].get<int64_t>();
    s.shard = j["shard"].get<std::string>();
    s.run_options = j["run_options"].dump();
    s.all_scans = j["all_scans"].get<bool>();
    s.gate = j["gate"].get<std::string>();
    s.zero_timings = j["zero_timings"].get<bool>();
    s.for_merge = j.value("for_merge", false);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(source + ": inputs: wrong type: " + e.what());
  }
  return s;
}

SweepInputs SweepInputs::Whole() const {
  SweepInputs w = *this;
  w.shard = "0/1";
  w.for_merge = false;
  return w;
}

std::string SweepTitle(const std::string& file, const std::string& shard) {
  return "preflight sweep: " + fs::path(file).stem().string() + " (shard " + shard + ")";
}

std::string SweepCommandLine(const std::string& file, const std::string& out, const std::string& shard) {
  return "preflight sweep " + file + " --out " + out + " --shard " + shard;
}

MetricsProvenance SweepProvenance(const SweepInputs& in, const std::string& shard) {
  MetricsProvenance prov;
  prov.preflight_version = VersionString();
  prov.input = in.file;
  prov.source_hash = in.source_hash;
  prov.seed = in.seed;
  prov.shard = shard;
  return prov;
}

void WriteShardParts(StagedDir& dir, const CommandIdentity& identity, const SweepInputs& inputs,
                     const std::map<int64_t, std::pair<std::string, std::string>>& cases) {
  std::vector<FileEntry> files;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir.staging(), ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path rel = fs::relative(it->path(), dir.staging());
    const std::string top = Top(rel);
    if (top == ".journal" || top == kShardPartsDir || (rel == top && kAggregateFiles.count(top))) {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (!it->is_regular_file()) continue;
    files.push_back({rel.generic_string(), HashFile(it->path()), static_cast<uint64_t>(it->file_size())});
  }
  if (ec) throw RuntimeFailure("cannot list '" + dir.staging().string() + "': " + ec.message());
  std::sort(files.begin(), files.end(), [](const FileEntry& a, const FileEntry& b) { return a.rel < b.rel; });
  std::string bin;
  ordered_json keys = ordered_json::array();
  for (const auto& [order, kp] : cases) {
    bin += kp.first + "\n" + std::to_string(kp.second.size()) + "\n" + kp.second;
    keys.push_back(kp.first);
  }
  ordered_json m;
  m["format"] = kShardFormat;
  m["identity"] = identity.Hash();
  m["preflight_version"] = VersionString();
  m["shard"] = inputs.shard;
  m["whole_identity"] = inputs.Whole().Identity().Hash();
  m["cases"] = keys;
  m["cases_bin"] = {{"hash", Hex64(HashBytes(bin))}, {"bytes", bin.size()}};
  ordered_json fl = ordered_json::array();
  for (const FileEntry& f : files) fl.push_back({f.rel, f.hash, f.size});
  m["files"] = fl;
  dir.Write(kCasesBin, bin);
  dir.Write(kShardJson, m.dump(1) + "\n");
}

bool ShardComplete(const std::string& dir, const CommandIdentity& identity, std::string* why) {
  const ShardDir s = ReadShard(dir);
  std::string reason = s.problem;
  if (reason.empty() && s.version != VersionString()) reason = "written by preflight " + s.version;
  if (reason.empty() && s.inputs.Identity().Hash() != identity.Hash())
    reason = "written by another command (identity " + s.inputs.Identity().Hash() + ", expected " + identity.Hash() + ")";
  if (why) *why = reason;
  return reason.empty();
}

MergeResult MergeShards(const MergeOptions& opt) {
  if (opt.shards.empty()) throw InputError("merge: no shard folders given (valid: DIR/shards/*)");
  const fs::path out = StagedDir::NormalizedOut(opt.out);
  // Every shard read first; the problems of all of them go into one message.
  std::vector<ShardDir> all;
  for (const std::string& p : opt.shards) all.push_back(ReadShard(p));
  std::sort(all.begin(), all.end(), [](const ShardDir& a, const ShardDir& b) { return a.path < b.path; });
  std::vector<std::string> problems;
  std::map<std::string, int> groups;
  for (const ShardDir& s : all)
    if (s.problem.empty()) ++groups[s.group];
  // The reference: the sweep most shards belong to (ties: the first by identity text).
  std::string ref_group;
  int best = 0;
  for (const auto& [g, n] : groups)
    if (n > best) ref_group = g, best = n;
  const ShardDir* ref = nullptr;
  for (const ShardDir& s : all)
    if (s.problem.empty() && s.group == ref_group && !ref) ref = &s;
  std::vector<std::string> incomplete, foreign, duplicate;
  for (const ShardDir& s : all)
    if (!s.problem.empty()) incomplete.push_back(Quote(s.path) + " (" + s.problem + ")");
  if (!ref) {
    std::string msg = "merge: refused, no complete shard among the " + std::to_string(all.size()) + " given: ";
    for (size_t i = 0; i < incomplete.size(); ++i) msg += (i ? "; " : "") + incomplete[i];
    throw InputError(msg + "; nothing written");
  }
  for (const ShardDir& s : all)
    if (s.problem.empty() && s.group != ref_group) foreign.push_back(Quote(s.path) + " (" + Difference(s, *ref) + ")");
  if (ref->version != VersionString())
    problems.push_back("the shards were written by preflight " + ref->version + " and this is preflight " +
                       VersionString() + " (merge with the binary that ran them)");
  const int64_t n = ref->shard.count;
  std::map<int64_t, std::vector<const ShardDir*>> by_index;
  for (const ShardDir& s : all)
    if (s.problem.empty() && s.group == ref_group) by_index[s.shard.index].push_back(&s);
  // A shard folder given as incomplete still counts as present for the missing list: it is named there.
  std::set<int64_t> named;
  for (const ShardDir& s : all)
    if (!s.problem.empty() && s.group == ref_group) named.insert(s.shard.index);
  // Where a missing shard's killed or unfinished attempt left its staging folder (beside the others).
  std::set<fs::path> parents;
  for (const auto& [i, v] : by_index) parents.insert(fs::path(v.front()->path).lexically_normal().parent_path());
  auto attempt = [&parents](int64_t i) {
    std::vector<std::string> names;
    for (const fs::path& p : parents)
      for (const auto& [staging, pid] : StagedDir::StagingFolders(p / std::to_string(i))) names.push_back(staging.string());
    std::sort(names.begin(), names.end());
    std::string found;
    for (const std::string& s : names) found += std::string(found.empty() ? "" : ", ") + Quote(s);
    return found.empty() ? std::string() : " (unfinished attempt: " + found + ")";
  };
  std::vector<std::string> missing;
  for (int64_t i = 0; i < n; ++i) {
    const auto it = by_index.find(i);
    if (it == by_index.end()) {
      if (!named.count(i)) missing.push_back(std::to_string(i) + "/" + std::to_string(n) + attempt(i));
    } else if (it->second.size() > 1) {
      std::string d = std::to_string(i) + "/" + std::to_string(n) + " in";
      for (const ShardDir* s : it->second) d += " " + Quote(s->path);
      duplicate.push_back(d);
    }
  }
  auto list = [&problems](const std::string& what, const std::vector<std::string>& v) {
    if (v.empty()) return;
    std::string s = what + ": ";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
    problems.push_back(s);
  };
  list("missing shards (no complete folder given for them)", missing);
  list("incomplete or unreadable", incomplete);
  list("foreign (another sweep, options, version or shard count)", foreign);
  list("duplicate shards", duplicate);
  if (!problems.empty()) {
    std::string msg = "merge: refused (" + std::to_string(n) + " shards of " + Quote(ref->inputs.file) + " expected, " +
                      std::to_string(all.size()) + " folders given): ";
    for (size_t i = 0; i < problems.size(); ++i) msg += (i ? "; " : "") + problems[i];
    throw InputError(msg + "; nothing written");
  }
  std::vector<const ShardDir*> shards;
  for (const auto& [i, v] : by_index) shards.push_back(v.front());

  const SweepInputs whole = ref->inputs.Whole();
  const CommandIdentity identity = whole.Identity();
  CheckMergeOut(out, all, identity.Hash(), opt.overwrite);
  const RunOptions run_options = RunOptionsFromJson(whole.run_options, ref->path + "/command.json");
  const std::vector<GateTerm> gate = whole.gate.empty() ? std::vector<GateTerm>{} : ParseGate(whole.gate);

  StagedDir dir(out);
  RunOutputOptions ro;
  ro.all_scans = whole.all_scans;
  ro.title = SweepTitle(whole.file, whole.shard);
  ro.command = SweepCommandLine(whole.file, opt.out, whole.shard);
  ro.zero_timings = whole.zero_timings;
  RunCollector col(&dir, ro, run_options);
  MergeResult res;
  std::map<std::string, std::string> owner;  // case file -> shard
  for (const ShardDir* s : shards) {
    for (const auto& [key, payload] : s->cases) {
      try {
        col.Restore(payload);
      } catch (const InputError& e) {
        throw InputError("merge: shard " + Quote(s->path) + ": case " + key + ": " + e.what() + "; nothing written");
      }
    }
    for (const FileEntry& f : s->files) {
      const auto [it, fresh] = owner.emplace(f.rel, s->path);
      if (!fresh)
        throw InputError("merge: shards " + Quote(it->second) + " and " + Quote(s->path) + " both hold '" + f.rel +
                         "'; nothing written");
      const std::string bytes = ReadFile(fs::path(s->path) / f.rel);
      if (bytes.size() != f.size || Hex64(HashBytes(bytes)) != f.hash)
        throw InputError("merge: shard " + Quote(s->path) + ": '" + f.rel +
                         "' changed since the shard was written (hash differs from shard/shard.json); nothing written");
      dir.Write(f.rel, bytes);
      ++res.files;
    }
    res.cases += static_cast<int64_t>(s->cases.size());
  }
  res.summary = col.Finish(SweepProvenance(whole, whole.shard), gate);
  // command.json: the shards' own, with the whole sweep's identity (the bytes `sweep` writes).
  ordered_json cmd = ordered_json::parse(ref->command_json);
  cmd["identity"] = identity.Hash();
  cmd["inputs"] = ordered_json::parse(whole.Json());
  dir.Write("command.json", cmd.dump(2) + "\n");
  // Replace the sweep outputs of --out (kept: shards/, slurm/).
  std::error_code ec;
  if (fs::exists(out, ec))
    for (const std::string& name : kSweepNames) {
      fs::remove_all(out / name, ec);
      if (ec) throw RuntimeFailure("cannot replace '" + (out / name).string() + "': " + ec.message());
    }
  dir.Commit();
  res.shards = static_cast<int>(shards.size());
  return res;
}

}  // namespace preflight
