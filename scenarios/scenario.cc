#include "scenarios/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "assets/a320.h"
#include "scenarios/scenario_yaml.h"
#include "scenarios/schema_traits.h"
#include "scenarios/skin_patches.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {

namespace fs = std::filesystem;
using schema::IsOptional;
using schema::IsSection;
using schema::IsSectionVector;
using schema::IsVector;

// ---------------------------------------------------------------------------------------------
// Type traits shared by the visitors.
namespace {


std::string Join(const std::string& parent, const char* key) {
  return parent.empty() ? std::string(key) : parent + "." + key;
}
std::string Index(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

std::string Num(double v) {
  std::ostringstream ss;
  ss.precision(12);
  ss << v;
  return ss.str();
}

std::string JoinList(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string RangeText(const FieldSpec& fs) {
  if (std::isinf(fs.lo) && std::isinf(fs.hi)) return "any finite number";
  return Num(fs.lo) + " .. " + Num(fs.hi);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// YAML loading.
namespace scenario_yaml {

std::string Where(const std::string& file, const YAML::Mark& mark) {
  if (mark.is_null() || mark.line < 0) return file + ": ";
  return file + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1) + ": ";
}

YAML::Node LoadYaml(const std::string& text, const std::string& file) {
  // YAML files are UTF-8 text (YAML 1.2 §5.2): an invalid byte anywhere is the file's error,
  // located — not a number or key that yaml-cpp half-parses around it (a fuzzed sweep's grid
  // value "0.5<0xNN> 1.0" reached a case record and broke its JSON round trip).
  for (size_t i = 0, line = 1, col = 1; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    const size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    bool ok = n != 0 && i + n <= text.size();
    for (size_t k = 1; ok && k < n; ++k) ok = (static_cast<unsigned char>(text[i + k]) >> 6) == 0x2;
    if (!ok) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", c);
      throw InputError(file + ":" + std::to_string(line) + ":" + std::to_string(col) + ": byte " + hex +
                       " is not valid UTF-8 (valid: a UTF-8 text file)");
    }
    if (c == '\n') ++line, col = 1;
    else ++col;
    i += n;
  }
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(Where(file, e.mark) + "malformed YAML: " + e.msg);
  }
}

namespace {

struct Ctx {
  std::string file;
  std::string base_dir;
  std::vector<OverrideSource> overrides;
  std::vector<std::string> checkpoint_ids;
  std::vector<std::string> item_ids;

  // A value at `path` (or below an overridden path) comes from the override's file.
  const std::string& FileFor(const std::string& path) const {
    const std::string* best = &file;
    size_t best_len = 0;
    for (const auto& o : overrides) {
      const bool under = path == o.path || (path.size() > o.path.size() && path.compare(0, o.path.size(), o.path) == 0 &&
                                            (path[o.path.size()] == '.' || path[o.path.size()] == '['));
      if (under && o.path.size() >= best_len) {
        best = &o.file;
        best_len = o.path.size();
      }
    }
    return *best;
  }

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& path, const std::string& msg) const {
    FailAt(node.IsDefined() ? node.Mark() : YAML::Mark::null_mark(), path, msg);
  }
  [[noreturn]] void FailAt(const YAML::Mark& mark, const std::string& path, const std::string& msg) const {
    throw InputError(Where(FileFor(path), mark) + (path.empty() ? "" : path + ": ") + msg);
  }
};

std::string Shown(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing";
}

// A plain (unquoted) finite number.
bool ScalarNumber(const YAML::Node& n, double* v) {
  if (!n.IsScalar() || n.Tag() == "!") return false;
  const std::string& s = n.Scalar();
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(x)) return false;
  // strtod also reads hex floats and "infinity"; scenario files use decimal numbers.
  for (char c : s)
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E'))
      return false;
  *v = x;
  return true;
}

double ReadNumber(const Ctx& ctx, const YAML::Node& n, const std::string& path, bool integer, const char* what) {
  double v;
  if (!ScalarNumber(n, &v)) {
    ctx.Fail(n, path, std::string("expected ") + (integer ? "an integer" : "a number") + what + ", got " + Shown(n));
  }
  if (integer && std::floor(v) != v) ctx.Fail(n, path, "value " + Num(v) + " must be an integer");
  return v;
}

void CheckInRange(const Ctx& ctx, const YAML::Node& n, const std::string& path, const FieldSpec& fs, double v) {
  if (v < fs.lo || v > fs.hi) {
    ctx.Fail(n, path, "value " + Num(v) + " is out of range (valid: " + RangeText(fs) + ")");
  }
}

const char* kDistHelp = " or a distribution (uniform: [a, b], normal: {mean, std}, choice: [...])";

// A distribution is one key; a second one is named with its line (issue 24: `{uniform: [1, 2],
// skew: 1}` used to say only "got a mapping").
[[noreturn]] void UnknownDistributionKey(const Ctx& ctx, const YAML::Node& n, const std::string& path) {
  std::string first;
  for (const auto& kv : n) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    const bool dist = k == "uniform" || k == "normal" || k == "choice";
    if (first.empty() && dist) {
      first = k;
      continue;
    }
    ctx.Fail(kv.first, path,
             first.empty() ? "unknown key '" + k + "' in a distribution (valid: one of uniform, normal, choice)"
                           : "unknown key '" + k + "' beside '" + first +
                                 "' (a distribution has one key: uniform, normal or choice)");
  }
  ctx.Fail(n, path, "a distribution has one key (uniform, normal or choice)");
}

