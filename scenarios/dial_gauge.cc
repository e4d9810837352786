#include "scenarios/dial_gauge.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "sim/error.h"

namespace preflight {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Violation tolerance of the support-plane simplex: a picometre, far below any graduation and
// far above the rounding of heights of a few centimetres (1e-17 m).
constexpr double kSupportTol = 1e-12;
// Below this 1 − cos(tilt) the rim's ellipse differs from its circle by < R·1e-6 (17 nm for the
// 34 mm stand, times the skin's slope relative to the stand, ≤ 0.1: < 2 nm of reading): no
// further fixed-point iteration on the tilt.
constexpr double kTiltIterTol = 1e-6;
constexpr int kMaxTiltIters = 6;
// Coarse-grid candidates refined by the pattern search (several local maxima: rivets, two dents).
constexpr int kCandidates = 4;
// Pattern-search moves per step size (a bound), and the improvement a move needs: a nanometre,
// ≪ the graduation, so plateaus (a ring inside a spherical cap reads the same everywhere) end
// the search instead of drifting on rounding noise.
constexpr int kMaxMovesPerLevel = 64;
constexpr double kMinGain = 1e-9;

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

void CheckOptions(const DialGaugeOptions& o) {
  std::string error;
  if (!o.IsValid(&error)) throw InputError("dial gauge options: " + error);
}

// Barycentric coordinates of p in the triangle (a, b, c).
Eigen::Vector3d Barycentric(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                            const Eigen::Vector2d& p) {
  const Eigen::Vector2d e1 = b - a, e2 = c - a, d = p - a;
  const double det = e1.x() * e2.y() - e1.y() * e2.x();
  const double s = (d.x() * e2.y() - d.y() * e2.x()) / det;
  const double t = (e1.x() * d.y() - e1.y() * d.x()) / det;
  return {1.0 - s - t, s, t};
}

// The surface sampled on a regular raster, interpolated bilinearly: the coarse search only
// (its job is to find the basins; every reported number comes from the exact height).
struct Raster {
  double x0 = 0, y0 = 0, step = 1;
  int nx = 0, ny = 0;
  std::vector<double> z;
  double operator()(double x, double y) const {
    const double fx = std::clamp((x - x0) / step, 0.0, nx - 1.000001);
    const double fy = std::clamp((y - y0) / step, 0.0, ny - 1.000001);
    const int i = static_cast<int>(fx), j = static_cast<int>(fy);
    const double u = fx - i, v = fy - j;
    const double* r0 = &z[static_cast<size_t>(j) * nx + i];
    const double* r1 = r0 + nx;
    return (1 - v) * ((1 - u) * r0[0] + u * r0[1]) + v * ((1 - u) * r1[0] + u * r1[1]);
  }
};

// The instrument: rim directions tabulated once, the last simplex basis kept as a warm start
// (neighbouring positions rest on nearly the same rim points).
class Gauge {
 public:
  explicit Gauge(const DialGaugeOptions& o) : o_(o), cos_(o.rim_samples), sin_(o.rim_samples) {
    for (int k = 0; k < o.rim_samples; ++k) {
      cos_[k] = std::cos(2.0 * M_PI * k / o.rim_samples);
      sin_[k] = std::sin(2.0 * M_PI * k / o.rim_samples);
    }
    q_.resize(o.rim_samples);
    h_.resize(o.rim_samples);
    ResetBasis();
  }

  int placements() const { return placements_; }

