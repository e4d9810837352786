#include "scenarios/sweep.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "scenarios/scenario_yaml.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace fs = std::filesystem;
using scenario_yaml::OverrideSource;
using scenario_yaml::Where;

namespace {

[[noreturn]] void Fail(const std::string& file, const YAML::Node& n, const std::string& path, const std::string& msg) {
  throw InputError(Where(file, n.IsDefined() ? n.Mark() : YAML::Mark::null_mark()) + (path.empty() ? "" : path + ": ") + msg);
}

SampledValue ValueOf(const std::string& path, const YAML::Node& n) {
  SampledValue v;
  v.path = path;
  if (n.IsScalar()) {
    char* end = nullptr;
    const std::string& s = n.Scalar();
    const double x = std::strtod(s.c_str(), &end);
    if (!s.empty() && end == s.c_str() + s.size() && std::isfinite(x) && n.Tag() != "!") {
      v.number = x;
      return v;
    }
    v.is_text = true;
    v.text = s;
    return v;
  }
  YAML::Emitter e;
  e << YAML::Flow << n;
  v.is_text = true;
  v.text = e.c_str();
  return v;
}

// Puts `value` at key path `path` ("a.b[2].c") in `root`, creating mappings on the way. An item
// given by its state name alone ("items.x: open") becomes {state: open} when a parameter of it is
// overridden.
void SetAtPath(YAML::Node root, const std::string& path, const YAML::Node& value, const std::string& file,
               const YAML::Node& where) {
  std::vector<std::string> segs;
  size_t start = 0;
  while (start <= path.size()) {
    const size_t dot = path.find('.', start);
    segs.push_back(path.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  YAML::Node cur = root;
  std::string done;
  for (size_t i = 0; i < segs.size(); ++i) {
    std::string seg = segs[i];
    std::vector<size_t> indices;
    const size_t br = seg.find('[');
    if (br != std::string::npos) {
      std::string rest = seg.substr(br);
      seg = seg.substr(0, br);
      while (!rest.empty()) {
        const size_t close = rest.find(']');
        if (rest[0] != '[' || close == std::string::npos || close == 1) Fail(file, where, path, "malformed key path");
        const std::string num = rest.substr(1, close - 1);
        if (num.find_first_not_of("0123456789") != std::string::npos || num.size() > 9) {
          Fail(file, where, path, "malformed key path");
        }
        indices.push_back(std::stoul(num));
        rest = rest.substr(close + 1);
      }
    }
    if (seg.empty()) Fail(file, where, path, "malformed key path (empty segment)");
    if (cur.IsScalar() && done.rfind("items.", 0) == 0 && std::count(done.begin(), done.end(), '.') == 1) {
      YAML::Node m(YAML::NodeType::Map);
      m["state"] = cur.Scalar();
      cur = m;
    }
    if (!cur.IsMap() && !cur.IsNull() && cur.IsDefined()) {
      Fail(file, where, path, "'" + done + "' is not a section, cannot set '" + seg + "' in it");
    }
    const bool last = i + 1 == segs.size() && indices.empty();
    if (last) {
      cur[seg] = value;
      return;
    }
    cur.reset(cur[seg]);
    done += (done.empty() ? "" : ".") + seg;
    for (size_t k = 0; k < indices.size(); ++k) {
      if (!cur.IsSequence() || indices[k] >= cur.size()) {
        Fail(file, where, path, "'" + done + "' has no element [" + std::to_string(indices[k]) + "]");
      }
      done += "[" + std::to_string(indices[k]) + "]";
      if (i + 1 == segs.size() && k + 1 == indices.size()) {
        cur[indices[k]] = value;
        return;
      }
      cur.reset(cur[indices[k]]);
    }
  }
}

}  // namespace

Shard Shard::Parse(const std::string& text) {
  const size_t slash = text.find('/');
  auto bad = [&]() -> Shard {
    throw InputError("--shard '" + text + "': expected i/n with 0 <= i < n (e.g. 0/4)");
  };
  if (slash == std::string::npos || slash == 0 || slash + 1 == text.size()) return bad();
  const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
  if (a.find_first_not_of("0123456789") != std::string::npos || b.find_first_not_of("0123456789") != std::string::npos ||
      a.size() > 12 || b.size() > 12) {
    return bad();
  }
  Shard s{std::stoll(a), std::stoll(b)};
  if (s.count < 1 || s.index >= s.count) return bad();
  return s;
}

int64_t ParseCount(const std::string& text) {
  // Parsed here, not by CLI11, so a number beyond int64 is named as written (issue 24).
  const bool digits = !text.empty() && text.size() <= 18 && text.find_first_not_of("0123456789") == std::string::npos;
  const int64_t v = digits ? std::stoll(text) : -1;
  if (!digits || v < 1 || v > kMaxCount)
    throw InputError("--count " + text + ": expected an integer 1 .. " + std::to_string(kMaxCount));
  return v;
}

std::vector<int64_t> ShardIndices(int64_t total, const Shard& shard) {
  std::vector<int64_t> v;
  for (int64_t k = shard.index; k < total; k += shard.count) v.push_back(k);
  return v;
}

namespace {
Sweep LoadSweepImpl(const std::string& path, std::optional<int64_t> count, bool keep_specs) {
  Sweep sw;
  sw.file = path;
  sw.preflight_version = VersionString();
  sw.dependencies = DependencyVersions();
  const std::string text = ReadFile(path);
  const YAML::Node root = scenario_yaml::LoadYaml(text, path);
  const fs::path p(path);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : ".";
  if (count && (*count < 1 || *count > kMaxCount)) {
    throw InputError("--count " + std::to_string(*count) + ": expected 1 .. " + std::to_string(kMaxCount));
  }

  if (root.IsMap() && !root["base"].IsDefined()) {
    // Sweep keys without `base:` (issue 24: the scenario parser blamed `samples:` as unknown).
    for (const auto& kv : root) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "";
      if (k == "samples" || k == "grid" || k == "random" || k == "set")
        Fail(path, kv.first, k,
             "'" + k + "' belongs to a sweep, which needs 'base: SCENARIO.yaml' (the scenario it varies); a plain "
             "scenario has no '" + k + "'");
    }
  }
  if (!root.IsMap() || !root["base"].IsDefined()) {
    // A plain scenario: a sweep of `count` samples without axes.
    ScenarioSpec spec = scenario_yaml::ParseScenario(root, path, dir);
    spec.sources.insert(spec.sources.begin(), SourceFile{"scenario", path, Hex64(HashBytes(text))});
    sw.seed = spec.seed;
    sw.samples = count.value_or(1);
    sw.sources = spec.sources;
    sw.grid_points.emplace_back();
    sw.specs.push_back(std::move(spec));
    return sw;
  }

  sw.is_sweep = true;
  static const std::vector<std::string> kKeys = {"version", "description", "base", "seed", "samples", "set", "grid", "random"};
  std::set<std::string> top_seen;
  for (const auto& kv : root) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    // yaml-cpp keeps both entries of a repeated key and root[k] reads the first (issue 24: a
    // second `set:` was silently ignored while `validate` said ok).
    if (!top_seen.insert(k).second) Fail(path, kv.first, k, "duplicate key '" + k + "'");
    bool known = false;
    for (const auto& x : kKeys) known = known || x == k;
    if (!known) {
      std::string valid;
      for (const auto& x : kKeys) valid += (valid.empty() ? "" : ", ") + x;
      Fail(path, kv.first, k, "unknown key '" + k + "' (valid: " + valid + ")");
    }
  }
  const YAML::Node version = root["version"];
  if (!version.IsDefined() || !version.IsScalar() || version.Scalar() != "1") {
    Fail(path, version.IsDefined() ? version : root, "version", "expected version: 1");
  }
  const YAML::Node base = root["base"];
  if (!base.IsScalar()) Fail(path, base, "base", "expected the path of the base scenario");
  const fs::path base_path = (fs::path(base.Scalar()).is_absolute() ? fs::path(base.Scalar()) : fs::path(dir) / base.Scalar()).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(base_path, ec)) {
    Fail(path, base, "base", "file '" + base.Scalar() + "' not found (looked for '" + base_path.string() + "')");
  }
  if (fs::equivalent(base_path, p, ec))
    Fail(path, base, "base", "the sweep names itself as its base (valid: the path of a scenario file)");
  const std::string base_text = ReadFile(base_path);
  if (const YAML::Node b = scenario_yaml::LoadYaml(base_text, base_path.string()); b.IsMap() && b["base"].IsDefined())
    Fail(path, base, "base",
         "'" + base.Scalar() + "' is a sweep (it has base:), not a scenario; a sweep's base is a scenario file");
  const std::string base_file = base_path.string();
  const std::string base_dir = base_path.has_parent_path() ? base_path.parent_path().string() : ".";
  if (const YAML::Node s = root["seed"]; s.IsDefined()) {
    if (!s.IsScalar() || s.Scalar().empty() || s.Scalar().size() > 20 ||
        s.Scalar().find_first_not_of("0123456789") != std::string::npos) {
      Fail(path, s, "seed", "expected a non-negative integer seed");
    }
    errno = 0;
    sw.seed = std::strtoull(s.Scalar().c_str(), nullptr, 10);
    if (errno == ERANGE) Fail(path, s, "seed", "seed does not fit in 64 bits");
  }
  if (const YAML::Node s = root["samples"]; s.IsDefined()) {
    if (!s.IsScalar() || s.Scalar().empty() || s.Scalar().size() > 9 ||
        s.Scalar().find_first_not_of("0123456789") != std::string::npos || std::stoll(s.Scalar()) < 1) {
      Fail(path, s, "samples", "expected an integer 1 .. 100000000");
    }
    sw.samples = std::stoll(s.Scalar());
  }
  if (count) sw.samples = *count;

