#pragma once
/// @file Dimensions measured on generated geometry (not copied from parameters), used by
/// `preflight model info` and by the dimension tests against the published A320 figures.

#include "assets/a320.h"

namespace preflight {

struct ModelDimensions {
  double length_m = 0;          ///< X extent of the whole model
  double wingspan_m = 0;        ///< Y extent of the whole model
  double height_m = 0;          ///< max Z (ground at z = 0)
  double fuselage_width_m = 0;  ///< Y extent of the fuselage parts in a slice at mid-cabin
  double fuselage_height_m = 0; ///< Z extent of the same slice
  double fuselage_axis_z_m = 0; ///< centre of that slice
  double main_gear_track_m = 0; ///< between the main gear pair centres (mean of the tyre centres per side)
  double wheelbase_m = 0;       ///< nose tyre centres to main tyre centres along X
  double nose_gear_x_m = 0;
};

/// Measures `ac`. Fields whose parts/items are absent stay 0.
ModelDimensions MeasureAircraft(const Aircraft& ac);

}  // namespace preflight