// Number or distribution, checked against the range of `fs`.
Distribution ReadDistribution(const Ctx& ctx, const YAML::Node& n, const std::string& path, const FieldSpec& fs,
                              bool integer) {
  Distribution d;
  d.integer = integer;
  if (n.IsScalar()) {
    d.value = ReadNumber(ctx, n, path, integer, kDistHelp);
    CheckInRange(ctx, n, path, fs, d.value);
    return d;
  }
  if (n.IsMap() && n.size() > 1) UnknownDistributionKey(ctx, n, path);
  if (!n.IsMap() || n.size() != 1) {
    ctx.Fail(n, path, std::string("expected ") + (integer ? "an integer" : "a number") + kDistHelp + ", got " + Shown(n));
  }
  const auto it = n.begin();
  const YAML::Node key = it->first;
  const YAML::Node val = it->second;
  const std::string kind = key.IsScalar() ? key.Scalar() : "";
  if (kind == "uniform") {
    if (!val.IsSequence() || val.size() != 2) ctx.Fail(val, path, "uniform expects [min, max], got " + Shown(val));
    d.kind = Distribution::Kind::kUniform;
    d.lo = ReadNumber(ctx, val[0], path, integer, "");
    d.hi = ReadNumber(ctx, val[1], path, integer, "");
    if (d.lo > d.hi) ctx.Fail(val, path, "uniform [" + Num(d.lo) + ", " + Num(d.hi) + "] has min > max");
    if (d.lo < fs.lo || d.hi > fs.hi) {
      ctx.Fail(val, path, "uniform [" + Num(d.lo) + ", " + Num(d.hi) + "] exceeds the valid range " + RangeText(fs));
    }
    return d;
  }
  if (kind == "normal") {
    if (integer) ctx.Fail(key, path, "normal is not available for integer parameters (valid: uniform, choice)");
    if (!val.IsMap()) ctx.Fail(val, path, "normal expects {mean, std[, min, max]}, got " + Shown(val));
    d.kind = Distribution::Kind::kNormal;
    bool has_mean = false, has_std = false, has_min = false, has_max = false;
    double mn = 0, mx = 0;
    std::set<std::string> seen;
    for (const auto& kv : val) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "";
      if (!seen.insert(k).second) ctx.Fail(kv.first, path, "duplicate key '" + k + "' in normal");
      const double x = ReadNumber(ctx, kv.second, path + ".normal." + k, false, "");
      if (k == "mean") has_mean = true, d.mean = x;
      else if (k == "std") has_std = true, d.stddev = x;
      else if (k == "min") has_min = true, mn = x;
      else if (k == "max") has_max = true, mx = x;
      else ctx.Fail(kv.first, path, "unknown key '" + k + "' in normal (valid: mean, std, min, max)");
    }
    if (!has_mean || !has_std) ctx.Fail(val, path, "normal needs both mean and std");
    if (d.stddev < 0) ctx.Fail(val, path, "normal std " + Num(d.stddev) + " is negative");
    if (has_min && has_max && mn > mx) ctx.Fail(val, path, "normal min " + Num(mn) + " > max " + Num(mx));
    if ((has_min && mn < fs.lo) || (has_max && mx > fs.hi)) {
      ctx.Fail(val, path, "normal truncation exceeds the valid range " + RangeText(fs));
    }
    // Truncated to the parameter's range where the file does not truncate it further.
    d.lo = has_min ? mn : fs.lo;
    d.hi = has_max ? mx : fs.hi;
    if (d.mean < d.lo || d.mean > d.hi) {
      ctx.Fail(val, path, "normal mean " + Num(d.mean) + " is out of range (valid: " + Num(d.lo) + " .. " + Num(d.hi) + ")");
    }
    return d;
  }
  if (kind == "choice") {
    if (!val.IsSequence() || val.size() == 0) ctx.Fail(val, path, "choice expects a non-empty list, got " + Shown(val));
    d.kind = Distribution::Kind::kChoice;
    for (const auto& c : val) {
      const double x = ReadNumber(ctx, c, path, integer, "");
      CheckInRange(ctx, c, path, fs, x);
      d.choices.push_back(x);
    }
    return d;
  }
  ctx.Fail(key, path, "unknown distribution '" + kind + "' (valid: uniform, normal, choice)");
}

void ReadBool(const Ctx& ctx, const YAML::Node& n, const std::string& path, bool* v) {
  if (n.IsScalar() && n.Tag() != "!") {
    const std::string& s = n.Scalar();
    if (s == "true" || s == "True") return void(*v = true);
    if (s == "false" || s == "False") return void(*v = false);
  }
  ctx.Fail(n, path, "expected true or false, got " + Shown(n));
}

std::vector<std::string> ValidIds(const Ctx& ctx, FieldSpec::Ids ids) {
  if (ids == FieldSpec::Ids::kCheckpoint) return ctx.checkpoint_ids;
  if (ids == FieldSpec::Ids::kPatch) return SkinPatchNames();
  return {};
}

// Strict UTF-8 (case records are JSON, which must be valid UTF-8).
bool ValidUtf8(const std::string& s) {
  size_t i = 0;
  while (i < s.size()) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    const size_t n = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xe ? 3 : (c >> 3) == 0x1e ? 4 : 0;
    if (n == 0 || i + n > s.size()) return false;
    for (size_t k = 1; k < n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
    i += n;
  }
  return true;
}

std::string ReadString(const Ctx& ctx, const YAML::Node& n, const std::string& path, const FieldSpec& fs) {
  if (!n.IsScalar()) ctx.Fail(n, path, "expected a string, got " + Shown(n));
  const std::string& s = n.Scalar();
  if (!ValidUtf8(s)) ctx.Fail(n, path, "the text is not valid UTF-8");
  std::vector<std::string> valid = fs.choices;
  if (fs.ids != FieldSpec::Ids::kNone) valid = ValidIds(ctx, fs.ids);
  if (!valid.empty() && std::find(valid.begin(), valid.end(), s) == valid.end()) {
    const char* what = fs.ids == FieldSpec::Ids::kCheckpoint ? "unknown checkpoint '"
                       : fs.ids == FieldSpec::Ids::kPatch    ? "unknown skin patch '"
                                                             : "invalid value '";
    ctx.Fail(n, path, what + s + "' (valid: " + JoinList(valid) +
                          (fs.ids == FieldSpec::Ids::kCheckpoint ? "; or 'all' instead of the list" : "") + ")");
  }
  return s;
}

