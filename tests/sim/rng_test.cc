// Deterministic random numbers (sim/rng.h): reproducibility, seed derivation, and the
// distributions' ranges and moments.
#include "sim/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <vector>

namespace preflight {
namespace {

constexpr int kN = 100000;
// 5 standard errors: false-failure odds ≈ 6e-7 per check, yet a wrong moment is caught.
double Tol(double std, int n = kN) { return 5.0 * std / std::sqrt(static_cast<double>(n)); }

TEST(Rng, SameSeedSameSequenceDifferentSeedDifferent) {
  Rng a(123), b(123), c(124);
  std::vector<uint64_t> sa, sc;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.NextU64();
    EXPECT_EQ(x, b.NextU64());
    sa.push_back(x);
    sc.push_back(c.NextU64());
  }
  int equal = 0;
  for (int i = 0; i < 1000; ++i) equal += sa[i] == sc[i];
  EXPECT_EQ(equal, 0);
}

TEST(Rng, FrozenSequenceForSeedZero) {
  // xoshiro256** seeded by SplitMix64(0): recomputed here independently of rng.cc.
  auto splitmix = [](uint64_t x) {
    x += 0x9e3779b97f4a7c15ULL;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  };
  uint64_t s[4];
  uint64_t x = 0;
  for (auto& v : s) v = x = splitmix(x);
  auto rotl = [](uint64_t v, int k) { return (v << k) | (v >> (64 - k)); };
  Rng rng(0);
  for (int i = 0; i < 10; ++i) {
    const uint64_t expected = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    EXPECT_EQ(rng.NextU64(), expected) << i;
  }
}

TEST(Rng, DeriveSeedIsIndependentOfOrderAndDistinct) {
  std::vector<uint64_t> forward, backward(1000);
  for (uint64_t i = 0; i < 1000; ++i) forward.push_back(DeriveSeed(77, i));
  for (int i = 999; i >= 0; --i) backward[i] = DeriveSeed(77, static_cast<uint64_t>(i));
  EXPECT_EQ(forward, backward);
  const std::set<uint64_t> unique(forward.begin(), forward.end());
  EXPECT_EQ(unique.size(), forward.size());
  EXPECT_NE(DeriveSeed(77, 0), DeriveSeed(78, 0));
  EXPECT_NE(DeriveSeed(77, 1), DeriveSeed(1, 77)) << "not symmetric in base and index";
  EXPECT_EQ(DeriveSeed(5, "noise"), DeriveSeed(5, HashBytes("noise")));
  EXPECT_NE(DeriveSeed(5, "noise"), DeriveSeed(5, "pose_error"));
  // Derived streams are not correlated: first draws of neighbouring sub-streams differ widely.
  double s = 0;
  for (uint64_t i = 0; i < 2000; ++i) s += Rng(DeriveSeed(9, i)).Uniform();
  EXPECT_NEAR(s / 2000, 0.5, Tol(std::sqrt(1.0 / 12), 2000));
}

TEST(Rng, HashBytesKnownValues) {
  // FNV-1a 64 reference vectors.
  EXPECT_EQ(HashBytes(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(HashBytes("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(HashBytes("foobar"), 0x85944171f73967e8ULL);
  EXPECT_EQ(Hex64(0xcbf29ce484222325ULL), "cbf29ce484222325");
  EXPECT_EQ(Hex64(1), "0000000000000001");
  EXPECT_EQ(Mix64(0), 0xe220a8397b1dcdafULL) << "SplitMix64 of 0";
}

TEST(Rng, UniformBoundsAndMoments) {
  Rng rng(5);
  double s = 0, s2 = 0, lo = 1, hi = 0;
  for (int i = 0; i < kN; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u;
    s2 += u * u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  const double mean = s / kN, var = s2 / kN - mean * mean;
  EXPECT_NEAR(mean, 0.5, Tol(std::sqrt(1.0 / 12)));
  EXPECT_NEAR(var, 1.0 / 12, 0.01 / 12 * 5) << "SE of the variance ≈ 0.3 %";
  EXPECT_LT(lo, 1e-3);
  EXPECT_GT(hi, 1 - 1e-3);
  for (int i = 0; i < 1000; ++i) {
    const double v = rng.Uniform(-2.5, 4.0);
    ASSERT_GE(v, -2.5);
    ASSERT_LT(v, 4.0);
  }
}

TEST(Rng, NormalMoments) {
  Rng rng(6);
  double s = 0, s2 = 0, s4 = 0;
  for (int i = 0; i < kN; ++i) {
    const double z = rng.Normal(3.0, 2.0);
    ASSERT_TRUE(std::isfinite(z));
    const double d = z - 3.0;
    s += z;
    s2 += d * d;
    s4 += d * d * d * d;
  }
  EXPECT_NEAR(s / kN, 3.0, Tol(2.0));
  const double var = s2 / kN;
  EXPECT_NEAR(std::sqrt(var), 2.0, 0.02 * 2.0) << "SE of a std ≈ 0.22 %";
  EXPECT_NEAR(s4 / kN / (var * var), 3.0, 0.1) << "normal kurtosis (SE ≈ 0.015)";
  Rng zero(7);
  EXPECT_EQ(zero.Normal(1.5, 0.0), 1.5);
}

TEST(Rng, UniformIntIsInRangeAndUnbiased) {
  Rng rng(8);
  std::map<int64_t, int> counts;
  constexpr int kDraws = 70000;
  for (int i = 0; i < kDraws; ++i) {
    const int64_t v = rng.UniformInt(-3, 3);
    ASSERT_GE(v, -3);
    ASSERT_LE(v, 3);
    ++counts[v];
  }
  ASSERT_EQ(counts.size(), 7u) << "both ends are inclusive";
  // Chi-square with 6 dof: P(chi2 > 22.46) = 0.001.
  double chi2 = 0;
  const double expected = kDraws / 7.0;
  for (const auto& [v, n] : counts) chi2 += (n - expected) * (n - expected) / expected;
  EXPECT_LT(chi2, 22.46);
  EXPECT_EQ(rng.UniformInt(5, 5), 5);
  // A span that does not divide 2^64 (rejection sampling): 3·2^62 values, top third rejected.
  // A modulo without rejection would give the first third 1/2 and the last 1/4.
  const int64_t big_lo = -(int64_t{1} << 62), big_hi = std::numeric_limits<int64_t>::max();
  int upper = 0;
  for (int i = 0; i < 30000; ++i) {
    const int64_t v = rng.UniformInt(big_lo, big_hi);
    ASSERT_GE(v, big_lo);
    ASSERT_LE(v, big_hi);
    upper += v >= (int64_t{1} << 62);  // last third of the range
  }
  EXPECT_NEAR(upper / 30000.0, 1.0 / 3.0, Tol(std::sqrt(2.0 / 9.0), 30000));
}

TEST(Rng, UniformDiskIsAreaUniform) {
  Rng rng(9);
  int inner = 0;
  for (int i = 0; i < kN; ++i) {
    double x, y;
    rng.UniformDisk(2.0, &x, &y);
    const double r = std::hypot(x, y);
    ASSERT_LE(r, 2.0);
    inner += r < 1.0;
  }
  EXPECT_NEAR(static_cast<double>(inner) / kN, 0.25, Tol(std::sqrt(0.25 * 0.75)));
}

}  // namespace
}  // namespace preflight
