// `preflight slurm sweep|dataset FILE --tasks N --out DIR …` (issue 20): writes a Slurm job array
// that runs the N shards of a sweep (or dataset) and a merge job that depends on it, as readable,
// editable sbatch scripts; with --submit hands them to sbatch; with --resume submits again only
// the shards that are not complete (sim/resume.h: a shard's folder exists only once it finished)
// and a new merge job.
//
// Layout of DIR:
//   slurm/sweep.sbatch (or dataset.sbatch)  the array: task i runs shard i/N into DIR/shards/i
//   slurm/merge.sbatch                      `preflight merge DIR/shards/* --out DIR`
//   slurm/logs/                             the jobs' stdout/stderr (%A_%a / %j)
//   slurm/jobs.json                         every submission: array and merge job ids, indices
//   shards/<i>/                             the shards (written by the tasks)
//
// Exit codes: 0 written (and submitted); 2 bad input, or --resume while tasks of the last array
// are still queued; 3 sbatch / scancel / squeue failed.
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "scenarios/merge.h"
#include "sim/error.h"
#include "sim/files.h"
#include "tools/cli_util.h"
#include "tools/command.h"

namespace preflight::cli {

// Defined in tools/cmd_run.cc: the identity inputs of `preflight sweep FILE ARGS --shard SHARD
// --for-merge`, ARGS parsed and checked as the sweep does. @throws InputError for bad arguments or files.
SweepInputs SweepShardInputs(const std::string& file, const std::vector<std::string>& args, const std::string& shard);
void CheckDatasetArgs(const std::string& file, const std::vector<std::string>& args);  // cmd_dataset.cc

namespace {
namespace fs = std::filesystem;

struct SlurmArgs {
  std::string kind;  // "sweep" or "dataset"
  std::string file;
  int tasks = 0;
  std::string out;
  std::string partition, time, mem;
  int cpus_per_task = 1;
  std::vector<std::string> sbatch_args;
  std::vector<std::string> passthrough;  // after --: the sweep's / dataset's own options
  bool submit = false;
  bool resume = false;
};

/// A word for a bash script: single-quoted unless it is plainly safe.
std::string Sh(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_./:=,+-@%") ==
                        std::string::npos)
    return w;
  std::string q = "'";
  for (char c : w) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string Absolute(const std::string& p) { return fs::absolute(fs::path(p)).lexically_normal().string(); }

std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw RuntimeFailure("cannot resolve /proc/self/exe: " + ec.message());
  return p.string();
}

void Check(const SlurmArgs& a) {
  if (a.tasks < 1 || a.tasks > 1000000)
    throw InputError("--tasks " + std::to_string(a.tasks) + " is out of range (valid: 1 .. 1000000; a cluster's "
                     "MaxArraySize, 1001 by default, bounds it further)");
  if (a.cpus_per_task < 1 || a.cpus_per_task > 64)
    throw InputError("--cpus-per-task " + std::to_string(a.cpus_per_task) + " is out of range (valid: 1 .. 64, the "
                     "sweep's --jobs range)");
  // sbatch's own formats (man sbatch), checked here so that a typo fails now, not in the queue.
  if (!a.time.empty() &&
      !std::regex_match(a.time, std::regex(R"(\d+|\d+:\d+|\d+:\d+:\d+|\d+-\d+|\d+-\d+:\d+|\d+-\d+:\d+:\d+)")))
    throw InputError("--time '" + a.time + "': not a Slurm time (valid: MIN, MIN:SEC, H:MIN:SEC, D-H, D-H:MIN, "
                     "D-H:MIN:SEC)");
  if (!a.mem.empty() && !std::regex_match(a.mem, std::regex(R"(\d+[KMGT]?)")))
    throw InputError("--mem '" + a.mem + "': not a Slurm memory size (valid: an integer with an optional K, M, G or T "
                     "suffix, megabytes by default)");
  if (!a.partition.empty() && !std::regex_match(a.partition, std::regex(R"([A-Za-z0-9_.\-]+(,[A-Za-z0-9_.\-]+)*)")))
    throw InputError("--partition '" + a.partition + "': not a partition name (valid: letters, digits, _ . -, "
                     "comma-separated)");
  for (const std::string& s : a.sbatch_args)
    if (s.empty() || s[0] != '-' || s.find_first_of("\n\r") != std::string::npos)
      throw InputError("--sbatch-arg '" + s + "': expected one sbatch option such as --account=A or --qos=Q (one "
                       "line, starting with -)");
  std::error_code ec;
  if (!fs::is_regular_file(a.file, ec))
    throw InputError("cannot read '" + a.file + "': no such file (valid: a sweep or scenario YAML)");
}

struct Scripts {
  std::string array, merge;  // text
  fs::path array_path, merge_path;
};

/// The common #SBATCH lines: partition, time, memory, the user's own.
std::string ResourceLines(const SlurmArgs& a) {
  std::string s;
  if (!a.partition.empty()) s += "#SBATCH --partition=" + a.partition + "\n";
  if (!a.time.empty()) s += "#SBATCH --time=" + a.time + "\n";
  if (!a.mem.empty()) s += "#SBATCH --mem=" + a.mem + "\n";
  for (const std::string& x : a.sbatch_args) s += "#SBATCH " + x + "\n";
  return s;
}

Scripts MakeScripts(const SlurmArgs& a, const std::string& exe, const std::string& file, const std::string& out) {
  const std::string n = std::to_string(a.tasks);
  const std::string name = "preflight-" + a.kind + "-" + fs::path(file).stem().string();
  const std::string logs = out + "/slurm/logs";
  std::string args;
  for (const std::string& x : a.passthrough) args += " " + Sh(x);
  const char* zero = std::getenv("PREFLIGHT_ZERO_TIMINGS");
  const bool zero_timings = zero && std::string(zero) == "1";
  std::string header = "# Written by `preflight slurm " + a.kind + "`; edit freely (modules, account, QOS: add\n"
                       "# #SBATCH lines or shell lines before the command). Every path is absolute: the folder " +
                       Sh(out) + "\n# must be on a filesystem every node sees, and the binary and its assets/ on "
                       "every node.\n";
  std::string env;
  if (zero_timings)
    env = "# Wall times written as 0 (PREFLIGHT_ZERO_TIMINGS=1 at generation), so outputs compare byte for byte.\n"
          "export PREFLIGHT_ZERO_TIMINGS=1\n";
  Scripts s;
  s.array_path = fs::path(out) / "slurm" / (a.kind + ".sbatch");
  s.merge_path = fs::path(out) / "slurm" / "merge.sbatch";
  const std::string task_cmd =
      a.kind == "sweep"
          ? Sh(exe) + " sweep " + Sh(file) + args + " --for-merge \\\n    --shard \"$SLURM_ARRAY_TASK_ID/" + n +
                "\" --out " + Sh(out) + "/shards/\"$SLURM_ARRAY_TASK_ID\" \\\n    --jobs \"${SLURM_CPUS_PER_TASK:-1}\""
          : Sh(exe) + " dataset " + Sh(file) + args + " \\\n    --shard \"$SLURM_ARRAY_TASK_ID/" + n + "\" --out " +
                Sh(out) + "/shards/\"$SLURM_ARRAY_TASK_ID\" \\\n    --jobs \"${SLURM_CPUS_PER_TASK:-1}\"";
  s.array = "#!/bin/bash\n" + header +
            "# Task i runs shard i/" + n + " into shards/i. Killed, timed out or preempted, a task leaves no\n"
            "# shards/i (only a staging folder the same command resumes): `preflight slurm " + a.kind +
            " … --resume`\n# submits the missing tasks again.\n"
            "#SBATCH --job-name=" + name + "\n"
            "#SBATCH --array=0-" + std::to_string(a.tasks - 1) + "\n"
            "#SBATCH --ntasks=1\n"
            "#SBATCH --cpus-per-task=" + std::to_string(a.cpus_per_task) + "\n" + ResourceLines(a) +
            "#SBATCH --output=" + logs + "/" + a.kind + "-%A_%a.out\n"
            "set -euo pipefail\n" + env + "mkdir -p " + Sh(out) + "/shards\n"
            "exec " + task_cmd + "\n";
  const std::string merge_cmd = a.kind == "sweep" ? Sh(exe) + " merge " + Sh(out) + "/shards/* --out " + Sh(out)
                                                  : Sh(exe) + " dataset merge " + Sh(out) + "/shards/* --out " + Sh(out);
  s.merge = "#!/bin/bash\n" + header +
            "# The merge of the " + n + " shards into " + Sh(out) + " (submitted with\n"
            "# --dependency=afterok:<array job>); it refuses, naming them, missing or foreign shards.\n"
            "#SBATCH --job-name=" + name + "-merge\n"
            "#SBATCH --ntasks=1\n"
            "#SBATCH --cpus-per-task=1\n" + ResourceLines(a) +
            "#SBATCH --output=" + logs + "/merge-%j.out\n"
            "set -euo pipefail\n" + env + "exec " + merge_cmd + "\n";
  return s;
}

/// Runs a command, returning its stdout; @throws RuntimeFailure (exit 3) when it fails.
std::string Run(const std::vector<std::string>& argv, int* status = nullptr) {
  std::string cmd;
  for (const std::string& w : argv) cmd += (cmd.empty() ? "" : " ") + Sh(w);
  cmd += " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw RuntimeFailure("cannot run '" + cmd + "'");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int rc = ::pclose(p);
  const int code = WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
  if (status) {
    *status = code;
    return out;
  }
  if (code != 0) throw RuntimeFailure("'" + cmd + "' failed (exit " + std::to_string(code) + "): " + out);
  return out;
}

/// The job id `sbatch --parsable` printed ("id" or "id;cluster").
std::string JobId(const std::string& out) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(R"((^|\n)(\d+)(;[^\n]*)?\s*$)")))
    throw RuntimeFailure("sbatch printed no job id: " + out);
  return m[2];
}

