#include "assets/catalog.h"

#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sim/error.h"
#include "sim/frames.h"

namespace preflight {
using nlohmann::ordered_json;

namespace {

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string Num(double v) {
  std::ostringstream ss;
  ss << v;
  return ss.str();
}

ordered_json Vec(const Eigen::Vector3d& v) { return ordered_json::array({v.x(), v.y(), v.z()}); }

Verification VerificationFromString(const std::string& s, const std::string& where) {
  for (Verification v : {Verification::kClosedOpen, Verification::kLatchedUnlatched, Verification::kClearUnclear,
                         Verification::kIntactBroken, Verification::kRemovedInPlace,
                         Verification::kUncoveredCovered, Verification::kUsableUsed, Verification::kCondition})
    if (ToString(v) == s) return v;
  throw InputError(where + ": unknown verification '" + s +
                   "' (valid: CLOSED/OPEN, LATCHED/UNLATCHED, CLEAR/UNCLEAR, INTACT/BROKEN, REMOVED/IN PLACE, "
                   "UNCOVERED/COVERED, USABLE/USED, CONDITION)");
}

Strategy StrategyFromString(const std::string& s, const std::string& where) {
  for (Strategy v : {Strategy::kImage, Strategy::kCadImage, Strategy::kCloud})
    if (ToString(v) == s) return v;
  throw InputError(where + ": unknown strategy '" + s + "' (valid: image, cad+image, cloud)");
}

// Strict JSON reading: every key must be known; types are checked with the key path named.
class Reader {
 public:
  Reader(const ordered_json& j, std::string path, std::string file) : j_(j), path_(std::move(path)), file_(std::move(file)) {}

