#pragma once
/// @file Strict YAML reading for sim's config files (internal to sim/*.cc; includes yaml-cpp).
///
/// HOUSE_STYLE: config structs are the schema, unknown keys are errors, errors name
/// file:line:column, the key path, the bad value and what is valid. Every function throws
/// InputError "file:line:column: key.path: message".

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "sim/error.h"

namespace preflight::strict_yaml {

inline std::string Where(const std::string& source, const YAML::Mark& mark) {
  if (mark.is_null()) return source;
  return source + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

[[noreturn]] inline void Fail(const std::string& source, const YAML::Node& node, const std::string& path,
                       const std::string& message) {
  throw InputError(Where(source, node.Mark()) + ": " + path + ": " + message);
}

inline std::string Shown(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a sequence";
  if (node.IsMap()) return "a mapping";
  return "nothing";
}

// A mapping whose keys must all be consumed; Finish() rejects the rest.
class StrictMap {
 public:
  StrictMap(const YAML::Node& node, std::string path, std::string source)
      : node_(node), path_(std::move(path)), source_(std::move(source)) {
    if (!node.IsMap()) Fail(source_, node, path_.empty() ? "(top level)" : path_, "expected a mapping, got " + Shown(node));
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (!keys_.emplace(key, it->first.Mark()).second)
        Fail(source_, it->first, Child(key), "duplicate key");
    }
  }

  std::string Child(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  YAML::Node Required(const std::string& key) {
    expected_.push_back(key);
    if (!keys_.count(key)) Fail(source_, node_, Child(key), "missing required key");
    used_.insert(key);
    return node_[key];
  }

  void Finish() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (used_.count(key)) continue;
      std::string valid;
      for (const auto& k : expected_) valid += (valid.empty() ? "" : ", ") + k;
      Fail(source_, it->first, Child(key), "unknown key; valid keys here: " + valid);
    }
  }

  const std::string& source() const { return source_; }

 private:
  YAML::Node node_;
  std::string path_;
  std::string source_;
  std::map<std::string, YAML::Mark> keys_;
  std::set<std::string> used_;
  std::vector<std::string> expected_;
};

inline bool ParseNumber(const std::string& text, double* value) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (begin != end && *begin == '+') ++begin;
  const auto res = std::from_chars(begin, end, *value);
  return res.ec == std::errc() && res.ptr == end && std::isfinite(*value);
}

// Fewest digits such that reading the text back and multiplying by `scale` gives exactly
// `si` (so files round-trip bit-exactly through the unit conversion).
inline std::string FormatExact(double si, double scale = 1.0) {
  const double file_value = si / scale;
  char buf[64];
  for (int precision = 1; precision <= 17; ++precision) {
    // Round to `precision` significant digits, then print that value in its shortest form
    // ("20", not "2e+01").
    const auto res = std::to_chars(buf, buf + sizeof(buf), file_value, std::chars_format::general, precision);
    double rounded = 0;
    if (!ParseNumber(std::string(buf, res.ptr), &rounded)) continue;
    const auto res2 = std::to_chars(buf, buf + sizeof(buf), rounded);
    const std::string text(buf, res2.ptr);
    double back = 0;
    if (ParseNumber(text, &back) && back * scale == si) return text;
  }
  const auto res = std::to_chars(buf, buf + sizeof(buf), file_value);
  return std::string(buf, res.ptr);
}

}  // namespace preflight::strict_yaml