/// "1,3,5-7" from sorted indices.
std::string ArraySpec(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size();) {
    size_t j = i;
    while (j + 1 < v.size() && v[j + 1] == v[j] + 1) ++j;
    s += (s.empty() ? "" : ",") + std::to_string(v[i]) + (j > i ? "-" + std::to_string(v[j]) : "");
    i = j + 1;
  }
  return s;
}

int RunSlurm(const SlurmArgs& a) {
  Check(a);
  const std::string exe = SelfExe();
  const std::string file = Absolute(a.file);
  const std::string out = StagedDir::NormalizedOut(Absolute(a.out)).string();
  CheckOutFolder(out);
  // The sweep's arguments are checked now, with the sweep's own parser (a typo fails here).
  // (The sweep is read once; the shards' identities differ only in their shard.)
  std::vector<CommandIdentity> identities;
  if (a.kind == "sweep") {
    SweepInputs in = SweepShardInputs(file, a.passthrough, "0/" + std::to_string(a.tasks));
    for (int i = 0; i < a.tasks; ++i) {
      in.shard = std::to_string(i) + "/" + std::to_string(a.tasks);
      identities.push_back(in.Identity());
    }
  } else {
    CheckDatasetArgs(file, a.passthrough);  // issue 24 re-run: `-- --bogus` failed only on the cluster
  }
  const fs::path shards = fs::path(out) / "shards";
  std::error_code ec;
  const bool have_shards = fs::is_directory(shards, ec) && fs::directory_iterator(shards, ec) != fs::directory_iterator();
  if (have_shards && !a.resume)
    throw InputError("'" + shards.string() + "' already holds shards; continue them with --resume (the same "
                     "arguments), or use another --out");
  // Which tasks to (re)submit.
  std::vector<int> todo;
  std::vector<std::string> notes;
  for (int i = 0; i < a.tasks; ++i) {
    const std::string dir = (shards / std::to_string(i)).string();
    if (!a.resume) {
      todo.push_back(i);
      continue;
    }
    std::string why;
    bool complete;
    if (a.kind == "sweep") {
      complete = ShardComplete(dir, identities[i], &why);
    } else {
      // The dataset's identity is the dataset command's own: a finished shard is a folder whose
      // command.json names this shard (its staging folder has another name until it finished).
      complete = false;
      try {
        const auto j = nlohmann::json::parse(ReadFile(fs::path(dir) / "command.json"));
        complete = j.at("inputs").at("shard").get<std::string>() == std::to_string(i) + "/" + std::to_string(a.tasks);
        if (!complete) why = "command.json names another shard";
      } catch (const std::exception& e) {
        why = "no finished shard folder";
      }
    }
    if (!complete) {
      todo.push_back(i);
      notes.push_back("shard " + std::to_string(i) + ": " + why);
    }
  }
  const Scripts s = MakeScripts(a, exe, file, out);
  fs::create_directories(fs::path(out) / "slurm" / "logs", ec);
  if (ec) throw RuntimeFailure("cannot create '" + out + "/slurm/logs': " + ec.message());
  WriteFileAtomic(s.array_path, s.array);
  WriteFileAtomic(s.merge_path, s.merge);
  fs::permissions(s.array_path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add, ec);
  fs::permissions(s.merge_path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add, ec);
  PrintOut("wrote " + s.array_path.string() + " (array 0-" + std::to_string(a.tasks - 1) + ", " +
           std::to_string(a.cpus_per_task) + " CPU(s) per task)");
  PrintOut("wrote " + s.merge_path.string());
  for (const std::string& n : notes) PrintOut("to run again: " + n);
  const std::string spec = ArraySpec(todo);
  const fs::path jobs_path = fs::path(out) / "slurm" / "jobs.json";
  nlohmann::ordered_json jobs = nlohmann::ordered_json::array();
  if (fs::is_regular_file(jobs_path, ec)) {
    try {
      jobs = nlohmann::ordered_json::parse(ReadFile(jobs_path));
    } catch (const std::exception&) {
      throw InputError("'" + jobs_path.string() + "': not JSON (the job ids of earlier submissions); remove it");
    }
  }
  if (!a.submit) {
    if (todo.empty()) {
      PrintOut("all " + std::to_string(a.tasks) + " shards are complete; merge: sbatch " + Sh(s.merge_path.string()));
    } else {
      PrintOut("submit: id=$(sbatch --parsable --array=" + spec + " " + Sh(s.array_path.string()) +
               ") && sbatch --parsable --dependency=afterok:$id " + Sh(s.merge_path.string()));
    }
    return 0;
  }
  if (a.resume && jobs.is_array() && !jobs.empty()) {
    // The last array must be over (a task still queued would be submitted twice), and its merge
    // job, waiting on a dependency that failed, is cancelled.
    const auto& last = jobs.back();
    const std::string array_id = last.value("array", "");
    if (!array_id.empty()) {
      const std::string q = Run({"squeue", "-h", "-r", "-j", array_id, "-o", "%i %T"});
      if (q.find_first_not_of(" \n") != std::string::npos)
        throw InputError("array job " + array_id + " still has tasks queued or running (" + q.substr(0, 200) +
                         "); wait for them, or scancel " + array_id + ", then --resume");
    }
    const std::string merge_id = last.value("merge", "");
    if (!merge_id.empty()) {
      int rc = 0;
      Run({"scancel", merge_id}, &rc);  // a finished job: nothing to cancel
    }
  }
  nlohmann::ordered_json rec;
  std::string array_id;
  if (!todo.empty()) {
    array_id = JobId(Run({"sbatch", "--parsable", "--array=" + spec, s.array_path.string()}));
    PrintOut("submitted array job " + array_id + " (tasks " + spec + ")");
    rec["array"] = array_id;
    rec["tasks"] = spec;
  }
  std::vector<std::string> merge_cmd = {"sbatch", "--parsable"};
  if (!array_id.empty()) merge_cmd.push_back("--dependency=afterok:" + array_id);
  merge_cmd.push_back(s.merge_path.string());
  const std::string merge_id = JobId(Run(merge_cmd));
  PrintOut("submitted merge job " + merge_id + (array_id.empty() ? "" : " (after array job " + array_id + " succeeds)"));
  rec["merge"] = merge_id;
  jobs.push_back(rec);
  WriteFileAtomic(jobs_path, jobs.dump(2) + "\n");
  return 0;
}

