#pragma once
/// @file The CASE_OR_SCENARIO argument shared by `render`, `scan`, `run` and `reproduce`.

#include <cstdint>
#include <optional>
#include <string>

#include "scenarios/case_record.h"
#include "scenarios/scenario.h"

namespace preflight::cli {

/// A case JSON (`.json`, used as is) or a scenario YAML resolved with `seed` (default: the
/// scenario's own seed) into a case record with provenance (version, dependencies, sources).
/// @throws InputError for a missing file, a malformed scenario/case, or a --seed given with a
/// case file.
CaseRecord LoadCaseOrScenario(const std::string& path, std::optional<uint64_t> seed = std::nullopt);

/// A case record for a loaded scenario resolved with `seed` (sample 0), with provenance.
CaseRecord CaseFromSpec(const ScenarioSpec& spec, uint64_t seed);

/// Hex64 hash of the case JSON: the identity of the world recorded in every output.
std::string CaseHash(const CaseRecord& c);

}  // namespace preflight::cli
