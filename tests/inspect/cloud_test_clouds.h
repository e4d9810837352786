#pragma once
// Analytic test clouds for the fuselage inspector: a plane, a cylinder of the fuselage radius or a
// sphere (radome-like), sampled on a jittered grid, with dents/protrusions (spherical caps or
// Gaussians), scratches and screw domes of known geometry, Gaussian noise along the viewing axis,
// seen by a scanner at `standoff` — all in the scanner frame S. Shared by the test and the bench.

#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <vector>

#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace testclouds {

enum class Surface { kPlane, kCylinder, kSphere };
enum class Profile { kCap, kGauss };

/// A dent (depth > 0) or protrusion (depth < 0) centred at (x, y) on the surface (arc-length
/// coordinates, metres). Cap: spherical cap of diameter D. Gauss: depth·exp(−r²/2s²), s = D/4.
struct Bump {
  double x = 0, y = 0, depth = 1e-3, diameter = 30e-3;
  Profile profile = Profile::kCap;
};
/// A groove of Gaussian cross-section (s = width/4) along a segment through (x, y) at `angle`
/// (rad from the surface x axis), rounded ends. `parabolic`: depth·(1 − (2d/width)²) for a
/// distance d < width/2 from the segment instead (the scenario simulator's tool groove).
struct Groove {
  double x = 0, y = 0, angle = 0, length = 60e-3, width = 4e-3, depth = 0.5e-3;
  bool parabolic = false;
};

struct CloudSpec {
  Surface surface = Surface::kCylinder;
  double radius = 1.975;          // cylinder/sphere radius (m); fuselage radius by default
  double size_x = 0.12, size_y = 0.12;  // patch extent in arc length (m)
  double spacing = 0.5e-3;        // sampling (m)
  double sigma = 0.1e-3;          // noise along the viewing axis (m)
  double standoff = 0.7;          // scanner to surface apex (m)
  double tilt = 8 * kDegToRad;    // scanner tilted about x_S
  uint64_t seed = 1;
  std::vector<Bump> bumps;
  std::vector<Groove> grooves;
};

/// Inward displacement (m, > 0 = into the skin) at surface coordinates (x, y).
inline double Displacement(const CloudSpec& c, double x, double y) {
  double disp = 0;
  for (const Bump& b : c.bumps) {
    const double r2 = (x - b.x) * (x - b.x) + (y - b.y) * (y - b.y);
    const double d = std::abs(b.depth), sgn = b.depth > 0 ? 1.0 : -1.0;
    if (b.profile == Profile::kCap) {
      const double half = 0.5 * b.diameter;
      if (r2 >= half * half) continue;
      const double Rc = (half * half + d * d) / (2 * d);
      disp += sgn * (std::sqrt(Rc * Rc - r2) - (Rc - d));
    } else {
      const double s = b.diameter / 4;
      disp += sgn * d * std::exp(-r2 / (2 * s * s));
    }
  }
  for (const Groove& g : c.grooves) {
    const double ux = std::cos(g.angle), uy = std::sin(g.angle);
    const double rx = x - g.x, ry = y - g.y;
    const double t = std::clamp(rx * ux + ry * uy, -0.5 * g.length, 0.5 * g.length);
    const double dx = rx - t * ux, dy = ry - t * uy;
    if (g.parabolic) {
      const double q = (dx * dx + dy * dy) / (0.25 * g.width * g.width);
      if (q < 1) disp += g.depth * (1 - q);
      continue;
    }
    const double s = g.width / 4;
    disp += g.depth * std::exp(-(dx * dx + dy * dy) / (2 * s * s));
  }
  return disp;
}

/// Point of the undisplaced surface in its own frame W (apex at the origin, outward normal +z_W)
/// and the outward normal there.
inline void SurfacePoint(const CloudSpec& c, double x, double y, Eigen::Vector3d* p, Eigen::Vector3d* n) {
  *p = Eigen::Vector3d(x, y, 0);
  *n = Eigen::Vector3d::UnitZ();
  switch (c.surface) {
    case Surface::kPlane:
      return;
    case Surface::kCylinder: {  // axis along x_W (the fuselage axis)
      const double a = y / c.radius;
      *n = Eigen::Vector3d(0, std::sin(a), std::cos(a));
      *p = Eigen::Vector3d(x, 0, -c.radius) + c.radius * *n;
      return;
    }
    case Surface::kSphere: {
      const double a = x / c.radius, b = y / c.radius;
      *n = Eigen::Vector3d(std::sin(a) * std::cos(b), std::sin(b), std::cos(a) * std::cos(b));
      *p = Eigen::Vector3d(0, 0, -c.radius) + c.radius * *n;
      return;
    }
  }
}

/// X_SW: the surface frame in S — scanner on the outward normal at `standoff`, looking at it.
inline Eigen::Isometry3d SurfaceInScanner(const CloudSpec& c) {
  const Eigen::Matrix3d R = RotX(c.tilt) * Eigen::Vector3d(1, -1, -1).asDiagonal();
  return MakePose(R, Eigen::Vector3d(0, 0, c.standoff));
}

/// Surface coordinates (x, y) in W → S.
inline Eigen::Vector3d ToScanner(const CloudSpec& c, double x, double y, double inward = 0) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::UnitZ();
  SurfacePoint(c, x, y, &p, &n);
  return SurfaceInScanner(c) * (p - inward * n);
}

inline std::vector<Eigen::Vector3d> MakeCloud(const CloudSpec& c) {
  Rng rng(c.seed);
  const Eigen::Isometry3d X_SW = SurfaceInScanner(c);
  const int nx = static_cast<int>(c.size_x / c.spacing), ny = static_cast<int>(c.size_y / c.spacing);
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(static_cast<size_t>(nx) * ny);
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const double x = -0.5 * c.size_x + (i + 0.5 + rng.Uniform(-0.3, 0.3)) * c.spacing;
      const double y = -0.5 * c.size_y + (j + 0.5 + rng.Uniform(-0.3, 0.3)) * c.spacing;
      Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::UnitZ();
      SurfacePoint(c, x, y, &p, &n);
      Eigen::Vector3d p_S = X_SW * (p - Displacement(c, x, y) * n);
      p_S *= 1.0 + rng.Normal(0.0, c.sigma) / p_S.norm();  // range noise along the ray
      pts.push_back(p_S);
    }
  }
  return pts;
}

}  // namespace testclouds
}  // namespace preflight