  // Raw placement (see the header). exact = false (coarse search): one pass with the rim on its
  // untilted circle and the probe along z_P (errors of order R·tilt², tilt·probe).
  template <class H>
  DialGaugeStand Place(const H& height, const Eigen::Vector2d& c, bool exact) {
    ++placements_;
    DialGaugeStand stand;
    const int n = o_.rim_samples;
    const double radius = 0.5 * o_.stand_diameter_m;
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    Eigen::Vector3d abc = Eigen::Vector3d::Zero();
    for (int it = 0; it < kMaxTiltIters; ++it) {
      // In-plane orthonormal basis (u, v) of the stand for the current axis: the rim samples
      // lie on the ellipse the tilted ring projects to.
      Eigen::Vector3d u = Eigen::Vector3d::UnitX() - normal.x() * normal;
      u.normalize();
      const Eigen::Vector3d v = normal.cross(u);
      const Eigen::Vector2d u2 = radius * u.head<2>(), v2 = radius * v.head<2>();
      for (int k = 0; k < n; ++k) {
        q_[k] = cos_[k] * u2 + sin_[k] * v2;
        h_[k] = height(c.x() + q_[k].x(), c.y() + q_[k].y());
        if (!std::isfinite(h_[k])) {
          stand.probe_m = kNaN;
          return stand;
        }
      }
      abc = SupportPlane();
      const Eigen::Vector3d next = Eigen::Vector3d(-abc[1], -abc[2], 1.0).normalized();
      const bool settled =
          !exact || (it == 0 && 1.0 - next.z() <= kTiltIterTol) || (it > 0 && (next - normal).norm() <= kTiltIterTol);
      normal = next;
      if (settled) break;
    }
    stand.n_P = normal;
    stand.p_PC = Eigen::Vector3d(c.x(), c.y(), abc[0]);
    const double z0 = height(c.x(), c.y());
    if (!std::isfinite(z0)) {
      stand.probe_m = kNaN;
      return stand;
    }
    double t0 = 0, g0 = abc[0] - z0;
    if (!exact || (normal.x() == 0 && normal.y() == 0)) {
      stand.probe_m = g0;
      return stand;
    }
    // Probe along −n from the ring centre: root of g(t) = (C_z − t n_z) − z(C_xy − t n_xy),
    // by the secant method (g' ≈ −n_z: two or three steps).
    double t1 = g0 / normal.z();
    for (int it = 0; it < 12; ++it) {
      const double g1 = (abc[0] - t1 * normal.z()) - height(c.x() - t1 * normal.x(), c.y() - t1 * normal.y());
      if (!std::isfinite(g1)) {
        stand.probe_m = kNaN;
        return stand;
      }
      if (g1 == g0 || std::abs(t1 - t0) < 1e-13) break;
      const double t2 = t1 - g1 * (t1 - t0) / (g1 - g0);
      t0 = t1;
      g0 = g1;
      t1 = t2;
    }
    stand.probe_m = t1;
    return stand;
  }

 private:
  void ResetBasis() {
    const int n = o_.rim_samples;
    idx_[0] = 0, idx_[1] = n / 3, idx_[2] = (2 * n) / 3;
  }

  // The stand plane z = abc[0] + abc[1]·qx + abc[2]·qy over the rim samples (q_k offsets from
  // the ring centre, h_k surface heights): the plane on or above every sample with the lowest
  // centre. Its dual is max Σλ_k h_k s.t. Σλ_k = 1, Σλ_k q_k = 0, λ ≥ 0 (the upper convex hull
  // of the lifted samples above the centre), solved by the simplex method: the basis is a
  // triangle of samples containing the centre; the most violated sample enters, the ratio test
  // on the barycentric coordinates picks the one that leaves (the centre stays inside).
  Eigen::Vector3d SupportPlane() {
    const int n = o_.rim_samples;
    // Warm start: the previous basis if its triangle still contains the centre.
    {
      const Eigen::Vector3d alpha = Barycentric(q_[idx_[0]], q_[idx_[1]], q_[idx_[2]], Eigen::Vector2d::Zero());
      if (!(alpha.minCoeff() >= 0)) ResetBasis();
    }
    Eigen::Vector3d abc = Eigen::Vector3d::Zero();
    for (int iter = 0; iter < 20 * n; ++iter) {
      Eigen::Matrix3d m;
      Eigen::Vector3d rhs;
      for (int r = 0; r < 3; ++r) {
        m.row(r) << 1.0, q_[idx_[r]].x(), q_[idx_[r]].y();
        rhs[r] = h_[idx_[r]];
      }
      abc = m.partialPivLu().solve(rhs);
      int worst = -1;
      double worst_v = kSupportTol;
      for (int k = 0; k < n; ++k) {
        const double v = h_[k] - (abc[0] + abc[1] * q_[k].x() + abc[2] * q_[k].y());
        if (v > worst_v) {
          worst_v = v;
          worst = k;
        }
      }
      if (worst < 0) break;
      const Eigen::Vector2d& a = q_[idx_[0]];
      const Eigen::Vector2d& b = q_[idx_[1]];
      const Eigen::Vector2d& c = q_[idx_[2]];
      const Eigen::Vector3d alpha = Barycentric(a, b, c, Eigen::Vector2d::Zero());
      const Eigen::Vector3d beta = Barycentric(a, b, c, q_[worst]);
      int leave = -1;
      double best_ratio = std::numeric_limits<double>::infinity();
      for (int r = 0; r < 3; ++r) {
        if (beta[r] > 1e-12) {
          const double ratio = std::max(0.0, alpha[r]) / beta[r];
          if (ratio < best_ratio) {
            best_ratio = ratio;
            leave = r;
          }
        }
      }
      if (leave < 0) break;  // cannot happen (Σβ = 1); defensive
      idx_[leave] = worst;
    }
    return abc;
  }

