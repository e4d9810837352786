#include "sim/localization.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace {

// Standard normal CDF.
double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// Inverse standard normal CDF: Acklam's rational approximation (relative error 1.15e-9)
// refined by one Halley step on erfc, which brings it to ~1e-15. Deterministic (no tables of
// the standard library's distributions, whose output is implementation-defined).
double InversePhi(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  constexpr double kLow = 0.02425;
  double x;
  if (p < kLow) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - kLow) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = Phi(x) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(0.5 * x * x);
  return x - u / (1 + 0.5 * x * u);
}

// Normal with std `sigma` truncated at ±kTruncation sigma, by inverting the CDF of one uniform
// draw: exactly one draw whatever the value, so the stream stays aligned (no rejection loop).
constexpr double kTruncation = 3.0;
double TruncatedNormal(double sigma, double u) {
  if (sigma == 0) return 0;
  const double lo = Phi(-kTruncation), hi = Phi(kTruncation);
  const double z = InversePhi(lo + u * (hi - lo));
  return sigma * std::clamp(z, -kTruncation, kTruncation);
}

}  // namespace

bool LocalizationErrorModel::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  switch (shape) {
    case PositionErrorShape::kNone:
    case PositionErrorShape::kDisk:
    case PositionErrorShape::kBox:
    case PositionErrorShape::kNormal:
      break;
    default:
      return fail("shape: unknown value " + std::to_string(static_cast<int>(shape)) +
                  "; valid: none, disk, box, normal");
  }
  const std::pair<const char*, double> fields[] = {
      {"disk_radius", disk_radius}, {"max_dx", max_dx},           {"max_dy", max_dy},
      {"sigma_x", sigma_x},         {"sigma_y", sigma_y},         {"max_heading", max_heading},
      {"max_height_offset", max_height_offset}};
  for (const auto& [name, v] : fields) {
    if (!std::isfinite(v)) return fail(std::string(name) + ": value is not finite; valid: a number >= 0");
    if (v < 0) return fail(std::string(name) + ": " + std::to_string(v) + " is negative; valid: a number >= 0");
  }
  if (max_heading > M_PI)
    return fail("max_heading: " + std::to_string(max_heading) + " rad exceeds pi; valid: 0 to pi");
  return true;
}

LocalizationError SampleLocalizationError(const LocalizationErrorModel& model, uint64_t seed) {
  // One stream, four uniform draws in a fixed order whatever the shape: position (two),
  // heading, height. So switching the position shape never shifts the heading/height draws.
  Rng rng(seed);
  const double u1 = rng.Uniform();
  const double u2 = rng.Uniform();
  const double u_heading = rng.Uniform();
  const double u_height = rng.Uniform();
  LocalizationError e;
  switch (model.shape) {
    case PositionErrorShape::kNone:
      break;
    case PositionErrorShape::kDisk: {
      // Area-uniform: r = R sqrt(u) (same mapping as Rng::UniformDisk).
      const double r = model.disk_radius * std::sqrt(u1);
      const double a = 2.0 * M_PI * u2;
      e.dx = r * std::cos(a);
      e.dy = r * std::sin(a);
      break;
    }
    case PositionErrorShape::kBox:
      e.dx = model.max_dx * (2.0 * u1 - 1.0);
      e.dy = model.max_dy * (2.0 * u2 - 1.0);
      break;
    case PositionErrorShape::kNormal:
      e.dx = TruncatedNormal(model.sigma_x, u1);
      e.dy = TruncatedNormal(model.sigma_y, u2);
      break;
  }
  e.dheading = model.max_heading * (2.0 * u_heading - 1.0);
  e.height_offset = model.max_height_offset * (2.0 * u_height - 1.0);
  return e;
}

Eigen::Isometry3d TruePose(const Eigen::Isometry3d& X_AR_believed, const LocalizationError& e) {
  Eigen::Isometry3d X = X_AR_believed;
  X.translation() += Eigen::Vector3d(e.dx, e.dy, 0.0);
  // About the robot's own Z (right-multiplied); for an upright robot this equals a rotation
  // about Z_A through the robot origin.
  X.linear() = X_AR_believed.linear() * RotZ(e.dheading);
  return X;
}

}  // namespace preflight