template <class T>
void Read(const Ctx& ctx, const YAML::Node& n, const std::string& path, const FieldSpec& fs, T& v);

// Reads the keys of a section from a mapping node; unknown keys are errors.
struct SectionReader {
  const Ctx& ctx;
  const YAML::Node& node;
  const std::string& path;
  std::vector<const char*> keys;

  template <class T>
  void operator()(const char* key, const FieldSpec& fs, T& member) {
    keys.push_back(key);
    const YAML::Node child = node[key];
    if (!child.IsDefined()) return;
    Read(ctx, child, Join(path, key), fs, member);
  }

  void CheckKeys() const {
    std::set<std::string> seen;
    for (const auto& kv : node) {
      const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      const YAML::Mark mark = kv.first.Mark().is_null() ? kv.second.Mark() : kv.first.Mark();
      if (!seen.insert(k).second) ctx.FailAt(mark, Join(path, k.c_str()), "duplicate key '" + k + "'");
      bool known = false;
      for (const char* key : keys) known = known || k == key;
      if (!known) {
        std::vector<std::string> valid(keys.begin(), keys.end());
        ctx.FailAt(mark, Join(path, k.c_str()), "unknown key '" + k + "' (valid: " + JoinList(valid) + ")");
      }
    }
  }
};

// Cross-field rules of a section (beyond per-key ranges).
template <class T>
std::string CheckSection(const T&) {
  return "";
}
template <class T>
std::string CheckLocation(const T& s) {
  if (s.center_A.has_value() == s.patch.has_value()) return "give exactly one of center_A or patch";
  return "";
}
std::string CheckSection(const DentT<true>& s) { return CheckLocation(s); }
std::string CheckSection(const HoleT<true>& s) { return CheckLocation(s); }
std::string CheckSection(const FastenerRowT<true>& s) { return CheckLocation(s); }
std::string CheckSection(const RepairPatchT<true>& s) { return CheckLocation(s); }
std::string CheckSection(const ScanTargetT<true>& s) { return CheckLocation(s); }
std::string CheckSection(const ScratchT<true>& s) {
  const bool in_a = !s.polyline_A.empty();
  const bool on_patch = !s.patch.empty() || !s.polyline_uv_mm.empty();
  if (in_a == on_patch) return "give exactly one of polyline_A or patch + polyline_uv_mm";
  if (in_a && s.polyline_A.size() < 2) return "polyline_A needs at least 2 points";
  if (on_patch && (s.patch.empty() || s.polyline_uv_mm.size() < 2)) {
    return "a patch scratch needs patch and at least 2 polyline_uv_mm points";
  }
  return "";
}
std::string CheckSection(const PatchPosT<true>& s) { return s.name.empty() ? "patch needs a name" : ""; }
std::string CheckSection(const AircraftT<true>& s) {
  if (s.model != "a320" && s.catalog.empty()) return "an external model needs a catalog (JSON)";
  if (s.model == "a320" && !s.catalog.empty()) return "the built-in a320 has its own catalog; remove catalog";
  return "";
}

template <size_t N>
void ReadVec(const Ctx& ctx, const YAML::Node& n, const std::string& path, const FieldSpec& fs, VecParam<N>& v) {
  const std::string len = std::to_string(N);
  if (n.IsSequence()) {
    if (n.size() != N) ctx.Fail(n, path, "expected " + len + " components, got " + std::to_string(n.size()));
    for (size_t i = 0; i < N; ++i) v.components[i].d = ReadDistribution(ctx, n[i], Index(path, i), fs, false);
    return;
  }
  if (n.IsMap() && n.size() > 1) UnknownDistributionKey(ctx, n, path);
  if (!n.IsMap() || n.size() != 1) {
    ctx.Fail(n, path, "expected a list of " + len + " numbers or a distribution, got " + Shown(n));
  }
  const YAML::Node key = n.begin()->first;
  const YAML::Node val = n.begin()->second;
  const std::string kind = key.IsScalar() ? key.Scalar() : "";
  auto read_vec = [&](const YAML::Node& e) {
    if (!e.IsSequence() || e.size() != N) ctx.Fail(e, path, "expected a list of " + len + " numbers, got " + Shown(e));
    std::array<double, N> a{};
    for (size_t i = 0; i < N; ++i) {
      a[i] = ReadNumber(ctx, e[i], path, false, "");
      CheckInRange(ctx, e[i], path, fs, a[i]);
    }
    return a;
  };
  if (kind == "uniform") {
    if (!val.IsSequence() || val.size() != 2) ctx.Fail(val, path, "uniform expects [[min...], [max...]]");
    const auto lo = read_vec(val[0]), hi = read_vec(val[1]);
    for (size_t i = 0; i < N; ++i) {
      if (lo[i] > hi[i]) ctx.Fail(val, path, "uniform component " + std::to_string(i) + " has min > max");
      Distribution& d = v.components[i].d;
      d = Distribution{};
      d.kind = lo[i] == hi[i] ? Distribution::Kind::kFixed : Distribution::Kind::kUniform;
      d.value = lo[i];
      d.lo = lo[i];
      d.hi = hi[i];
    }
    return;
  }
  if (kind == "normal") {
    if (!val.IsMap() || !val["mean"] || !val["std"] || val.size() != 2) {
      ctx.Fail(val, path, "vector normal expects {mean: [...], std: [...]}");
    }
    const auto mean = read_vec(val["mean"]);
    const YAML::Node sn = val["std"];
    if (!sn.IsSequence() || sn.size() != N) ctx.Fail(sn, path, "expected " + len + " std values");
    for (size_t i = 0; i < N; ++i) {
      Distribution& d = v.components[i].d;
      d = Distribution{};
      d.kind = Distribution::Kind::kNormal;
      d.mean = mean[i];
      d.stddev = ReadNumber(ctx, sn[i], path, false, "");
      if (d.stddev < 0) ctx.Fail(sn[i], path, "normal std " + Num(d.stddev) + " is negative");
      d.lo = fs.lo;
      d.hi = fs.hi;
    }
    return;
  }
  if (kind == "choice") {
    if (!val.IsSequence() || val.size() == 0) ctx.Fail(val, path, "choice expects a non-empty list of vectors");
    for (const auto& e : val) v.choices.push_back(read_vec(e));
    return;
  }
  ctx.Fail(key, path, "unknown distribution '" + kind + "' (valid: uniform, normal, choice)");
}

