#pragma once
/// @file Internal to scenarios/*.cc: the JSON forms of poses and pixel lists that every output
/// writes the same way (row-major 4×4, [[x, y], …]). Included by .cc files only.

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <vector>

namespace preflight {

/// A pose as 16 numbers, row-major (README "File formats": `X_AC_true` and the like).
inline nlohmann::ordered_json Matrix4RowMajor(const Eigen::Isometry3d& X) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  const Eigen::Matrix4d m = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) j.push_back(m(r, c));
  return j;
}

/// Pixels as [[x, y], …].
inline nlohmann::ordered_json PixelsJson(const std::vector<Eigen::Vector2d>& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const auto& p : v) a.push_back({p.x(), p.y()});
  return a;
}

}  // namespace preflight
