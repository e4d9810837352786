#pragma once
/// @file Localization error model (SPEC §2, thesis §2.4): navigation reports X_AR wrong by up
/// to 1 m along X_A and 0.5 m along Y_A, with a heading error, and the aircraft sits up to
/// 0.5 m higher/lower than the model (tyres, cargo).
///
/// The robot *believes* it stands at the commanded checkpoint; it *truly* stands elsewhere.
/// The true pose renders the sensors; the believed pose is the only one inspectors get.

#include <Eigen/Geometry>
#include <cstdint>
#include <string>

namespace preflight {

/// How the position error is drawn.
enum class PositionErrorShape {
  kNone,    ///< no position error
  kDisk,    ///< uniform in a disk of `disk_radius` (metres)
  kBox,     ///< uniform per axis in [-max_dx, max_dx] x [-max_dy, max_dy] (metres, along X_A, Y_A)
  kNormal,  ///< normal per axis with std sigma_x, sigma_y, truncated at 3 sigma
};

struct LocalizationErrorModel {
  PositionErrorShape shape = PositionErrorShape::kNone;
  double disk_radius = 0.0;
  double max_dx = 0.0, max_dy = 0.0;
  double sigma_x = 0.0, sigma_y = 0.0;
  double max_heading = 0.0;        ///< heading error uniform in [-max_heading, max_heading] (rad)
  double max_height_offset = 0.0;  ///< aircraft height offset uniform in [-h, h] (metres)

  /// @return false and a message naming the field when a value is negative or not finite.
  bool IsValid(std::string* error) const;
};

/// One draw of the error: applied to the believed pose it gives the true one.
struct LocalizationError {
  double dx = 0, dy = 0;          ///< true minus believed position, along X_A, Y_A (metres)
  double dheading = 0;            ///< true minus believed heading (rad)
  double height_offset = 0;       ///< aircraft raised by this much vs the model (metres)
};

/// Draws one error from `model` with a deterministic stream for `seed`.
/// One Rng(seed), exactly four uniform draws in a fixed order whatever the shape: position
/// (two: disk radius/angle, box or truncated-normal x/y by inverse CDF), heading, height.
/// So the same seed gives the same heading and height error for every position shape.
/// The model is not validated here: call IsValid() first.
LocalizationError SampleLocalizationError(const LocalizationErrorModel& model, uint64_t seed);

/// True robot pose in A given the believed one and an error: translation by (dx, dy), heading
/// rotated by dheading about the robot's own Z. The aircraft height offset does not move the
/// robot in A; it moves the airframe (A320Params::height_offset, the renderers' ground).
Eigen::Isometry3d TruePose(const Eigen::Isometry3d& X_AR_believed, const LocalizationError& e);

}  // namespace preflight
