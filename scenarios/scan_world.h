#pragma once
/// @file The hangar half of the world mapping (issue 5): a ResolvedWorld's `skin:` section as
/// SkinDefects on the true airframe, its `scanner:` section as a ScannerModel / SweepOptions, its
/// scan targets, and the plan of one scan: the robot at a station aims the pantograph + PTU rig
/// (sim/scanner_rig.h) at a target from its BELIEVED pose; the cloud is simulated from the TRUE
/// pose (believed + the station's localization error), as on the real robot (thesis §4.4).
///
/// Frames: A aircraft (X aft, Y starboard, Z up), R robot, S scanner optical frame. SI units
/// inside; the scenario's file units (mm, deg) are converted here.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "render/ray/aircraft_scan.h"
#include "render/ray/skin_defects.h"
#include "scenarios/scenario.h"
#include "sim/scanner_rig.h"

namespace preflight {

/// One skin feature of the world with the scenario key it came from ("skin.dents[0]").
struct WorldSkinFeature {
  SkinDefect defect;
  std::string key;
};

/// Every `skin:` entry as a SkinDefect on the TRUE airframe (skin patches anchored on the
/// analytic skin of WorldA320Params). Ids 1, 2, ... in the order dents, protrusions,
/// scratches, holes, fasteners, repair patches; a riveted repair patch adds four rows of
/// domed rivets (5 mm heads, 0.15 mm high, 25 mm pitch, 10 mm inside its edges) after it.
/// Orientations are measured from +X_A projected on the skin's tangent plane at the feature
/// (the x axis of every scan patch, render/ray/aircraft_scan.cc), scratch polylines are
/// expressed in that frame. Profiles: spherical → spherical cap, gaussian, cosine.
/// @throws InputError "skin.<list>[i]: ..." for an entry the scanner cannot represent
/// (e.g. a scratch polyline of one point, a location farther than 0.5 m from the skin).
std::vector<WorldSkinFeature> WorldSkinFeatures(const ResolvedWorld& world);

/// The tangent axes of a feature at a skin point with outward unit normal n (frame A): x = +X_A
/// projected on the tangent plane (+Z_A at the nose tip, where +X_A is the normal), y = n × x.
/// The convention every feature orientation and scratch polyline of WorldSkinFeatures uses.
void SkinFeatureAxes(const Eigen::Vector3d& n_A, Eigen::Vector3d* x_A, Eigen::Vector3d* y_A);

/// The scanner of the world's `scanner:` section on the built-in Artec Eva rig:
/// noise_sigma_mm → σ at the scan standoff (the reference range of the σ ∝ range² model is
/// standoff_m, so the cloud's noise at the target is what the scenario states, at any
/// standoff), points → one-shot decimation target,
/// dropouts.grazing_deg → max incidence, dropouts.dark_albedo → the signal below which no point
/// is returned (min_signal), dropouts.random_fraction → random_dropout.
/// @throws InputError "scanner.<key>: ..." when the mapped model is invalid.
ScannerModel WorldScannerModel(const ResolvedWorld& world);

/// Scanning-mode sweep of the world: sweep_pan_deg, frames, registration_error_mm (σ of the
/// per-frame translation error per axis; the rotation σ keeps its default).
SweepOptions WorldSweepOptions(const ResolvedWorld& world);

/// Where the robot is asked to scan: a point on the skin of the airframe the robot ASSUMES
/// (aircraft.prior.assumed_height_offset_m) and the outward normal there.
struct WorldScanTarget {
  std::string id;
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_A = Eigen::Vector3d::UnitZ();
};

/// The world's `scanner.targets` (in order). A `center_A` target is projected onto the skin.
std::vector<WorldScanTarget> WorldScanTargets(const ResolvedWorld& world);

/// The target with `id`. @throws InputError "unknown scan target 'x' (valid: S1, S2)".
WorldScanTarget FindScanTarget(const ResolvedWorld& world, const std::string& id);

/// A target at an arbitrary point of A (`--target X,Y,Z`), projected onto the assumed skin.
/// @throws InputError when the point is farther than 1 m from the skin.
WorldScanTarget ScanTargetAt(const ResolvedWorld& world, const Eigen::Vector3d& p_A, const std::string& id = "target");

/// A planar robot pose on the ground (A): position and heading (rad, from +X_A towards +Y_A).
struct StationPose {
  double x_m = 0, y_m = 0, heading_rad = 0;
};

/// Where the robot parks to scan a target (the hangar's scan station): facing the skin along
/// the ground projection of its normal (under the belly or the crown: on the target's side),
/// at the distance (0.2–3.0 m, 2 cm steps) where the pantograph + PTU rig reaches the target
/// on its axis at `standoff_m` with the smallest incidence (if no distance is reachable: the
/// best effort, see ScannerAim). `aim` (optional) receives that aim.
StationPose PlanScanStation(const WorldScanTarget& target, double standoff_m, ScannerAim* aim = nullptr);

/// One scan, planned as the robot would: which station, the rig's joint state, and the request
/// for AircraftScanner (poses, scanner model, sweep, defects, seed).
struct ScanPlan {
  WorldScanTarget target;
  /// Station the robot scans from: a `robot.poses` entry whose id is the target's id, else
  /// the planned scan station "scan/<target id>" (PlanScanStation) whose localization error is
  /// drawn from robot.pose_error with DeriveSeed(seed, "robot.pose_error/scan/<target id>").
  std::string station_id;
  bool station_planned = true;
  Eigen::Isometry3d X_AR_believed = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_AR_true = Eigen::Isometry3d::Identity();
  ScannerAim aim;                  ///< the rig's aim from the believed pose
  ScanRequest request;
  /// X_AS_believed⁻¹ · X_AS_true: the scanner-frame pose error the robot does not know.
  Eigen::Isometry3d pose_error = Eigen::Isometry3d::Identity();
};

/// Plans a scan of `target`. `mode` overrides the world's scanner.mode. The request's seed is
/// DeriveSeed(seed, "scan/" + target.id); the features are WorldSkinFeatures(world).
/// @throws InputError as WorldSkinFeatures / WorldScannerModel.
ScanPlan PlanScan(const ResolvedWorld& world, uint64_t seed, const WorldScanTarget& target,
                  std::optional<ScanMode> mode = std::nullopt);

/// Plans the close-up scan (E9, inspect/cloud/closeup.h) of a point `target_A` the survey
/// `survey` reported: a one-shot scan at `standoff_m` from the skin where the survey measured
/// it (the assumed skin's normal through `target_A`, moved to `target_A`), aimed from the
/// believed pose. The robot drives to the scan station planned for that
/// target and standoff (PlanScanStation). Its localization error there is the survey station's
/// (a localizer's error persists over a short drive) plus odometry noise over the distance d
/// driven: σ = 1 % of d per axis and 0.3°/m of heading, drawn with
/// DeriveSeed(seed, "robot.odometry/<close-up id>"). The close-up id is
/// "<survey target id>/closeup/<index>"; the request's seed is DeriveSeed(seed, "scan/" + id).
/// Scanner model and features as the survey's.
ScanPlan PlanCloseupScan(const ResolvedWorld& world, uint64_t seed, const ScanPlan& survey,
                         const Eigen::Vector3d& target_A, double standoff_m, int index);

/// Plans survey retake `index` (1, 2, …; inspect/cloud/survey.h decides it) of the survey
/// `first`: the same target with the skin assumed `skin_offset_m` along its outward normal from
/// the CAD skin (measured in the last shot's cloud, or searched), at the world's standoff and
/// scan mode. The robot drives there as for a close-up (PlanCloseupScan: `first`'s error plus
/// the odometry of the drive). Its station is "scan/<target id>/survey/<index>", its seeds are
/// drawn with "<target id>/survey/<index>" as a close-up's; the target keeps its id (reports).
ScanPlan PlanSurveyRetake(const ResolvedWorld& world, uint64_t seed, const ScanPlan& first, double skin_offset_m,
                          int index);

/// "one-shot" → kOneShot, "scanning" → kScanning. @throws InputError naming the valid values.
ScanMode ParseScanMode(const std::string& text);

}  // namespace preflight
