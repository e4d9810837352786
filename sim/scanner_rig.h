#pragma once
/// @file The 3D scanner rig (SPEC §3, thesis §4.4.1): an Artec Eva class structured-light
/// scanner on a pan-tilt unit (PTU) lifted by a pantograph on the robot.
///
/// Pose chain (every frame in metres/radians, X_AB = pose of B in A):
///   R  robot (X forward, Y left, Z up, origin on the ground)
///   B  pantograph base: axes of R, origin t_RB (a point on the robot deck)
///   E  elevated PTU base: axes of R, origin t_RB + elevation · Z_R (the pantograph lifts along
///      Z_R; `elevation` is measured from B)
///   P  PTU head: E rotated by pan then tilt, with the PTZ camera's convention (PAN = TILT = 0
///      looks along +X_R; positive pan turns right = about −Z, positive tilt looks up = about
///      −Y of the panned head). Thesis §4.4.1: "pure rotations around Y and Z axes".
///   S  scanner optical frame, like the PTZ camera's C (OpenCV: +z along the viewing axis,
///      +x image right, +y image down); origin t_PS in P (the scanner's camera sits off the
///      PTU rotation centre), z_S = +X_P, x_S = −Y_P, y_S = −Z_P.
///   L  structured-light projector: axes of S, origin at (baseline, 0, 0) in S. A point is
///      measured only where both S and L see it (triangulation shadows, SPEC §3).
/// X_RS = X_RB · X_BE(elevation) · X_EP(pan, tilt) · X_PS.

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <string>

#include "sim/frames.h"

namespace preflight {

/// Joint state of the rig.
struct ScannerRigState {
  double elevation = 0.6;  ///< pantograph extension along Z_R from B (metres)
  double pan = 0;          ///< PTU pan (rad), positive = right
  double tilt = 0;         ///< PTU tilt (rad), positive = up
};

/// Rig and scanner parameters = the schema of assets/config/scanner_artec_eva.yaml (see
/// ScannerRigToYaml). SI units inside; the file uses _m, _mm, _deg, _hz suffixes.
struct ScannerRigConfig {
  std::string model = "Artec Eva";
  // --- rig (assumed geometry of the Air-Cobot pantograph + PTU, thesis Fig. 4.4b) ---
  Eigen::Vector3d t_RB{-0.30, 0.0, 0.45};      ///< pantograph base on the robot deck, in R
  double elevation_min = 0.60;                 ///< pantograph range along Z_R (metres)
  double elevation_max = 2.60;
  double pan_min = -180.0 * kDegToRad;         ///< PTU pan limits (rad); [−pi, pi] = unlimited
  double pan_max = 180.0 * kDegToRad;
  double tilt_min = -60.0 * kDegToRad;         ///< PTU tilt limits (rad)
  double tilt_max = 90.0 * kDegToRad;
  Eigen::Vector3d t_PS{0.10, 0.0, 0.06};       ///< scanner optical centre in the PTU head frame P
  // --- scanner (Artec Eva published figures, SPEC §3, thesis §4.4.1) ---
  double range_min = 0.40;                     ///< working distance along the viewing axis (m)
  double range_max = 1.00;
  double hfov = 30.0 * kDegToRad;              ///< full angular FOV across x_S (rad)
  double vfov = 21.0 * kDegToRad;              ///< full angular FOV across y_S (rad)
  double resolution = 0.5 * 1e-3;                 ///< 3D resolution = point spacing (m)
  double accuracy = 0.1 * 1e-3;                  ///< point accuracy, 1-sigma along the ray (m)
  double frame_rate = 16.0;                    ///< frames per second (Hz)
  double projector_baseline = 0.085;           ///< S to projector L along x_S (m), assumed

