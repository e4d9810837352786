#pragma once
/// @file Atomic output files (non-negotiable 4: no half-written outputs).

#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace preflight {

/// Writes `contents` to `path` through a temporary file in the same directory, then renames it
/// into place, so a reader sees either the old file or the complete new one. Creates missing
/// parent directories. @throws InputError naming the path when it cannot be written.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view contents);

/// An id (case, scan target, checkpoint, item) as one path component of an output folder:
/// characters other than [A-Za-z0-9._-] become '_', and a name of dots only (or empty) gets a
/// leading '_', so no id can climb out of the folder ("..", issue 24). A name longer than
/// kMaxPathComponent keeps its first 63 characters and ends in '~' and the Hex64 hash of the id.
std::string SafePathComponent(std::string name);
inline constexpr size_t kMaxPathComponent = 80;

/// Refuses an output folder that is, or holds, one of the command's `inputs` (issue 24 re-run:
/// `sample dir/in.yaml --out dir --overwrite` replaced dir whole and deleted the input with
/// everything beside it). Paths are compared with symbolic links resolved; missing inputs are
/// skipped (their own error comes later). @throws InputError naming the folder and the input.
void CheckOutHoldsNoInput(const std::filesystem::path& out, const std::vector<std::string>& inputs);

/// Reads a whole file. @throws InputError "cannot read 'path': reason".
std::string ReadFile(const std::filesystem::path& path);

/// An output folder filled atomically: files are written into a hidden staging folder beside
/// `final_dir` and moved into `final_dir` by Commit(). If the object dies without Commit()
/// (an exception on the way), the staging folder is removed and `final_dir` is untouched.
class StagedDir {
 public:
  /// @throws InputError when the staging folder cannot be created (names the path).
  /// Removes the stale staging folders of `final_dir` left by dead processes (issue 24).
  explicit StagedDir(std::filesystem::path final_dir);
  /// Uses `staging` (an existing folder named StagingPath(final_dir) of this process, e.g. the
  /// adopted staging of a killed run, sim/resume.h) instead of a new one.
  StagedDir(std::filesystem::path final_dir, std::filesystem::path staging);
  ~StagedDir();
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;

  /// Path inside the staging folder for `relative` (parent folders are created).
  std::filesystem::path Path(const std::filesystem::path& relative) const;
  /// Writes a file into the staging folder.
  void Write(const std::filesystem::path& relative, std::string_view contents) const;
  /// Moves every staged file into final_dir (each by rename, replacing older files).
  void Commit();
  /// Replaces final_dir whole by the staging folder: what was in final_dir before is gone.
  void CommitReplacing();
  /// Leaves the staging folder in place when the object dies without Commit() (a resumable run
  /// stopped by an exception keeps its finished cases for the same command, sim/resume.h).
  void Keep() { keep_ = true; }

  const std::filesystem::path& final_dir() const { return final_dir_; }
  const std::filesystem::path& staging() const { return staging_; }

  /// `out` without trailing separators ("out/" -> "out"). @throws InputError for the root.
  static std::filesystem::path NormalizedOut(const std::filesystem::path& out);
  /// A new staging path of this process for `final_dir`: `.<name>.staging-PID-N` beside it.
  static std::filesystem::path StagingPath(const std::filesystem::path& final_dir);
  /// The staging folders of `final_dir` that exist beside it, with the PID in their name.
  static std::vector<std::pair<std::filesystem::path, long>> StagingFolders(const std::filesystem::path& final_dir);
  /// The folders `.<name><kind>PID-N` beside `final_dir` (kind ".staging-" or ".old-"), with the PID.
  static std::vector<std::pair<std::filesystem::path, long>> Folders(const std::filesystem::path& final_dir,
                                                                     const std::string& kind);
  /// Whether `pid` is this process or a running preflight process (not a dead one's PID).
  static bool ProcessAlive(long pid);

 private:
  std::filesystem::path final_dir_;
  std::filesystem::path staging_;
  bool committed_ = false;
  bool keep_ = false;
};

}  // namespace preflight
