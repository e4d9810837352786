#include "scenarios/case_record.h"

#include "scenarios/json_parse.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <algorithm>
#include <map>
#include <cmath>
#include <set>
#include <sstream>

#include "scenarios/schema_traits.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace {

using json = nlohmann::ordered_json;
using schema::IsOptional;
using schema::IsSection;
using schema::IsVector;
using schema::IsSectionVector;

std::string Join(const std::string& parent, const char* key) {
  return parent.empty() ? std::string(key) : parent + "." + key;
}
std::string Index(const std::string& path, size_t i) { return path + "[" + std::to_string(i) + "]"; }

// --- writing ---------------------------------------------------------------------------------

struct Writer {
  json* obj;
  template <class A>
  void operator()(const char* key, const FieldSpec&, const A& a) {
    if constexpr (IsOptional<A>::value) {
      if (a) (*obj)[key] = Value(*a);
    } else {
      (*obj)[key] = Value(a);
    }
  }
  template <class A>
  static json Value(const A& a) {
    if constexpr (IsSection<A>::value) {
      json o = json::object();
      Writer w{&o};
      A::Fields(w, a);
      return o;
    } else if constexpr (IsVector<A>::value) {
      json arr = json::array();
      for (const auto& x : a) arr.push_back(Value(x));
      return arr;
    } else {
      return json(a);  // double, int64_t, bool, string, std::array
    }
  }
};

json SampledJson(const std::vector<SampledValue>& v) {
  json o = json::object();
  for (const auto& s : v) {
    if (s.is_text) o[s.path] = s.text;
    else o[s.path] = s.number;
  }
  return o;
}

json WorldJson(const ResolvedWorld& w) {
  json j = json::object();
  j["version"] = w.version;
  j["description"] = w.description;
  j["aircraft"] = Writer::Value(w.aircraft);
  json items = json::object();
  for (const auto& [id, st] : w.items) {
    json it = json::object();
    it["type"] = ToString(w.item_types.at(id));
    it["state"] = st.name;
    json params = json::object();
    for (const auto& [k, v] : st.params) params[k] = v;
    it["params"] = params;
    items[id] = it;
  }
  j["items"] = items;
  j["skin"] = Writer::Value(w.skin);
  j["environment"] = Writer::Value(w.environment);
  j["robot"] = Writer::Value(w.robot);
  j["camera"] = Writer::Value(w.camera);
  j["scanner"] = Writer::Value(w.scanner);
  j["stations"] = Writer::Value(w.stations);
  return j;
}

// --- reading ---------------------------------------------------------------------------------

