#include "render/ray/skin_defects.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "assets/fuselage_shape.h"
#include "assets/mesh_builder.h"
#include "sim/error.h"

namespace preflight {
namespace {

// Marching stops when the ray is this close (vertically) to the surface: 0.1 µm, three orders
// below the 0.1 mm scanner accuracy.
constexpr double kHitEpsilonM = 1e-7;
constexpr int kMaxMarchSteps = 2000;
// A root closer than this to tnear is the surface the ray was spawned from (1 µm).
constexpr double kSelfHitM = 1e-6;
// Central-difference step for normals: small against the narrowest feature (0.1 mm scratch).
constexpr double kNormalStepM = 2e-6;

double Smoothstep01(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}

// Normalized radial profiles f(ρ), f(0) = 1, f(1) = 0, and the bound of |f'| on [0, 1].
constexpr double kGaussK = 4.5;  // σ = a/3

double ProfileValue(DefectProfile profile, double rho, double depth, double a_ref) {
  if (rho >= 1.0) return 0.0;
  switch (profile) {
    case DefectProfile::kGaussian: {
      const double e0 = std::exp(-kGaussK);
      return (std::exp(-kGaussK * rho * rho) - e0) / (1.0 - e0);
    }
    case DefectProfile::kCosine:
      return 0.5 * (1.0 + std::cos(M_PI * rho));
    case DefectProfile::kSphericalCap: {
      if (depth <= 0) return 0.0;
      const double rs = (a_ref * a_ref + depth * depth) / (2.0 * depth);
      const double r = rho * a_ref;
      return (std::sqrt(std::max(0.0, rs * rs - r * r)) - (rs - depth)) / depth;
    }
  }
  return 0.0;
}

double ProfileSlopeBound(DefectProfile profile, double depth, double a_ref) {
  switch (profile) {
    case DefectProfile::kGaussian:
      return std::sqrt(2.0 * kGaussK) * std::exp(-0.5) / (1.0 - std::exp(-kGaussK));
    case DefectProfile::kCosine:
      return 0.5 * M_PI;
    case DefectProfile::kSphericalCap: {
      if (depth <= 0) return 0.0;
      const double rs = (a_ref * a_ref + depth * depth) / (2.0 * depth);
      // f'(1) = a² / (d (rs − d)), the steepest point (the rim).
      return a_ref * a_ref / (depth * std::max(1e-12, rs - depth));
    }
  }
  return 0.0;
}

double DistanceToPolyline(const std::vector<Eigen::Vector2d>& pts, const Eigen::Vector2d& q) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const Eigen::Vector2d ab = pts[i + 1] - pts[i];
    const double len2 = ab.squaredNorm();
    const double s = len2 > 0 ? std::clamp((q - pts[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (pts[i] + s * ab - q).norm());
  }
  return best;
}

struct FeatureEval {
  double disp = 0;
  bool covered = false;
  bool hole = false;
};

// Displacement of one feature at local coordinates (u, v) (feature frame, metres).
FeatureEval EvalFeature(const SkinDefect& f, double u, double v) {
  FeatureEval e;
  const double a = 0.5 * f.size_x_m;
  const double b = 0.5 * (f.size_y_m > 0 ? f.size_y_m : f.size_x_m);
  switch (f.type) {
    case SkinFeatureType::kDent:
    case SkinFeatureType::kProtrusion: {
      const double rho = std::sqrt((u / a) * (u / a) + (v / b) * (v / b));
      if (rho < 1.0) {
        e.covered = true;
        const double sign = f.type == SkinFeatureType::kDent ? -1.0 : 1.0;
        e.disp = sign * f.depth_m * ProfileValue(f.profile, rho, f.depth_m, std::sqrt(a * b));
      }
      break;
    }
    case SkinFeatureType::kHole: {
      const double rho = std::sqrt((u / a) * (u / a) + (v / b) * (v / b));
      e.covered = e.hole = rho < 1.0;
      break;
    }
    case SkinFeatureType::kScratch: {
      const double half_w = 0.5 * f.width_m;
      const double dist = DistanceToPolyline(f.polyline_m, Eigen::Vector2d(u, v));
      if (dist < half_w) {
        e.covered = true;
        const double s = dist / half_w;
        e.disp = -f.depth_m * (1.0 - s * s);
      }
      break;
    }
    case SkinFeatureType::kRivetRow: {
      const int k = static_cast<int>(std::clamp(std::round(u / f.pitch_m), 0.0, double(f.count - 1)));
      const double du = u - k * f.pitch_m;
      const double rho = std::sqrt(du * du + v * v) / a;
      if (rho < 1.0) {
        e.covered = true;
        e.disp = f.countersunk ? -f.depth_m * ProfileValue(DefectProfile::kCosine, rho, f.depth_m, a)
                               : f.depth_m * ProfileValue(DefectProfile::kSphericalCap, rho, f.depth_m, a);
      }
      break;
    }
    case SkinFeatureType::kRepairPatch: {
      const double inset = std::min(a - std::abs(u), b - std::abs(v));
      if (inset >= 0) {
        e.covered = true;
        e.disp = f.depth_m * Smoothstep01(f.bevel_m > 0 ? inset / f.bevel_m : 1.0);
      }
      break;
    }
  }
  return e;
}

double FeatureReach(const SkinDefect& f) {
  const double a = 0.5 * f.size_x_m;
  const double b = 0.5 * (f.size_y_m > 0 ? f.size_y_m : f.size_x_m);
  switch (f.type) {
    case SkinFeatureType::kDent:
    case SkinFeatureType::kProtrusion:
    case SkinFeatureType::kHole:
      return std::max(a, b);
    case SkinFeatureType::kScratch: {
      double r = 0;
      for (const auto& p : f.polyline_m) r = std::max(r, p.norm());
      return r + 0.5 * f.width_m;
    }
    case SkinFeatureType::kRivetRow:
      return (f.count - 1) * f.pitch_m + a;
    case SkinFeatureType::kRepairPatch:
      return std::hypot(a, b);
  }
  return 0;
}

double FeatureSlopeBound(const SkinDefect& f) {
  const double a = 0.5 * f.size_x_m;
  const double b = 0.5 * (f.size_y_m > 0 ? f.size_y_m : f.size_x_m);
  switch (f.type) {
    case SkinFeatureType::kDent:
    case SkinFeatureType::kProtrusion:
      // |∇ρ| ≤ 1 / min(a, b).
      return f.depth_m * ProfileSlopeBound(f.profile, f.depth_m, std::sqrt(a * b)) / std::min(a, b);
    case SkinFeatureType::kHole:
      return 0;
    case SkinFeatureType::kScratch:
      return 4.0 * f.depth_m / f.width_m;
    case SkinFeatureType::kRivetRow:
      return f.depth_m *
             ProfileSlopeBound(f.countersunk ? DefectProfile::kCosine : DefectProfile::kSphericalCap, f.depth_m, a) / a;
    case SkinFeatureType::kRepairPatch:
      return f.bevel_m > 0 ? 1.5 * f.depth_m / f.bevel_m : 0.0;
  }
  return 0;
}

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

}  // namespace

const char* SkinFeatureTypeName(SkinFeatureType type) {
  switch (type) {
    case SkinFeatureType::kDent: return "dent";
    case SkinFeatureType::kProtrusion: return "protrusion";
    case SkinFeatureType::kScratch: return "scratch";
    case SkinFeatureType::kHole: return "hole";
    case SkinFeatureType::kRivetRow: return "rivet_row";
    case SkinFeatureType::kRepairPatch: return "repair_patch";
  }
  return "?";
}

const char* DefectProfileName(DefectProfile profile) {
  switch (profile) {
    case DefectProfile::kGaussian: return "gaussian";
    case DefectProfile::kSphericalCap: return "spherical_cap";
    case DefectProfile::kCosine: return "cosine";
  }
  return "?";
}

bool SkinDefect::IsDefect() const {
  return type != SkinFeatureType::kRivetRow && type != SkinFeatureType::kRepairPatch;
}

bool SkinDefect::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "skin feature " + std::to_string(id) + " (" + SkinFeatureTypeName(type) + "): " + m;
    return false;
  };
  if (id == 0) return fail("id must be > 0 (0 is sound skin)");
  if (!(size_x_m > 0)) return fail("size_x_m = " + Num(size_x_m) + " must be > 0");
  if (size_y_m < 0) return fail("size_y_m = " + Num(size_y_m) + " must be >= 0");
  if (!(depth_m >= 0) || depth_m > 0.05) return fail("depth_m = " + Num(depth_m) + " must be in [0, 0.05]");
  if (type == SkinFeatureType::kScratch) {
    if (polyline_m.size() < 2) return fail("a scratch needs >= 2 polyline points");
    if (!(width_m > 0)) return fail("width_m = " + Num(width_m) + " must be > 0");
  }
  if (type == SkinFeatureType::kRivetRow) {
    if (count < 1) return fail("count = " + std::to_string(count) + " must be >= 1");
    if (count > 1 && pitch_m < size_x_m)
      return fail("pitch_m = " + Num(pitch_m) + " must be >= the head diameter " + Num(size_x_m));
  }
  if (type == SkinFeatureType::kRepairPatch && bevel_m < 0) return fail("bevel_m must be >= 0");
  return true;
}

