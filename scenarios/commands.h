#pragma once
/// @file The work behind `preflight validate | sample | explain` (tools/cmd_scenarios.cc is a
/// thin CLI11 wrapper), callable from tests.

#include <cstdint>
#include <optional>
#include <string>

#include "scenarios/case_record.h"

namespace preflight {

/// Validates a scenario or sweep file and returns the one-line summary, e.g.
/// "ok: x.yaml: scenario, sections: aircraft, items, robot; 3 distributions; 1 sample".
/// @throws InputError with file:line:column, key path, bad value and what is valid.
std::string ValidateFile(const std::string& path);

struct SampleOptions {
  std::string file;
  std::optional<int64_t> count;  ///< overrides the sweep's `samples:` (plain scenario: default 1)
  std::string shard = "0/1";     ///< "i/n": the samples k with k ≡ i (mod n)
  int jobs = 1;                  ///< threads; the output bytes do not depend on it
  std::string out_dir;
  /// Replace an out_dir written by another command whole (default: refused, sim/resume.h).
  bool overwrite = false;
  /// Run even when the estimated output does not fit on the disk.
  bool force = false;
};

struct SampleReport {
  int64_t total = 0;    ///< samples in the whole sweep
  int64_t written = 0;  ///< cases written by this shard
  std::string summary;  ///< one line
};

/// Writes DIR/case-NNNNNN.json for every sample of the shard, DIR/index.json (cases with
/// their seeds and hashes) and DIR/command.json, all through a ResumableDir (sim/resume.h):
/// nothing is visible until the end; killed, the same command resumes from the finished cases.
/// @throws InputError for bad input (file, --count, --shard, --jobs, output folder).
SampleReport SampleToDir(const SampleOptions& options);

/// File name of sample k: "case-000042.json" (at least 6 digits).
std::string CaseFileName(int64_t k);

/// A readable summary of a case: what is irregular (non-nominal item states, skin defects), the
/// robot's believed vs. true pose per station, lighting, camera effects, scanner, sampled values.
std::string ExplainCase(const CaseRecord& c);

}  // namespace preflight