template <class T>
void Read(const Ctx& ctx, const YAML::Node& n, const std::string& path, const FieldSpec& fs, T& v) {
  if constexpr (std::is_same_v<T, Param<double>>) {
    v.d = ReadDistribution(ctx, n, path, fs, false);
  } else if constexpr (std::is_same_v<T, Param<int64_t>>) {
    v.d = ReadDistribution(ctx, n, path, fs, true);
  } else if constexpr (std::is_same_v<T, Param<bool>>) {
    v.options.clear();
    if (n.IsMap() && n.size() == 1 && n.begin()->first.Scalar() == "choice") {
      const YAML::Node val = n.begin()->second;
      if (!val.IsSequence() || val.size() == 0) ctx.Fail(val, path, "choice expects a non-empty list");
      for (const auto& c : val) {
        bool b;
        ReadBool(ctx, c, path, &b);
        v.options.push_back(b);
      }
    } else {
      bool b;
      ReadBool(ctx, n, path, &b);
      v.options.push_back(b);
    }
  } else if constexpr (std::is_same_v<T, Param<std::string>>) {
    v.options.clear();
    if (n.IsMap() && n.size() == 1 && n.begin()->first.Scalar() == "choice") {
      const YAML::Node val = n.begin()->second;
      if (!val.IsSequence() || val.size() == 0) ctx.Fail(val, path, "choice expects a non-empty list");
      for (const auto& c : val) v.options.push_back(ReadString(ctx, c, path, fs));
    } else {
      if (!n.IsScalar()) ctx.Fail(n, path, "expected a string or {choice: [...]}, got " + Shown(n));
      v.options.push_back(ReadString(ctx, n, path, fs));
    }
  } else if constexpr (std::is_same_v<T, Param<Vec2>>) {
    v = Param<Vec2>();
    ReadVec<2>(ctx, n, path, fs, v);
  } else if constexpr (std::is_same_v<T, Param<Vec3>>) {
    v = Param<Vec3>();
    ReadVec<3>(ctx, n, path, fs, v);
  } else if constexpr (std::is_same_v<T, std::string>) {
    v = ReadString(ctx, n, path, fs);
  } else if constexpr (std::is_same_v<T, std::vector<std::string>>) {
    v.clear();
    if (fs.ids == FieldSpec::Ids::kCheckpoint && n.IsScalar() && n.Scalar() == "all") {
      v = ctx.checkpoint_ids;
      return;
    }
    if (!n.IsSequence()) ctx.Fail(n, path, "expected a list of names" + std::string(fs.ids == FieldSpec::Ids::kCheckpoint ? " or 'all'" : "") + ", got " + Shown(n));
    for (size_t i = 0; i < n.size(); ++i) v.push_back(ReadString(ctx, n[i], Index(path, i), fs));
  } else if constexpr (IsOptional<T>::value) {
    v.emplace();
    Read(ctx, n, path, fs, *v);
  } else if constexpr (IsVector<T>::value) {
    v.clear();
    if (n.IsNull()) return;
    if (!n.IsSequence()) ctx.Fail(n, path, "expected a list, got " + Shown(n));
    v.resize(n.size());
    for (size_t i = 0; i < n.size(); ++i) Read(ctx, n[i], Index(path, i), fs, v[i]);
  } else if constexpr (IsSection<T>::value) {
    if (n.IsNull()) return;
    if (!n.IsMap()) ctx.Fail(n, path, "expected a mapping of keys, got " + Shown(n));
    SectionReader r{ctx, n, path, {}};
    T::Fields(r, v);
    r.CheckKeys();
    const std::string err = CheckSection(v);
    if (!err.empty()) ctx.Fail(n, path, err);
  } else {
    static_assert(sizeof(T) == 0, "no YAML reader for this field type");
  }
}