double BaseSurface::Height(double x, double y) const {
  switch (kind) {
    case Kind::kPlane: return 0.0;
    case Kind::kCylinder: {
      const double R = std::abs(radius_m);
      const double s = radius_m >= 0 ? 1.0 : -1.0;
      return s * (std::sqrt(std::max(0.0, R * R - y * y)) - R);
    }
    case Kind::kSphere: {
      const double R = std::abs(radius_m);
      const double s = radius_m >= 0 ? 1.0 : -1.0;
      return s * (std::sqrt(std::max(0.0, R * R - x * x - y * y)) - R);
    }
    case Kind::kQuadric:
      return q0 + qx * x + qy * y + 0.5 * qxx * x * x + qxy * x * y + 0.5 * qyy * y * y;
    case Kind::kHeightGrid:
      return grid ? grid->Eval(x, y, nullptr) : 0.0;
  }
  return 0.0;
}

Eigen::Vector2d BaseSurface::Gradient(double x, double y) const {
  switch (kind) {
    case Kind::kPlane: return {0, 0};
    case Kind::kCylinder: {
      const double R = std::abs(radius_m);
      const double s = radius_m >= 0 ? 1.0 : -1.0;
      return {0, -s * y / std::sqrt(std::max(1e-300, R * R - y * y))};
    }
    case Kind::kSphere: {
      const double R = std::abs(radius_m);
      const double s = radius_m >= 0 ? 1.0 : -1.0;
      const double q = std::sqrt(std::max(1e-300, R * R - x * x - y * y));
      return {-s * x / q, -s * y / q};
    }
    case Kind::kQuadric:
      return {qx + qxx * x + qxy * y, qy + qxy * x + qyy * y};
    case Kind::kHeightGrid: {
      Eigen::Vector2d g(0, 0);
      if (grid) grid->Eval(x, y, &g);
      return g;
    }
  }
  return {0, 0};
}