void SetupSlurm(CLI::App& root, int* exit_code) {
  CLI::App* slurm = root.add_subcommand(
      "slurm", "Run a sweep or a dataset as a Slurm job array with a merge job: write the sbatch scripts, "
               "optionally submit them, resume the shards that did not finish");
  slurm->require_subcommand(1);
  for (const char* kind : {"sweep", "dataset"}) {
    auto a = std::make_shared<SlurmArgs>();
    a->kind = kind;
    CLI::App* cmd = slurm->add_subcommand(
        kind, std::string("Job array of `preflight ") + kind + " FILE --shard i/N` + `preflight " +
                  (std::string(kind) == "sweep" ? "merge" : "dataset merge") +
                  "`; options after -- go to each task's " + kind);
    cmd->add_option("FILE", a->file, std::string(kind) == "sweep" ? "Sweep or scenario YAML" : "Scenario or sweep YAML")
        ->required();
    cmd->add_option("ARGS", a->passthrough, std::string("After --: the ") + kind + "'s own options (e.g. --count N)");
    cmd->add_option("--tasks", a->tasks, "Array tasks = shards N")->required();
    cmd->add_option("--out", a->out, "Output folder: DIR/slurm/ scripts and logs, DIR/shards/<i>, the merge in DIR")
        ->required();
    cmd->add_option("--partition", a->partition, "sbatch --partition");
    cmd->add_option("--time", a->time, "sbatch --time of each task and of the merge (e.g. 2:00:00)");
    cmd->add_option("--cpus-per-task", a->cpus_per_task, "CPUs per task, = the task's --jobs (default 1)");
    cmd->add_option("--mem", a->mem, "sbatch --mem per task (e.g. 4G)");
    cmd->add_option("--sbatch-arg", a->sbatch_args,
                    "One more #SBATCH line for both scripts, e.g. --sbatch-arg=--account=A (repeatable)")
        ->allow_extra_args(false);
    cmd->add_flag("--submit", a->submit, "Submit with sbatch --parsable and print the job ids");
    cmd->add_flag("--resume", a->resume,
                  "Submit again only the shards that are not complete, and a new merge job (same arguments)");
    cmd->callback([a, exit_code] { *exit_code = RunSlurm(*a); });
  }
}

}  // namespace

PREFLIGHT_COMMAND(60, "slurm", SetupSlurm);

}  // namespace preflight::cli
