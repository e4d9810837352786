#pragma once
/// @file The robot's Pan-Tilt-Zoom camera (SPEC §2–3, thesis §2.1.1, §2.5): mount geometry,
/// pan/tilt conventions and limits, pointing quantization and repeatability, and the per-zoom
/// calibration (intrinsics + OpenCV distortion for every predefined zoom step).
///
/// Frames (sim/frames.h): R robot (X forward, Y left, Z up). M mount: the axes of R, origin at
/// the pan/tilt rotation centre t_RM. C camera optical frame (OpenCV: +z optical axis, +x image
/// right, +y image down). Modelling assumption: the pan/tilt rotation centre coincides with the
/// optical centre, so the origin of C is t_RM whatever the pan/tilt (the real offset of a
/// dome camera is a few centimetres, negligible at the 2–30 m the robot inspects from).
///
/// Angle conventions: PAN = TILT = 0 looks along +X_R with the image upright. Positive pan
/// turns right (clockwise seen from above, a rotation about −Z_R); positive tilt looks up.
/// Pan is endless and reported wrapped to (−pi, pi]. SI units: metres, radians.

#include <Eigen/Geometry>
#include <filesystem>
#include <string>
#include <vector>

#include "sim/camera.h"
#include "sim/frames.h"

namespace preflight {

class Rng;

/// Intrinsics calibrated offline for one predefined zoom value (thesis §2.1.1.1: "intrinsic
/// parameters have been read from these stored files for each of the predefined zoom values").
struct ZoomCalibration {
  double zoom = 1.0;             ///< nominal zoom ratio (1 = widest), as commanded to the camera
  CameraIntrinsics intrinsics;   ///< pixels; distortion in OpenCV's (k1, k2, p1, p2, k3)
};

/// Configuration of one PTZ camera = the schema of its YAML calibration file
/// (see PtzCameraToYaml for the layout). Angles in radians, lengths in metres.
struct PtzCameraConfig {
  std::string model = "AXIS Q6045-E Mk II";
  /// Pan/tilt rotation centre (= optical centre, see file comment) in R: SPEC §2 thesis values
  /// x = 0.580, y = −0.320; z = camera height h (default 1.40 m, configurable).
  Eigen::Vector3d t_RM{0.580, -0.320, 1.40};
  /// Tilt limits (rad). The Q6045-E tilts 220° (−20° below the horizon, through the zenith, to
  /// 20° below the opposite horizon); the part beyond +90° duplicates pan + 180° with the image
  /// upside down, so this model uses −20° … +90° for a dome on top of the robot.
  double tilt_min = -20.0 * kDegToRad;
  double tilt_max = 90.0 * kDegToRad;
  /// Pointing quantization (rad): commanded pan/tilt are rounded to multiples of the step
  /// (thesis §2.5: not every computed pan/tilt is reachable). 0 disables quantization.
  double pan_step = 0.1 * kDegToRad;
  double tilt_step = 0.1 * kDegToRad;
  /// Repeatability (1-sigma, rad): a normal error added to the quantized pan/tilt when the
  /// camera moves (only when Command() is given an Rng). 0 disables it.
  double pan_repeatability = 0.05 * kDegToRad;
  double tilt_repeatability = 0.05 * kDegToRad;
  /// Calibrated zoom steps, strictly increasing in zoom, at least one. All share one image size.
  std::vector<ZoomCalibration> calibration;

  /// @return false and a message naming the offending field (and value) when: t_RM or an
  /// angle is not finite, tilt_min >= tilt_max or outside [−pi/2, pi/2], a step or
  /// repeatability is negative, the calibration is empty, zooms are not strictly increasing or
  /// not positive, an image size differs between steps or is not positive, fx/fy <= 0.
  bool IsValid(std::string* error) const;

  /// The calibrated zoom step nearest to `zoom` (linear distance; a tie goes to the wider,
  /// lower zoom so the item stays in view). Values beyond the range snap to the first/last
  /// step. Snapping mirrors the thesis: only predefined zoom values have calibrated intrinsics,
  /// and using the intrinsics of another zoom would bias every projection (§2.6).
  /// @throws std::logic_error when the calibration is empty.
  double SnapZoom(double zoom) const;

