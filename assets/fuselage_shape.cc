// The analytic A320 fuselage outer mould line (SPEC §4). Profiles are fitted by eye to
// published A320 side/top views: nose tip Z 3.40, radome joint X 2.30 (lower joint at
// Z ~2.6, Y ~+-0.8 where the radome latches sit), windscreen X ~2.4-3.3, constant section
// 3.95 x 4.14 m from X 6.5, belly up-sweep from X ~24, tail cone end Z ~5.2 (APU exhaust).
#include "assets/fuselage_shape.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace preflight {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// Fritsch-Carlson monotone slopes for knots (t, y); end slopes fixed when finite.
std::vector<double> MonotoneSlopes(const std::vector<double>& t, const std::vector<double>& y, double m0,
                                   double m1) {
  const size_t n = t.size();
  std::vector<double> d(n - 1), m(n);
  for (size_t i = 0; i + 1 < n; ++i) d[i] = (y[i + 1] - y[i]) / (t[i + 1] - t[i]);
  m[0] = d[0];
  m[n - 1] = d[n - 2];
  for (size_t i = 1; i + 1 < n; ++i) {
    if (d[i - 1] * d[i] <= 0) {
      m[i] = 0;
    } else {
      // Weighted harmonic mean (Fritsch-Butland), keeps monotonicity and is C1.
      const double h0 = t[i] - t[i - 1], h1 = t[i + 1] - t[i];
      const double w0 = 2 * h1 + h0, w1 = h1 + 2 * h0;
      m[i] = (w0 + w1) / (w0 / d[i - 1] + w1 / d[i]);
    }
  }
  if (std::isfinite(m0)) m[0] = m0;
  if (std::isfinite(m1)) m[n - 1] = m1;
  return m;
}

}  // namespace

double FuselageShape::Spline::Eval(double s, double* dy) const {
  const size_t n = t.size();
  if (s <= t.front()) {
    if (dy) *dy = m.front();
    return y.front() + m.front() * (s - t.front());
  }
  if (s >= t.back()) {
    if (dy) *dy = m.back();
    return y.back() + m.back() * (s - t.back());
  }
  size_t i = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), s) - t.begin()) - 1;
  i = std::min(i, n - 2);
  const double h = t[i + 1] - t[i], u = (s - t[i]) / h;
  const double u2 = u * u, u3 = u2 * u;
  const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
  if (dy) {
    const double d00 = 6 * u2 - 6 * u, d10 = 3 * u2 - 4 * u + 1, d01 = -6 * u2 + 6 * u, d11 = 3 * u2 - 2 * u;
    *dy = (d00 * y[i] + d01 * y[i + 1]) / h + d10 * m[i] + d11 * m[i + 1];
  }
  return h00 * y[i] + h10 * h * m[i] + h01 * y[i + 1] + h11 * h * m[i + 1];
}

FuselageShape::FuselageShape(const A320Params& p) { Init(p, p.height_offset); }
FuselageShape::FuselageShape(const A320Params& p, double dz) { Init(p, dz); }

void FuselageShape::Init(const A320Params& p, double dz) {
  length_ = p.length;
  dz_ = dz;
  nose_end_ = 6.5;
  tail_start_ = p.length - 13.57;  // belly up-sweep starts at X ~24 for the 37.57 m A320
  tip_z_ = p.nose_tip_z + dz;
  top_z_ = p.fuselage_axis_z + 0.5 * p.fuselage_height + dz;
  belly_z_ = p.fuselage_axis_z - 0.5 * p.fuselage_height + dz;
  half_width_ = 0.5 * p.fuselage_width;
  exponent_ = 2.0;
  const double inf = std::numeric_limits<double>::infinity();
  auto nose = [&](const std::vector<double>& xs, const std::vector<double>& fr) {
    Spline s;
    for (double x : xs) s.t.push_back(std::sqrt(x / nose_end_));
    s.y = fr;
    s.m = MonotoneSlopes(s.t, s.y, inf, 0.0);  // zero slope at the constant section
    return s;
  };
  // Nose fractions of the full rise (0 at the tip, 1 at the constant section). Knots in X.
  // Upper line: radome top, windscreen base (X 2.3), windscreen top (X 3.3), cockpit roof.
  nose_top_ = nose({0, 0.6, 1.4, 2.3, 3.3, 4.5, 6.5}, {0, 0.214, 0.389, 0.525, 0.786, 0.934, 1.0});
  // Lower line: flatter than the upper one (drop 1.57 m vs rise 2.57 m).
  nose_bot_ = nose({0, 0.6, 1.4, 2.3, 3.5, 5.0, 6.5}, {0, 0.287, 0.522, 0.701, 0.873, 0.968, 1.0});
  // Half width: radome base ~2.6 m wide at the joint.
  nose_w_ = nose({0, 0.6, 1.4, 2.3, 3.3, 4.5, 6.5}, {0, 0.365, 0.532, 0.658, 0.785, 0.911, 1.0});
  // Tail offsets (metres) from the constant-section value, knots in X relative to the length.
  const double L = p.length;
  auto tail = [&](const std::vector<double>& from_end, const std::vector<double>& off) {
    Spline s;
    s.t.push_back(nose_end_);
    s.y.push_back(0.0);
    for (size_t i = 0; i < from_end.size(); ++i) {
      s.t.push_back(L - from_end[i]);
      s.y.push_back(off[i]);
    }
    s.m = MonotoneSlopes(s.t, s.y, 0.0, inf);
    return s;
  };
  tail_bot_ = tail({13.57, 10.57, 6.57, 3.07, 0.0}, {0.0, 0.32, 1.12, 2.12, 3.15});  // up-sweep
  tail_top_ = tail({7.57, 4.57, 2.07, 0.0}, {0.0, 0.11, 0.29, 0.55});
  tail_w_ = tail({8.57, 5.57, 2.57, 0.0}, {0.0, 0.145, 0.755, half_width_ - 0.22});
}

