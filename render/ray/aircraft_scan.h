#pragma once
/// @file Scanning the aircraft skin at a target (SPEC §3, §5; thesis §4.4–4.5): the API behind
/// `preflight scan`. The aircraft's Embree scene is built once; each scan adds one fine
/// patch of the analytic skin (FuselageShape, exact radome curvature) under the scanner's
/// footprint carrying the requested defects, scans one-shot or sweeping, and returns the cloud
/// with per-point truth and plain metadata (X_AS true/believed, scanner parameters, defects).
///
/// Frames: A aircraft, S scanner optical frame (sim/scanner_rig.h), P patch. Metres, radians.
/// Known limit: the patch replaces the skin parts (radome, fuselage skin, belly) inside its
/// footprint, so skin cut-outs there (door/window/oxygen-bay seams) are covered by the patch;
/// items standing on the skin (probes, static-port plate and frame, latches) stay real meshes.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "assets/fuselage_shape.h"
#include "render/ray/raycaster.h"
#include "render/ray/scanner_sim.h"
#include "render/ray/skin_defects.h"

namespace preflight {

/// One-shot (one frame) or scanning (pan sweep of SweepOptions::frames frames).
enum class ScanMode { kOneShot, kScanning };
/// "one-shot", "scanning".
const char* ScanModeName(ScanMode mode);

/// What to scan.
struct ScanRequest {
  ScanMode mode = ScanMode::kOneShot;
  /// True pose of the scanner (what generates the cloud) and the pose the robot believes
  /// (recorded only; the cloud is in S either way).
  Eigen::Isometry3d X_AS_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_AS_believed = Eigen::Isometry3d::Identity();
  ScannerModel scanner = ScannerModelFromRig(BuiltinScannerRig());
  SweepOptions sweep;                ///< scanning mode only; the sweep is centred on X_AS_true
  std::vector<SkinDefect> defects;   ///< in A; those outside the patch footprint are not rendered
  uint64_t seed = 1;
  /// Build the fine skin patch even without defects (exact curvature instead of the mesh's
  /// chords, ≈ 0.3 mm on the fuselage). Off: defects are ignored and the mesh is scanned.
  bool fine_skin = true;
  double patch_margin_m = 0.03;      ///< added around the computed footprint
  int num_threads = 0;               ///< 0 = the scanner's caster threads
};

/// A defect as rendered (JSON-able plain data for scan.json).
struct ScanDefectRecord {
  uint32_t id = 0;
  std::string type;            ///< SkinFeatureTypeName
  std::string profile;         ///< DefectProfileName
  bool is_defect = true;       ///< false for rivet rows / repair patches (non-defects)
  bool rendered = false;       ///< inside the patch footprint
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();       ///< centre projected on the skin
  Eigen::Vector3d normal_A = Eigen::Vector3d::UnitZ(); ///< outward skin normal there
  Eigen::Vector3d major_axis_A = Eigen::Vector3d::UnitX();  ///< feature +x direction in A
  double depth_m = 0;          ///< signed: < 0 inward (dent, scratch), > 0 outward
  double size_x_m = 0, size_y_m = 0;
  double orientation_rad = 0;  ///< about the normal, from the patch x axis
  size_t points = 0;           ///< cloud points labelled with this id
};

/// Everything scan.json records besides the cloud (plain data; the CLI adds case hash and
/// version).
struct ScanMetadata {
  ScanMode mode = ScanMode::kOneShot;
  uint64_t seed = 0;
  Eigen::Isometry3d X_AS_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_AS_believed = Eigen::Isometry3d::Identity();
  ScannerModel scanner;
  SweepOptions sweep;            ///< meaningful in scanning mode
  int frames = 1;
  size_t points = 0;
  bool has_patch = false;
  Eigen::Isometry3d X_AP = Eigen::Isometry3d::Identity();  ///< patch frame
  double patch_half_x_m = 0, patch_half_y_m = 0;
  std::string patch_base_part;   ///< part name the patch hits report
  std::vector<ScanDefectRecord> defects;
};

/// A scan: cloud (points in S of X_AS_true; per-point truth) and metadata.
struct ScanResult {
  ScanCloud cloud;
  ScanMetadata metadata;
};

/// The aircraft prepared for scanning. Immutable after construction; Scan is thread-safe.
class AircraftScanner {
 public:
  /// Builds the Embree scene of `aircraft.model` (plus a ground quad at z = 0) once (nothing
  /// of `aircraft` is referenced afterwards). The skin
  /// parts replaced by patches are "radome/skin", "fuselage/skin" and "fuselage/belly".
  /// @throws InputError when the model has none of those parts; RuntimeFailure on Embree errors.
  explicit AircraftScanner(const Aircraft& aircraft, const RayCasterOptions& options = DefaultOptions());
  /// Ground plane on, Embree default build quality, all hardware threads.
  static RayCasterOptions DefaultOptions();

  /// Scans per `request`. An empty cloud (nothing in range) is a value.
  /// @throws InputError for an invalid scanner model / sweep options / defect (names the field).
  ScanResult Scan(const ScanRequest& request) const;

  /// The fine skin patch a scan at X_AS_true (with `request`'s mode/sweep) would use, or
  /// nothing (returns false) when the optical axis does not meet the skin within range.
  bool PatchFor(const ScanRequest& request, DefectPatch* patch, std::vector<ScanDefectRecord>* records) const;

  const RayCaster& caster() const { return caster_; }
  const FuselageShape& shape() const { return shape_; }

 private:
  std::vector<std::string> part_names_;
  FuselageShape shape_;
  RayCaster caster_;
  std::vector<int> skin_parts_;
  double radome_x_;
};

/// A scanner pose looking straight at p_A (frame A) against the outward normal n_A from
/// `standoff_m`: z_S = −n, x_S = x_hint_A projected on the tangent plane (default +X_A),
/// y_S = z_S × x_S. (A free-flying pose; sim/scanner_rig.h AimScanner gives the rig-reachable one.)
/// @throws InputError when n_A is zero or x_hint_A is parallel to it.
Eigen::Isometry3d ScannerPoseFacing(const Eigen::Vector3d& p_A, const Eigen::Vector3d& n_A, double standoff_m,
                                    const Eigen::Vector3d& x_hint_A = Eigen::Vector3d::UnitX());

/// Deterministic JSON text of the metadata (2-space indent, poses as 4x4 row-major arrays,
/// lengths in metres, angles in radians).
std::string ScanMetadataJson(const ScanMetadata& metadata);

}  // namespace preflight