namespace {

// Catmull-Rom weights for the 4 nodes around t ∈ [0, 1], and their derivatives (per unit t).
inline void CatmullRom(double t, double w[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t + 2 * t2 - t3);
  w[1] = 0.5 * (2 - 5 * t2 + 3 * t3);
  w[2] = 0.5 * (t + 4 * t2 - 3 * t3);
  w[3] = 0.5 * (-t2 + t3);
}
inline void CatmullRomDerivative(double t, double dw[4]) {
  const double t2 = t * t;
  dw[0] = 0.5 * (-1 + 4 * t - 3 * t2);
  dw[1] = 0.5 * (-10 * t + 9 * t2);
  dw[2] = 0.5 * (1 + 8 * t - 9 * t2);
  dw[3] = 0.5 * (-2 * t + 3 * t2);
}

}  // namespace

double HeightGrid::Eval(double x, double y, Eigen::Vector2d* grad) const {
  const double fx = (x - x0) / step, fy = (y - y0) / step;
  const int i = std::clamp(static_cast<int>(std::floor(fx)), 1, nx - 3);
  const int j = std::clamp(static_cast<int>(std::floor(fy)), 1, ny - 3);
  double wx[4], wy[4];
  CatmullRom(fx - i, wx);
  CatmullRom(fy - j, wy);
  const double* base = &z[static_cast<size_t>(j - 1) * nx + (i - 1)];
  double rows[4];
  for (int b = 0; b < 4; ++b) {
    const double* row = base + static_cast<size_t>(b) * nx;
    rows[b] = wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3];
  }
  const double v = wy[0] * rows[0] + wy[1] * rows[1] + wy[2] * rows[2] + wy[3] * rows[3];
  if (grad) {
    double dwx[4], dwy[4];
    CatmullRomDerivative(fx - i, dwx);
    CatmullRomDerivative(fy - j, dwy);
    double gx = 0;
    for (int b = 0; b < 4; ++b) {
      const double* row = base + static_cast<size_t>(b) * nx;
      gx += wy[b] * (dwx[0] * row[0] + dwx[1] * row[1] + dwx[2] * row[2] + dwx[3] * row[3]);
    }
    const double gy = dwy[0] * rows[0] + dwy[1] * rows[1] + dwy[2] * rows[2] + dwy[3] * rows[3];
    *grad = Eigen::Vector2d(gx / step, gy / step);
  }
  return v;
}

