#pragma once
/// @file Resumable output folders (issue 24): the one mechanism by which a killed `sweep` or
/// `sample` (and the future `dataset`) continues from its finished cases when the same command
/// is run again.
///
/// A resumable command writes into a staging folder `.<out>.staging-PID-N` beside `--out`
/// (sim/files.h StagedDir) that holds, besides the outputs:
///   command.json            the command's identity (kept in the final output)
///   .journal/log-*          one record per finished case, appended after the case's files:
///                           its key, the hash and size of every file it wrote, and an opaque
///                           payload (what the command needs to assemble its totals without
///                           running the case again); each record carries its own hash.
/// Run again with the same identity, the command adopts the staging of a dead process (its PID
/// is not running preflight), keeps the cases whose files still match their hashes, deletes
/// everything else in it (a case half written when the process died), and runs only the rest.
/// Commit() drops the journal and replaces `--out` whole. An existing `--out` written by another
/// command (another identity, or no command.json) is refused unless `overwrite`.
/// Stopped by an exception (exit 3: the disk check, out of memory, a failing case) after a case
/// finished, the staging folder is kept as a kill leaves it, so the same command resumes the
/// finished cases; with no finished case it is removed (nothing to resume).

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "sim/files.h"

namespace preflight {

/// What makes a command's outputs: the command name and a canonical text of its inputs and
/// options (input paths as given, content hashes, seeds, counts, options that change bytes;
/// never --jobs or --timings). The preflight version is added by Hash().
struct CommandIdentity {
  std::string command;  ///< "sweep", "sample"
  std::string inputs;   ///< canonical JSON object text
  /// Hex64 of command, version and inputs.
  std::string Hash() const;
};

/// A staging folder that survives a kill and is resumed by the same command.
class ResumableDir {
 public:
  /// Prepares `out` for `identity`. Refuses (InputError, nothing touched) an existing non-empty
  /// `out` whose command.json is not this identity unless `overwrite`, and an `out` another live
  /// preflight process is writing. Removes the stale staging folders of `out` left by dead
  /// processes, adopting the one of this identity (its verified cases are finished()).
  /// @throws InputError naming the folder and what to do.
  ResumableDir(const std::filesystem::path& out, CommandIdentity identity, bool overwrite);
  ~ResumableDir();
  ResumableDir(const ResumableDir&) = delete;
  ResumableDir& operator=(const ResumableDir&) = delete;

  /// The staging folder the command writes into (for writers that take a StagedDir).
  StagedDir& dir() { return *dir_; }
  /// Cases adopted from a killed run, verified: key -> payload.
  const std::map<std::string, std::string>& finished() const { return finished_; }
  /// Files of the adopted cases (relative path -> size in bytes), for estimates.
  uint64_t finished_bytes() const { return finished_bytes_; }

  /// Records case `key` as finished: `files` (relative to the output folder, already written
  /// into the staging folder; a hash may be given, else the file is read back) and `payload`.
  /// Thread-safe. Returns the total size of the case's files in bytes.
  uint64_t FinishCase(const std::string& key, const std::vector<std::pair<std::string, std::string>>& files,
                      const std::string& payload);

  /// Drops the journal and replaces `out` whole with the staging folder (one rename when `out`
  /// does not exist). @throws InputError when `out` cannot be replaced.
  void Commit();

  /// Where the staging folder of a live process would be, for messages.
  const std::filesystem::path& out() const { return out_; }

 private:
  std::filesystem::path out_;
  CommandIdentity identity_;
  std::unique_ptr<StagedDir> dir_;
  std::unique_ptr<std::ofstream> journal_;
  std::filesystem::path journal_path_;
  std::map<std::string, std::string> finished_;
  uint64_t finished_bytes_ = 0;
  bool committed_ = false;
  std::mutex mutex_;
};

/// Progress of a long run (issue 24): after the first finished case, the disk the rest needs,
/// refused (RuntimeFailure, exit 3) when the free space of the output's disk cannot hold it
/// unless `force`; after 2 s, when the rest takes 10 s or more, an estimate of its time and disk;
/// then a line with the rate and the ETA every 5 s.
/// Lines go to `print` (default: stderr, never stdout, which may be machine-read).
class ProgressMeter {
 public:
  /// `what`: "sweep", "sample"; `total`: cases of this run; `done`: of those, finished before
  /// (resumed); `out`: the output folder (its disk is checked).
  ProgressMeter(std::string what, int64_t total, int64_t done, std::filesystem::path out, bool force);
  /// One case finished with `bytes` of output. Thread-safe.
  /// @throws RuntimeFailure after the first case when the rest cannot fit on the disk.
  void Done(uint64_t bytes);
  /// Where lines go (tests).
  void set_print(std::function<void(const std::string&)> print) { print_ = std::move(print); }
  /// The disk check: `cases_left` cases of `bytes_per_case` on a disk with `free_bytes` free.
  /// @throws RuntimeFailure "WHAT: the N cases left need about …" unless `force` (then a line
  /// to `print`); `note` ends the message. `sample` calls it before its per-case arrays (10^8
  /// cases: 2.6 GB and 39 s before the check after the first case, issue 24 re-run).
  static void DiskCheck(const std::string& what, double bytes_per_case, int64_t cases_left,
                        const std::filesystem::path& out, double free_bytes, bool force,
                        const std::function<void(const std::string&)>& print, const std::string& note = "");
  /// Free bytes of the disk `out` is (to be) on; a huge number when unknown.
  static double FreeBytes(const std::filesystem::path& out);
  /// Free bytes for the output (tests may pretend a small disk).
  void set_free_bytes(std::function<uint64_t()> free_bytes) { free_bytes_ = std::move(free_bytes); }

 private:
  std::string what_;
  int64_t total_, done_, resumed_, run_ = 0;
  std::filesystem::path out_;
  bool force_;
  bool estimated_ = false;
  uint64_t bytes_ = 0;
  double start_s_, last_s_;
  std::function<void(const std::string&)> print_;
  std::function<uint64_t()> free_bytes_;
  std::mutex mutex_;
};

/// "1.2 GB", "340 kB" (powers of 1000).
std::string HumanBytes(double bytes);
/// "2 h 05 min", "3 min 20 s", "4.2 s".
std::string HumanSeconds(double seconds);

/// Hex64 hash of a file's bytes. @throws InputError when it cannot be read.
std::string HashFile(const std::filesystem::path& path);

}  // namespace preflight
