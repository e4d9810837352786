#include "sim/files.h"

#include <cctype>
#include <signal.h>
#include <unistd.h>

#include <algorithm>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <fstream>
#include <sstream>

#include "sim/error.h"
#include "sim/rng.h"

namespace preflight {
namespace fs = std::filesystem;

std::string JoinChoices(const std::initializer_list<std::string>& choices) {
  std::string out;
  for (const auto& c : choices) {
    if (!out.empty()) out += ", ";
    out += c;
  }
  return out;
}

static std::string UniqueSuffix() {
  static std::atomic<uint64_t> counter{0};  // thread-safe: writers may run concurrently
  return std::to_string(::getpid()) + "-" + std::to_string(++counter);
}

void WriteFileAtomic(const fs::path& path, std::string_view contents) {
  std::error_code ec;
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw InputError("cannot write '" + path.string() + "': " + ec.message());
  const fs::path tmp = parent / ("." + path.filename().string() + ".tmp-" + UniqueSuffix());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) {
      throw InputError("cannot write '" + path.string() + "': " + std::strerror(errno));
    }
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      fs::remove(tmp, ec);
      throw InputError("cannot write '" + path.string() + "': write failed");
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw InputError("cannot write '" + path.string() + "': " + ec.message());
  }
}

std::string ReadFile(const fs::path& path) {
  // Only regular files: a FIFO would block forever, a folder reads as nothing (issue 24).
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    const char* what = fs::is_directory(st) ? "a folder" : fs::is_fifo(st) ? "a FIFO" : fs::is_socket(st) ? "a socket"
                       : fs::is_character_file(st) || fs::is_block_file(st) ? "a device" : "not a regular file";
    throw InputError("cannot read '" + path.string() + "': it is " + what + " (valid: a regular file)");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path.string() + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Why `abs` (absolute, normal) may not be an output folder, or "" when it may: an output folder
// may be replaced whole (--overwrite), so never the filesystem root, a top-level folder (/tmp,
// /usr, /home), the home folder, or the current folder or one of its parents.
static std::string NotAnOutputFolder(const fs::path& abs) {
  std::error_code ec;
  if (abs == abs.root_path() || abs.relative_path().empty()) return "the filesystem root";
  const fs::path cwd = fs::weakly_canonical(fs::current_path(ec), ec).lexically_normal();
  if (!cwd.empty()) {
    const fs::path rel = cwd.lexically_relative(abs);
    if (!rel.empty() && *rel.begin() != "..") return "the current folder or one of its parents";
  }
  const char* home = std::getenv("HOME");
  if (home && *home && fs::path(home).lexically_normal() == abs) return "the home folder";
  if (std::distance(abs.relative_path().begin(), abs.relative_path().end()) == 1) return "a top-level folder";
  return "";
}

fs::path StagedDir::NormalizedOut(const fs::path& out) {
  fs::path p = out.lexically_normal();
  while (!p.empty() && p.filename().empty() && p != p.root_path()) p = p.parent_path();
  if (p.empty()) throw InputError("--out: an output folder is required (valid: a folder of its own, e.g. out/run)");
  std::error_code ec;
  const fs::path abs = fs::absolute(p, ec).lexically_normal();
  // As typed and with symbolic links resolved: `--out link` where link -> / (or -> the current
  // folder) writes where the link points (issue 24 re-run).
  const fs::path real = fs::weakly_canonical(abs, ec).lexically_normal();
  std::string why = NotAnOutputFolder(abs);
  if (why.empty() && !real.empty() && real != abs) {
    why = NotAnOutputFolder(real);
    if (!why.empty()) why = "a symbolic link to " + why + " ('" + real.string() + "')";
  }
  if (!why.empty())
    throw InputError("output folder '" + out.string() + "' is " + why +
                     (why == "the filesystem root" ? " (valid: a folder of its own, e.g. out/run)"
                                                   : " (valid: a folder of its own, e.g. out/run or /tmp/run)"));
  return p;
}

void CheckOutHoldsNoInput(const fs::path& out, const std::vector<std::string>& inputs) {
  std::error_code ec;
  const fs::path o = fs::weakly_canonical(fs::absolute(out, ec), ec).lexically_normal();
  if (ec || o.empty()) return;
  for (const std::string& in : inputs) {
    if (in.empty() || !fs::exists(in, ec)) continue;
    const fs::path i = fs::weakly_canonical(fs::absolute(in, ec), ec).lexically_normal();
    const fs::path rel = i.lexically_relative(o);
    if (ec || rel.empty() || *rel.begin() == "..") continue;
    throw InputError("output folder '" + out.string() + "' holds the input '" + in +
                     "' (an output folder is replaced whole; valid: a folder that does not hold the input, e.g. "
                     "out/run)");
  }
}

fs::path StagedDir::StagingPath(const fs::path& final_dir) {
  const fs::path parent = final_dir.has_parent_path() ? final_dir.parent_path() : fs::path(".");
  return parent / ("." + final_dir.filename().string() + ".staging-" + UniqueSuffix());
}

std::vector<std::pair<fs::path, long>> StagedDir::StagingFolders(const fs::path& final_dir) {
  return Folders(final_dir, ".staging-");
}

std::vector<std::pair<fs::path, long>> StagedDir::Folders(const fs::path& final_dir, const std::string& kind) {
  std::vector<std::pair<fs::path, long>> out;
  const fs::path parent = final_dir.has_parent_path() ? final_dir.parent_path() : fs::path(".");
  const std::string prefix = "." + final_dir.filename().string() + kind;
  std::error_code ec;
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // PID-N
    const size_t dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos || rest.find_first_not_of("0123456789-") != std::string::npos) continue;
    out.emplace_back(it->path(), std::stol(rest.substr(0, dash)));
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool StagedDir::ProcessAlive(long pid) {
  if (pid == static_cast<long>(::getpid())) return true;
  if (pid <= 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  if (stat) {
    // "pid (comm) S …": a PID reused by another program is not a preflight writing this folder,
    // and a killed one not yet reaped (zombie, state Z or X) writes nothing any more.
    std::string line;
    std::getline(stat, line);
    const size_t open = line.find('('), close = line.rfind(')');
    if (open == std::string::npos || close == std::string::npos || close + 2 >= line.size()) return false;
    const std::string name = line.substr(open + 1, close - open - 1);
    const char state = line[close + 2];
    return name.rfind("preflight", 0) == 0 && state != 'Z' && state != 'X';
  }
  std::error_code ec;
  if (fs::exists("/proc/self", ec)) return false;  // /proc is mounted and has no such process
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH;
}

static void PrepareParent(const fs::path& final_dir) {
  std::error_code ec;
  const fs::path parent = final_dir.has_parent_path() ? final_dir.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  if (ec) throw InputError("cannot create output folder '" + final_dir.string() + "': " + ec.message());
  if (fs::exists(final_dir) && !fs::is_directory(final_dir)) {
    throw InputError("output path '" + final_dir.string() + "' exists and is not a folder");
  }
}

// Interrupted runs leave their staging folder behind (issue 24): those of dead processes are removed.
// So are the `.<out>.old-PID-N` folders a replacement killed half way left (CommitReplacing).
static void RemoveStaleStaging(const fs::path& final_dir, const fs::path& keep) {
  for (const char* kind : {".staging-", ".old-"})
    for (const auto& [path, pid] : StagedDir::Folders(final_dir, kind)) {
      if (path == keep || StagedDir::ProcessAlive(pid)) continue;
      std::error_code ec;
      fs::remove_all(path, ec);
    }
}

StagedDir::StagedDir(fs::path final_dir) : final_dir_(NormalizedOut(final_dir)) {
  PrepareParent(final_dir_);
  staging_ = StagingPath(final_dir_);
  RemoveStaleStaging(final_dir_, staging_);
  std::error_code ec;
  fs::create_directories(staging_, ec);
  if (ec) throw InputError("cannot create output folder '" + final_dir_.string() + "': " + ec.message());
}

StagedDir::StagedDir(fs::path final_dir, fs::path staging)
    : final_dir_(NormalizedOut(final_dir)), staging_(std::move(staging)) {
  PrepareParent(final_dir_);
  RemoveStaleStaging(final_dir_, staging_);
  std::error_code ec;
  fs::create_directories(staging_, ec);
  if (ec) throw InputError("cannot create output folder '" + final_dir_.string() + "': " + ec.message());
}

StagedDir::~StagedDir() {
  if (keep_ && !committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

fs::path StagedDir::Path(const fs::path& relative) const {
  const fs::path p = staging_ / relative;
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  return p;
}

void StagedDir::Write(const fs::path& relative, std::string_view contents) const {
  WriteFileAtomic(Path(relative), contents);
}

void StagedDir::Commit() {
  std::error_code ec;
  // Fast path: a new output folder is the staging folder renamed (one atomic rename, whatever
  // the number of files, e.g. 10 000 case records).
  if (!fs::exists(final_dir_, ec)) {
    fs::rename(staging_, final_dir_, ec);
    if (!ec) {
      committed_ = true;
      return;
    }
    ec.clear();
  }
  fs::create_directories(final_dir_, ec);
  if (ec) throw InputError("cannot create output folder '" + final_dir_.string() + "': " + ec.message());
  for (auto it = fs::recursive_directory_iterator(staging_); it != fs::recursive_directory_iterator(); ++it) {
    if (it->is_directory()) continue;
    const fs::path rel = fs::relative(it->path(), staging_);
    const fs::path dst = final_dir_ / rel;
    fs::create_directories(dst.parent_path(), ec);
    fs::rename(it->path(), dst, ec);
    if (ec) throw InputError("cannot write '" + dst.string() + "': " + ec.message());
  }
  committed_ = true;
}

void StagedDir::CommitReplacing() {
  std::error_code ec;
  if (fs::exists(final_dir_, ec)) {
    // The old folder is moved aside first, so a reader sees the old or the new one whole.
    const fs::path parent = final_dir_.has_parent_path() ? final_dir_.parent_path() : fs::path(".");
    const fs::path old = parent / ("." + final_dir_.filename().string() + ".old-" + UniqueSuffix());
    fs::rename(final_dir_, old, ec);
    if (ec) throw InputError("cannot replace output folder '" + final_dir_.string() + "': " + ec.message());
    fs::rename(staging_, final_dir_, ec);
    if (ec) {
      std::error_code ec2;
      fs::rename(old, final_dir_, ec2);
      throw InputError("cannot replace output folder '" + final_dir_.string() + "': " + ec.message());
    }
    fs::remove_all(old, ec);
    committed_ = true;
    return;
  }
  fs::rename(staging_, final_dir_, ec);
  if (ec) throw InputError("cannot create output folder '" + final_dir_.string() + "': " + ec.message());
  committed_ = true;
}

std::string SafePathComponent(std::string s) {
  const std::string id = s;
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  if (s.empty() || s.find_first_not_of('.') == std::string::npos) s = "_" + s;
  // A file name holds 255 bytes and a failure record joins three ids (case__checkpoint__item):
  // a long id keeps its start and gets the hash of the whole id (issue 24 re-run: a 300-character
  // target id failed with "File name too long" after the whole scan).
  if (s.size() > kMaxPathComponent) s = s.substr(0, kMaxPathComponent - 17) + "~" + Hex64(HashBytes(id));
  return s;
}

}  // namespace preflight
