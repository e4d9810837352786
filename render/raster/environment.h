#pragma once
/// @file Seeded scene environment around the aircraft: background clutter geometry and the
/// artificial lights a site adds (SPEC §4 "Environment", issue 4). Frame A, metres.

#include <Eigen/Geometry>
#include <vector>

#include "assets/mesh.h"
#include "render/raster/rasterizer.h"

namespace preflight {

/// Material name of self-lit environment parts (hangar ceiling panels, mast lamps). Handled by
/// the rasterizer as emissive; other renderers may treat it as "paint_white".
inline constexpr const char* kEmissiveMaterial = "env_emissive";

/// Background clutter for `environment` around an aircraft occupying `aircraft_bounds_A`:
/// tarmac: buildings (60–160 m away), service vehicles, tugs, staff silhouettes and cones
/// (outside the bounds grown by a robot lane of 8 m); hangar: walls, roof with light panels,
/// work platforms, carts and cabinets along the walls. Deterministic in environment.seed; the
/// count of movable objects scales with clutter_density (0 = none; hangar walls/roof remain).
/// Part names are "env/<kind>_<k>/<piece>".
/// @throws InputError if clutter_density is negative or not finite.
Model BuildEnvironmentClutter(const RasterEnvironment& environment, const Eigen::AlignedBox3d& aircraft_bounds_A);

/// Lights the site adds to environment.spots: night apron flood-light masts (tarmac, night or
/// dusk) and the hangar's ceiling lights (hangar, any time). Frame A.
std::vector<SpotLight> SiteLights(const RasterEnvironment& environment, const Eigen::AlignedBox3d& aircraft_bounds_A);

}  // namespace preflight