BaseSurface BaseSurface::FromFuselage(const FuselageShape& shape, const Eigen::Isometry3d& X_AP, double half_x_m,
                                      double half_y_m, double step_m) {
  if (!(step_m > 0) || !(half_x_m > 0) || !(half_y_m > 0))
    throw InputError("fuselage patch base: step " + Num(step_m) + " m and half sizes (" + Num(half_x_m) + ", " +
                     Num(half_y_m) + ") m must be > 0");
  auto g = std::make_shared<HeightGrid>();
  g->step = step_m;
  g->nx = 2 * (static_cast<int>(std::ceil(half_x_m / step_m)) + 2) + 1;
  g->ny = 2 * (static_cast<int>(std::ceil(half_y_m / step_m)) + 2) + 1;
  g->x0 = -0.5 * (g->nx - 1) * step_m;
  g->y0 = -0.5 * (g->ny - 1) * step_m;
  g->z.assign(static_cast<size_t>(g->nx) * g->ny, 0.0);
  const Eigen::Matrix3d R_PA = X_AP.linear().transpose();
  const Eigen::Vector3d o = X_AP.translation();
  const Eigen::Vector3d z_A = X_AP.linear().col(2);
  std::vector<Eigen::Vector2d> sol(g->z.size());  // (x, phi) per node
  auto fail = [&](double x, double y, const std::string& why) {
    return InputError("fuselage patch base: the skin is not a height field over the patch at P (" + Num(x) + ", " +
                      Num(y) + ") m (" + why + "); use a smaller footprint there");
  };
  // Newton on (x_s, phi): the skin point whose P coordinates are (x, y, ·).
  auto solve = [&](int i, int j, Eigen::Vector2d guess) {
    const double x = g->x0 + i * step_m, y = g->y0 + j * step_m;
    Eigen::Vector2d s = guess;
    for (int it = 0; it < 30; ++it) {
      if (s.x() < 1e-3 || s.x() > shape.length() - 1e-3) throw fail(x, y, "beyond the fuselage ends");
      Eigen::Vector3d dPdx, dPdphi;
      shape.Tangents(s.x(), s.y(), &dPdx, &dPdphi);
      const Eigen::Vector3d q = R_PA * (shape.Point(s.x(), s.y()) - o);
      const Eigen::Vector2d r(q.x() - x, q.y() - y);
      if (r.norm() < 1e-11) {
        const Eigen::Vector3d n = shape.Normal(s.x(), s.y());
        if (n.dot(z_A) < 0.25) throw fail(x, y, "the skin turns away from the patch normal");
        g->z[static_cast<size_t>(j) * g->nx + i] = q.z();
        sol[static_cast<size_t>(j) * g->nx + i] = s;
        return;
      }
      Eigen::Matrix2d J;
      const Eigen::Vector3d a = R_PA * dPdx, b = R_PA * dPdphi;
      J << a.x(), b.x(), a.y(), b.y();
      const double det = J.determinant();
      if (!(std::abs(det) > 1e-12)) throw fail(x, y, "singular parametrization");
      s -= J.inverse() * r;
    }
    throw fail(x, y, "no convergence");
  };
  double x_c = 0, phi_c = 0;
  shape.Project(o, &x_c, &phi_c);
  const int mi = g->nx / 2, mj = g->ny / 2;
  solve(mi, mj, Eigen::Vector2d(x_c, phi_c));
  auto at = [&](int i, int j) { return sol[static_cast<size_t>(j) * g->nx + i]; };
  for (int j = mj + 1; j < g->ny; ++j) solve(mi, j, at(mi, j - 1));
  for (int j = mj - 1; j >= 0; --j) solve(mi, j, at(mi, j + 1));
  for (int j = 0; j < g->ny; ++j) {
    for (int i = mi + 1; i < g->nx; ++i) solve(i, j, at(i - 1, j));
    for (int i = mi - 1; i >= 0; --i) solve(i, j, at(i + 1, j));
  }
  for (int j = 0; j < g->ny; ++j)
    for (int i = 0; i < g->nx; ++i) {
      const int i0 = std::max(0, i - 1), i1 = std::min(g->nx - 1, i + 1);
      const int j0 = std::max(0, j - 1), j1 = std::min(g->ny - 1, j + 1);
      const double gx = (g->z[static_cast<size_t>(j) * g->nx + i1] - g->z[static_cast<size_t>(j) * g->nx + i0]) /
                        ((i1 - i0) * step_m);
      const double gy = (g->z[static_cast<size_t>(j1) * g->nx + i] - g->z[static_cast<size_t>(j0) * g->nx + i]) /
                        ((j1 - j0) * step_m);
      g->max_slope = std::max(g->max_slope, std::hypot(gx, gy));
    }
  BaseSurface b;
  b.kind = Kind::kHeightGrid;
  b.grid = std::move(g);
  return b;
}