FuselageSection FuselageShape::Section(double x) const {
  x = std::clamp(x, 0.0, length_);
  FuselageSection s;
  s.exponent = exponent_;
  double top, bot, hw, dtop, dbot, dhw;
  if (x < nose_end_) {
    const double xe = std::max(x, 1e-12);
    const double u = std::sqrt(xe / nose_end_);
    const double du = 0.5 / std::sqrt(xe * nose_end_);
    double ft, fb, fw;
    top = tip_z_ + (top_z_ - tip_z_) * nose_top_.Eval(u, &ft);
    bot = tip_z_ - (tip_z_ - belly_z_) * nose_bot_.Eval(u, &fb);
    hw = half_width_ * nose_w_.Eval(u, &fw);
    if (x <= 0) top = bot = tip_z_, hw = 0;
    dtop = (top_z_ - tip_z_) * ft * du;
    dbot = -(tip_z_ - belly_z_) * fb * du;
    dhw = half_width_ * fw * du;
  } else {
    double a, b, c;
    top = top_z_ - tail_top_.Eval(x, &a);
    bot = belly_z_ + tail_bot_.Eval(x, &b);
    hw = half_width_ - tail_w_.Eval(x, &c);
    dtop = -a;
    dbot = b;
    dhw = -c;
  }
  s.zc = 0.5 * (top + bot);
  s.half_height_top = s.half_height_bottom = 0.5 * (top - bot);
  s.half_width = hw;
  s.d_zc = 0.5 * (dtop + dbot);
  s.d_half_height_top = s.d_half_height_bottom = 0.5 * (dtop - dbot);
  s.d_half_width = dhw;
  return s;
}

namespace {

// rho(phi) and d rho / d phi of the superellipse (rho = 1 for n = 2).
void Rho(double n, double S, double C, double* rho, double* drho) {
  if (n == 2.0) {
    *rho = 1.0;
    *drho = 0.0;
    return;
  }
  const double as = std::abs(S), ac = std::abs(C);
  const double sum = std::pow(as, n) + std::pow(ac, n);
  *rho = std::pow(sum, -1.0 / n);
  const double sgs = S < 0 ? -1.0 : 1.0, sgc = C < 0 ? -1.0 : 1.0;
  *drho = -std::pow(*rho, n + 1) * (std::pow(as, n - 1) * sgs * C - std::pow(ac, n - 1) * sgc * S);
}

void TangentsOn(const FuselageSection& s, double phi, Eigen::Vector3d* dPdx, Eigen::Vector3d* dPdphi) {
  const double S = std::sin(phi), C = std::cos(phi);
  double rho, drho;
  Rho(s.exponent, S, C, &rho, &drho);
  const double h = C >= 0 ? s.half_height_top : s.half_height_bottom;
  const double dh = C >= 0 ? s.d_half_height_top : s.d_half_height_bottom;
  if (dPdx) *dPdx = Eigen::Vector3d(1.0, s.d_half_width * rho * S, s.d_zc + dh * rho * C);
  if (dPdphi) *dPdphi = Eigen::Vector3d(0.0, s.half_width * (drho * S + rho * C), h * (drho * C - rho * S));
}

}  // namespace

Eigen::Vector3d FuselageShape::PointOn(const FuselageSection& s, double x, double phi) {
  const double S = std::sin(phi), C = std::cos(phi);
  double rho, drho;
  Rho(s.exponent, S, C, &rho, &drho);
  const double h = C >= 0 ? s.half_height_top : s.half_height_bottom;
  return Eigen::Vector3d(x, s.half_width * rho * S, s.zc + h * rho * C);
}

Eigen::Vector3d FuselageShape::NormalOn(const FuselageSection& s, double phi) {
  Eigen::Vector3d px, pp;
  TangentsOn(s, phi, &px, &pp);
  const Eigen::Vector3d n = px.cross(pp);
  const double len = n.norm();
  if (!(len > 1e-12) || s.half_width <= 0) return Eigen::Vector3d(-1, 0, 0);
  return n / len;
}