  std::vector<std::vector<YAML::Node>> grid_values;
  std::vector<OverrideSource> overrides;
  std::set<std::string> used;

  if (const YAML::Node g = root["grid"]; g.IsDefined() && !g.IsNull()) {
    if (!g.IsMap()) Fail(path, g, "grid", "expected a mapping of key path to a list of values");
    for (const auto& kv : g) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      if (!kv.second.IsSequence() || kv.second.size() == 0) {
        Fail(path, kv.second, "grid." + k, "expected a non-empty list of values");
      }
      if (!used.insert(k).second) Fail(path, kv.first, "grid." + k, "key path used twice");
      sw.grid_paths.push_back(k);
      sw.grid_sizes.push_back(kv.second.size());
      grid_values.emplace_back(kv.second.begin(), kv.second.end());
      overrides.push_back({k, path});
    }
  }
  std::vector<std::pair<std::string, YAML::Node>> random;  // `set` (fixed) and `random` overrides
  if (const YAML::Node r = root["set"]; r.IsDefined() && !r.IsNull()) {
    if (!r.IsMap()) Fail(path, r, "set", "expected a mapping of key path to a value");
    for (const auto& kv : r) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      if (!used.insert(k).second) Fail(path, kv.first, "set." + k, "key path already used by another axis");
      random.emplace_back(k, kv.second);
      overrides.push_back({k, path});
    }
  }
  if (const YAML::Node r = root["random"]; r.IsDefined() && !r.IsNull()) {
    if (!r.IsMap()) Fail(path, r, "random", "expected a mapping of key path to a distribution");
    for (const auto& kv : r) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      if (!used.insert(k).second) Fail(path, kv.first, "random." + k, "key path already used by another axis");
      sw.random_paths.push_back(k);
      random.emplace_back(k, kv.second);
      overrides.push_back({k, path});
    }
  }
  size_t points = 1;
  for (size_t n : sw.grid_sizes) {
    points *= n;
    if (points > 1000000) Fail(path, root["grid"], "grid", "more than 1000000 grid points");
  }
  if (static_cast<double>(points) * static_cast<double>(sw.samples) > 1e9) {
    Fail(path, root, "samples", "grid points × samples exceeds 1e9");
  }

  sw.sources.push_back({"sweep", path, Hex64(HashBytes(text))});
  sw.sources.push_back({"scenario", base_file, Hex64(HashBytes(base_text))});
  // The base is parsed once and each point's values are set into that one document before it is
  // parsed as a scenario (every point sets every grid axis, then the set/random overrides, in the
  // order a fresh document got them). The values go in as fresh copies (YAML::Clone per point):
  // assigning the sweep's own nodes made yaml-cpp merge every point's node memory into one
  // ever-growing set, and with the base re-read per point validation was quadratic (issue 24:
  // 4 096 points 90 s). Copies carry no line:column, so a point that fails is parsed again, from a
  // fresh base with the sweep's own nodes, for the message.
  sw.points = static_cast<int64_t>(points);
  if (keep_specs) sw.specs.reserve(points);
  sw.grid_points.reserve(points);
  YAML::Node doc = scenario_yaml::LoadYaml(base_text, base_file);
  if (!doc.IsMap()) Fail(base_file, doc, "", "a scenario must be a mapping of sections");
  std::vector<size_t> idx(sw.grid_sizes.size());
  // The order the overrides are set in: the grid axes, then set/random, except that a path goes
  // before the paths inside it, which refine it (issue 24 re-run: `set: robot.pose_error: {…}` came
  // after `grid: robot.pose_error.max_dx_m: […]` and replaced it, so every case of
  // hangar_navigation_error_sweep.yaml ran with the set's 0.25 m while its sweep_point said 1 m).
  // Sweeps without such nesting keep the order they always had.
  std::vector<std::pair<int64_t, std::string>> order;  // grid axis a (>= 0) or -1 - random index
  for (size_t a = 0; a < sw.grid_paths.size(); ++a) order.emplace_back(static_cast<int64_t>(a), sw.grid_paths[a]);
  for (size_t r = 0; r < random.size(); ++r) order.emplace_back(-1 - static_cast<int64_t>(r), random[r].first);
  auto inside = [](const std::string& child, const std::string& parent) {
    return child.rfind(parent + ".", 0) == 0 || child.rfind(parent + "[", 0) == 0;
  };
  for (size_t i = 0; i < order.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (inside(order[j].second, order[i].second)) {
        std::rotate(order.begin() + static_cast<std::ptrdiff_t>(j), order.begin() + static_cast<std::ptrdiff_t>(i),
                    order.begin() + static_cast<std::ptrdiff_t>(i) + 1);
        break;
      }
  auto set_values = [&](YAML::Node target, bool with_marks) {
    for (const auto& [which, key] : order) {
      const YAML::Node& v = which >= 0 ? grid_values[static_cast<size_t>(which)][idx[static_cast<size_t>(which)]]
                                       : random[static_cast<size_t>(-1 - which)].second;
      SetAtPath(target, key, with_marks ? v : YAML::Clone(v), path, v);
    }
  };
  for (size_t g = 0; g < points; ++g) {
    // yaml-cpp frees a document's nodes only with the document: a fresh base now and then keeps
    // the replaced values from piling up (memory flat in the points).
    if (g > 0 && g % 4096 == 0) doc = scenario_yaml::LoadYaml(base_text, base_file);
    std::vector<SampledValue> point;
    size_t rem = g;
    for (size_t a = sw.grid_sizes.size(); a-- > 0;) {
      idx[a] = rem % sw.grid_sizes[a];
      rem /= sw.grid_sizes[a];
    }
    for (size_t a = 0; a < idx.size(); ++a) point.push_back(ValueOf(sw.grid_paths[a], grid_values[a][idx[a]]));
    ScenarioSpec spec;
    try {
      set_values(doc, false);
      spec = scenario_yaml::ParseScenario(doc, base_file, base_dir, overrides);
    } catch (const InputError&) {
      // Again from a fresh base with the sweep's nodes: the same error, with the sweep file's
      // line:column (or the base's).
      YAML::Node fresh = scenario_yaml::LoadYaml(base_text, base_file);
      set_values(fresh, true);
      scenario_yaml::ParseScenario(fresh, base_file, base_dir, overrides);
      throw;
    }
    if (g == 0)
      for (const auto& s : spec.sources) sw.sources.push_back(s);
    sw.grid_points.push_back(std::move(point));
    if (keep_specs || g == 0) sw.specs.push_back(std::move(spec));
  }
  return sw;
}

}  // namespace

Sweep LoadSweep(const std::string& path, std::optional<int64_t> count, bool keep_specs) {
  try {
    return LoadSweepImpl(path, count, keep_specs);
  } catch (const YAML::Exception& e) {
    // yaml-cpp errors not anticipated above (third-party errors are converted at the wrapper).
    throw InputError(Where(path, e.mark) + "invalid YAML: " + e.msg);
  }
}

CaseRecord SampleCase(const Sweep& sweep, int64_t k) {
  if (k < 0 || k >= sweep.Count()) throw std::out_of_range("sample index " + std::to_string(k) + " out of range");
  const size_t point = static_cast<size_t>(k / sweep.samples);
  CaseRecord c;
  c.preflight_version = sweep.preflight_version;
  c.dependencies = sweep.dependencies;
  c.sources = RecordedSources(sweep.sources);
  c.source_hash = CombinedSourceHash(sweep.sources);
  c.sweep_seed = sweep.seed;
  c.sample_index = k;
  c.seed = DeriveSeed(sweep.seed, static_cast<uint64_t>(k));
  c.sweep_point = sweep.grid_points[point];
  c.world = Resolve(sweep.specs[point], c.seed, &c.sampled);
  return c;
}

}  // namespace preflight
