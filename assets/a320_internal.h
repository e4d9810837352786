#pragma once
/// @file Internal interface between the pieces of the A320 generator (not for other modules).
///
/// a320.cc owns the list of items, validates states, calls each builder, then designs the
/// checkpoints and assigns zooms. Each builder adds its parts (unique names, prefixed by the
/// component: "fuselage/skin", "oxygen_bay/door") and the catalog entries of the items it
/// builds (everything but checkpoints and zoom). All coordinates in frame A, metres; the
/// airframe is raised by ctx.dz (= params.height_offset), tyres stay on the ground (z = 0).

#include <functional>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "assets/mesh.h"

namespace preflight::a320 {

struct BuildContext {
  const A320Params& p;
  const ItemStates& states;         ///< complete: every built-in item id has a state
  Model* model;
  std::vector<CatalogItem>* items;
  double dz = 0.0;                  ///< airframe height offset
  int tess = 1;                     ///< tessellation multiplier (1 or 2)

  const ItemState& StateOf(const std::string& item_id) const { return states.at(item_id); }
};

/// One built-in item: its id and type. The single list of items of the built-in A320.
struct ItemDecl {
  const char* id;
  ItemType type;
};
const std::vector<ItemDecl>& BuiltinItems();

// --- builders (one file each) ---
/// Fuselage skin (real cross-section), radome + joint, cockpit and cabin windows, passenger and
/// cargo doors with seams, and every skin item: oxygen bay (+ indicator), Pitot probes (+ covers),
/// AOA probes, static ports with frames and covers, air inlet vents, radome latches.
void BuildFuselage(BuildContext& ctx);          // a320_fuselage.cc, a320_skin_items.cc
/// Wings (sweep, dihedral, taper), horizontal and vertical stabilizers.
void BuildWingsAndTail(BuildContext& ctx);      // a320_wing.cc
/// Nacelles (inlet lip, cowling), fan with twisted blades, spinner, pylons; engine items.
void BuildEngines(BuildContext& ctx);           // a320_engine.cc
/// Nose and main landing gear, tyres with 4 treads, wheel chocks; tyre and chock items.
void BuildLandingGear(BuildContext& ctx);       // a320_gear.cc

}  // namespace preflight::a320
