#pragma once
/// @file Structured-light scanner simulator (Artec Eva class; SPEC §3, §5; thesis §4.2–4.3).
///
/// Frame S: the scanner camera's optical frame (OpenCV convention: +z along the optical axis,
/// +x to image right, +y to image down), metres. The projector centre sits at p_SP (the
/// triangulation baseline, along +x_S as in sim/scanner_rig.h: frame L). Per frame:
///  1. a coarse probe grid (packet-traced like everything below) estimates the working distance (median in-range depth) and the
///     fraction of the field that yields points;
///  2. rays are cast on a regular lattice of the camera's image plane whose pitch is the 3D
///     resolution at the working distance (0.5 mm on a perpendicular surface), coarsened
///     uniformly when the expected point count exceeds the decimation target (the scanner's
///     output decimation; rays that would be discarded are not cast);
///  3. a point exists only if the surface lies in the working range (depth z_S), faces both the
///     camera and the projector within max_incidence, the projector sees it (shadow ray:
///     triangulation shadows, occlusion by probes/frames), and it survives the dropout draw
///     (dark/specular materials, grazing light, far range);
///  4. the range along the ray gets Gaussian noise σ(z, θ) (truth first, noise after).
/// Randomness: one Rng stream per (frame, lattice row) from DeriveSeed, so clouds are
/// byte-identical whatever the thread count.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "render/ray/raycaster.h"
#include "sim/scanner_rig.h"

namespace preflight {

/// Scanner parameters (nominal Artec Eva values, SPEC §3). The rig config (sim/scanner_rig.h)
/// is the single source of truth for the shared figures: use ScannerModelFromRig; the fields
/// below it does not set (noise growth, dropouts, decimation, probe grid) are the simulator's.
struct ScannerModel {
  double hfov_rad = 30.0 * 0.017453292519943295;  ///< camera field of view, horizontal (x_S)
  double vfov_rad = 21.0 * 0.017453292519943295;  ///< vertical (y_S)
  double min_range_m = 0.4;   ///< working range on depth z_S
  double max_range_m = 1.0;
  double resolution_m = 0.5e-3;  ///< lattice pitch on a perpendicular surface at the working distance
  /// Range noise σ = sigma_m · (z / sigma_ref_range_m)^sigma_range_exponent / cos(θ)^sigma_incidence_exponent,
  /// θ = angle between the viewing ray and the surface normal.
  double sigma_m = 0.1e-3;
  double sigma_ref_range_m = 0.7;
  double sigma_range_exponent = 2.0;
  double sigma_incidence_exponent = 1.0;
  /// Hard dropout when the camera or the projector sees the surface beyond this incidence.
  double max_incidence_rad = 75.0 * 0.017453292519943295;
  /// Returned signal s = reflectance · cos θ_projector · (sigma_ref_range_m / z)². Points with
  /// s ≤ min_signal always drop, s ≥ full_signal never; linear keep probability in between.
  double min_signal = 0.06;
  double full_signal = 0.25;
  /// Fraction of points dropped at random on top of the signal model (specular glints, the
  /// scanner's own outlier rejection): the keep probability is multiplied by 1 − random_dropout.
  double random_dropout = 0.0;
  /// Output decimation target for one frame ('one shot' ≈ 30 000); 0 keeps the full lattice.
  int target_points = 30000;
  /// Projector centre in S: the rig's X_SL translation, (projector_baseline, 0, 0) = 85 mm
  /// along +x_S for the built-in rig.
  Eigen::Vector3d p_SP = Eigen::Vector3d(0.085, 0.0, 0.0);
  /// Probe grid of step 1 (columns × rows) used to estimate working distance and yield.
  int probe_cols = 64;
  int probe_rows = 45;