struct In {
  const std::string& file;
  [[noreturn]] void Fail(const std::string& path, const std::string& msg) const {
    throw InputError(file + ": " + path + ": " + msg);
  }
  const json& Obj(const json& j, const std::string& path) const {
    if (!j.is_object()) Fail(path, "expected an object");
    return j;
  }
  const json& Key(const json& j, const std::string& path, const char* key) const {
    auto it = j.find(key);
    if (it == j.end()) Fail(Join(path, key), "missing key");
    return *it;
  }
  void OnlyKeys(const json& j, const std::string& path, const std::vector<std::string>& keys) const {
    for (auto it = j.begin(); it != j.end(); ++it) {
      bool known = false;
      for (const auto& k : keys) known = known || k == it.key();
      if (!known) Fail(Join(path, it.key().c_str()), "unknown key '" + it.key() + "'");
    }
  }
  template <class A>
  void Value(const json& j, const std::string& path, A& a) const {
    if constexpr (std::is_same_v<A, double>) {
      if (!j.is_number()) Fail(path, "expected a number");
      a = j.get<double>();
    } else if constexpr (std::is_same_v<A, int64_t>) {
      if (!j.is_number_integer()) Fail(path, "expected an integer");
      a = j.get<int64_t>();
    } else if constexpr (std::is_same_v<A, uint64_t>) {
      if (!j.is_number_unsigned()) Fail(path, "expected a non-negative integer");
      a = j.get<uint64_t>();
    } else if constexpr (std::is_same_v<A, bool>) {
      if (!j.is_boolean()) Fail(path, "expected true or false");
      a = j.get<bool>();
    } else if constexpr (std::is_same_v<A, std::string>) {
      if (!j.is_string()) Fail(path, "expected a string");
      a = j.get<std::string>();
    } else if constexpr (std::is_same_v<A, Vec2> || std::is_same_v<A, Vec3>) {
      if (!j.is_array() || j.size() != a.size()) Fail(path, "expected " + std::to_string(a.size()) + " numbers");
      for (size_t i = 0; i < a.size(); ++i) Value(j[i], Index(path, i), a[i]);
    } else if constexpr (IsVector<A>::value) {
      if (!j.is_array()) Fail(path, "expected a list");
      a.assign(j.size(), typename A::value_type{});
      for (size_t i = 0; i < j.size(); ++i) Value(j[i], Index(path, i), a[i]);
    } else if constexpr (IsSection<A>::value) {
      Obj(j, path);
      SectionIn r{*this, j, path, {}};
      A::Fields(r, a);
      OnlyKeys(j, path, r.keys);
    } else {
      static_assert(sizeof(A) == 0, "no JSON reader for this type");
    }
  }
  struct SectionIn {
    const In& in;
    const json& j;
    const std::string& path;
    std::vector<std::string> keys;
    template <class A>
    void operator()(const char* key, const FieldSpec& spec, A& a) {
      keys.push_back(key);
      if constexpr (IsOptional<A>::value) {
        auto it = j.find(key);
        if (it == j.end()) {
          a.reset();
          return;
        }
        a.emplace();
        in.Value(*it, Join(path, key), *a);
        in.Check(spec, Join(path, key), *a);
      } else if (const AddedKey* added = j.find(key) == j.end() ? AddedLater(Join(path, key)) : nullptr) {
        // A record written before the key existed: the value it ran with.
        if constexpr (std::is_same_v<A, double>) {
          if (added->has_ran_with) a = added->ran_with;
        }
        return;
      } else {
        in.Value(in.Key(j, path, key), Join(path, key), a);
        in.Check(spec, Join(path, key), a);
      }
    }
  };
  /// The scenario's checks on a value read from a case (issue 24): its range and its choices, in
  /// the file's keys and units, so a hand-edited case fails at load, not deep in a run.
  template <class A>
  void Check(const FieldSpec& spec, const std::string& path, const A& a) const {
    if constexpr (std::is_same_v<A, double> || std::is_same_v<A, int64_t> || std::is_same_v<A, uint64_t>) {
      const double v = static_cast<double>(a);
      if (!(v >= spec.lo && v <= spec.hi)) {
        std::ostringstream ss;
        ss.precision(12);
        ss << "value " << v << " is out of range (valid: ";
        if (std::isinf(spec.lo) && std::isinf(spec.hi)) ss << "any finite number";
        else ss << spec.lo << " .. " << spec.hi;
        ss << ")";
        Fail(path, ss.str());
      }
    } else if constexpr (std::is_same_v<A, std::string>) {
      if (!spec.choices.empty() && std::find(spec.choices.begin(), spec.choices.end(), a) == spec.choices.end()) {
        std::string valid;
        for (const auto& c : spec.choices) valid += (valid.empty() ? "" : ", ") + c;
        Fail(path, "invalid value '" + a + "' (valid: " + valid + ")");
      }
    } else if constexpr (std::is_same_v<A, Vec2> || std::is_same_v<A, Vec3>) {
      for (size_t i = 0; i < a.size(); ++i) Check(spec, Index(path, i), a[i]);
    } else if constexpr (IsVector<A>::value && !IsSectionVector<A>::value) {
      for (size_t i = 0; i < a.size(); ++i) Check(spec, Index(path, i), a[i]);
    }
    // Sections check their own fields as they are read.
  }
  /// Keys added to the case format after records were first written (and frozen). A record
  /// without one reads it as what that record ran with: the field's default, or `ran_with` when
  /// the key came with a default that changes what such a record did; every other key stays
  /// required.
  struct AddedKey {
    const char* path;
    bool has_ran_with;
    double ran_with;
  };
  static const AddedKey* AddedLater(const std::string& key_path) {
    static const AddedKey kAdded[] = {
        {"world.camera.defocus_settles_after", false, 0},  // issue 16: the auto-focus settles; default 0 = never
        {"world.camera.veiling_glare", true, 0.0},         // issue 23: default 0.25; records before it ran without
        // issue 18: the chock's placement and material; the defaults are the chock before them
        {"world.items.<wheel_chock>.params.side", false, 0},
        {"world.items.<wheel_chock>.params.gap_mm", false, 0},
        {"world.items.<wheel_chock>.params.yaw_deg", false, 0},
        {"world.items.<wheel_chock>.params.material", false, 0},
    };
    for (const AddedKey& k : kAdded)
      if (key_path == k.path) return &k;
    return nullptr;
  }