// `items:` — by id or `all <type>s`.
void ReadItems(const Ctx& ctx, const YAML::Node& n, const ScenarioSpec& spec, std::vector<ItemEntrySpec>* out) {
  const std::string path = "items";
  if (n.IsNull()) return;
  if (!n.IsMap()) ctx.Fail(n, path, "expected a mapping of item id (or 'all <type>s') to state, got " + Shown(n));
  std::set<std::string> seen;
  for (const auto& kv : n) {
    const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    const std::string kpath = path + "." + key;
    const YAML::Mark kmark = kv.first.Mark().is_null() ? kv.second.Mark() : kv.first.Mark();
    if (!seen.insert(key).second) ctx.FailAt(kmark, kpath, "duplicate item '" + key + "'");
    ItemEntrySpec e;
    e.key = key;
    if (auto t = ParseAllOfType(key)) {
      e.all_of_type = true;
      e.type = *t;
    } else {
      auto it = spec.item_types.find(key);
      if (it == spec.item_types.end()) {
        std::string types;
        for (ItemType t : AllItemTypes()) types += (types.empty() ? "" : ", ") + std::string("all ") + ToString(t) + "s";
        ctx.FailAt(kmark, kpath, "unknown item '" + key + "' (valid: " + JoinList(spec.item_ids) + "; or " + types + ")");
      }
      e.type = it->second;
    }
    const auto& states = StatesOf(e.type);
    FieldSpec state_fs;
    for (const auto& s : states) state_fs.choices.push_back(s.name);
    const YAML::Node v = kv.second;
    auto read_state = [&](const YAML::Node& sn) {
      const std::string spath = kpath + ".state";
      if (sn.IsScalar()) {
        if (std::find(state_fs.choices.begin(), state_fs.choices.end(), sn.Scalar()) == state_fs.choices.end()) {
          ctx.Fail(sn, spath, "unknown state '" + sn.Scalar() + "' for " + ToString(e.type) + " (valid: " +
                                  JoinList(state_fs.choices) + ")");
        }
      }
      Read(ctx, sn, spath, state_fs, e.state);
      for (const auto& s : e.state.options)
        if (std::find(state_fs.choices.begin(), state_fs.choices.end(), s) == state_fs.choices.end())
          ctx.Fail(sn, spath, "unknown state '" + s + "' for " + ToString(e.type));
    };
    if (v.IsScalar()) {
      read_state(v);
    } else if (v.IsMap()) {
      const YAML::Node sn = v["state"];
      if (!sn.IsDefined()) ctx.Fail(v, kpath, "missing key 'state' (valid: " + JoinList(state_fs.choices) + ")");
      read_state(sn);
      for (const auto& pkv : v) {
        const std::string pk = pkv.first.IsScalar() ? pkv.first.Scalar() : "?";
        if (pk == "state") continue;
        const std::string ppath = kpath + "." + pk;
        const YAML::Mark pmark = pkv.first.Mark().is_null() ? pkv.second.Mark() : pkv.first.Mark();
        if (e.params.count(pk)) ctx.FailAt(pmark, ppath, "duplicate key '" + pk + "'");
        // The parameter must belong to one of the possible states.
        const StateParamSpec* ps = nullptr;
        std::vector<std::string> valid;
        for (const auto& s : states) {
          if (std::find(e.state.options.begin(), e.state.options.end(), s.name) == e.state.options.end()) continue;
          for (const auto& p : s.params) {
            valid.push_back(p.key);
            if (p.key == pk && !ps) ps = &p;
          }
        }
        if (!ps) {
          ctx.FailAt(pmark, ppath, "unknown parameter '" + pk + "' for state " + JoinList(e.state.options) + " of " +
                                       ToString(e.type) + " (valid: state" + (valid.empty() ? "" : ", " + JoinList(valid)) + ")");
        }
        Param<double> param;
        if (!ps->choices.empty()) {
          Param<std::string> names;
          Read(ctx, pkv.second, ppath, FieldChoices(ps->choices), names);
          Distribution d;
          d.integer = true;
          auto index_of = [&](const std::string& nm) {
            return static_cast<double>(std::find(ps->choices.begin(), ps->choices.end(), nm) - ps->choices.begin());
          };
          if (names.options.size() == 1) {
            d.value = index_of(names.options[0]);
          } else {
            d.kind = Distribution::Kind::kChoice;
            for (const auto& nm : names.options) d.choices.push_back(index_of(nm));
          }
          param.d = d;
        } else {
          const bool integer = ps->key == "blade_index";
          param.d = ReadDistribution(ctx, pkv.second, ppath, FieldRange(ps->min_value, ps->max_value), integer);
        }
        e.params[pk] = param;
      }
    } else {
      ctx.Fail(v, kpath, "expected a state name or {state: ..., <parameter>: ...}, got " + Shown(v));
    }
    out->push_back(std::move(e));
  }
}

std::string HashOfFile(const std::string& path) { return Hex64(HashBytes(ReadFile(path))); }

}  // namespace

