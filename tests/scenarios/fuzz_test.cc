// Seeded random-mutation fuzzing of the scenario and sweep loaders (issue 3, "no input crashes
// it"): example files are mutated byte-wise and token-wise; loading may only ever succeed or
// throw InputError. Whatever loads must also resolve and round-trip through a case record.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "scenarios/case_record.h"
#include "scenarios/scenario.h"
#include "scenarios/sweep.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/rng.h"

namespace preflight {
namespace {

namespace fs = std::filesystem;

const fs::path kExamples = fs::path(PREFLIGHT_SOURCE_DIR) / "scenarios" / "examples";

struct Example {
  std::string name, text;
};

std::vector<Example> Examples() {
  std::vector<Example> v;
  for (const auto& e : fs::directory_iterator(kExamples))
    if (e.path().extension() == ".yaml") v.push_back({e.path().filename().string(), ReadFile(e.path())});
  std::sort(v.begin(), v.end(), [](const Example& a, const Example& b) { return a.name < b.name; });
  return v;
}

std::vector<std::string> Tokens(const std::string& s) {
  std::vector<std::string> t;
  std::string cur;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-') {
      cur += c;
    } else {
      if (!cur.empty()) t.push_back(cur);
      cur.clear();
      t.push_back(std::string(1, c));
    }
  }
  if (!cur.empty()) t.push_back(cur);
  return t;
}

std::string Mutate(const std::string& text, const std::vector<std::string>& pool, Rng& rng) {
  static const std::string kBytes = "{}[]:,-#&*!|>'\"%@` \n\t0123456789.eE+~?";
  std::string s = text;
  const int edits = static_cast<int>(rng.UniformInt(1, 4));
  for (int e = 0; e < edits; ++e) {
    const int64_t op = rng.UniformInt(0, 5);
    if (s.empty()) s = "x";
    const size_t pos = static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(s.size()) - 1));
    if (op == 0) {
      s[pos] = kBytes[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(kBytes.size()) - 1))];
    } else if (op == 1) {
      s.insert(pos, 1, kBytes[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(kBytes.size()) - 1))]);
    } else if (op == 2) {
      s.erase(pos, static_cast<size_t>(rng.UniformInt(1, 8)));
    } else if (op == 3) {
      s[pos] = static_cast<char>(rng.UniformInt(0, 255));
    } else {
      // Token-wise: replace one token by a token from the pool (other files, edge values).
      std::vector<std::string> t = Tokens(s);
      const size_t i = static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(t.size()) - 1));
      t[i] = pool[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(pool.size()) - 1))];
      if (op == 5 && i + 1 < t.size()) std::swap(t[i], t[i + 1]);
      s.clear();
      for (const auto& x : t) s += x;
    }
  }
  return s;
}

std::vector<std::string> Pool(const std::vector<Example>& ex) {
  std::vector<std::string> pool = {"-1", "0", "1e308", "1e-320", "99999999999999999999", "nan", ".inf", "-.inf",
                                   "~", "null", "true", "all", "P99", "uniform", "normal", "choice", "[", "]", "{",
                                   "}", "1e400", "0x10", "-0", "18446744073709551616", "&a", "*a", "!!str", "base",
                                   "state", "patch", "center_A", "open_angle_deg", "all tyres"};
  for (const auto& e : ex) {
    const auto t = Tokens(e.text);
    for (size_t i = 0; i < t.size(); i += 7) pool.push_back(t[i]);
  }
  return pool;
}

// Loads `text` as a scenario; only InputError may escape. Returns whether it loaded.
bool TryScenario(const std::string& text) {
  ScenarioSpec s;
  try {
    s = LoadScenarioText(text, "fuzz.yaml", kExamples.string());
  } catch (const InputError&) {
    return false;
  }
  CaseRecord c;
  c.world = Resolve(s, 42, &c.sampled);
  const std::string json = CaseToJson(c);
  EXPECT_TRUE(CaseFromJson(json, "fuzz.json") == c) << text;
  return true;
}

