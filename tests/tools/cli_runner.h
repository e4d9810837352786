#pragma once
// Runs the built `preflight` binary for CLI tests (tests/tools/*_test.cc).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include "sim/files.h"

namespace preflight::testing_cli {

struct CliRun {
  int code = -1;  ///< exit code (-1: did not exit normally)
  std::string out, err;
};

/// Runs `preflight ARGS`; stdout and stderr captured separately. `tag` keeps the stderr files
/// of concurrently running test programs apart.
inline CliRun Preflight(const std::string& args, const std::string& tag = "cli") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("preflight_" + tag + "_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string err_file = (dir / "stderr.txt").string();
  const std::string cmd = std::string(PREFLIGHT_BINARY_DIR) + "/tools/preflight " + args + " 2>" + err_file;
  CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = ReadFile(err_file);
  return r;
}

/// A fresh (removed) temporary folder path for test outputs.
inline std::filesystem::path TempDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("preflight_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

inline size_t Lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace preflight::testing_cli
