#include "sim/files.h"

#include <cctype>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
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
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path.string() + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

StagedDir::StagedDir(fs::path final_dir) : final_dir_(std::move(final_dir)) {
  std::error_code ec;
  // An output folder replaces files it writes into: never the filesystem root (issue 24).
  const fs::path abs = fs::absolute(final_dir_, ec).lexically_normal();
  if (!ec && (abs == abs.root_path() || abs.relative_path().empty()))
    throw InputError("output folder '" + final_dir_.string() +
                     "' is the filesystem root (valid: a folder of its own, e.g. out/run)");
  fs::path parent = final_dir_.has_parent_path() ? final_dir_.parent_path() : fs::path(".");
  if (final_dir_.filename().empty()) parent = final_dir_.parent_path().parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw InputError("cannot create output folder '" + final_dir_.string() + "': " + ec.message());
  if (fs::exists(final_dir_) && !fs::is_directory(final_dir_)) {
    throw InputError("output path '" + final_dir_.string() + "' exists and is not a folder");
  }
  staging_ = parent / ("." + final_dir_.filename().string() + ".staging-" + UniqueSuffix());
  fs::create_directories(staging_, ec);
  if (ec) throw InputError("cannot create output folder '" + final_dir_.string() + "': " + ec.message());
}

StagedDir::~StagedDir() {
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

std::string SafePathComponent(std::string s) {
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) c = '_';
  if (s.empty() || s.find_first_not_of('.') == std::string::npos) s = "_" + s;
  return s;
}

}  // namespace preflight