ScenarioSpec ParseScenario(const YAML::Node& root, const std::string& file, const std::string& base_dir,
                           const std::vector<OverrideSource>& overrides) {
  Ctx ctx{file, base_dir, overrides, {}, {}};
  ScenarioSpec spec;
  if (!root.IsMap()) ctx.Fail(root, "", "a scenario must be a mapping of sections, got " + Shown(root));
  static const std::vector<std::string> kTop = {"version", "description", "aircraft", "items", "skin",
                                                "environment", "robot", "camera", "scanner", "seed"};
  std::set<std::string> seen;
  for (const auto& kv : root) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : "?";
    const YAML::Mark mark = kv.first.Mark().is_null() ? kv.second.Mark() : kv.first.Mark();
    if (std::find(kTop.begin(), kTop.end(), k) == kTop.end()) {
      ctx.FailAt(mark, k, "unknown key '" + k + "' (valid: " + JoinList(kTop) + ")");
    }
    if (!seen.insert(k).second) ctx.FailAt(mark, k, "duplicate key '" + k + "'");
    spec.sections.push_back(k);
  }
  const YAML::Node version = root["version"];
  if (!version.IsDefined()) ctx.Fail(root, "version", "missing key 'version' (valid: 1)");
  spec.version = static_cast<int64_t>(ReadNumber(ctx, version, "version", true, ""));
  if (spec.version != 1) ctx.Fail(version, "version", "unsupported version " + Num(spec.version) + " (valid: 1)");
  if (const YAML::Node d = root["description"]; d.IsDefined()) spec.description = ReadString(ctx, d, "description", {});
  if (const YAML::Node s = root["seed"]; s.IsDefined()) {
    if (!s.IsScalar() || s.Scalar().empty() ||
        s.Scalar().find_first_not_of("0123456789") != std::string::npos || s.Scalar().size() > 20) {
      ctx.Fail(s, "seed", "expected a non-negative integer seed, got " + Shown(s));
    }
    errno = 0;
    const unsigned long long x = std::strtoull(s.Scalar().c_str(), nullptr, 10);
    if (errno == ERANGE) ctx.Fail(s, "seed", "seed " + s.Scalar() + " does not fit in 64 bits");
    spec.seed = x;
  }

  // The aircraft first: item ids and checkpoints depend on it.
  if (const YAML::Node a = root["aircraft"]; a.IsDefined()) Read(ctx, a, "aircraft", FieldAny(), spec.aircraft);
  if (spec.aircraft.model == "a320") {
    spec.item_ids = BuiltinItemIds();
    for (const auto& id : spec.item_ids) spec.item_types[id] = BuiltinItemType(id);
    spec.checkpoint_table = BuiltinCheckpoints(A320Params{});
  } else {
    const YAML::Node a = root["aircraft"];
    auto resolve = [&](const std::string& p, const char* key) {
      fs::path full = fs::path(p).is_absolute() ? fs::path(p) : fs::path(base_dir) / p;
      full = full.lexically_normal();
      std::error_code ec;
      if (!fs::is_regular_file(full, ec)) {
        ctx.Fail(a[key], std::string("aircraft.") + key,
                 "file '" + p + "' not found (looked for '" + full.string() + "'; valid: 'a320' or an existing file)");
      }
      return full.string();
    };
    const std::string model = resolve(spec.aircraft.model, "model");
    const std::string catalog = resolve(spec.aircraft.catalog, "catalog");
    Catalog cat;
    try {
      cat = CatalogFromJson(ReadFile(catalog), catalog);
    } catch (const InputError& e) {
      ctx.Fail(a["catalog"], "aircraft.catalog", e.what());
    }
    for (const auto& it : cat.items) {
      spec.item_ids.push_back(it.id);
      spec.item_types[it.id] = it.type;
    }
    spec.checkpoint_table = cat.checkpoints;
    spec.sources.push_back({"model", model, HashOfFile(model)});
    spec.sources.push_back({"catalog", catalog, HashOfFile(catalog)});
  }
  for (const auto& cp : spec.checkpoint_table) ctx.checkpoint_ids.push_back(cp.id);
  ctx.item_ids = spec.item_ids;

  if (const YAML::Node n = root["items"]; n.IsDefined()) ReadItems(ctx, n, spec, &spec.items);
  if (const YAML::Node n = root["skin"]; n.IsDefined()) Read(ctx, n, "skin", FieldAny(), spec.skin);
  if (const YAML::Node n = root["environment"]; n.IsDefined()) Read(ctx, n, "environment", FieldAny(), spec.environment);
  if (const YAML::Node n = root["robot"]; n.IsDefined()) Read(ctx, n, "robot", FieldAny(), spec.robot);
  if (const YAML::Node n = root["camera"]; n.IsDefined()) Read(ctx, n, "camera", FieldAny(), spec.camera);
  if (const YAML::Node n = root["scanner"]; n.IsDefined()) Read(ctx, n, "scanner", FieldAny(), spec.scanner);

  // Station ids must be unique (they name the localization-error streams); scan target ids too
  // (they name the scan folders and failure records: issue 24, a second target with the same id
  // overwrote the first's folder while the metrics counted two clouds). The error names both
  // places.
  auto where = [](const YAML::Node& n, const std::string& path) {
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? path + " (line " + std::to_string(m.line + 1) + ")" : path;
  };
  std::map<std::string, std::string> ids;  // station id -> where it was first given
  const YAML::Node robot = root["robot"];
  for (size_t i = 0; i < spec.robot.checkpoints.size(); ++i) {
    const std::string& c = spec.robot.checkpoints[i];
    const YAML::Node n = robot["checkpoints"].IsSequence() ? robot["checkpoints"][i] : robot["checkpoints"];
    const std::string here = Index("robot.checkpoints", i);
    if (!ids.emplace(c, where(n, here)).second)
      ctx.Fail(n, here, "checkpoint '" + c + "' listed twice (first at " + ids[c] + ")");
  }
  for (size_t i = 0; i < spec.robot.poses.size(); ++i) {
    auto& p = spec.robot.poses[i];
    if (p.id.empty()) p.id = "pose" + std::to_string(i);
    const std::string here = Index("robot.poses", i);
    // A pose named like a listed checkpoint stands in for it (the walk-around inspects that
    // checkpoint's items from the pose: a field failure seen from elsewhere, failure_tyre_backlight.yaml).
    const bool stands_in = std::find(spec.robot.checkpoints.begin(), spec.robot.checkpoints.end(), p.id) !=
                           spec.robot.checkpoints.end();
    if (!ids.emplace(p.id, where(robot["poses"][i], here)).second && (!stands_in || ids[p.id].rfind("robot.poses", 0) == 0))
      ctx.Fail(robot["poses"][i], here, "pose id '" + p.id + "' is already used by a station (at " + ids[p.id] + ")");
    if (stands_in) ids[p.id] = where(robot["poses"][i], here);
  }
  // Compared as the folder names they become ("a/b" and "a_b" are both scans/<case>/a_b); printed
  // in reports and drawn on pictures, so no control characters (issue 24 re-run: "a\nb" failed
  // in the height map's title after the whole scan).
  std::map<std::string, std::pair<std::string, std::string>> target_ids;  // folder -> where, id
  const YAML::Node scanner = root["scanner"];
  for (size_t i = 0; i < spec.scanner.targets.size(); ++i) {
    const std::string& id = spec.scanner.targets[i].id;
    const std::string here = Index("scanner.targets", i);
    for (const char ch : id)
      if (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f)
        ctx.Fail(scanner["targets"][i], here, "target id has a control character (byte " +
                                                  std::to_string(static_cast<int>(static_cast<unsigned char>(ch))) +
                                                  "; valid: printable characters)");
    const std::string folder = SafePathComponent(id);
    const auto [it, fresh] = target_ids.emplace(folder, std::make_pair(where(scanner["targets"][i], here), id));
    if (!fresh)
      ctx.Fail(scanner["targets"][i], here,
               "target id '" + id + "' is already used by another target (at " + it->second.first +
                   (it->second.second == id ? "" : "; '" + it->second.second + "' and '" + id + "' both name the folder '" + folder + "'") +
                   ")");
  }
  return spec;
}

}  // namespace scenario_yaml