  /// Intrinsics of the calibrated step nearest to `zoom` (see SnapZoom). The reference is
  /// valid as long as the config is alive and unchanged.
  /// @throws std::logic_error when the calibration is empty.
  const CameraIntrinsics& IntrinsicsAt(double zoom) const;
};

/// Exact equality of every field (used to check that a shipped file equals the built-in).
bool operator==(const PtzCameraConfig& a, const PtzCameraConfig& b);
inline bool operator!=(const PtzCameraConfig& a, const PtzCameraConfig& b) { return !(a == b); }

/// A pan/tilt/zoom state (radians, nominal zoom ratio).
struct PtzState {
  double pan = 0;   ///< positive = right (about −Z_R); wrapped to (−pi, pi] by Command()
  double tilt = 0;  ///< positive = up; elevation of the optical axis above the horizontal
  double zoom = 1;  ///< nominal zoom ratio
};

/// What the camera did with a command: the state it reached and whether the request was
/// reachable. An unreachable request is not an error (HOUSE_STYLE: outcomes are values): the
/// camera goes as close as it can and `reason` says why it could not do better.
struct PtzCommandResult {
  PtzState state;          ///< achieved state: pan wrapped, tilt clamped, both quantized (+ error)
  bool reachable = true;   ///< false when the tilt or the zoom had to be clamped
  std::string reason;      ///< empty when reachable, else e.g. "tilt 95.00 deg above limit 90.00 deg"
};

/// The AXIS Q6045-E Mk II class camera generated from published figures (SPEC §3): 1920×1080,
/// 20 calibrated zoom steps 1, 2, …, 20. The pinhole HFOV is 55.8° at zoom 1 and 3.2° at zoom
/// 20 (the published figures; together they imply a real magnification of ≈ 19× for the
/// nominal 20×, so fx(z) = fx(1)·z^γ with γ ≈ 0.98). Distortion shrinks with zoom (k1 −0.25 at
/// wide to 0 at tele, k2 +0.08 to 0, small tangential terms) and the principal point drifts by
/// a few pixels, as a real PTZ lens does. Equal to assets/config/ptz_axis_q6045e.yaml.
PtzCameraConfig BuiltinPtzCamera();

/// Reads a calibration file written in the PtzCameraToYaml layout. Strict: every key is
/// required, unknown keys are errors.
/// @throws InputError "file:line:column: key.path: message" naming the bad value and what
/// is valid (yaml-cpp marks are 1-based in the message), or "cannot read 'file': ..." when the
/// file is unreadable, or a YAML syntax error with its position.
PtzCameraConfig LoadPtzCamera(const std::filesystem::path& path);

/// Parses calibration text; `source_name` names it in error messages (e.g. the file path).
/// @throws InputError as LoadPtzCamera.
PtzCameraConfig ParsePtzCamera(const std::string& yaml_text, const std::string& source_name);

/// Deterministic YAML text of a config (angles in degrees, lengths in metres, with comments).
/// Numbers are printed with the fewest digits that read back to exactly the same double, so
/// ParsePtzCamera(PtzCameraToYaml(c)) == c.
std::string PtzCameraToYaml(const PtzCameraConfig& config);

/// Pose of the camera optical frame C in the robot frame R for a pan/tilt state:
/// X_RC = [RotZ(−pan)·RotY(−tilt)·R_MC0 | t_RM] where R_MC0 maps the optical frame at
/// pan = tilt = 0 into M (z_C = +X_R, x_C = −Y_R, y_C = −Z_R). The zoom is ignored.
Eigen::Isometry3d X_RC(const PtzCameraConfig& config, const PtzState& state);

/// Sends a pan/tilt/zoom command to the camera model: wraps pan to (−pi, pi], clamps tilt to
/// [tilt_min, tilt_max], snaps zoom to the nearest calibrated step, quantizes pan/tilt to their
/// steps (keeping tilt inside the limits), then — when `rng` is not null — adds the
/// repeatability error: two normal draws in a fixed order (pan, then tilt), tilt clamped again.
/// With rng == nullptr the result is deterministic and error-free.
/// @throws std::logic_error when the calibration is empty.
PtzCommandResult Command(const PtzCameraConfig& config, const PtzState& desired, Rng* rng);

}  // namespace preflight
