#pragma once
/// @file The item catalog (the robot's prior knowledge, SPEC §4) and the walk-around
/// checkpoints. Generated from the same parameters as the mesh (assets/a320.h) so the two
/// never drift apart; also read/written as JSON for external models.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "assets/items.h"

namespace preflight {

/// A named 3D point of an item used for pose re-estimation (thesis §3.6.1.6), frame A.
struct KeyPoint {
  std::string name;
  Eigen::Vector3d p_A;
};

struct CatalogItem {
  std::string id;                          ///< unique, e.g. "pitot_left_fwd"
  ItemType type;
  std::vector<Verification> verifications;
  Strategy strategy;
  Eigen::Vector3d p_AI;                    ///< centre of gravity of the item in A (thesis §2.5)
  Eigen::Vector3d n_A{0, 0, 0};            ///< outward direction the item faces (unit), zero if none
  std::vector<std::string> cad_parts;      ///< parts of the prior model to project (may be empty)
  bool in_cad_prior = true;                ///< false: not in the CAD model (radome latches, §3.6.2)
  std::vector<KeyPoint> key_points;
  std::vector<std::string> checkpoints;    ///< checkpoints from which it is inspected, best first
  double zoom = 1.0;                       ///< zoom for the inspection image from its first checkpoint
  double size_m = 0.1;                     ///< characteristic size (largest extent), metres
};

/// A walk-around station (thesis §2.7): robot position on the ground in A and heading.
struct Checkpoint {
  std::string id;             ///< "P1" ...
  double x = 0, y = 0;        ///< metres in A
  double heading = 0;         ///< radians, angle from +X_A to +X_R about +Z
  std::vector<std::string> items;  ///< items inspected from here
  std::string note;
};

struct Catalog {
  std::string model_name;                  ///< "a320-builtin" or the external model's name
  std::vector<CatalogItem> items;
  std::vector<Checkpoint> checkpoints;

  /// Item by id or nullptr.
  const CatalogItem* FindItem(const std::string& id) const;
  const Checkpoint* FindCheckpoint(const std::string& id) const;
  /// @throws InputError "unknown item 'x' (valid: ...)".
  const CatalogItem& Item(const std::string& id) const;
  /// @throws InputError "unknown checkpoint 'x' (valid: ...)".
  const Checkpoint& GetCheckpoint(const std::string& id) const;
  std::vector<std::string> ItemIds() const;
  std::vector<std::string> CheckpointIds() const;
};

/// JSON text of a catalog (stable key order, the format of `preflight catalog --json`).
std::string CatalogToJson(const Catalog& catalog);
/// Parses a catalog JSON file. Unknown keys are errors. @throws InputError naming the file,
/// the key path (e.g. items[3].p_AI) and the bad value.
Catalog CatalogFromJson(const std::string& text, const std::string& file_name);

}  // namespace preflight