  std::vector<SampledValue> Sampled(const json& j, const std::string& path) const {
    Obj(j, path);
    std::vector<SampledValue> out;
    for (auto it = j.begin(); it != j.end(); ++it) {
      SampledValue s;
      s.path = it.key();
      if (it->is_string()) {
        s.is_text = true;
        s.text = it->get<std::string>();
      } else if (it->is_number()) {
        s.number = it->get<double>();
      } else {
        Fail(Join(path, it.key().c_str()), "expected a number or a string");
      }
      out.push_back(s);
    }
    return out;
  }

  void World(const json& j, const std::string& path, ResolvedWorld& w) const {
    Obj(j, path);
    OnlyKeys(j, path, {"version", "description", "aircraft", "items", "skin", "environment", "robot", "camera",
                       "scanner", "stations"});
    Value(Key(j, path, "version"), Join(path, "version"), w.version);
    Value(Key(j, path, "description"), Join(path, "description"), w.description);
    Value(Key(j, path, "aircraft"), Join(path, "aircraft"), w.aircraft);
    const std::string ipath = Join(path, "items");
    const json& items = Obj(Key(j, path, "items"), ipath);
    for (auto it = items.begin(); it != items.end(); ++it) {
      const std::string p = Join(ipath, it.key().c_str());
      Obj(*it, p);
      OnlyKeys(*it, p, {"type", "state", "params"});
      std::string type_name, state;
      Value(Key(*it, p, "type"), Join(p, "type"), type_name);
      Value(Key(*it, p, "state"), Join(p, "state"), state);
      const json& params = Obj(Key(*it, p, "params"), Join(p, "params"));
      std::map<std::string, double> pm;
      for (auto pit = params.begin(); pit != params.end(); ++pit)
        Value(*pit, Join(Join(p, "params"), pit.key().c_str()), pm[pit.key()]);
      try {
        const ItemType type = ItemTypeFromString(type_name);
        ItemState st = MakeItemState(type, state, pm);
        // A parameter added to a state later (AddedKey "world.items.<type>.params.KEY") reads as its
        // default, which is what a record written before it ran with.
        for (const auto& [key, value] : st.params)
          if (!pm.count(key) && AddedLater("world.items.<" + type_name + ">.params." + key)) pm[key] = value;
        if (st.params.size() != pm.size()) Fail(Join(p, "params"), "missing parameters of state '" + state + "'");
        w.items[it.key()] = st;
        w.item_types[it.key()] = type;
      } catch (const InputError& e) {
        Fail(p, e.what());
      }
    }
    Value(Key(j, path, "skin"), Join(path, "skin"), w.skin);
    Value(Key(j, path, "environment"), Join(path, "environment"), w.environment);
    Value(Key(j, path, "robot"), Join(path, "robot"), w.robot);
    Value(Key(j, path, "camera"), Join(path, "camera"), w.camera);
    Value(Key(j, path, "scanner"), Join(path, "scanner"), w.scanner);
    Value(Key(j, path, "stations"), Join(path, "stations"), w.stations);
  }
};

}  // namespace

bool CaseRecord::operator==(const CaseRecord& o) const {
  return format == o.format && preflight_version == o.preflight_version && dependencies == o.dependencies &&
         sources == o.sources && source_hash == o.source_hash && sweep_seed == o.sweep_seed &&
         sample_index == o.sample_index && seed == o.seed && sweep_point == o.sweep_point && sampled == o.sampled &&
         world == o.world;
}

std::string CombinedSourceHash(const std::vector<SourceFile>& sources) {
  std::string all;
  for (const auto& s : sources) all += s.hash;
  return Hex64(HashBytes(all));
}

