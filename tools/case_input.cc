#include "tools/case_input.h"

#include <filesystem>

#include "scenarios/scenario.h"
#include "sim/error.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight::cli {

CaseRecord LoadCaseOrScenario(const std::string& path, std::optional<uint64_t> seed) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError("cannot read '" + path +
                     "': no such file or not a regular file (valid: a scenario .yaml or a case .json)");
  if (fs::path(path).extension() == ".json") {
    if (seed)
      throw InputError("--seed " + std::to_string(*seed) + " applies to scenario files only; the case '" + path +
                       "' is used with its own seed");
    return LoadCase(path);
  }
  const ScenarioSpec spec = LoadScenario(path);
  return CaseFromSpec(spec, seed ? *seed : spec.seed);
}

CaseRecord CaseFromSpec(const ScenarioSpec& spec, uint64_t seed) {
  CaseRecord c;
  c.preflight_version = VersionString();
  c.dependencies = DependencyVersions();
  c.sources = spec.sources;
  c.source_hash = CombinedSourceHash(spec.sources);
  c.sweep_seed = c.seed = seed;
  c.sample_index = 0;
  c.world = Resolve(spec, c.seed, &c.sampled);
  return c;
}

std::string CaseHash(const CaseRecord& c) { return Hex64(HashBytes(CaseToJson(c))); }

}  // namespace preflight::cli
