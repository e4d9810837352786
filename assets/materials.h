#pragma once
/// @file The material library shared by the rasterizer and the ray-caster.
///
/// Parameters are physically plausible, linear-RGB albedo; renderers map them to their own
/// shading models. Names are the keys used by Part::material.

#include <string>
#include <vector>

namespace preflight {

struct Material {
  std::string name;
  float albedo[3];     ///< linear RGB diffuse reflectance in [0, 1]
  float roughness;     ///< 0 mirror .. 1 fully rough (GGX alpha = roughness^2)
  float metallic;      ///< 0 dielectric .. 1 metal
  float specular;      ///< dielectric F0 scale (0.5 -> F0 = 0.04)
  float scanner_reflectance;  ///< fraction of projector light returned (dark/specular drop out)
};

/// Every material; the first one is the fallback for unknown names.
const std::vector<Material>& MaterialLibrary();

/// Material by name, or nullptr.
const Material* FindMaterial(const std::string& name);

}  // namespace preflight
