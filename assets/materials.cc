#include "assets/materials.h"

namespace preflight {

const std::vector<Material>& MaterialLibrary() {
  // albedo (linear), roughness, metallic, specular, scanner reflectance
  static const std::vector<Material> kLibrary = {
      {"paint_white", {0.80f, 0.80f, 0.79f}, 0.35f, 0.0f, 0.5f, 0.9f},
      {"paint_grey_belly", {0.45f, 0.47f, 0.50f}, 0.45f, 0.0f, 0.5f, 0.8f},
      {"paint_livery_blue", {0.03f, 0.08f, 0.30f}, 0.35f, 0.0f, 0.5f, 0.5f},
      {"radome_paint", {0.75f, 0.76f, 0.76f}, 0.40f, 0.0f, 0.5f, 0.9f},
      {"glass_dark", {0.015f, 0.018f, 0.022f}, 0.05f, 0.0f, 0.6f, 0.05f},
      {"decal_red", {0.55f, 0.03f, 0.03f}, 0.40f, 0.0f, 0.5f, 0.6f},
      {"cover_red", {0.60f, 0.02f, 0.02f}, 0.70f, 0.0f, 0.4f, 0.6f},
      {"flag_red", {0.62f, 0.03f, 0.03f}, 0.85f, 0.0f, 0.3f, 0.6f},
      {"rubber_black", {0.025f, 0.025f, 0.025f}, 0.85f, 0.0f, 0.3f, 0.15f},
      {"metal_blade", {0.55f, 0.56f, 0.58f}, 0.30f, 1.0f, 0.5f, 0.3f},
      {"metal_bare", {0.60f, 0.60f, 0.62f}, 0.35f, 1.0f, 0.5f, 0.4f},
      {"metal_dark", {0.08f, 0.08f, 0.09f}, 0.50f, 0.8f, 0.5f, 0.2f},
      {"spinner_paint", {0.35f, 0.36f, 0.38f}, 0.30f, 0.5f, 0.5f, 0.6f},
      {"cavity_dark", {0.04f, 0.04f, 0.045f}, 0.90f, 0.0f, 0.3f, 0.1f},
      {"probe_metal", {0.50f, 0.50f, 0.52f}, 0.30f, 1.0f, 0.5f, 0.35f},
      {"indicator_green", {0.05f, 0.45f, 0.10f}, 0.40f, 0.0f, 0.5f, 0.6f},
      {"gear_grey", {0.55f, 0.56f, 0.57f}, 0.40f, 0.3f, 0.5f, 0.6f},
      {"wheel_hub", {0.50f, 0.50f, 0.50f}, 0.35f, 0.8f, 0.5f, 0.5f},
      {"chock_yellow", {0.65f, 0.45f, 0.02f}, 0.75f, 0.0f, 0.4f, 0.7f},
      {"chock_wood", {0.35f, 0.20f, 0.09f}, 0.85f, 0.0f, 0.3f, 0.6f},
      {"foreign_object", {0.70f, 0.62f, 0.15f}, 0.60f, 0.0f, 0.4f, 0.7f},
      {"tarmac_asphalt", {0.09f, 0.09f, 0.095f}, 0.90f, 0.0f, 0.4f, 0.4f},
      {"tarmac_marking", {0.70f, 0.60f, 0.10f}, 0.80f, 0.0f, 0.4f, 0.7f},
      {"hangar_concrete", {0.42f, 0.41f, 0.39f}, 0.85f, 0.0f, 0.4f, 0.7f},
      {"clutter_grey", {0.30f, 0.30f, 0.31f}, 0.60f, 0.2f, 0.5f, 0.5f},
  };
  return kLibrary;
}

const Material* FindMaterial(const std::string& name) {
  for (const auto& m : MaterialLibrary())
    if (m.name == name) return &m;
  return nullptr;
}

}  // namespace preflight
