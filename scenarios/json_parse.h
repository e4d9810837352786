#pragma once
/// @file The one JSON parse of the files a user hands in (case records, failure records).

#include <nlohmann/json_fwd.hpp>
#include <string>

namespace preflight {

/// Parses `text` (the contents of `file`). A syntax error or a number beyond double
/// (`1e999`) is an InputError naming the file, the line and the key path of the value, e.g.
/// "c.json:57: world.environment.sun_elevation_deg: number overflow parsing '1e999' (valid: a
/// finite number within ±1.8e308)".
nlohmann::ordered_json ParseJsonText(const std::string& text, const std::string& file);

}  // namespace preflight
