#pragma once
/// @file Sweeps (issue 3): a base scenario plus axes — `grid` (cartesian product of listed values
/// for key paths) and `random` (distributions replacing base values) — with `samples:` and
/// `seed:`. A plain scenario file is a sweep with no axes whose sample count is `--count`.
///
/// ```yaml
/// version: 1
/// base: ../examples/nominal_transit.yaml   # relative to this file
/// seed: 7
/// samples: 20                               # per grid point (default 1)
/// set:                                      # fixed overrides of the base
///   robot.checkpoints: [P3]
/// grid:                                     # first axis varies slowest
///   robot.pose_error.disk_radius_m: [0.0, 0.5, 1.0]
///   environment.time: [day, dusk, night]
/// random:
///   camera.bias: {uniform: [0.3, 0.7]}
/// ```
///
/// Sample k (0 <= k < points × samples) uses grid point k / samples and seed
/// DeriveSeed(sweep seed, k): it is the same whichever shard or thread computes it.
/// Shard "i/n" selects the samples with k ≡ i (mod n); the n shards partition the sweep.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scenarios/case_record.h"
#include "scenarios/scenario.h"

namespace preflight {

/// A loaded, validated sweep (or plain scenario).
struct Sweep {
  std::string file;                       ///< the file given (sweep or scenario)
  bool is_sweep = false;                  ///< false: a plain scenario file
  uint64_t seed = 0;                      ///< sweep seed (the scenario's seed for a plain file)
  int64_t samples = 1;                    ///< samples per grid point
  std::vector<std::string> grid_paths;    ///< grid axes (key paths), file order
  std::vector<size_t> grid_sizes;         ///< values per grid axis
  std::vector<std::string> random_paths;  ///< random axes (key paths)
  std::vector<std::vector<SampledValue>> grid_points;  ///< per grid point: axis values
  std::vector<ScenarioSpec> specs;        ///< per grid point: base + overrides, validated (only the
                                          ///< first when loaded with keep_specs = false)
  int64_t points = 1;                     ///< grid points (1 for a plain scenario)
  std::vector<SourceFile> sources;        ///< scenario (+ sweep, model, catalog) with hashes
  std::string preflight_version;
  std::vector<std::pair<std::string, std::string>> dependencies;

  /// Total number of samples: grid points × samples.
  int64_t Count() const { return points * samples; }
};

/// Loads a sweep file (has `base:`) or a plain scenario. `count` overrides `samples:`.
/// Every grid point is validated here, so sampling never fails on input.
/// @throws InputError naming file:line:column and the key path (override values are reported
/// against the sweep file).
/// Linear in the grid points (issue 24: 10^5 points validate in seconds). `keep_specs = false`
/// (validation) validates every point but keeps only the first spec, so memory stays flat;
/// SampleCase needs the specs.
Sweep LoadSweep(const std::string& path, std::optional<int64_t> count = std::nullopt, bool keep_specs = true);

/// Materializes sample k. @throws std::out_of_range when k is not in [0, Count()).
CaseRecord SampleCase(const Sweep& sweep, int64_t k);

/// A shard "i/n" (0 <= i < n).
struct Shard {
  int64_t index = 0;
  int64_t count = 1;
  /// Parses "i/n". @throws InputError "--shard 'x': expected i/n with 0 <= i < n".
  static Shard Parse(const std::string& text);
  bool Contains(int64_t k) const { return k % count == index; }
};

/// The largest --count (and samples:) a sweep takes.
inline constexpr int64_t kMaxCount = 100000000;
/// Parses a --count argument as written. @throws InputError "--count TEXT: expected an integer
/// 1 .. 100000000" (also for a value beyond int64, named as typed).
int64_t ParseCount(const std::string& text);

/// The sample indices of a shard, ascending.
std::vector<int64_t> ShardIndices(int64_t total, const Shard& shard);

}  // namespace preflight