  DialGaugeOptions o_;
  std::vector<double> cos_, sin_;
  std::vector<Eigen::Vector2d> q_;
  std::vector<double> h_;
  int idx_[3] = {0, 0, 0};
  int placements_ = 0;
};

}  // namespace

bool DialGaugeOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(stand_diameter_m > 0) || !std::isfinite(stand_diameter_m))
    return fail("stand_diameter_m = " + Num(stand_diameter_m) + " (need a finite value > 0)");
  if (rim_samples < 6 || rim_samples > 100000)
    return fail("rim_samples = " + std::to_string(rim_samples) + " (need 6 to 100000)");
  if (!(search_radius_m >= 0) || !std::isfinite(search_radius_m))
    return fail("search_radius_m = " + Num(search_radius_m) + " (need a finite value >= 0)");
  if (!(search_step_m > 0) || !std::isfinite(search_step_m))
    return fail("search_step_m = " + Num(search_step_m) + " (need a finite value > 0)");
  if (search_radius_m / search_step_m > 1000)
    return fail("search_radius_m / search_step_m = " + Num(search_radius_m / search_step_m) +
                " (need <= 1000: too many positions)");
  if (!(refine_step_m > 0) || !std::isfinite(refine_step_m))
    return fail("refine_step_m = " + Num(refine_step_m) + " (need a finite value > 0)");
  if (!(resolution_m >= 0) || !std::isfinite(resolution_m))
    return fail("resolution_m = " + Num(resolution_m) + " (need a finite value >= 0)");
  return true;
}

DialGaugeStand PlaceDialGauge(const HeightFunction& height_P, const Eigen::Vector2d& position_P,
                              const DialGaugeOptions& options) {
  CheckOptions(options);
  Gauge gauge(options);
  return gauge.Place(height_P, position_P, true);
}

double DialGaugeReadingAt(const HeightFunction& height_P, const HeightFunction& base_height_P,
                          const Eigen::Vector2d& position_P, const DialGaugeOptions& options) {
  CheckOptions(options);
  Gauge gauge(options);
  const double s = gauge.Place(height_P, position_P, true).probe_m;
  const double b = gauge.Place(base_height_P, position_P, true).probe_m;
  return std::isfinite(s) && std::isfinite(b) ? s - b : kNaN;
}

