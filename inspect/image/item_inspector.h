#pragma once
/// @file The interface every walk-around image inspector implements (one file per item type,
/// e.g. inspect/image/oxygen_bay.cc), and the registry by ItemType that the acquisition loop
/// (walkaround.h) uses. To add an item type: implement ItemInspector in a new file, add one line
/// to MakeImageInspector (inspectors.cc). No OpenCV type here.
///
/// Split of responsibilities: the loop (ItemAcquisition) decides which image to take next; the
/// inspector analyses each image when it arrives (detection, pose re-estimation, the per-image
/// evidence for each verification) — the image is not kept — and, at the end, turns the
/// per-image evidence into the final verdicts (Decide).

#include <Eigen/Geometry>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "assets/catalog.h"
#include "inspect/image/walkaround.h"

namespace preflight {

/// What the robot knows when one image arrives.
struct ViewInput {
  const Image8* image = nullptr;  ///< the image (valid during Analyze only)
  int image_index = -1;           ///< index in ItemInspection::images
  PtzState commanded;             ///< the PTZ state the robot commanded (the camera's error is unknown)
  /// The robot pose the CAD is projected from: the navigation's belief, or one the loop
  /// re-estimated on an earlier image (prior_reestimated = true).
  Eigen::Isometry3d X_AR_prior = Eigen::Isometry3d::Identity();
  bool prior_reestimated = false;
  /// How far (pixels) the item may be from its projection: δ of thesis Eq. 3.8, set by the loop
  /// from the pose uncertainty of X_AR_prior.
  double position_uncertainty_px = 400;
  /// True for the inspection (zoomed) image, where the fine verifications (LATCHED/UNLATCHED) run.
  bool zoomed = false;
};

/// What an inspector made of one image.
struct ViewAnalysis {
  Detection detection;
  PoseEstimate pose;                     ///< ok when re-estimated on this image
  std::vector<Eigen::Vector2d> projected_outline_px;    ///< CAD outline from X_AR_prior
  std::vector<Eigen::Vector2d> reprojected_outline_px;  ///< CAD outline from the re-estimated pose
  /// Verdicts this image supports (image_index set), at most one per verification; the loop's
  /// Decide picks among them. Empty when the item was not detected.
  std::vector<Verdict> evidence;
  double sharpness = 0;                  ///< variance of the Laplacian (for the refocus decision)
  std::map<std::string, double> timings_s;
};

/// The robot's knowledge of the item being inspected (non-owning).
struct ItemContext {
  const WalkaroundPrior* prior = nullptr;
  const CatalogItem* item = nullptr;
};

class ItemInspector {
 public:
  virtual ~ItemInspector() = default;
  virtual ItemType type() const = 0;
  /// Detects the item on one image, re-estimates the camera pose when it can, and computes the
  /// per-image evidence. Never throws because the image is bad (not found is a value).
  virtual ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const = 0;
  /// Final verdicts, one per catalog verification of the item in catalog order, from the
  /// analyses of all the images taken (in order). Default: for each verification the evidence of
  /// the last image that has some; kNotFound (with a reason) when none has.
  virtual std::vector<Verdict> Decide(const ItemContext& ctx, const std::vector<ViewAnalysis>& analyses) const;
};

/// The inspector for an item type, or nullptr when the robot has none (HasImageInspector).
std::unique_ptr<ItemInspector> MakeImageInspector(ItemType type);

/// Oxygen bay (thesis §3.6.1), inspect/image/oxygen_bay.cc.
std::unique_ptr<ItemInspector> MakeOxygenBayInspector();
/// Static port (thesis §3.7.1), inspect/image/static_port.cc.
std::unique_ptr<ItemInspector> MakeStaticPortInspector();
/// Engine (thesis §3.6.4), inspect/image/engine.cc.
std::unique_ptr<ItemInspector> MakeEngineInspector();
/// Tyre (thesis §3.7.2), inspect/image/tyre.cc.
std::unique_ptr<ItemInspector> MakeTyreInspector();
/// Wheel chock (thesis §3.7.3), inspect/image/wheel_chock.cc.
std::unique_ptr<ItemInspector> MakeWheelChockInspector();
/// Air inlet vent (thesis §3.6.3), inspect/image/air_inlet_vent.cc.
std::unique_ptr<ItemInspector> MakeAirInletVentInspector();
/// Oxygen discharge indicator (issue 17, beyond the thesis), inspect/image/oxygen_indicator.cc.
std::unique_ptr<ItemInspector> MakeOxygenIndicatorInspector();
/// Pitot probe and its cover (thesis §3.6.5, §3.6.6), inspect/image/pitot_probe.cc.
std::unique_ptr<ItemInspector> MakePitotProbeInspector();

}  // namespace preflight
