#pragma once
/// @file Deterministic random numbers.
///
/// SPEC invariant 2: everything random is seeded and bit-reproducible for the same build,
/// whatever the thread count. The standard library's distributions are implementation-defined,
/// so preflight uses its own: xoshiro256** seeded through SplitMix64, uniform from the top 53
/// bits, normal by Box–Muller (no cached second value, so a draw never depends on call parity).
/// Work split across threads must derive one Rng per work item with DeriveSeed(), never share.

#include <cstdint>
#include <string>
#include <string_view>

namespace preflight {

/// SplitMix64 finalizer: a bijective 64-bit mix.
uint64_t Mix64(uint64_t x);

/// Seed for sub-stream `index` of `base` (sample k of a sweep, pixel row r, frame f ...).
/// Independent of the order in which sub-streams are created.
uint64_t DeriveSeed(uint64_t base, uint64_t index);

/// Seed for a named sub-stream ("pose_error", "noise"), so adding a new consumer of randomness
/// does not shift the draws of the existing ones.
uint64_t DeriveSeed(uint64_t base, std::string_view stream_name);

/// FNV-1a 64-bit hash of bytes (file hashes in case records, stream names).
uint64_t HashBytes(std::string_view bytes);

/// Lower-case 16-digit hex of a 64-bit value.
std::string Hex64(uint64_t value);

class Rng {
 public:
  explicit Rng(uint64_t seed);

  /// Next raw 64-bit value (xoshiro256**). Inline: hot loops (the camera noise draws 1.2 M per
  /// frame) would otherwise pay a call per draw.
  uint64_t NextU64() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  /// Uniform in [0, 1).
  double Uniform();
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi);
  /// Uniform integer in [lo, hi] (inclusive).
  int64_t UniformInt(int64_t lo, int64_t hi);
  /// Normal(mean, stddev).
  double Normal(double mean = 0.0, double stddev = 1.0);
  /// Uniform point in a disk of `radius` (area-uniform); returns x and y through pointers.
  void UniformDisk(double radius, double* x, double* y);

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace preflight
