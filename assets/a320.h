#pragma once
/// @file The built-in parametric Airbus A320 (SPEC §4), generated in C++ from published
/// figures. The mesh, the item catalog and the walk-around checkpoints come from the same
/// parameters, so they cannot drift apart.

#include <string>

#include "assets/catalog.h"
#include "assets/items.h"
#include "assets/mesh.h"

namespace preflight {

/// Published A320 figures and generator settings. Metres unless suffixed.
struct A320Params {
  double length = 37.57;
  double fuselage_width = 3.95;
  double fuselage_height = 4.14;
  double fuselage_axis_z = 3.90;       ///< fuselage axis above ground (belly ≈ 1.83 m)
  double nose_tip_z = 3.40;
  double radome_length = 2.30;         ///< radome joint at this X
  double nose_gear_x = 5.07;
  double wheelbase = 12.64;            ///< main gear X = nose gear X + wheelbase
  double main_gear_track = 7.59;
  double main_wheel_diameter = 1.168;  ///< 46x17R20
  double main_wheel_width = 0.43;
  double main_wheel_spacing = 0.93;
  double nose_wheel_diameter = 0.762;  ///< 30x8.8R15
  double nose_wheel_width = 0.224;
  double nose_wheel_spacing = 0.50;
  double fan_diameter = 1.735;         ///< CFM56-5B
  int fan_blades = 36;
  double engine_y = 5.75;              ///< engine centreline from the fuselage axis
  double fan_face_x = 11.5;
  double engine_axis_z = 1.60;         ///< fan axis above ground
  double wing_root_le_x = 12.4;
  double wing_sweep_deg = 25.0;
  double wing_dihedral_deg = 5.0;
  double wingspan = 34.1;
  bool sharklets = false;              ///< 35.8 m span with sharklets
  double htail_span = 12.45;
  double fin_top_z = 11.76;
  double door1_x = 5.04;
  double door1_width = 0.81;
  double cabin_window_width = 0.235;
  double cabin_window_height = 0.335;

  double height_offset = 0.0;          ///< airframe raised (+) / lowered (−) vs the nominal (tyres, cargo), ±0.5
  int tessellation = 1;                ///< 1 normal, 2 finer (silhouettes at 20× zoom)

  /// Checks ranges. @return false and a message naming the key and value when invalid.
  bool IsValid(std::string* error) const;
};

/// The generated aircraft: every part in frame A plus the catalog and the checkpoints.
struct Aircraft {
  A320Params params;
  ItemStates states;  ///< state of every item (nominal filled in for unlisted items)
  Model model;
  Catalog catalog;
};

/// Builds the A320 with the given item states (missing ids are nominal).
/// @throws InputError for an unknown item id, a state of the wrong type or invalid params.
Aircraft BuildA320(const A320Params& params = {}, const ItemStates& states = {});

/// The catalog and checkpoints, identical to BuildA320(params).catalog.
Catalog BuildA320Catalog(const A320Params& params = {});

/// The walk-around checkpoints of the built-in aircraft (cheap: no mesh is built); identical
/// to BuildA320(params).catalog.checkpoints.
std::vector<Checkpoint> BuiltinCheckpoints(const A320Params& params = {});

/// Ids of the built-in items, in catalog order (cheap).
std::vector<std::string> BuiltinItemIds();

/// Item id -> item type for the built-in aircraft.
ItemType BuiltinItemType(const std::string& item_id);

}  // namespace preflight
