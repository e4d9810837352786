#pragma once
/// @file Scenario parameters that are either a fixed value or a distribution (SPEC §1, §7).
///
/// A scenario file may write any numeric parameter as `3.2`, `{uniform: [a, b]}`,
/// `{normal: {mean: m, std: s, min: lo, max: hi}}` (min/max optional: truncation) or
/// `{choice: [v1, v2, ...]}`; strings and booleans as a value or `{choice: [...]}`; vectors as a
/// list of components (each a number or a distribution), `{uniform: [[lo...], [hi...]]}`,
/// `{normal: {mean: [...], std: [...]}}` or `{choice: [[...], [...]]}`.
///
/// Resolution (Param<T>::Resolve) draws from `Rng(seed)`; callers pass
/// `DeriveSeed(sample_seed, "key.path")` so that every parameter has its own stream and adding a
/// parameter never changes the draws of the others (sim/rng.h). Vector components use the
/// stream "key.path[i]".

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace preflight {

using Vec2 = std::array<double, 2>;
using Vec3 = std::array<double, 3>;

/// A scalar distribution over numbers (file units). Validated by the loader: lo <= hi,
/// stddev >= 0, choices non-empty and within the parameter's range.
struct Distribution {
  enum class Kind { kFixed, kUniform, kNormal, kChoice };
  Kind kind = Kind::kFixed;
  double value = 0;                ///< kFixed
  double lo = 0, hi = 0;           ///< kUniform bounds; kNormal truncation bounds (inclusive)
  double mean = 0, stddev = 0;     ///< kNormal
  std::vector<double> choices;     ///< kChoice, drawn with equal probability
  bool integer = false;            ///< kUniform draws integers in [lo, hi] (inclusive)

  static Distribution Fixed(double v) {
    Distribution d;
    d.value = v;
    return d;
  }
  bool IsRandom() const { return kind != Kind::kFixed; }
  /// One draw from Rng(seed). A truncated normal uses rejection (at most 64 tries), then
  /// clamps, so the result is always inside [lo, hi].
  double Sample(uint64_t seed) const;
  /// Human-readable form: "uniform [0, 1]", "normal(0, 0.5) in [-1, 1]", "choice {1, 2}", "3".
  std::string Describe() const;
  bool operator==(const Distribution& o) const;
};

/// An unresolved scenario parameter of type T (double, int64_t, bool, std::string, Vec2, Vec3).
template <class T>
struct Param;

template <>
struct Param<double> {
  Distribution d;
  Param(double v = 0) : d(Distribution::Fixed(v)) {}  // NOLINT: implicit from a default value
  bool IsRandom() const { return d.IsRandom(); }
  double Resolve(uint64_t seed) const { return d.Sample(seed); }
};

template <>
struct Param<int64_t> {
  Distribution d;
  Param(int64_t v = 0) : d(Distribution::Fixed(static_cast<double>(v))) { d.integer = true; }  // NOLINT
  bool IsRandom() const { return d.IsRandom(); }
  int64_t Resolve(uint64_t seed) const { return static_cast<int64_t>(d.Sample(seed)); }
};

template <>
struct Param<bool> {
  std::vector<bool> options;  ///< one entry: fixed; several: choice
  Param(bool v = false) : options{v} {}  // NOLINT
  bool IsRandom() const { return options.size() > 1; }
  bool Resolve(uint64_t seed) const;
};

template <>
struct Param<std::string> {
  std::vector<std::string> options;  ///< one entry: fixed; several: choice
  Param(const char* v = "") : options{v} {}  // NOLINT
  Param(std::string v) : options{std::move(v)} {}  // NOLINT
  bool IsRandom() const { return options.size() > 1; }
  std::string Resolve(uint64_t seed) const;
};

/// A vector parameter: per-component distributions, or a choice among whole vectors.
template <size_t N>
struct VecParam {
  std::array<Param<double>, N> components;
  std::vector<std::array<double, N>> choices;  ///< non-empty: a choice of whole vectors
  VecParam() = default;
  VecParam(const std::array<double, N>& v) {  // NOLINT
    for (size_t i = 0; i < N; ++i) components[i] = Param<double>(v[i]);
  }
  bool IsRandom() const {
    if (!choices.empty()) return true;
    for (const auto& c : components)
      if (c.IsRandom()) return true;
    return false;
  }
  /// `seed_of(i)` gives the stream of component i; `choice_seed` the stream of a whole-vector choice.
  template <class SeedOf>
  std::array<double, N> Resolve(uint64_t choice_seed, SeedOf seed_of) const;
};

template <>
struct Param<Vec2> : VecParam<2> {
  using VecParam<2>::VecParam;
};
template <>
struct Param<Vec3> : VecParam<3> {
  using VecParam<3>::VecParam;
};

/// Index in [0, n) drawn from Rng(seed) (choices).
size_t DrawIndex(uint64_t seed, size_t n);

template <size_t N>
template <class SeedOf>
std::array<double, N> VecParam<N>::Resolve(uint64_t choice_seed, SeedOf seed_of) const {
  if (!choices.empty()) return choices[DrawIndex(choice_seed, choices.size())];
  std::array<double, N> v{};
  for (size_t i = 0; i < N; ++i) v[i] = components[i].Resolve(seed_of(i));
  return v;
}

}  // namespace preflight