  /// @return false and a message naming the field and value when a value is not finite, a
  /// range is empty (min >= max), tilt limits leave [−90°, 90°], pan limits leave [−180°, 180°],
  /// range_min <= 0, FOVs not in (0, 180°), or resolution/accuracy/frame rate/baseline <= 0.
  bool IsValid(std::string* error) const;
};

/// Exact equality of every field (shipped file == built-in test).
bool operator==(const ScannerRigConfig& a, const ScannerRigConfig& b);
inline bool operator!=(const ScannerRigConfig& a, const ScannerRigConfig& b) { return !(a == b); }

/// The built-in Artec Eva rig (the struct defaults). Equal to assets/config/scanner_artec_eva.yaml.
ScannerRigConfig BuiltinScannerRig();

/// Reads a rig file in the ScannerRigToYaml layout. Strict: every key is required, unknown
/// keys are errors. @throws InputError "file:line:column: key.path: message" naming the bad
/// value and what is valid, or "cannot read 'file': ..." when unreadable.
ScannerRigConfig LoadScannerRig(const std::filesystem::path& path);

/// Parses rig text; `source_name` names it in error messages. @throws InputError as above.
ScannerRigConfig ParseScannerRig(const std::string& yaml_text, const std::string& source_name);

/// Deterministic YAML text of a rig config (fewest digits that read back exactly).
/// @throws std::logic_error when the config is invalid.
std::string ScannerRigToYaml(const ScannerRigConfig& config);

/// X_RB: pantograph base in R (translation t_RB).
Eigen::Isometry3d X_RB(const ScannerRigConfig& config);
/// X_BE: elevated PTU base in B (translation elevation · Z).
Eigen::Isometry3d X_BE(double elevation);
/// X_EP: PTU head in E (rotation RotZ(−pan) · RotY(−tilt), no translation).
Eigen::Isometry3d X_EP(double pan, double tilt);
/// X_PS: scanner optical frame in the PTU head (translation t_PS, optical axes).
Eigen::Isometry3d X_PS(const ScannerRigConfig& config);
/// X_SL: projector in the scanner frame (translation (baseline, 0, 0), same axes).
Eigen::Isometry3d X_SL(const ScannerRigConfig& config);

/// X_RS = X_RB · X_BE · X_EP · X_PS for a joint state. Joint limits are not applied.
Eigen::Isometry3d X_RS(const ScannerRigConfig& config, const ScannerRigState& state);

/// Result of aiming the rig at a surface point.
struct ScannerAim {
  ScannerRigState state;   ///< joint state (inside the joint limits even when unreachable)
  /// True when, inside the joint limits, the target lies on the viewing axis at exactly
  /// `standoff` (to 1e-6 m). False: `state` is the best effort (target on the axis at another
  /// range if possible, joints clamped) and `reason` says what failed.
  bool reachable = false;
  double range = 0;        ///< distance from S to the target along the axis with `state` (m)
  /// Angle between the viewing axis and −n (rad): 0 = looking straight at the surface.
  /// With 3 joints and a fixed robot, the axis through the target at the standoff is
  /// determined up to two solutions (PTU below or above the target); the one with the smaller
  /// incidence is chosen, so positioning the robot is what makes incidence small.
  double incidence = 0;
  std::string reason;      ///< empty when reachable
};

/// Aims the rig on a robot at X_AR at the target p_A (frame A) on a surface with outward
/// normal n_A (frame A, any length > 0), so that the target is on the viewing axis at
/// `standoff` metres, looking along −n as far as the joints allow (see ScannerAim).
/// Does not check `standoff` against the working range: use InWorkingVolume on the result.
/// @throws InputError when n_A is zero or not finite, or standoff <= 0.
ScannerAim AimScanner(const ScannerRigConfig& config, const Eigen::Isometry3d& X_AR, const Eigen::Vector3d& p_A,
                      const Eigen::Vector3d& n_A, double standoff);

/// True when a point in S is inside the working volume: range_min <= z <= range_max and
/// inside the angular FOV (|x| <= z·tan(hfov/2), |y| <= z·tan(vfov/2)). Range is the depth
/// along the viewing axis, as the scanner's working distance is specified.
bool InWorkingVolume(const ScannerRigConfig& config, const Eigen::Vector3d& p_S);

/// Corners of the FOV at depth `range` in S, in image order: top-left (−x, −y), top-right,
/// bottom-right, bottom-left.
std::array<Eigen::Vector3d, 4> FrustumCorners(const ScannerRigConfig& config, double range);

/// Linear field of view (width along x_S, height along y_S) at depth `range` (metres).
Eigen::Vector2d LinearFov(const ScannerRigConfig& config, double range);

}  // namespace preflight
