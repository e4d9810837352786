#include "assets/external_model.h"

#include <cstdio>

#include "sim/error.h"
#include "sim/files.h"

namespace preflight {

namespace {

// A real CAD has thousands of parts: list the first few in error messages.
constexpr size_t kMaxListedParts = 20;

std::string ListParts(const Model& model) {
  std::string s;
  for (size_t i = 0; i < model.parts.size() && i < kMaxListedParts; ++i)
    s += (i ? ", " : "") + model.parts[i].name;
  if (model.parts.size() > kMaxListedParts)
    s += ", ... (" + std::to_string(model.parts.size() - kMaxListedParts) + " more)";
  return s;
}

std::string Vec(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "[%.3f, %.3f, %.3f]", v.x(), v.y(), v.z());
  return buf;
}

}  // namespace

void ValidateCatalogAgainstModel(const Model& model, const Catalog& catalog, const std::string& catalog_name) {
  const Eigen::AlignedBox3d bounds = model.Bounds();
  Eigen::AlignedBox3d grown = bounds;
  if (!bounds.isEmpty()) {
    grown.min().array() -= kItemBoundsMargin;
    grown.max().array() += kItemBoundsMargin;
  }
  auto check_point = [&](const std::string& where, const std::string& item_id, const Eigen::Vector3d& p) {
    if (!grown.contains(p))
      throw InputError(catalog_name + ": " + where + ": " + Vec(p) + " of item '" + item_id +
                       "' is outside the model bounds " + Vec(bounds.min()) + " .. " + Vec(bounds.max()) +
                       " (+ " + std::to_string(static_cast<int>(kItemBoundsMargin)) +
                       " m margin); the catalog must be in frame A, metres");
  };
  for (size_t i = 0; i < catalog.items.size(); ++i) {
    const CatalogItem& item = catalog.items[i];
    const std::string where = "items[" + std::to_string(i) + "]";
    for (const auto& name : item.cad_parts)
      if (!model.FindPart(name))
        throw InputError(catalog_name + ": " + where + ".cad_parts: unknown part '" + name +
                         "' (valid: " + ListParts(model) + ")");
    check_point(where + ".p_AI", item.id, item.p_AI);
    for (size_t k = 0; k < item.key_points.size(); ++k)
      check_point(where + ".key_points[" + std::to_string(k) + "].p_A", item.id, item.key_points[k].p_A);
  }
}

void AssignItemIds(Model* model, const Catalog& catalog) {
  for (auto& part : model->parts) {
    const std::string* best = nullptr;
    for (const auto& item : catalog.items) {
      const std::string& id = item.id;
      const bool match = part.name == id || (part.name.size() > id.size() && part.name.compare(0, id.size(), id) == 0 &&
                                             part.name[id.size()] == '/');
      if (match && (!best || id.size() > best->size())) best = &id;
    }
    if (best) part.item_id = *best;
  }
  for (const auto& item : catalog.items)
    for (const auto& name : item.cad_parts)
      if (Part* part = model->FindPart(name); part && part->item_id.empty()) part->item_id = item.id;
}

Aircraft LoadExternalAircraft(const std::filesystem::path& model_path, const std::filesystem::path& catalog_path,
                              const ImportOptions& options) {
  Aircraft aircraft;
  aircraft.model = ImportModel(model_path, options);
  const std::string catalog_name = catalog_path.string();
  aircraft.catalog = CatalogFromJson(ReadFile(catalog_path), catalog_name);
  ValidateCatalogAgainstModel(aircraft.model, aircraft.catalog, catalog_name);
  AssignItemIds(&aircraft.model, aircraft.catalog);
  for (const auto& item : aircraft.catalog.items) aircraft.states[item.id] = NominalState(item.type);
  return aircraft;
}

}  // namespace preflight