DefectPatch::DefectPatch(const Eigen::Isometry3d& X_AP, const BaseSurface& base, double half_x_m, double half_y_m,
                         std::vector<SkinDefect> features, int base_part)
    : X_AP_(X_AP), X_PA_(X_AP.inverse()), base_(base), half_x_(half_x_m), half_y_(half_y_m),
      features_(std::move(features)), base_part_(base_part) {
  if (base_part_ >= 0) replaced_parts_ = {base_part_};
  if (!(half_x_ > 0) || !(half_y_ > 0))
    throw InputError("defect patch: half sizes (" + Num(half_x_) + ", " + Num(half_y_) + ") m must be > 0");
  const double corner = std::hypot(half_x_, half_y_);
  if ((base_.kind == BaseSurface::Kind::kCylinder && std::abs(base_.radius_m) < 1.2 * half_y_) ||
      (base_.kind == BaseSurface::Kind::kSphere && std::abs(base_.radius_m) < 1.2 * corner))
    throw InputError("defect patch: base radius " + Num(base_.radius_m) + " m too small for a footprint of " +
                     Num(2 * half_x_) + " x " + Num(2 * half_y_) + " m");
  double neg = 0, pos = 0;
  double slope = 0;
  for (const auto& f : features_) {
    std::string err;
    if (!f.IsValid(&err)) throw InputError("defect patch: " + err);
    const Eigen::Vector3d p_P = X_PA_ * f.p_A;
    centre_P_.emplace_back(p_P.x(), p_P.y());
    cos_.push_back(std::cos(f.orientation_rad));
    sin_.push_back(std::sin(f.orientation_rad));
    reach_.push_back(FeatureReach(f));
    slope_.push_back(FeatureSlopeBound(f));
    slope += slope_.back();
    const bool inward = f.type == SkinFeatureType::kDent || f.type == SkinFeatureType::kScratch ||
                        (f.type == SkinFeatureType::kRivetRow && f.countersunk);
    if (f.type != SkinFeatureType::kHole) (inward ? neg : pos) += f.depth_m;
  }
  // Base slope and height range over the footprint: gradients of these bases grow toward the
  // corners (cylinder/sphere) or are linear (quadric), so the corners bound |∇|; heights are
  // sampled on a grid with a slope-based margin.
  double base_slope = 0;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2)
      base_slope = std::max(base_slope, base_.Gradient(sx * half_x_, sy * half_y_).norm());
  // A sampled height field has no monotone gradient: take the bound over all of its nodes.
  if (base_.kind == BaseSurface::Kind::kHeightGrid && base_.grid) base_slope = std::max(base_slope, 1.1 * base_.grid->max_slope);
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  constexpr int kSamples = 16;
  for (int i = 0; i <= kSamples; ++i)
    for (int j = 0; j <= kSamples; ++j) {
      const double z = base_.Height(half_x_ * (2.0 * i / kSamples - 1), half_y_ * (2.0 * j / kSamples - 1));
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
    }
  const double cell = 2.0 * std::max(half_x_, half_y_) / kSamples;
  z_min_ = zmin - base_slope * cell - neg - 1e-5;
  z_max_ = zmax + base_slope * cell + pos + 1e-5;
  base_slope_ = base_slope;
  lipschitz_ = (base_slope + slope) * 1.05 + 1e-9;
  replace_tol_ = std::max(0.01, 2.0 * (neg + pos) + 0.005);
}