TEST(Fuzz, ScenarioLoaderOnlyThrowsInputError) {
  const auto ex = Examples();
  const auto pool = Pool(ex);
  Rng rng(20240611);
  int loaded = 0, rejected = 0;
  constexpr int kIterations = 4000;
  for (int i = 0; i < kIterations; ++i) {
    const Example& e = ex[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(ex.size()) - 1))];
    const std::string text = Mutate(e.text, pool, rng);
    try {
      (TryScenario(text) ? loaded : rejected)++;
    } catch (const std::exception& err) {
      FAIL() << "iteration " << i << " (" << e.name << "): " << typeid(err).name() << ": " << err.what()
             << "\n--- input ---\n" << text;
    }
  }
  // Both outcomes must occur, or the mutations are too weak / too strong to test anything.
  EXPECT_GT(loaded, kIterations / 20);
  EXPECT_GT(rejected, kIterations / 20);
}

TEST(Fuzz, SweepLoaderOnlyThrowsInputError) {
  const auto ex = Examples();
  const auto pool = Pool(ex);
  const fs::path dir = fs::temp_directory_path() / "preflight_scen_fuzz";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<Example> sweeps;
  // The bases are copied beside the mutated sweep, so its `base:` stays relative and the
  // mutations do not depend on where the tree is checked out (they did: a clone whose path had
  // one more character hit another input).
  for (const auto& e : ex) {
    std::ofstream(dir / e.name, std::ios::binary) << e.text;
    if (e.text.find("\nbase: ") != std::string::npos) sweeps.push_back(e);
  }
  ASSERT_GE(sweeps.size(), 2u);
  Rng rng(77);
  int loaded = 0;
  constexpr int kIterations = 400;
  for (int i = 0; i < kIterations; ++i) {
    const Example& e = sweeps[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(sweeps.size()) - 1))];
    const std::string text = Mutate(e.text, pool, rng);
    const fs::path f = dir / "sweep.yaml";
    std::ofstream(f, std::ios::binary | std::ios::trunc) << text;
    try {
      const Sweep sw = LoadSweep(f.string(), 2);
      const CaseRecord c = SampleCase(sw, sw.Count() - 1);
      EXPECT_TRUE(CaseFromJson(CaseToJson(c), "fuzz.json") == c);
      ++loaded;
    } catch (const InputError&) {
    } catch (const std::exception& err) {
      FAIL() << "iteration " << i << ": " << typeid(err).name() << ": " << err.what() << "\n--- input ---\n" << text;
    }
  }
  EXPECT_GT(loaded, 0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {

// Issue 24 re-run: a key repeated anywhere in a case record (the same object naming it twice) is
// an error naming its key path, never one value silently kept. Every key of a real record, at a
// seeded random choice of places, gets a twin in its own object.
TEST(Fuzz, ARepeatedKeyAnywhereInACaseRecordIsAnError) {
  const ScenarioSpec s = LoadScenarioText(ReadFile(kExamples / "hangar_skin_scan.yaml"), "fuzz.yaml", kExamples.string());
  CaseRecord c;
  c.world = Resolve(s, 42, &c.sampled);
  const std::string text = CaseToJson(c);
  ASSERT_TRUE(CaseFromJson(text, "fuzz.json") == c);
  std::vector<size_t> keys;  // offsets of `"name": ` (a key, not a string value)
  for (size_t at = text.find('"'); at != std::string::npos; at = text.find('"', at + 1)) {
    const size_t end = text.find('"', at + 1);
    if (end == std::string::npos) break;
    if (text.compare(end + 1, 2, ": ") == 0) keys.push_back(at);
    at = end;
  }
  ASSERT_GT(keys.size(), 100u);
  Rng rng(2412);
  for (int i = 0; i < 60; ++i) {
    const size_t at = keys[static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(keys.size()) - 1))];
    const std::string key = text.substr(at, text.find('"', at + 1) - at + 1);
    std::string twice = text;
    twice.insert(at, key + ": 0, ");
    try {
      CaseFromJson(twice, "fuzz.json");
      ADD_FAILURE() << key << " twice was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key.substr(1, key.size() - 2) + ": duplicate key"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace preflight
