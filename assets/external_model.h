#pragma once
/// @file An external aircraft: a user's CAD mesh (any format ImportModel reads) plus its item
/// catalog JSON (the format of CatalogToJson, "preflight-catalog" version 1), cross-checked.

#include <filesystem>
#include <string>

#include "assets/a320.h"
#include "assets/catalog.h"
#include "assets/mesh.h"
#include "assets/mesh_io.h"

namespace preflight {

/// How far (metres) an item's p_AI or key point may lie outside the model's bounding box: items
/// stand off the skin (probes ≈ 0.25 m, chocks on the ground beside a tyre), while a catalog in
/// the wrong unit or frame is off by metres.
constexpr double kItemBoundsMargin = 1.0;

/// Checks the catalog against the model it describes:
///   - every name in items[i].cad_parts is a part of `model`;
///   - every items[i].p_AI and key point lies inside model.Bounds() grown by kItemBoundsMargin.
/// @param catalog_name the catalog file name used in messages.
/// @throws InputError e.g. "catalog.json: items[2].cad_parts: unknown part 'x' (valid: a, b, ...)"
///   or "catalog.json: items[0].p_AI: [x, y, z] of item 'id' is outside the model bounds ...".
void ValidateCatalogAgainstModel(const Model& model, const Catalog& catalog, const std::string& catalog_name);

/// Sets Part::item_id from the catalog: a part named "<item_id>" or "<item_id>/..." belongs to
/// that item (the longest matching id wins); then every part listed in an item's cad_parts that
/// has no item yet belongs to that item (first item in catalog order wins). Other parts keep
/// their item_id (normally "": structure).
void AssignItemIds(Model* model, const Catalog& catalog);

/// Loads an external aircraft: ImportModel(model_path, options) (frame A, metres, after
/// options.scale / up_axis), CatalogFromJson of the catalog file, ValidateCatalogAgainstModel,
/// AssignItemIds, and Aircraft::states = NominalState(type) for every catalog item.
/// Aircraft::params keeps its defaults (it describes only the built-in A320).
/// @throws InputError naming the file (model or catalog) for a missing/unreadable/malformed
///   file, an unknown key or bad value in the catalog, or a cross-reference error (see
///   ValidateCatalogAgainstModel).
Aircraft LoadExternalAircraft(const std::filesystem::path& model_path, const std::filesystem::path& catalog_path,
                              const ImportOptions& options = {});

}  // namespace preflight