DialGaugeResult DialGaugeMax(const HeightFunction& height_P, const HeightFunction& base_height_P,
                             const Eigen::Vector2d& centre_P, DialGaugeSense sense,
                             const DialGaugeOptions& options) {
  CheckOptions(options);
  Gauge gauge(options);
  DialGaugeResult result;
  result.position_P = centre_P;
  const double sign = sense == DialGaugeSense::kDent ? 1.0 : -1.0;
  const double radius = 0.5 * options.stand_diameter_m;
  const double step = options.search_step_m;
  auto base_probe = [&](const Eigen::Vector2d& p) { return gauge.Place(base_height_P, p, true).probe_m; };
  auto surface_probe = [&](const Eigen::Vector2d& p) { return gauge.Place(height_P, p, true).probe_m; };

  // Coarse stage: the disc of positions at `step`, on a bilinear raster of the surface (step
  // ≤ 0.5 mm: interpolation error ≤ step²·curvature/8, a few µm on a 5 mm dent), zeroed with the
  // base reading at the centre (exactly constant on a cylinder, slowly varying otherwise).
  const double base0 = base_probe(centre_P);
  if (!std::isfinite(base0)) {
    result.value_m = result.raw_m = kNaN;
    result.placements = gauge.placements();
    return result;
  }
  const double reach = options.search_radius_m + radius + 2 * std::min(0.5e-3, 0.5 * step);
  Raster raster;
  raster.step = std::max(std::min(0.5e-3, 0.5 * step), 2 * reach / 400);  // ≤ 401² nodes
  raster.nx = raster.ny = static_cast<int>(std::ceil(2 * reach / raster.step)) + 1;
  raster.x0 = centre_P.x() - reach;
  raster.y0 = centre_P.y() - reach;
  raster.z.resize(static_cast<size_t>(raster.nx) * raster.ny);
  for (int j = 0; j < raster.ny; ++j)
    for (int i = 0; i < raster.nx; ++i)
      raster.z[static_cast<size_t>(j) * raster.nx + i] =
          height_P(raster.x0 + i * raster.step, raster.y0 + j * raster.step);

  struct Candidate {
    double value;
    Eigen::Vector2d p;
  };
  std::vector<Candidate> grid;
  // Row-major from −y, −x: a fixed order; ties keep the first.
  const int k = static_cast<int>(std::floor(options.search_radius_m / step + 1e-9));
  const double r2 = (options.search_radius_m / step) * (options.search_radius_m / step) + 1e-9;
  for (int j = -k; j <= k; ++j) {
    for (int i = -k; i <= k; ++i) {
      if (i * i + j * j > r2) continue;
      const Eigen::Vector2d p = centre_P + step * Eigen::Vector2d(i, j);
      const double v = sign * (gauge.Place(raster, p, false).probe_m - base0);
      if (std::isfinite(v)) grid.push_back({v, p});
    }
  }
  std::stable_sort(grid.begin(), grid.end(), [](const Candidate& a, const Candidate& b) { return a.value > b.value; });
  // The best few distinct basins (a candidate next to a better one climbs the same hill).
  std::vector<Candidate> starts;
  for (const auto& c : grid) {
    if (static_cast<int>(starts.size()) >= kCandidates) break;
    bool near = false;
    for (const auto& s : starts) near = near || (s.p - c.p).norm() < 1.5 * step;
    if (!near) starts.push_back(c);
  }

  // Pattern search on the exact surface from each start: 8 neighbours at ±h, move on an
  // improvement of kMinGain, else halve h down to refine_step_m; positions stay within the search disc
  // (plus one coarse step). The base reading is taken at the start (it changes by far less than
  // a graduation over a step) and again, exactly, where the search ends.
  const double limit = options.search_radius_m + step;
  bool found = false;
  Candidate best{0, centre_P};
  for (const Candidate& start : starts) {
    const double base_s = base_probe(start.p);
    if (!std::isfinite(base_s)) continue;
    auto score = [&](const Eigen::Vector2d& p) { return sign * (surface_probe(p) - base_s); };
    Candidate c{score(start.p), start.p};
    if (!std::isfinite(c.value)) continue;
    for (double hstep = 0.5 * step; hstep >= options.refine_step_m * (1 - 1e-9); hstep *= 0.5) {
      for (int move = 0; move < kMaxMovesPerLevel; ++move) {
        Candidate next = c;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            if (di == 0 && dj == 0) continue;
            const Eigen::Vector2d p = c.p + hstep * Eigen::Vector2d(di, dj);
            if ((p - centre_P).norm() > limit) continue;
            const double v = score(p);
            if (std::isfinite(v) && v > next.value + kMinGain) next = {v, p};
          }
        }
        if (next.p == c.p) break;
        c = next;
      }
    }
    const double exact = sign * (surface_probe(c.p) - base_probe(c.p));
    if (std::isfinite(exact) && (!found || exact > best.value)) {
      best = {exact, c.p};
      found = true;
    }
  }
  result.placements = gauge.placements();
  if (!found) {
    result.value_m = result.raw_m = kNaN;
    return result;
  }
  result.raw_m = std::max(0.0, best.value);
  result.position_P = best.p;
  const double res = options.resolution_m;
  result.value_m = res > 0 ? std::max(0.0, std::round(best.value / res) * res) : result.raw_m;
  return result;
}

double DialGaugeDepth(const HeightFunction& height_P, const HeightFunction& base_height_P,
                      const Eigen::Vector2d& centre_P, const DialGaugeOptions& options) {
  return DialGaugeMax(height_P, base_height_P, centre_P, DialGaugeSense::kDent, options).value_m;
}

}  // namespace preflight
