#pragma once
/// @file E6, whole-defect depth: a bowl model fitted to every point over and around a defect.
/// Internal to the fuselage inspector (inspect/cloud); Eigen only.
///
/// The thesis reads a defect's depth as the largest |Δz| between the ideal surface and the
/// smoothed cloud (§4.5.2.4). In a sparse one-shot cloud that is the maximum of ≈ 30 noisy
/// samples near the bottom, biased away from zero by the noise (a 0.8 mm dent at σ = 0.1 mm
/// reads ±5–10 %). Fitting one smooth bowl to the few hundred points of the whole defect and
/// its ring uses all of them, which is what brings the one-shot worst case under 8 %.

#include <vector>

namespace preflight {
namespace cloud_internal {

/// Result of FitBowl. Lengths in metres, in the (u, v) frame of the samples.
struct BowlFit {
  bool ok = false;      ///< converged, finite, enough inliers
  double depth = 0;     ///< d: signed depth of the bowl above the local plane (m)
  double u0 = 0, v0 = 0;  ///< bowl centre (m)
  double a = 0, b = 0;  ///< semi-axes of the support along u and v (m; large for a Gaussian)
  double half_u = 0, half_v = 0;  ///< semi-axes of the half-depth contour (m)
  double p = 0;         ///< profile exponent (dimensionless, in [0.7, 200])
  double rms = 0;       ///< robust σ of the weight-standardized residual, last round (m)
  int points = 0;       ///< inlier samples of the last round
};

/// Fits, by Levenberg–Marquardt on 9 parameters (then once more without the points beyond 3σ
/// of the residual: another defect, a screw head in the ring),
///   z(u, v) = c0 + c1 u + c2 v + d · (1 − ρ²)₊^p,   ρ² = ((u − u0)/a)² + ((v − v0)/b)²
/// to the samples (u[i], v[i], z[i]) with weights weight[i] (empty: all 1; a sample that is
/// the mean of k points has weight k, so binned clouds fit like the raw ones, much faster). u is the defect's long axis, v its short axis. The plane
/// c0 + c1 u + c2 v absorbs the local error of the ideal-surface fit; p spans the bowls an
/// impact leaves: a shallow spherical cap is p = 1, a raised cosine ≈ 2.4, a Gaussian large p
/// (internally the widths a/√p, b/√p are fitted, which stay determined as p grows).
/// `*_init` are the starting depth, centre and semi-axes. Needs at least 27 samples; returns
/// ok = false otherwise or when the fit diverges.
BowlFit FitBowl(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& z,
                const std::vector<double>& weight, double d_init, double u_init, double v_init, double a_init,
                double b_init);

}  // namespace cloud_internal
}  // namespace preflight
