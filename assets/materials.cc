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
      // Static port covers (thesis Fig. 3.67b, 3.74c/i): not the frame's paint. Type 1 is a
      // coated nylon pad, a fluorescent red-orange (dye lightfast, weathered: linear 0.78 / 0.13 /
      // 0.04, hue ~8 deg against the frame's ~1 deg), matte; type 2 a moulded rubber suction
      // cup, a deep red, half-gloss.
      {"cover_fabric_orange_red", {0.78f, 0.13f, 0.04f}, 0.85f, 0.0f, 0.3f, 0.6f},
      {"cover_rubber_dark_red", {0.26f, 0.012f, 0.02f}, 0.35f, 0.0f, 0.5f, 0.4f},
      // Static port plate: a polished stainless plate (near mirror, slightly hazed): it shows
      // the environment it faces, not the skin's paint, so in shade it stands apart from the
      // white skin whatever the sky; its holes are dark bores.
      {"metal_polished", {0.62f, 0.62f, 0.63f}, 0.16f, 1.0f, 0.5f, 0.4f},
      // Polysulphide sealant bead round flush fittings (static port plate): dark grey, matte.
      {"sealant_dark", {0.05f, 0.05f, 0.055f}, 0.75f, 0.0f, 0.4f, 0.2f},
      // Carbon-black tyre rubber reflects 4-6 % (worn tread, dusted with brake and tarmac
      // dust, is at the top of that range); its fine matte texture keeps a soft sheen. The tread
      // grooves are this rubber too: their darkness is the slot's occlusion, computed from the
      // groove's depth and width by the rasterizer (render/raster/shaders.cc TyreSkin).
      {"rubber_black", {0.055f, 0.055f, 0.055f}, 0.80f, 0.0f, 0.3f, 0.15f},
      // CFM56 fan blades: shot-peened / eroded titanium, a satin grey (not polished), seen in
      // the shade of the inlet; rough 0.45 spreads the reflected sky over +-40 deg.
      {"metal_blade", {0.40f, 0.41f, 0.42f}, 0.45f, 1.0f, 0.5f, 0.3f},
      // In-service bare aluminium / stainless (static-port plate, latch handles, inlet lip,
      // indicator frame): brushed and weathered, so a satin grey: rough 0.5 averages the
      // reflected sky over a wide lobe instead of mirroring the blue zenith, and the oxide and
      // grime film scatters about a third of the light diffusely (metallic 0.7), so in shade
      // the part reads grey rather than sky blue.
      {"metal_bare", {0.58f, 0.58f, 0.59f}, 0.50f, 0.7f, 0.5f, 0.4f},
      // Hard-chromed oleo piston: ground and polished, the one near-mirror on the gear.
      {"metal_chrome", {0.60f, 0.60f, 0.62f}, 0.25f, 1.0f, 0.5f, 0.4f},
      // Exhaust plug: heat-tinted, oxidised Inconel, a dull brownish grey.
      {"metal_exhaust", {0.26f, 0.24f, 0.22f}, 0.60f, 0.8f, 0.5f, 0.3f},
      {"metal_dark", {0.08f, 0.08f, 0.09f}, 0.50f, 0.8f, 0.5f, 0.2f},
      // Spinner: a painted cone, i.e. a dielectric coat (only ~4 % Fresnel reflection of the
      // sky, no mirrored horizon), semi-gloss and eroded by the airflow.
      {"spinner_paint", {0.30f, 0.31f, 0.32f}, 0.45f, 0.0f, 0.5f, 0.6f},
      {"cavity_dark", {0.04f, 0.04f, 0.045f}, 0.90f, 0.0f, 0.3f, 0.1f},
      // Pitot / AOA probes: heated stainless / nickel-plated, weathered to a satin finish with
      // a diffusing film, as metal_bare.
      {"probe_metal", {0.50f, 0.50f, 0.51f}, 0.50f, 0.7f, 0.5f, 0.35f},
      {"indicator_green", {0.05f, 0.45f, 0.10f}, 0.40f, 0.0f, 0.5f, 0.6f},
      {"gear_grey", {0.55f, 0.56f, 0.57f}, 0.40f, 0.3f, 0.5f, 0.6f},
      // Wheels are forged aluminium painted light grey; brake dust dulls the paint.
      {"wheel_hub", {0.45f, 0.45f, 0.45f}, 0.55f, 0.2f, 0.5f, 0.5f},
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
