#pragma once
/// @file Inspectable item types, their verification types and the states the world can take
/// (SPEC §4 table). An item's state is a generator parameter of the aircraft model.

#include <map>
#include <string>
#include <vector>

namespace preflight {

enum class ItemType {
  kOxygenBay,        ///< oxygen bay door: rounded rectangle, hinge, handle (thesis §3.6.1)
  kOxygenIndicator,  ///< crew oxygen discharge indicator (green disc), landmark
  kPitotProbe,       ///< ≈ 23 cm probe standing off the skin (§3.6.5) and its red cover (§3.6.6)
  kAoaProbe,         ///< angle-of-attack vane, landmark/distractor
  kStaticPort,       ///< static port plate inside a red rounded-square frame (§3.7.1)
  kAirInletVent,     ///< elliptical air inlet vent (§3.6.3)
  kRadomeLatch,      ///< radome latch at the lower radome joint, not in the CAD prior (§3.6.2)
  kEngine,           ///< CFM56-class fan, spinner, inlet (§3.6.4)
  kTyre,             ///< landing-gear tyre with 4 circumferential treads (§3.7.2)
  kWheelChock,       ///< wheel chock in front of a tyre (§3.7.3)
};

enum class Verification {
  kClosedOpen,
  kLatchedUnlatched,
  kClearUnclear,
  kIntactBroken,
  kRemovedInPlace,
  kUncoveredCovered,
  kUsableUsed,
  kCondition,
};

/// How the robot inspects the item (thesis §3.1): image only, CAD projection + image, 3D cloud.
enum class Strategy { kImage, kCadImage, kCloud };

std::string ToString(ItemType t);       ///< "oxygen_bay", "pitot_probe", ...
std::string ToString(Verification v);   ///< "CLOSED/OPEN", ...
std::string ToString(Strategy s);       ///< "image", "cad+image", "cloud"
/// Identifier form of a verification for metric names and files: "closed_open", "latched_unlatched", …
std::string VerificationSlug(Verification v);
/// @throws InputError naming the value and the valid choices.
ItemType ItemTypeFromString(const std::string& s);
std::vector<ItemType> AllItemTypes();

/// One numeric parameter of a state, as written in files (unit in the key: `_deg`, `_mm`,
/// fractions unitless). `si_scale` converts the file value to SI (deg -> rad, mm -> m).
struct StateParamSpec {
  std::string key;          ///< e.g. "open_angle_deg"
  double min_value;         ///< valid range in file units, inclusive
  double max_value;
  double default_value;     ///< in file units
  double si_scale;          ///< SI = file value * si_scale
  std::string doc;
  std::vector<std::string> choices;  ///< non-empty: the value is an index into these names
};

/// One state an item type can take; the first state of a type is its nominal (regular) state.
struct StateSpec {
  std::string name;         ///< e.g. "closed_latched", "open", "broken"
  bool regular;             ///< true when this state passes inspection
  std::string doc;
  std::vector<StateParamSpec> params;
};

/// The states of a type, nominal first.
const std::vector<StateSpec>& StatesOf(ItemType type);

/// The state of one item: a state name and its parameters in file units (every parameter of
/// the state is present after parsing, defaults filled in).
struct ItemState {
  std::string name;
  std::map<std::string, double> params;  ///< file units, e.g. {"open_angle_deg": 5}

  /// SI value of a parameter (rad, m, fraction). @throws std::logic_error if absent.
  double Si(ItemType type, const std::string& key) const;
  /// The choice name of a choice parameter.
  std::string Choice(ItemType type, const std::string& key) const;
  /// "open:open_angle_deg=5" (parameters sorted by key; the inverse of ParseItemState).
  std::string ToString() const;
  bool operator==(const ItemState& o) const { return name == o.name && params == o.params; }
};

/// The nominal state of a type (its first state, defaults filled).
ItemState NominalState(ItemType type);

/// Parses "STATE" or "STATE:key=value,key=value" for `type`. Choice parameters take the choice
/// name ("shape=bag"). Missing parameters get their defaults.
/// @throws InputError naming the bad state/key/value and listing what is valid.
ItemState ParseItemState(ItemType type, const std::string& text);

/// Builds a state from a name and parameters (file units), validating like ParseItemState.
/// `context` prefixes error messages (e.g. "scenario.yaml:12:5: items.oxygen_bay").
ItemState MakeItemState(ItemType type, const std::string& name,
                        const std::map<std::string, double>& params, const std::string& context = "");

/// Whether the state passes inspection (StateSpec::regular).
bool IsRegular(ItemType type, const ItemState& state);

/// States of items by item id; items not listed are nominal.
using ItemStates = std::map<std::string, ItemState>;

}  // namespace preflight
