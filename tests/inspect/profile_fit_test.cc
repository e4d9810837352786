// Tests of the E6 whole-defect bowl fit (inspect/cloud/profile_fit.h): exact on its own model,
// small bias on the impact profiles it approximates, and a depth noise near the information
// bound of the samples.
#include "inspect/cloud/profile_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>

#include "sim/rng.h"

namespace preflight {
namespace cloud_internal {
namespace {

using ProfileFn = std::function<double(double rho)>;  // unit-depth profile over ρ = r / a, 0 beyond 1

double Cap(double rho, double depth, double a) {  // spherical cap of depth `depth`, radius a
  if (rho >= 1) return 0;
  const double rs = (a * a + depth * depth) / (2 * depth), r = rho * a;
  return (std::sqrt(rs * rs - r * r) - (rs - depth)) / depth;
}
double Cosine(double rho) { return rho >= 1 ? 0 : 0.5 * (1 + std::cos(M_PI * rho)); }
double TruncGauss(double rho) {  // Gaussian of σ = a/3 truncated at a, rescaled to reach 0 at the rim
  if (rho >= 1) return 0;
  const double k = 4.5, e0 = std::exp(-k);
  return (std::exp(-k * rho * rho) - e0) / (1 - e0);
}

struct Samples {
  std::vector<double> u, v, z;
};

// Jittered grid of spacing h over 1.6 a around an elliptic bowl (semi-axes a, b = 0.8 a) of
// signed depth d centred at (cu, cv), on a tilted plane, plus N(0, σ) noise.
Samples Make(const ProfileFn& g, double d, double a, double h, double sigma, uint64_t seed, double cu = 0,
             double cv = 0) {
  Rng rng(seed);
  const double b = 0.8 * a, reach = 1.6 * a;
  Samples s;
  for (double y = -reach; y <= reach; y += h)
    for (double x = -reach; x <= reach; x += h) {
      const double u = x + rng.Uniform(-0.3, 0.3) * h, v = y + rng.Uniform(-0.3, 0.3) * h;
      if (u * u + v * v > reach * reach) continue;
      const double rho = std::sqrt((u - cu) * (u - cu) / (a * a) + (v - cv) * (v - cv) / (b * b));
      s.u.push_back(u);
      s.v.push_back(v);
      s.z.push_back(2e-5 + 1e-3 * u - 4e-4 * v + d * g(rho) + rng.Normal(0, sigma));
    }
  return s;
}

BowlFit Fit(const Samples& s, double d_guess, double a) {
  return FitBowl(s.u, s.v, s.z, {}, d_guess, 0.0, 0.0, 0.9 * a, 0.9 * 0.8 * a);
}

TEST(BowlFit, RecoversItsOwnModelExactly) {
  // Noise-free samples of the model itself (p = 1.8, off-centre): every parameter comes back.
  const double a = 15e-3, p = 1.8;
  const Samples s = Make([&](double r) { return r >= 1 ? 0 : std::pow(1 - r * r, p); }, 0.8e-3, a, 1.0e-3, 0, 1,
                         1.5e-3, -1e-3);
  const BowlFit f = FitBowl(s.u, s.v, s.z, {}, 0.7e-3, 0, 0, 0.9 * a, 0.9 * 0.8 * a);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.depth, 0.8e-3, 1e-8);
  EXPECT_NEAR(f.p, p, 1e-4);
  EXPECT_NEAR(f.a, a, 1e-7);
  EXPECT_NEAR(f.b, 0.8 * a, 1e-7);
  EXPECT_NEAR(f.u0, 1.5e-3, 1e-7);
  EXPECT_NEAR(f.v0, -1e-3, 1e-7);
}

TEST(BowlFit, ImpactProfilesReadWithinOnePercentWithoutNoise) {
  // The bowl family only approximates a spherical cap, a raised cosine and a truncated
  // Gaussian; without noise the depth bias of that approximation must stay below 1 % (a third
  // of the 3 % mean-error budget of issue 6), for shallow and deep, small and large defects.
  constexpr double kBias = 0.01;
  for (double d : {0.3e-3, 3e-3})
    for (double a : {7.5e-3, 50e-3}) {
      const double h = a / 10;
      const std::vector<std::pair<const char*, ProfileFn>> profiles = {
          {"cap", [&](double r) { return Cap(r, d, a); }}, {"cosine", Cosine}, {"gauss", TruncGauss}};
      for (const auto& [name, g] : profiles) {
        const BowlFit f = Fit(Make(g, d, a, h, 0, 2), 0.8 * d, a);
        ASSERT_TRUE(f.ok) << name;
        EXPECT_NEAR(f.depth / d, 1.0, kBias) << name << " d=" << d << " a=" << a << " p=" << f.p;
      }
    }
}

TEST(BowlFit, DepthNoiseIsNearTheSampleBound) {
  // A 0.6 mm × 20 mm cosine dent at 1.3 mm spacing, σ = 0.1 mm (a one-shot cloud at 0.5 m):
  // the spread of the fitted depth over 200 noise draws must be within 2.5× the bound
  // σ / √(Σ g²) of a fit that knew the shape (the 8 nuisance parameters cost the rest), and
  // unbiased within 2 % — what makes the whole-defect fit better than a peak read-out.
  const double d = 0.6e-3, a = 10e-3, h = 1.3e-3, sigma = 0.1e-3;
  double sg2 = 0;
  const Samples clean = Make(Cosine, d, a, h, 0, 3);
  for (size_t i = 0; i < clean.u.size(); ++i) {
    const double rho = std::sqrt(clean.u[i] * clean.u[i] / (a * a) + clean.v[i] * clean.v[i] / (0.64 * a * a));
    sg2 += Cosine(rho) * Cosine(rho);
  }
  const double bound = sigma / std::sqrt(sg2);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (uint64_t seed = 100; seed < 300; ++seed) {
    const BowlFit f = Fit(Make(Cosine, d, a, h, sigma, seed), 0.8 * d, a);
    if (!f.ok) continue;
    sum += f.depth;
    sum2 += f.depth * f.depth;
    ++n;
  }
  ASSERT_GE(n, 195);
  const double mean = sum / n, sd = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  std::printf("bound %.4f mm, sd %.4f mm (%.2fx), bias %.2f %%\n", bound * 1e3, sd * 1e3, sd / bound,
              100 * (mean - d) / d);
  EXPECT_LT(sd, 2.5 * bound);
  EXPECT_NEAR(mean / d, 1.0, 0.02);
}

TEST(BowlFit, TooFewSamplesIsNotOk) {
  const Samples s = Make(Cosine, 1e-3, 10e-3, 6e-3, 0, 4);
  ASSERT_LT(s.u.size(), 27u);
  EXPECT_FALSE(Fit(s, 1e-3, 10e-3).ok);
}

}  // namespace
}  // namespace cloud_internal
}  // namespace preflight
