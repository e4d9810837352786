#pragma once
/// @file Case records (SPEC §7, issue 3): one self-contained JSON per sample — the fully resolved
/// world (no distributions left), the derived seed, the sample index, the source files and their
/// hashes, the preflight and dependency versions. A case is the unit later stages render, scan,
/// inspect, score and replay.
///
/// Format: nlohmann ordered_json dumped with 2-space indentation and a trailing newline; keys in
/// the schema's order; doubles written in their shortest round-trip form, so
/// CaseFromJson(CaseToJson(c)) == c exactly.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "scenarios/scenario.h"

namespace preflight {

/// The format tag written as "format".
inline constexpr const char* kCaseFormat = "preflight-case/1";

struct CaseRecord {
  std::string format = kCaseFormat;
  std::string preflight_version;                                   ///< sim/version.h
  std::vector<std::pair<std::string, std::string>> dependencies;  ///< (name, version)
  std::vector<SourceFile> sources;  ///< scenario, sweep, model, catalog files with hashes
  std::string source_hash;          ///< Hex64 of HashBytes over the sources' hashes, in order
  uint64_t sweep_seed = 0;          ///< the sweep's (or plain scenario's) seed
  int64_t sample_index = 0;         ///< k
  uint64_t seed = 0;                ///< DeriveSeed(sweep_seed, k): the seed Resolve() used
  std::vector<SampledValue> sweep_point;  ///< grid axes of this sample: key path -> value
  std::vector<SampledValue> sampled;      ///< every distribution drawn: key path -> value
  ResolvedWorld world;

  bool operator==(const CaseRecord& o) const;
};

/// The JSON text of a case (stable formatting, trailing newline).
std::string CaseToJson(const CaseRecord& c);

/// Parses a case JSON. Strict: every key is required (except absent optional locations), unknown
/// keys and wrong types are errors, item states are validated with MakeItemState.
/// @throws InputError "file: key.path: problem".
CaseRecord CaseFromJson(const std::string& text, const std::string& file_name);

/// Reads and parses a case file. @throws InputError (also for a missing file).
CaseRecord LoadCase(const std::string& path);

/// Combined hash of source files: Hex64(HashBytes(hash1 + hash2 + ...)).
std::string CombinedSourceHash(const std::vector<SourceFile>& sources);

/// The sources as a case records them: each by its file name, with its hash — not the path as
/// typed, so the same file reached by two paths gives the same case bytes (issue 24).
std::vector<SourceFile> RecordedSources(std::vector<SourceFile> sources);

/// Hex64 hash of the case JSON: the identity of the world recorded in every output.
std::string CaseHash(const CaseRecord& c);

/// A case record for a loaded scenario resolved with `seed` (sample 0), with provenance
/// (version, dependencies, sources).
CaseRecord CaseFromSpec(const ScenarioSpec& spec, uint64_t seed);

/// The CASE_OR_SCENARIO argument of `render`, `scan`, `run` and `reproduce`: a case JSON
/// (`.json`, used as is) or a scenario YAML resolved with `seed` (default: the scenario's own).
/// @throws InputError for a missing file, a malformed scenario/case, or a seed given with a case file.
CaseRecord LoadCaseOrScenario(const std::string& path, std::optional<uint64_t> seed = std::nullopt);

}  // namespace preflight
