#include "sim/version.h"

#include "preflight_deps.h"
#include "preflight_version.h"

namespace preflight {

std::string VersionString() { return PREFLIGHT_VERSION_STRING; }

std::vector<std::pair<std::string, std::string>> DependencyVersions() {
  return {
      {"eigen", PREFLIGHT_DEP_EIGEN},     {"opencv", PREFLIGHT_DEP_OPENCV},
      {"pcl", PREFLIGHT_DEP_PCL},         {"embree", PREFLIGHT_DEP_EMBREE},
      {"mesa", PREFLIGHT_DEP_MESA},       {"assimp", PREFLIGHT_DEP_ASSIMP},
      {"yaml-cpp", PREFLIGHT_DEP_YAMLCPP}, {"nlohmann-json", PREFLIGHT_DEP_JSON},
      {"meshoptimizer", PREFLIGHT_DEP_MESHOPTIMIZER},
  };
}

}  // namespace preflight