DefectPatch DefectPatch::OverMesh(const TriangleMesh& mesh, int base_part, const Eigen::Vector3d& p_A,
                                  const Eigen::Vector3d& n_hint_A, const Eigen::Vector3d& tangent_A, double half_x_m,
                                  double half_y_m, std::vector<SkinDefect> features) {
  double radius = 1.5 * std::max(half_x_m, half_y_m);
  std::vector<int> near;
  for (int attempt = 0; attempt < 10; ++attempt, radius *= 1.5) {
    near.clear();
    for (size_t i = 0; i < mesh.positions.size(); ++i)
      if ((mesh.positions[i].cast<double>() - p_A).norm() < radius &&
          mesh.normals[i].cast<double>().dot(n_hint_A) > 0.3)
        near.push_back(static_cast<int>(i));
    if (near.size() >= 12) break;
  }
  if (near.size() < 12)
    throw InputError("defect patch over mesh: fewer than 12 vertices facing the hint normal near (" + Num(p_A.x()) +
                     ", " + Num(p_A.y()) + ", " + Num(p_A.z()) + ") m in A");
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int i : near) n += mesh.normals[i].cast<double>();
  if (n.dot(n_hint_A) < 0) n = -n;
  const Eigen::Isometry3d X_AP = FrameFromNormal(p_A, n.normalized(), tangent_A);
  const Eigen::Isometry3d X_PA = X_AP.inverse();
  // Least squares z = q0 + qx x + qy y + ½qxx x² + qxy xy + ½qyy y², weighted toward the centre.
  Eigen::MatrixXd M(near.size(), 6);
  Eigen::VectorXd z(near.size());
  for (size_t k = 0; k < near.size(); ++k) {
    const Eigen::Vector3d q = X_PA * mesh.positions[near[k]].cast<double>();
    const double w = 1.0 / (1.0 + (q.head<2>().norm() / radius));
    M.row(k) << w, w * q.x(), w * q.y(), w * 0.5 * q.x() * q.x(), w * q.x() * q.y(), w * 0.5 * q.y() * q.y();
    z(k) = w * q.z();
  }
  const Eigen::VectorXd c = M.colPivHouseholderQr().solve(z);
  BaseSurface base;
  base.kind = BaseSurface::Kind::kQuadric;
  base.q0 = c(0);
  base.qx = c(1);
  base.qy = c(2);
  base.qxx = c(3);
  base.qxy = c(4);
  base.qyy = c(5);
  return DefectPatch(X_AP, base, half_x_m, half_y_m, std::move(features), base_part);
}