Eigen::Vector3d FuselageShape::Point(double x, double phi) const {
  x = std::clamp(x, 0.0, length_);
  return PointOn(Section(x), x, phi);
}

Eigen::Vector3d FuselageShape::Normal(double x, double phi) const {
  if (x <= 1e-9) return Eigen::Vector3d(-1, 0, 0);
  return NormalOn(Section(x), phi);
}

void FuselageShape::Tangents(double x, double phi, Eigen::Vector3d* dPdx, Eigen::Vector3d* dPdphi) const {
  TangentsOn(Section(x), phi, dPdx, dPdphi);
}

double FuselageShape::Project(const Eigen::Vector3d& p, double* x_out, double* phi_out) const {
  double x = std::clamp(p.x(), 1e-6, length_);
  FuselageSection s = Section(x);
  const double hw = std::max(s.half_width, 1e-9);
  const double dzp = p.z() - s.zc;
  const double h = std::max(dzp >= 0 ? s.half_height_top : s.half_height_bottom, 1e-9);
  double phi = std::atan2(p.y() / hw, dzp / h);
  for (int it = 0; it < 40; ++it) {
    s = Section(x);
    Eigen::Vector3d px, pp;
    TangentsOn(s, phi, &px, &pp);
    const Eigen::Vector3d r = PointOn(s, x, phi) - p;
    Eigen::Matrix2d A;
    A << px.dot(px), px.dot(pp), px.dot(pp), pp.dot(pp);
    A(0, 0) += 1e-14;
    A(1, 1) += 1e-14;
    const Eigen::Vector2d g(px.dot(r), pp.dot(r));
    const Eigen::Vector2d d = -A.ldlt().solve(g);
    double step = 1.0;
    // Keep steps moderate: the metric changes quickly near the nose tip.
    const double scale = std::abs(d[0]) + std::abs(d[1]) * std::sqrt(pp.squaredNorm());
    if (scale > 0.3) step = 0.3 / scale;
    x = std::clamp(x + step * d[0], 1e-6, length_);
    phi += step * d[1];
    if (scale < 1e-13) break;
  }
  phi = std::fmod(phi, kTwoPi);
  if (phi < 0) phi += kTwoPi;
  if (x_out) *x_out = x;
  if (phi_out) *phi_out = phi;
  const FuselageSection sf = Section(x);
  return (p - PointOn(sf, x, phi)).dot(NormalOn(sf, phi));
}

double FuselageShape::SignedDistance(const Eigen::Vector3d& p_A) const { return Project(p_A, nullptr, nullptr); }

double FuselageShape::PhiAtZ(double x, double z, bool port) const {
  const FuselageSection s = Section(x);
  // z(phi) decreases monotonically on [0, pi].
  double lo = 0, hi = M_PI;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (PointOn(s, x, mid).z() > z) lo = mid;
    else hi = mid;
  }
  const double phi = 0.5 * (lo + hi);
  return port ? kTwoPi - phi : phi;
}

namespace {
double SpeedOn(const FuselageSection& s, double phi) {
  Eigen::Vector3d pp;
  TangentsOn(s, phi, nullptr, &pp);
  return pp.norm();
}
// 6-point Gauss-Legendre on [a, b] (the speed is smooth and slowly varying: ~1e-12 relative
// for the sub-radian arcs of cut-outs; longer arcs are split).
double ArcOn(const FuselageSection& s, double a, double b) {
  static const double xs[3] = {0.2386191860831969, 0.6612093864662645, 0.9324695142031521};
  static const double ws[3] = {0.4679139345726910, 0.3607615730481386, 0.1713244923791704};
  const int pieces = 1 + static_cast<int>(std::abs(b - a) / 0.8);
  double sum = 0;
  for (int k = 0; k < pieces; ++k) {
    const double a0 = a + (b - a) * k / pieces, b0 = a + (b - a) * (k + 1) / pieces;
    const double c = 0.5 * (a0 + b0), h = 0.5 * (b0 - a0);
    double part = 0;
    for (int i = 0; i < 3; ++i) part += ws[i] * (SpeedOn(s, c - h * xs[i]) + SpeedOn(s, c + h * xs[i]));
    sum += part * h;
  }
  return sum;
}
}  // namespace

double FuselageShape::ArcLength(double x, double phi0, double phi1) const { return ArcOn(Section(x), phi0, phi1); }

double FuselageShape::ArcToPhi(double x, double phi0, double arc) const {
  const FuselageSection s = Section(x);
  const double v0 = std::max(SpeedOn(s, phi0), 1e-9);
  // Midpoint-speed initial guess (error O(arc^3)), then Newton on the exact arc length.
  double phi = phi0 + arc / std::max(SpeedOn(s, phi0 + 0.5 * arc / v0), 1e-9);
  for (int it = 0; it < 4; ++it) {
    const double f = ArcOn(s, phi0, phi) - arc;
    phi -= f / std::max(SpeedOn(s, phi), 1e-9);
    if (std::abs(f) < 1e-11) break;
  }
  return phi;
}

}  // namespace preflight
