#pragma once
/// @file The analytic outer mould line of the built-in A320 fuselage (SPEC §4), in frame A.
///
/// The same surface generates the skin mesh, places every skin item and is reused by the 3D
/// scanner simulator (fine defect geometry on the true surface) and by tests.
///
/// Parametrization: a point of the skin is P(x, phi) with x in [0, length] the station along
/// +X_A (0 = nose tip) and phi the angle around the section, measured from the top, positive
/// toward starboard: phi = 0 top (+Z), pi/2 starboard (+Y), pi belly (-Z), 3pi/2 port (-Y).
/// The section at x is a superellipse (exponent n, n = 2 is an ellipse)
///   P(x, phi) = (x, hw * rho * sin(phi), zc + h * rho * cos(phi)),
///   rho = (|sin phi|^n + |cos phi|^n)^(-1/n),  h = half_height_top (cos >= 0) or
///   half_height_bottom (cos < 0).
/// All lengths in metres, angles in radians, heights above the ground including the airframe
/// height offset dz.

#include <Eigen/Core>
#include <vector>

#include "assets/a320.h"

namespace preflight {

/// One cross-section of the fuselage at a station x (frame A, metres).
struct FuselageSection {
  double zc = 0;                  ///< centre height above ground (includes dz)
  double half_width = 0;          ///< half of the width (Y extent)
  double half_height_top = 0;     ///< top = zc + half_height_top
  double half_height_bottom = 0;  ///< belly = zc - half_height_bottom
  double exponent = 2;            ///< superellipse exponent (2 = ellipse)
  // d/dx of the above (per metre of x).
  double d_zc = 0, d_half_width = 0, d_half_height_top = 0, d_half_height_bottom = 0;
};

/// The fuselage outer surface: radome/nose (x < nose_end_x), constant section, tail cone to
/// `length` with the lower line sweeping up to the APU exhaust. Profiles are C1 monotone
/// cubic splines; the nose profiles are splines in sqrt(x) so the nose tip is blunt and has a
/// vertical tangent plane (normal -X there). Cheap to copy; immutable.
class FuselageShape {
 public:
  /// Shape for `p` with the airframe raised by p.height_offset.
  explicit FuselageShape(const A320Params& p);
  /// Shape for `p` raised by `dz` metres (p.height_offset ignored).
  FuselageShape(const A320Params& p, double dz);

  double length() const { return length_; }
  double dz() const { return dz_; }
  /// End of the nose (radome + cockpit) blend: the constant section starts here.
  double nose_end_x() const { return nose_end_; }
  /// Start of the tail-cone lower-line up-sweep.
  double tail_start_x() const { return tail_start_; }

  /// Section at x (x clamped to [0, length]). At x = 0 the section has zero size.
  FuselageSection Section(double x) const;

  /// Surface point at (x, phi), frame A.
  Eigen::Vector3d Point(double x, double phi) const;
  /// Outward unit normal at (x, phi). At the nose tip (x <= 1e-9) returns -X.
  Eigen::Vector3d Normal(double x, double phi) const;
  /// Partial derivatives dP/dx and dP/dphi (not normalized). Normal = dPdx x dPdphi, normalized.
  void Tangents(double x, double phi, Eigen::Vector3d* dPdx, Eigen::Vector3d* dPdphi) const;
  /// Point and normal from a precomputed section (fast path for mesh generation).
  static Eigen::Vector3d PointOn(const FuselageSection& s, double x, double phi);
  static Eigen::Vector3d NormalOn(const FuselageSection& s, double phi);

  /// Closest surface parameters to a point near the skin (Gauss-Newton, ~1e-9 m converged for
  /// points within ~0.5 m of the surface away from the nose tip). x is clamped to
  /// [0, length], phi is returned in [0, 2pi). @return the signed distance of p_A to the
  /// surface along the normal (positive outside).
  double Project(const Eigen::Vector3d& p_A, double* x, double* phi) const;
  /// Signed distance to the surface (positive outside, negative inside), via Project.
  double SignedDistance(const Eigen::Vector3d& p_A) const;
  /// True if p_A is inside the skin (SignedDistance < 0).
  bool Contains(const Eigen::Vector3d& p_A) const { return SignedDistance(p_A) < 0; }

  /// The phi at which the section at x reaches height z on the given side (port = -Y).
  /// z is clamped to the section's vertical extent.
  double PhiAtZ(double x, double z, bool port) const;
  /// The phi reached from phi0 by moving `arc` metres along the section curve at x (positive
  /// arc = increasing phi). Exact to ~1e-7 relative for |arc| up to ~1 m.
  double ArcToPhi(double x, double phi0, double arc) const;
  /// Arc length along the section at x from phi0 to phi1 (signed).
  double ArcLength(double x, double phi0, double phi1) const;

 private:
  void Init(const A320Params& p, double dz);
  double length_ = 0, dz_ = 0, nose_end_ = 0, tail_start_ = 0;
  double tip_z_ = 0, top_z_ = 0, belly_z_ = 0, half_width_ = 0, exponent_ = 2;
  struct Spline {
    std::vector<double> t, y, m;  ///< knots, values, slopes (C1 cubic Hermite)
    double Eval(double s, double* dy) const;
  };
  Spline nose_top_, nose_bot_, nose_w_;   ///< fractions of the rise, in u = sqrt(x / nose_end)
  Spline tail_top_, tail_bot_, tail_w_;   ///< offsets in metres, in x
};

}  // namespace preflight