DefectPatch DefectPatch::OverFuselage(const FuselageShape& shape, int base_part, const Eigen::Vector3d& p_A,
                                      const Eigen::Vector3d& tangent_A, double half_x_m, double half_y_m,
                                      std::vector<SkinDefect> features, std::vector<int> replaced_parts) {
  double x = 0, phi = 0;
  const double dist = shape.Project(p_A, &x, &phi);
  if (!(std::abs(dist) < 0.5))
    throw InputError("defect patch over the fuselage: point (" + Num(p_A.x()) + ", " + Num(p_A.y()) + ", " +
                     Num(p_A.z()) + ") m in A is " + Num(dist) + " m from the skin (need < 0.5 m)");
  const Eigen::Isometry3d X_AP = FrameFromNormal(shape.Point(x, phi), shape.Normal(x, phi), tangent_A);
  DefectPatch patch(X_AP, BaseSurface::FromFuselage(shape, X_AP, half_x_m, half_y_m), half_x_m, half_y_m,
                    std::move(features), base_part);
  if (!replaced_parts.empty()) patch.set_replaced_parts(std::move(replaced_parts));
  return patch;
}

double DefectPatch::Displacement(double x, double y, uint32_t* feature_id) const {
  double total = 0, best = -1;
  uint32_t id = 0;
  bool hole = false;
  for (size_t k = 0; k < features_.size(); ++k) {
    const double dx = x - centre_P_[k].x(), dy = y - centre_P_[k].y();
    if (dx * dx + dy * dy >= reach_[k] * reach_[k]) continue;
    const double u = cos_[k] * dx + sin_[k] * dy;
    const double v = -sin_[k] * dx + cos_[k] * dy;
    const FeatureEval e = EvalFeature(features_[k], u, v);
    total += e.disp;
    if (e.covered && !hole && (e.hole || std::abs(e.disp) > best)) {
      best = std::abs(e.disp);
      id = features_[k].id;
      hole = e.hole;
    }
  }
  if (feature_id) *feature_id = id;
  return total;
}

bool DefectPatch::InHole(double x, double y) const {
  for (size_t k = 0; k < features_.size(); ++k) {
    if (features_[k].type != SkinFeatureType::kHole) continue;
    const double dx = x - centre_P_[k].x(), dy = y - centre_P_[k].y();
    const double u = cos_[k] * dx + sin_[k] * dy;
    const double v = -sin_[k] * dx + cos_[k] * dy;
    if (EvalFeature(features_[k], u, v).hole) return true;
  }
  return false;
}

double DefectPatch::Height(double x, double y) const { return base_.Height(x, y) + Displacement(x, y, nullptr); }

Eigen::Vector3d DefectPatch::NormalP(double x, double y) const {
  // Base gradient analytic; the displacement's by central differences (the features have
  // no closed-form gradient everywhere: scratches, bevels).
  Eigen::Vector2d g = base_.Gradient(x, y);
  const double h = kNormalStepM;
  g.x() += (Displacement(x + h, y, nullptr) - Displacement(x - h, y, nullptr)) / (2 * h);
  g.y() += (Displacement(x, y + h, nullptr) - Displacement(x, y - h, nullptr)) / (2 * h);
  return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}

