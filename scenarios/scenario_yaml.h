#pragma once
/// @file Internal (scenarios/*.cc only): the YAML side of the scenario loader, shared with the
/// sweep loader. Includes yaml-cpp, so it must not be included from public headers.

#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "scenarios/scenario.h"

namespace preflight::scenario_yaml {

/// A key path whose value came from another file (a sweep's grid/random axis).
struct OverrideSource {
  std::string path;  ///< key path, e.g. "camera.bias"
  std::string file;  ///< file the value node came from
};

/// "file:line:col: " (1-based) or "file: " when the mark is unknown.
std::string Where(const std::string& file, const YAML::Mark& mark);

/// Parses YAML text. @throws InputError "file:line:col: malformed YAML: ..." on a syntax error.
YAML::Node LoadYaml(const std::string& text, const std::string& file);

/// Validates a parsed scenario document. `file` names the scenario in messages; values at key
/// paths listed in `overrides` are reported against their own file.
ScenarioSpec ParseScenario(const YAML::Node& root, const std::string& file, const std::string& base_dir,
                           const std::vector<OverrideSource>& overrides = {});

}  // namespace preflight::scenario_yaml
