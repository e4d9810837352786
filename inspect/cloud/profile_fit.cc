// E6 whole-defect bowl fit (see profile_fit.h).
#include "inspect/cloud/profile_fit.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace preflight {
namespace cloud_internal {
namespace {

constexpr int kP = 9;
using Vec = Eigen::Matrix<double, kP, 1>;
using Mat = Eigen::Matrix<double, kP, kP>;

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

BowlFit FitBowl(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& z,
                const std::vector<double>& weight, double d_init, double u_init, double v_init, double a_init,
                double b_init) {
  const int n = static_cast<int>(u.size());
  BowlFit out;
  if (n < 3 * kP || v.size() != u.size() || z.size() != u.size() || !(a_init > 0) || !(b_init > 0) ||
      !(weight.empty() || weight.size() == u.size()))
    return out;
  const std::vector<double> w0 = weight.empty() ? std::vector<double>(n, 1.0) : weight;
  const double s = std::max(a_init, b_init);  // length scale: keeps the normal equations conditioned
  // θ = [c0, c1·s, c2·s, d, u0/s, v0/s, ln α, ln β, ln p] with the widths α = a/√p, β = b/√p:
  // written as (1 − r²/p)^p, r² = (du/α)² + (dv/β)², the bowl tends to the Gaussian exp(−r²) as
  // p grows, so α stays determined where a and p alone would slide along each other.
  const double p0 = 1.5;
  Vec th;
  th << 0, 0, 0, d_init, u_init / s, v_init / s, std::log(a_init / std::sqrt(p0)), std::log(b_init / std::sqrt(p0)),
      std::log(p0);
  const double kLnPMin = std::log(0.7), kLnPMax = std::log(200.0);  // below 0.7 the rim is a cusp
  std::vector<double> w = w0;
  auto model = [&](const Vec& t, int i, Vec* J) {
    const double al = std::exp(t[6]), be = std::exp(t[7]), p = std::exp(t[8]);
    const double du = u[i] - t[4] * s, dv = v[i] - t[5] * s;
    const double r2 = du * du / (al * al) + dv * dv / (be * be);
    const double q = 1.0 - r2 / p;
    double g = 0, gq = 0;  // (1 − r²/p)^p and (1 − r²/p)^(p−1)
    if (q > 0) {
      g = std::pow(q, p);
      gq = g / q;
    }
    if (J) {
      (*J)[0] = 1;
      (*J)[1] = u[i] / s;
      (*J)[2] = v[i] / s;
      (*J)[3] = g;
      (*J)[4] = t[3] * gq * 2.0 * du / (al * al) * s;
      (*J)[5] = t[3] * gq * 2.0 * dv / (be * be) * s;
      (*J)[6] = t[3] * gq * 2.0 * du * du / (al * al);
      (*J)[7] = t[3] * gq * 2.0 * dv * dv / (be * be);
      (*J)[8] = q > 0 ? t[3] * g * (std::log(q) + r2 / (p * q)) * p : 0.0;
    }
    return t[0] + t[1] * u[i] / s + t[2] * v[i] / s + t[3] * g;
  };
  auto cost = [&](const Vec& t) {
    double c = 0;
    for (int i = 0; i < n; ++i) {
      if (w[i] == 0) continue;
      const double r = z[i] - model(t, i, nullptr);
      c += w[i] * r * r;
    }
    return c;
  };
  for (int round = 0; round < 2; ++round) {
    double lambda = 1e-3;
    double c = cost(th);
    for (int it = 0; it < 50; ++it) {
      Mat A = Mat::Zero();
      Vec g = Vec::Zero();
      Vec J;
      for (int i = 0; i < n; ++i) {
        if (w[i] == 0) continue;
        const double r = z[i] - model(th, i, &J);
        A.selfadjointView<Eigen::Lower>().rankUpdate(J, w[i]);
        g += w[i] * r * J;
      }
      A = A.selfadjointView<Eigen::Lower>();
      bool improved = false, converged = false;
      for (int tries = 0; tries < 10 && !improved; ++tries) {
        Mat Ad = A;
        for (int k = 0; k < kP; ++k) Ad(k, k) += lambda * std::max(A(k, k), 1e-12);
        const Vec step = Ad.ldlt().solve(g);
        if (!step.allFinite()) break;
        Vec cand = th + step;
        cand[8] = std::clamp(cand[8], kLnPMin, kLnPMax);
        const double cc = cost(cand);
        if (cc < c) {
          converged = c - cc <= 1e-9 * c;
          th = cand;
          c = cc;
          lambda = std::max(lambda * 0.3, 1e-9);
          improved = true;
        } else {
          lambda *= 10;
        }
      }
      if (!improved || converged) break;
    }
    // Residuals standardized by the weight (a bin mean of k points has σ/√k).
    std::vector<double> ares;
    ares.reserve(n);
    for (int i = 0; i < n; ++i)
      if (w[i] > 0) ares.push_back(std::abs(z[i] - model(th, i, nullptr)) * std::sqrt(w[i]));
    out.rms = 1.4826 * MedianOf(ares);
    if (round == 0)
      for (int i = 0; i < n; ++i)
        w[i] = std::abs(z[i] - model(th, i, nullptr)) * std::sqrt(w0[i]) > 3.0 * out.rms ? 0.0 : w0[i];
  }
  out.points = static_cast<int>(std::count_if(w.begin(), w.end(), [](double x) { return x > 0; }));
  out.depth = th[3];
  out.u0 = th[4] * s;
  out.v0 = th[5] * s;
  out.p = std::exp(th[8]);
  out.a = std::exp(th[6]) * std::sqrt(out.p);
  out.b = std::exp(th[7]) * std::sqrt(out.p);
  const double half = std::sqrt(1.0 - std::pow(0.5, 1.0 / out.p));  // ρ at half depth
  out.half_u = out.a * half;
  out.half_v = out.b * half;
  out.ok = th.allFinite() && out.points >= 3 * kP;
  return out;
}

}  // namespace cloud_internal
}  // namespace preflight
