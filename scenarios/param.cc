#include "scenarios/param.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sim/rng.h"

namespace preflight {
namespace {

std::string Num(double v) {
  std::ostringstream ss;
  ss.precision(10);
  ss << v;
  return ss.str();
}

}  // namespace

size_t DrawIndex(uint64_t seed, size_t n) {
  Rng rng(seed);
  return static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(n) - 1));
}

double Distribution::Sample(uint64_t seed) const {
  switch (kind) {
    case Kind::kFixed:
      return value;
    case Kind::kUniform: {
      Rng rng(seed);
      if (integer) {
        return static_cast<double>(rng.UniformInt(static_cast<int64_t>(lo), static_cast<int64_t>(hi)));
      }
      if (lo == hi) return lo;
      return rng.Uniform(lo, hi);
    }
    case Kind::kNormal: {
      Rng rng(seed);
      double x = mean;
      for (int i = 0; i < 64; ++i) {
        x = rng.Normal(mean, stddev);
        if (x >= lo && x <= hi) return x;
      }
      // Only reached when [lo, hi] holds a tiny fraction of the mass; clamping keeps the bound.
      return std::clamp(x, lo, hi);
    }
    case Kind::kChoice:
      return choices[DrawIndex(seed, choices.size())];
  }
  return value;
}

std::string Distribution::Describe() const {
  switch (kind) {
    case Kind::kFixed:
      return Num(value);
    case Kind::kUniform:
      return std::string(integer ? "uniform integer [" : "uniform [") + Num(lo) + ", " + Num(hi) + "]";
    case Kind::kNormal: {
      std::string s = "normal(mean " + Num(mean) + ", std " + Num(stddev) + ")";
      if (std::isfinite(lo) || std::isfinite(hi)) s += " in [" + Num(lo) + ", " + Num(hi) + "]";
      return s;
    }
    case Kind::kChoice: {
      std::string s = "choice {";
      for (size_t i = 0; i < choices.size(); ++i) s += (i ? ", " : "") + Num(choices[i]);
      return s + "}";
    }
  }
  return "?";
}

bool Distribution::operator==(const Distribution& o) const {
  return kind == o.kind && value == o.value && lo == o.lo && hi == o.hi && mean == o.mean && stddev == o.stddev &&
         choices == o.choices && integer == o.integer;
}

bool Param<bool>::Resolve(uint64_t seed) const {
  return options.size() == 1 ? options[0] : options[DrawIndex(seed, options.size())];
}

std::string Param<std::string>::Resolve(uint64_t seed) const {
  return options.size() == 1 ? options[0] : options[DrawIndex(seed, options.size())];
}

}  // namespace preflight