bool DefectPatch::Intersect(const Eigen::Vector3d& o_A, const Eigen::Vector3d& d_A, double tnear, double tfar,
                            PatchHit* hit) const {
  const Eigen::Vector3d o = X_PA_ * o_A;
  const Eigen::Vector3d d = X_PA_.linear() * d_A;
  // Clip to the footprint box (slabs).
  double t0 = tnear, t1 = tfar;
  const double lo[3] = {-half_x_, -half_y_, z_min_};
  const double hi[3] = {half_x_, half_y_, z_max_};
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-300) {
      if (o[a] < lo[a] || o[a] > hi[a]) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  // Lipschitz marching: |d/dt (z(t) − h(x(t), y(t)))| ≤ |d_z| + L |d_xy|, so stepping by
  // |f| / that bound never crosses the surface; it converges onto the first root. L is local:
  // a step is at most |f| / |d_z| long, so it moves at most R = |f| |d_xy| / |d_z| across the
  // tangent plane, and only features whose reach comes within R of the current point add
  // their slope bound (far from features the base slope alone sets the step: ~3 steps/ray).
  const double dxy = std::hypot(d.x(), d.y()), adz = std::abs(d.z());
  double t = t0;
  for (int i = 0; i < kMaxMarchSteps; ++i) {
    const Eigen::Vector3d p = o + t * d;
    const double xc = std::clamp(p.x(), -half_x_, half_x_), yc = std::clamp(p.y(), -half_y_, half_y_);
    uint32_t id = 0;
    const double disp = Displacement(xc, yc, &id);
    const double base_z = base_.Height(xc, yc);
    const double f = p.z() - base_z - disp;
    if (std::abs(f) < kHitEpsilonM) {
      if (t - tnear < kSelfHitM) {  // the ray starts on this surface: step off it
        t += kSelfHitM;
        continue;
      }
      if (InHole(xc, yc)) return false;  // the surface is absent there: the ray goes through
      if (hit) {
        const Eigen::Vector3d s_P(xc, yc, base_z + disp);
        hit->t = t;
        hit->p_A = X_AP_ * s_P;
        hit->n_A = X_AP_.linear() * NormalP(xc, yc);
        hit->p_base_A = X_AP_ * Eigen::Vector3d(xc, yc, base_z);
        hit->true_depth_m = disp;
        hit->feature_id = id;
      }
      return true;
    }
    const double af = std::abs(f);
    const double R = adz > 1e-12 ? af * dxy / adz : std::numeric_limits<double>::infinity();
    double L = base_slope_;
    for (size_t k = 0; k < features_.size(); ++k) {
      const double ex = xc - centre_P_[k].x(), ey = yc - centre_P_[k].y();  // clamping is 1-Lipschitz
      const double reach = reach_[k] + R;
      if (ex * ex + ey * ey < reach * reach) L += slope_[k];
    }
    t += af / (adz + (L * 1.05 + 1e-9) * dxy);
    if (t > t1) return false;
  }
  return false;  // tangent ray that never converged: treated as a miss
}

bool DefectPatch::Replaces(const Eigen::Vector3d& p_A) const {
  const Eigen::Vector3d p = X_PA_ * p_A;
  if (std::abs(p.x()) > half_x_ || std::abs(p.y()) > half_y_) return false;
  return std::abs(p.z() - base_.Height(p.x(), p.y())) < replace_tol_;
}

Eigen::AlignedBox3d DefectPatch::BoundsA() const {
  Eigen::AlignedBox3d box;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c((i & 1) ? half_x_ : -half_x_, (i & 2) ? half_y_ : -half_y_, (i & 4) ? z_max_ : z_min_);
    box.extend(X_AP_ * c);
  }
  const Eigen::Vector3d margin = Eigen::Vector3d::Constant(1e-5);
  box.min() -= margin;
  box.max() += margin;
  return box;
}

}  // namespace preflight