  void AllowOnly(const std::vector<std::string>& keys) const {
    if (!j_.is_object()) Fail("", "expected an object");
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      bool ok = false;
      for (const auto& k : keys) ok |= (k == it.key());
      if (!ok) throw InputError(file_ + ": unknown key '" + Path(it.key()) + "' (valid: " + Join(keys) + ")");
    }
  }
  const ordered_json& Get(const std::string& key, bool required = true) const {
    static const ordered_json kNull;
    if (!j_.contains(key)) {
      if (required) Fail(key, "missing required key");
      return kNull;
    }
    return j_.at(key);
  }
  std::string String(const std::string& key, const std::string& def = "", bool required = true) const {
    const auto& v = Get(key, required);
    if (v.is_null()) return def;
    if (!v.is_string()) Fail(key, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  double Number(const std::string& key, double def = 0, bool required = true) const {
    const auto& v = Get(key, required);
    if (v.is_null()) return def;
    if (!v.is_number()) Fail(key, "expected a number, got " + v.dump());
    return v.get<double>();
  }
  bool Bool(const std::string& key, bool def, bool required = false) const {
    const auto& v = Get(key, required);
    if (v.is_null()) return def;
    if (!v.is_boolean()) Fail(key, "expected true or false, got " + v.dump());
    return v.get<bool>();
  }
  Eigen::Vector3d Vec3(const std::string& key, bool required = true) const {
    const auto& v = Get(key, required);
    if (v.is_null()) return Eigen::Vector3d::Zero();
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
      Fail(key, "expected [x, y, z] numbers, got " + v.dump());
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
  }
  std::vector<std::string> Strings(const std::string& key, bool required = false) const {
    const auto& v = Get(key, required);
    std::vector<std::string> out;
    if (v.is_null()) return out;
    if (!v.is_array()) Fail(key, "expected an array of strings, got " + v.dump());
    for (const auto& e : v) {
      if (!e.is_string()) Fail(key, "expected an array of strings, got " + v.dump());
      out.push_back(e.get<std::string>());
    }
    return out;
  }
  std::string Path(const std::string& key) const { return path_.empty() ? key : (key.empty() ? path_ : path_ + "." + key); }
  [[noreturn]] void Fail(const std::string& key, const std::string& msg) const {
    throw InputError(file_ + ": " + Path(key) + ": " + msg);
  }

 private:
  const ordered_json& j_;
  std::string path_, file_;
};

}  // namespace

const CatalogItem* Catalog::FindItem(const std::string& id) const {
  for (const auto& it : items)
    if (it.id == id) return &it;
  return nullptr;
}

const Checkpoint* Catalog::FindCheckpoint(const std::string& id) const {
  for (const auto& cp : checkpoints)
    if (cp.id == id) return &cp;
  return nullptr;
}

const CatalogItem& Catalog::Item(const std::string& id) const {
  if (const auto* it = FindItem(id)) return *it;
  throw InputError("unknown item '" + id + "' (valid: " + Join(ItemIds()) + ")");
}

const Checkpoint& Catalog::GetCheckpoint(const std::string& id) const {
  if (const auto* cp = FindCheckpoint(id)) return *cp;
  throw InputError("unknown checkpoint '" + id + "' (valid: " + Join(CheckpointIds()) + ")");
}

std::vector<std::string> Catalog::ItemIds() const {
  std::vector<std::string> v;
  for (const auto& it : items) v.push_back(it.id);
  return v;
}

std::vector<std::string> Catalog::CheckpointIds() const {
  std::vector<std::string> v;
  for (const auto& cp : checkpoints) v.push_back(cp.id);
  return v;
}

std::string CatalogToJson(const Catalog& catalog) {
  ordered_json j;
  j["format"] = "preflight-catalog";
  j["version"] = 1;
  j["model_name"] = catalog.model_name;
  j["items"] = ordered_json::array();
  for (const auto& it : catalog.items) {
    ordered_json e;
    e["id"] = it.id;
    e["type"] = ToString(it.type);
    e["verifications"] = ordered_json::array();
    for (auto v : it.verifications) e["verifications"].push_back(ToString(v));
    e["strategy"] = ToString(it.strategy);
    e["p_AI"] = Vec(it.p_AI);
    e["n_A"] = Vec(it.n_A);
    e["cad_parts"] = it.cad_parts;
    e["in_cad_prior"] = it.in_cad_prior;
    e["key_points"] = ordered_json::array();
    for (const auto& kp : it.key_points) e["key_points"].push_back({{"name", kp.name}, {"p_A", Vec(kp.p_A)}});
    e["checkpoints"] = it.checkpoints;
    e["zoom"] = it.zoom;
    e["size_m"] = it.size_m;
    j["items"].push_back(e);
  }
  j["checkpoints"] = ordered_json::array();
  for (const auto& cp : catalog.checkpoints) {
    j["checkpoints"].push_back({{"id", cp.id},
                                {"x_m", cp.x},
                                {"y_m", cp.y},
                                {"heading_deg", cp.heading * kRadToDeg},
                                {"items", cp.items},
                                {"note", cp.note}});
  }
  return j.dump(2) + "\n";
}

Catalog CatalogFromJson(const std::string& text, const std::string& file_name) {
  ordered_json j;
  // A key twice in one object is an error (nlohmann would keep one value silently; issue 24 re-run).
  std::vector<std::set<std::string>> keys;
  auto no_repeats = [&](int, nlohmann::json::parse_event_t event, ordered_json& parsed) {
    using E = nlohmann::json::parse_event_t;
    if (event == E::object_start) keys.emplace_back();
    if (event == E::object_end && !keys.empty()) keys.pop_back();
    if (event == E::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second)
      throw InputError(file_name + ": duplicate key '" + parsed.get<std::string>() + "' (valid: each key once per object)");
    return true;
  };
  try {
    j = ordered_json::parse(text, no_repeats);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file_name + ": malformed JSON: " + e.what());
  }
  Reader root(j, "", file_name);
  root.AllowOnly({"format", "version", "model_name", "items", "checkpoints"});
  if (root.String("format") != "preflight-catalog")
    root.Fail("format", "expected \"preflight-catalog\", got " + j["format"].dump());
  const double version = root.Number("version");
  if (version != 1) root.Fail("version", "unsupported version " + j["version"].dump() + " (valid: 1)");
  Catalog c;
  c.model_name = root.String("model_name", "external", false);
  const auto& items = root.Get("items");
  if (!items.is_array()) root.Fail("items", "expected an array");
  for (size_t i = 0; i < items.size(); ++i) {
    Reader r(items[i], "items[" + std::to_string(i) + "]", file_name);
    r.AllowOnly({"id", "type", "verifications", "strategy", "p_AI", "n_A", "cad_parts", "in_cad_prior",
                 "key_points", "checkpoints", "zoom", "size_m"});
    CatalogItem it;
    it.id = r.String("id");
    if (it.id.empty()) r.Fail("id", "must not be empty");
    if (c.FindItem(it.id)) r.Fail("id", "duplicate item id '" + it.id + "'");
    try {
      it.type = ItemTypeFromString(r.String("type"));
    } catch (const InputError& e) {
      throw InputError(file_name + ": " + r.Path("type") + ": " + e.what());
    }
    for (const auto& v : r.Strings("verifications")) it.verifications.push_back(VerificationFromString(v, file_name + ": " + r.Path("verifications")));
    it.strategy = StrategyFromString(r.String("strategy", "image", false), file_name + ": " + r.Path("strategy"));
    it.p_AI = r.Vec3("p_AI");
    it.n_A = r.Vec3("n_A", false);
    it.cad_parts = r.Strings("cad_parts");
    it.in_cad_prior = r.Bool("in_cad_prior", true);
    const auto& kps = r.Get("key_points", false);
    if (!kps.is_null()) {
      if (!kps.is_array()) r.Fail("key_points", "expected an array");
      for (size_t k = 0; k < kps.size(); ++k) {
        Reader kr(kps[k], r.Path("key_points[" + std::to_string(k) + "]"), file_name);
        kr.AllowOnly({"name", "p_A"});
        it.key_points.push_back({kr.String("name"), kr.Vec3("p_A")});
      }
    }
    it.checkpoints = r.Strings("checkpoints");
    it.zoom = r.Number("zoom", 1.0, false);
    if (!(it.zoom >= 1.0 && it.zoom <= 20.0)) r.Fail("zoom", "value " + Num(it.zoom) + " is out of range (valid: 1 .. 20)");
    it.size_m = r.Number("size_m", 0.1, false);
    if (!(it.size_m > 0)) r.Fail("size_m", "must be > 0");
    c.items.push_back(std::move(it));
  }
  const auto& cps = root.Get("checkpoints", false);
  if (!cps.is_null()) {
    if (!cps.is_array()) root.Fail("checkpoints", "expected an array");
    for (size_t i = 0; i < cps.size(); ++i) {
      Reader r(cps[i], "checkpoints[" + std::to_string(i) + "]", file_name);
      r.AllowOnly({"id", "x_m", "y_m", "heading_deg", "items", "note"});
      Checkpoint cp;
      cp.id = r.String("id");
      if (c.FindCheckpoint(cp.id)) r.Fail("id", "duplicate checkpoint id '" + cp.id + "'");
      cp.x = r.Number("x_m");
      cp.y = r.Number("y_m");
      cp.heading = r.Number("heading_deg") * kDegToRad;
      cp.items = r.Strings("items");
      cp.note = r.String("note", "", false);
      c.checkpoints.push_back(std::move(cp));
    }
  }
  // Cross references.
  for (size_t i = 0; i < c.items.size(); ++i)
    for (const auto& cpid : c.items[i].checkpoints)
      if (!c.FindCheckpoint(cpid))
        throw InputError(file_name + ": items[" + std::to_string(i) + "].checkpoints: unknown checkpoint '" + cpid +
                         "' (valid: " + Join(c.CheckpointIds()) + ")");
  for (size_t i = 0; i < c.checkpoints.size(); ++i)
    for (const auto& id : c.checkpoints[i].items)
      if (!c.FindItem(id))
        throw InputError(file_name + ": checkpoints[" + std::to_string(i) + "].items: unknown item '" + id +
                         "' (valid: " + Join(c.ItemIds()) + ")");
  return c;
}

}  // namespace preflight