// ---------------------------------------------------------------------------------------------

std::optional<ItemType> ParseAllOfType(const std::string& key) {
  if (key.rfind("all ", 0) != 0) return std::nullopt;
  std::string t = key.substr(4);
  for (ItemType type : AllItemTypes()) {
    const std::string name = ToString(type);
    if (t == name || t == name + "s") return type;
  }
  return std::nullopt;
}

ScenarioSpec LoadScenarioText(const std::string& text, const std::string& file_name, const std::string& base_dir) {
  const YAML::Node root = scenario_yaml::LoadYaml(text, file_name);
  ScenarioSpec spec;
  try {
    spec = scenario_yaml::ParseScenario(root, file_name, base_dir);
  } catch (const YAML::Exception& e) {
    // yaml-cpp errors not anticipated by the reader (third-party errors are converted here).
    throw InputError(scenario_yaml::Where(file_name, e.mark) + "invalid YAML: " + e.msg);
  }
  spec.sources.insert(spec.sources.begin(), SourceFile{"scenario", file_name, Hex64(HashBytes(text))});
  return spec;
}

ScenarioSpec LoadScenario(const std::string& path) {
  const std::string text = ReadFile(path);
  const fs::path p(path);
  return LoadScenarioText(text, path, p.has_parent_path() ? p.parent_path().string() : ".");
}

// ---------------------------------------------------------------------------------------------
// Resolution.
namespace {

struct Resolver {
  uint64_t seed;
  std::string path;
  std::vector<SampledValue>* sampled;

  void Record(const std::string& p, double v) const {
    if (sampled) sampled->push_back({p, false, v, ""});
  }
  void RecordText(const std::string& p, const std::string& v) const {
    if (sampled) sampled->push_back({p, true, 0.0, v});
  }

  template <class A, class B>
  void operator()(const char* key, const FieldSpec&, const A& spec, B& out) const {
    // Fixed values need no stream (and no key path): the common case stays cheap.
    if constexpr (std::is_same_v<A, Param<double>> || std::is_same_v<A, Param<int64_t>>) {
      if (!spec.IsRandom()) {
        out = static_cast<B>(spec.d.value);
        return;
      }
    }
    Into(Join(path, key), spec, out);
  }

  template <class A, class B>
  void Into(const std::string& p, const A& spec, B& out) const {
    if constexpr (std::is_same_v<A, Param<double>> || std::is_same_v<A, Param<int64_t>> ||
                  std::is_same_v<A, Param<bool>>) {
      out = spec.Resolve(spec.IsRandom() ? DeriveSeed(seed, p) : 0);
      if (spec.IsRandom()) {
        if constexpr (std::is_same_v<A, Param<bool>>) RecordText(p, out ? "true" : "false");
        else Record(p, static_cast<double>(out));
      }
    } else if constexpr (std::is_same_v<A, Param<std::string>>) {
      out = spec.Resolve(spec.IsRandom() ? DeriveSeed(seed, p) : 0);
      if (spec.IsRandom()) RecordText(p, out);
    } else if constexpr (std::is_same_v<A, Param<Vec2>> || std::is_same_v<A, Param<Vec3>>) {
      if (!spec.IsRandom()) {
        for (size_t i = 0; i < out.size(); ++i) out[i] = spec.components[i].d.value;
        return;
      }
      out = spec.Resolve(DeriveSeed(seed, p), [&](size_t i) { return DeriveSeed(seed, Index(p, i)); });
      for (size_t i = 0; i < out.size(); ++i) Record(Index(p, i), out[i]);
    } else if constexpr (std::is_same_v<A, std::string> || std::is_same_v<A, std::vector<std::string>>) {
      out = spec;
    } else if constexpr (IsOptional<A>::value) {
      if (spec) {
        out.emplace();
        Into(p, *spec, *out);
      } else {
        out.reset();
      }
    } else if constexpr (IsVector<A>::value) {
      out.resize(spec.size());
      for (size_t i = 0; i < spec.size(); ++i) Into(Index(p, i), spec[i], out[i]);
    } else if constexpr (IsSection<A>::value) {
      Resolver sub{seed, p, sampled};
      A::Fields(sub, spec, out);
    } else {
      static_assert(sizeof(A) == 0, "no resolver for this field type");
    }
  }
};

struct Counter {
  int n = 0;
  template <class A>
  void operator()(const char*, const FieldSpec&, const A& a) {
    Count(a);
  }
  template <class A>
  void Count(const A& a) {
    if constexpr (std::is_same_v<A, std::string> || std::is_same_v<A, std::vector<std::string>>) {
    } else if constexpr (IsOptional<A>::value) {
      if (a) Count(*a);
    } else if constexpr (IsVector<A>::value) {
      for (const auto& x : a) Count(x);
    } else if constexpr (IsSection<A>::value) {
      A::Fields(*this, a);
    } else {
      n += a.IsRandom() ? 1 : 0;
    }
  }
};

struct Equal {
  bool ok = true;
  template <class A>
  void operator()(const char*, const FieldSpec&, const A& a, const A& b) {
    Cmp(a, b);
  }
  template <class A>
  void Cmp(const A& a, const A& b) {
    if (!ok) return;
    if constexpr (IsOptional<A>::value) {
      if (a.has_value() != b.has_value()) ok = false;
      else if (a) Cmp(*a, *b);
    } else if constexpr (IsSectionVector<A>::value) {
      if (a.size() != b.size()) ok = false;
      for (size_t i = 0; ok && i < a.size(); ++i) Cmp(a[i], b[i]);
    } else if constexpr (IsSection<A>::value) {
      A::Fields(*this, a, b);
    } else {
      ok = a == b;
    }
  }
};

}  // namespace

