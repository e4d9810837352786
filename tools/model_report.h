#pragma once
/// @file JSON/text views of the model, the catalog and pointing (shared by CLI and demo).

#include <nlohmann/json.hpp>
#include <string>

#include "assets/a320.h"
#include "sim/ptz_camera.h"

namespace preflight::cli {

/// `preflight model info --json`: measured dimensions, parts (triangles, material, item),
/// items, checkpoints, build time.
nlohmann::ordered_json ModelInfoJson(const Aircraft& ac, double build_seconds);
std::string ModelInfoText(const nlohmann::ordered_json& info);

/// Human-readable catalog table.
std::string CatalogText(const Catalog& c);

/// Blind pointing of the PTZ at `item` from `cp` with the believed pose = the checkpoint:
/// ideal pan/tilt (thesis §2.5), the commanded (quantized) state, and the pixel where the item
/// centre projects with that state.
nlohmann::ordered_json PointingJson(const PtzCameraConfig& cam, const Checkpoint& cp, const CatalogItem& item,
                                    double zoom);

}  // namespace preflight::cli
