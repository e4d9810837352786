#pragma once
/// @file Version of preflight and of the libraries it was built with (recorded in every output).

#include <string>
#include <utility>
#include <vector>

namespace preflight {

/// "0.1.0+<git describe>".
std::string VersionString();

/// (name, version) of every third-party library found at configure time: Eigen, OpenCV, PCL,
/// Embree, Mesa (OSMesa), assimp, yaml-cpp, nlohmann-json.
std::vector<std::pair<std::string, std::string>> DependencyVersions();

}  // namespace preflight