std::string CaseToJson(const CaseRecord& c) {
  json j = json::object();
  j["format"] = c.format;
  j["preflight_version"] = c.preflight_version;
  json deps = json::object();
  for (const auto& [n, v] : c.dependencies) deps[n] = v;
  j["dependencies"] = deps;
  json src = json::array();
  for (const auto& s : c.sources) src.push_back(json{{"role", s.role}, {"path", s.path}, {"hash", s.hash}});
  j["sources"] = src;
  j["source_hash"] = c.source_hash;
  j["sweep_seed"] = c.sweep_seed;
  j["sample_index"] = c.sample_index;
  j["seed"] = c.seed;
  j["sweep_point"] = SampledJson(c.sweep_point);
  j["sampled"] = SampledJson(c.sampled);
  j["world"] = WorldJson(c.world);
  // Strings from scenario files are validated UTF-8; file paths are replaced where they are not.
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

CaseRecord CaseFromJson(const std::string& text, const std::string& file_name) {
  const json j = ParseJsonText(text, file_name);
  In in{file_name};
  CaseRecord c;
  in.Obj(j, "case");
  in.OnlyKeys(j, "case", {"format", "preflight_version", "dependencies", "sources", "source_hash", "sweep_seed",
                          "sample_index", "seed", "sweep_point", "sampled", "world"});
  in.Value(in.Key(j, "", "format"), "format", c.format);
  if (c.format != kCaseFormat) in.Fail("format", "unsupported format '" + c.format + "' (valid: " + kCaseFormat + ")");
  in.Value(in.Key(j, "", "preflight_version"), "preflight_version", c.preflight_version);
  const json& deps = in.Obj(in.Key(j, "", "dependencies"), "dependencies");
  for (auto it = deps.begin(); it != deps.end(); ++it) {
    std::string v;
    in.Value(*it, Join("dependencies", it.key().c_str()), v);
    c.dependencies.emplace_back(it.key(), v);
  }
  const json& src = in.Key(j, "", "sources");
  if (!src.is_array()) in.Fail("sources", "expected a list");
  for (size_t i = 0; i < src.size(); ++i) {
    const std::string p = Index("sources", i);
    in.Obj(src[i], p);
    in.OnlyKeys(src[i], p, {"role", "path", "hash"});
    SourceFile s;
    in.Value(in.Key(src[i], p, "role"), Join(p, "role"), s.role);
    in.Value(in.Key(src[i], p, "path"), Join(p, "path"), s.path);
    in.Value(in.Key(src[i], p, "hash"), Join(p, "hash"), s.hash);
    c.sources.push_back(s);
  }
  in.Value(in.Key(j, "", "source_hash"), "source_hash", c.source_hash);
  in.Value(in.Key(j, "", "sweep_seed"), "sweep_seed", c.sweep_seed);
  in.Value(in.Key(j, "", "sample_index"), "sample_index", c.sample_index);
  in.Value(in.Key(j, "", "seed"), "seed", c.seed);
  c.sweep_point = in.Sampled(in.Key(j, "", "sweep_point"), "sweep_point");
  c.sampled = in.Sampled(in.Key(j, "", "sampled"), "sampled");
  in.World(in.Key(j, "", "world"), "world", c.world);
  // The scenario's uniqueness of ids (scenario.cc) holds for a hand-edited record too: they name
  // the output folders (issue 24 re-run: a record with one scan target twice was accepted).
  std::map<std::string, size_t> targets, stations;
  for (size_t i = 0; i < c.world.scanner.targets.size(); ++i)
    if (const auto [it, fresh] = targets.emplace(SafePathComponent(c.world.scanner.targets[i].id), i); !fresh)
      in.Fail(Index("world.scanner.targets", i) + ".id",
              "target id '" + c.world.scanner.targets[i].id + "' is already used by world.scanner.targets[" +
                  std::to_string(it->second) + "] (valid: unique ids)");
  for (size_t i = 0; i < c.world.stations.size(); ++i)
    if (const auto [it, fresh] = stations.emplace(c.world.stations[i].id, i); !fresh)
      in.Fail(Index("world.stations", i) + ".id", "station id '" + c.world.stations[i].id +
                                                  "' is already used by world.stations[" + std::to_string(it->second) +
                                                  "] (valid: unique ids)");
  return c;
}

CaseRecord LoadCase(const std::string& path) { return CaseFromJson(ReadFile(path), path); }


std::vector<SourceFile> RecordedSources(std::vector<SourceFile> sources) {
  for (SourceFile& s : sources) s.path = std::filesystem::path(s.path).filename().string();
  return sources;
}

std::string CaseHash(const CaseRecord& c) { return Hex64(HashBytes(CaseToJson(c))); }

CaseRecord CaseFromSpec(const ScenarioSpec& spec, uint64_t seed) {
  CaseRecord c;
  c.preflight_version = VersionString();
  c.dependencies = DependencyVersions();
  c.sources = RecordedSources(spec.sources);
  c.source_hash = CombinedSourceHash(spec.sources);
  c.sweep_seed = c.seed = seed;
  c.sample_index = 0;
  c.world = Resolve(spec, c.seed, &c.sampled);
  return c;
}

CaseRecord LoadCaseOrScenario(const std::string& path, std::optional<uint64_t> seed) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError("cannot read '" + path +
                     "': no such file or not a regular file (valid: a scenario .yaml or a case .json)");
  if (fs::path(path).extension() == ".json") {
    if (seed)
      throw InputError("--seed " + std::to_string(*seed) + " applies to scenario files only; the case '" + path +
                       "' is used with its own seed");
    return LoadCase(path);
  }
  const ScenarioSpec spec = LoadScenario(path);
  return CaseFromSpec(spec, seed ? *seed : spec.seed);
}

}  // namespace preflight