  /// @return false and a message naming the field and value when a parameter is out of range.
  bool IsValid(std::string* error) const;
  /// Range noise σ (metres) at depth z (m) and incidence θ (rad).
  double RangeSigma(double depth_m, double incidence_rad) const;
  /// Keep probability of a point from its material reflectance, the projector's cos θ and depth.
  double KeepProbability(double reflectance, double cos_projector, double depth_m) const;
};

/// The scanner model of a rig: FOV, working range, resolution, accuracy (σ at the reference
/// range) and the projector offset p_SP = X_SL(rig).translation() come from the rig; every
/// other field keeps its ScannerModel default.
/// @throws InputError when the rig config is invalid (its IsValid message).
ScannerModel ScannerModelFromRig(const ScannerRigConfig& rig);

/// A simulated cloud with per-point ground truth. Points are in S of X_AS (float, metres).
struct ScanCloud {
  Eigen::Isometry3d X_AS = Eigen::Isometry3d::Identity();  ///< true pose of the cloud's frame S
  std::vector<Eigen::Vector3f> points_S;       ///< measured (noisy, registered) points
  std::vector<uint32_t> labels;                ///< SkinDefect id covering the point, 0 = sound skin
  std::vector<float> true_depth_m;             ///< displacement of the true surface (< 0 dent)
  std::vector<Eigen::Vector3f> true_points_S;  ///< noise-free surface point (true pose)
  std::vector<Eigen::Vector3f> base_points_S;  ///< undisplaced surface point (true pose)
  std::vector<int16_t> parts;                  ///< part index (kGroundPart = −1)
  std::vector<uint16_t> frames;                ///< frame index within a sweep (0 for one shot)
  /// Per frame: true pose of the frame's S in A, and the registration's belief of it (the
  /// points of frame f are placed with the believed pose; truth fields with the true one).
  std::vector<Eigen::Isometry3d> X_AS_frames_true;
  std::vector<Eigen::Isometry3d> X_AS_frames_believed;
  /// Working distance (m) the lattice of each frame was built for (0 if nothing in range).
  std::vector<double> frame_working_distance_m;
  size_t size() const { return points_S.size(); }
};

/// One frame. `num_threads` 0 = the caster's thread count. An empty cloud (nothing in range)
/// is a value. @throws InputError if the model is invalid (message from IsValid).
ScanCloud ScanOneShot(const RayCaster& caster, const ScannerModel& model, const Eigen::Isometry3d& X_AS,
                      uint64_t seed, int num_threads = 0);

/// 'Scanning' mode parameters: the pan-tilt unit sweeps, frames are merged after registration.
struct SweepOptions {
  int frames = 150;
  double pan_range_rad = 10.0 * 0.017453292519943295;  ///< total pan, centred on the given pose
  Eigen::Vector3d p_S_pivot = Eigen::Vector3d(0.0, 0.0, -0.12);  ///< PTU pan axis point in S
  Eigen::Vector3d axis_S = Eigen::Vector3d(0.0, -1.0, 0.0);      ///< pan axis in S (up)
  int target_points = 170000;  ///< merged cloud size; each frame gets target / frames
  double registration_sigma_rad = 0.01 * 0.017453292519943295;  ///< per-frame rotation error σ (per axis)
  double registration_sigma_m = 0.05e-3;                       ///< per-frame translation error σ (per axis)
  /// @return false and a message naming the field when invalid.
  bool IsValid(std::string* error) const;
};

/// Poses of the frames of a pan sweep about `axis_S` through `p_S_pivot` of the centre pose.
std::vector<Eigen::Isometry3d> PanSweepPoses(const Eigen::Isometry3d& X_AS_centre, const SweepOptions& options);

/// Scans every frame pose (true poses in A), merges them into the S frame of X_AS_ref with a
/// seeded per-frame registration error. Frames run in parallel (fixed per-frame work).
/// @throws InputError if the model or options are invalid or X_AS_frames is empty.
ScanCloud ScanSweep(const RayCaster& caster, const ScannerModel& model, const Eigen::Isometry3d& X_AS_ref,
                    const std::vector<Eigen::Isometry3d>& X_AS_frames, const SweepOptions& options, uint64_t seed,
                    int num_threads = 0);

}  // namespace preflight