int ScenarioSpec::CountDistributions() const {
  Counter c;
  c.Count(aircraft);
  c.Count(skin);
  c.Count(environment);
  c.Count(robot);
  c.Count(camera);
  c.Count(scanner);
  for (const auto& e : items) {
    c.n += e.state.IsRandom() ? 1 : 0;
    for (const auto& [k, p] : e.params) c.n += p.IsRandom() ? 1 : 0;
  }
  return c.n;
}

bool ResolvedWorld::operator==(const ResolvedWorld& o) const {
  Equal e;
  e.ok = version == o.version && description == o.description && items == o.items && item_types == o.item_types;
  e.Cmp(aircraft, o.aircraft);
  e.Cmp(skin, o.skin);
  e.Cmp(environment, o.environment);
  e.Cmp(robot, o.robot);
  e.Cmp(camera, o.camera);
  e.Cmp(scanner, o.scanner);
  e.Cmp(stations, o.stations);
  return e.ok;
}

LocalizationErrorModel ToLocalizationModel(const PoseErrorT<false>& e) {
  LocalizationErrorModel m;
  m.shape = e.shape == "disk"     ? PositionErrorShape::kDisk
            : e.shape == "box"    ? PositionErrorShape::kBox
            : e.shape == "normal" ? PositionErrorShape::kNormal
                                  : PositionErrorShape::kNone;
  m.disk_radius = e.disk_radius_m;
  m.max_dx = e.max_dx_m;
  m.max_dy = e.max_dy_m;
  m.sigma_x = e.sigma_x_m;
  m.sigma_y = e.sigma_y_m;
  m.max_heading = e.max_heading_deg * kDegToRad;
  m.max_height_offset = 0.0;  // the airframe height is aircraft.height_offset_m
  return m;
}

Eigen::Isometry3d BelievedPoseOf(const Station& s) { return PlanarPose(s.x_m, s.y_m, s.heading_deg * kDegToRad); }

Eigen::Isometry3d TruePoseOf(const Station& s) {
  LocalizationError e;
  e.dx = s.error_dx_m;
  e.dy = s.error_dy_m;
  e.dheading = s.error_heading_deg * kDegToRad;
  return TruePose(BelievedPoseOf(s), e);
}

ResolvedWorld Resolve(const ScenarioSpec& spec, uint64_t seed, std::vector<SampledValue>* sampled) {
  ResolvedWorld w;
  w.version = spec.version;
  w.description = spec.description;
  Resolver r{seed, "", sampled};
  r.Into("aircraft", spec.aircraft, w.aircraft);
  r.Into("skin", spec.skin, w.skin);
  r.Into("environment", spec.environment, w.environment);
  r.Into("robot", spec.robot, w.robot);
  r.Into("camera", spec.camera, w.camera);
  r.Into("scanner", spec.scanner, w.scanner);

  // Items: nominal, then `all <type>s` entries (each item draws on its own stream), then ids.
  for (const auto& id : spec.item_ids) w.items[id] = NominalState(spec.item_types.at(id));
  w.item_types = spec.item_types;
  auto apply = [&](const ItemEntrySpec& e, const std::string& id, const std::string& prefix) {
    std::string state;
    r.Into(prefix + ".state", e.state, state);
    std::map<std::string, double> params;
    for (const auto& spec_state : StatesOf(e.type)) {
      if (spec_state.name != state) continue;
      for (const auto& ps : spec_state.params) {
        auto it = e.params.find(ps.key);
        if (it == e.params.end()) continue;
        double v = 0;
        r.Into(prefix + "." + ps.key, it->second, v);
        params[ps.key] = v;
      }
    }
    try {
      w.items[id] = MakeItemState(e.type, state, params, "items." + e.key);
    } catch (const InputError& err) {
      throw std::logic_error(std::string("scenario resolution produced an invalid state: ") + err.what());
    }
  };
  for (const auto& e : spec.items) {
    if (!e.all_of_type) continue;
    for (const auto& id : spec.item_ids)
      if (spec.item_types.at(id) == e.type) apply(e, id, "items." + e.key + "/" + id);
  }
  for (const auto& e : spec.items)
    if (!e.all_of_type) apply(e, e.key, "items." + e.key);

  // Stations: believed poses, then one localization error each.
  std::vector<std::string> cps = w.robot.checkpoints;
  if (cps.empty() && w.robot.poses.empty())
    for (const auto& c : spec.checkpoint_table) cps.push_back(c.id);
  const LocalizationErrorModel model = ToLocalizationModel(w.robot.pose_error);
  auto add_station = [&](const std::string& id, double x, double y, double heading_deg) {
    Station s;
    s.id = id;
    s.x_m = x;
    s.y_m = y;
    s.heading_deg = heading_deg;
    const LocalizationError e = SampleLocalizationError(model, DeriveSeed(seed, "robot.pose_error/" + id));
    s.error_dx_m = e.dx;
    s.error_dy_m = e.dy;
    s.error_heading_deg = e.dheading * kRadToDeg;
    w.stations.push_back(s);
  };
  auto posed = [&](const std::string& id) {
    for (const auto& p : w.robot.poses)
      if (p.id == id) return true;
    return false;
  };
  for (const auto& id : cps)
    for (const auto& c : spec.checkpoint_table)
      if (c.id == id && !posed(id)) add_station(c.id, c.x, c.y, c.heading * kRadToDeg);  // a pose stands in
  for (const auto& p : w.robot.poses) add_station(p.id, p.x_m, p.y_m, p.heading_deg);
  return w;
}

}  // namespace preflight
