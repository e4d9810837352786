// The walk-around closed loop end to end through the CLI (issue 16): outputs, the CI gate, the
// believed-pose hand-off, determinism across job counts, and the autofocus field failure with its
// bit-for-bit replay.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "sim/files.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using testing_cli::CliRun;
using testing_cli::Preflight;
using testing_cli::TempDir;

std::string Src(const std::string& rel) { return (fs::path(PREFLIGHT_SOURCE_DIR) / rel).string(); }

json Strip(json j) {  // metrics without run-dependent numbers (timings)
  if (j.is_object()) {
    json o = json::object();
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key().find("timing") == std::string::npos && it.key().size() > 2 &&
          it.key().compare(it.key().size() - 2, 2, "_s") != 0)
        o[it.key()] = Strip(it.value());
    return o;
  }
  if (j.is_array()) {
    json a = json::array();
    for (const auto& v : j) a.push_back(Strip(v));
    return a;
  }
  return j;
}

TEST(WalkaroundLoop, RunWritesEveryOutput) {
  const fs::path out = TempDir("walk_run");
  const CliRun r = Preflight("run " + Src("scenarios/examples/demo_oxygen_bay.yaml") + " --out " + out.string(), "walk");
  ASSERT_EQ(r.code, 0) << r.out << r.err;
  // P3: the oxygen bay, the oxygen discharge indicator and the two left Pitot probes (issue 17).
  EXPECT_NE(r.out.find("walk-around: 4 items"), std::string::npos) << r.out;
  const json m = json::parse(ReadFile(out / "metrics.json"));
  ASSERT_TRUE(m.contains("walkaround")) << m.dump(1);
  EXPECT_EQ(m["walkaround"]["totals"]["oxygen_bay.items"].get<double>(), 1);
  json door = json::array();
  int indicator = 0;
  for (const auto& v : m["walkaround"]["verdicts"]) {
    if (v["item_id"] == "oxygen_bay") door.push_back(v);
    indicator += v["item_id"] == "oxygen_indicator";
  }
  EXPECT_EQ(indicator, 1);     // INTACT/BROKEN
  ASSERT_EQ(door.size(), 2u);  // CLOSED/OPEN and LATCHED/UNLATCHED
  EXPECT_EQ(door[0]["verification"], "closed_open");
  EXPECT_EQ(door[0]["true_state"], "open:open_angle_deg=5");
  EXPECT_TRUE(door[0]["truth_irregular"].get<bool>());
  const fs::path item = out / "views" / "demo_oxygen_bay" / "P3" / "oxygen_bay";
  ASSERT_TRUE(fs::exists(item / "item.json"));
  const json ij = json::parse(ReadFile(item / "item.json"));
  const size_t n = ij["images"].size();
  EXPECT_GE(n, 2u);  // at least a wide and a zoomed image
  for (size_t k = 0; k < n; ++k) {
    EXPECT_TRUE(fs::exists(item / ("image_" + std::to_string(k) + ".png")));
    EXPECT_TRUE(fs::exists(item / ("overlay_" + std::to_string(k) + ".jpg")));
  }
  const std::string junit = ReadFile(out / "junit.xml");
  EXPECT_NE(junit.find("name=\"P3/oxygen_bay\""), std::string::npos);
  EXPECT_NE(ReadFile(out / "report.html").find("Walk-around"), std::string::npos);
  fs::remove_all(out);
}

// The harness hands the robot its BELIEVED pose: the first image is commanded by blind pointing
// from the checkpoint (the believed pose), not from where the robot really stands (0.5 m away).
TEST(WalkaroundLoop, FirstImageIsBlindPointedFromTheBelievedPose) {
  const fs::path out = TempDir("walk_believed");
  ASSERT_EQ(Preflight("run " + Src("scenarios/examples/demo_oxygen_bay.yaml") + " --out " + out.string(), "walkb").code, 0);
  const json ij = json::parse(ReadFile(out / "views" / "demo_oxygen_bay" / "P3" / "oxygen_bay" / "item.json"));
  const CliRun p = Preflight("point --checkpoint P3 --item oxygen_bay --zoom 1 --json", "walkp");
  ASSERT_EQ(p.code, 0) << p.err;
  const json pj = json::parse(p.out);
  EXPECT_EQ(ij["images"][0]["purpose"], "blind");
  EXPECT_NEAR(ij["images"][0]["commanded"]["pan_deg"].get<double>(), pj["ideal_pan_deg"].get<double>(), 1e-9);
  EXPECT_NEAR(ij["images"][0]["commanded"]["tilt_deg"].get<double>(), pj["ideal_tilt_deg"].get<double>(), 1e-9);
  fs::remove_all(out);
}

// The CI gate (issue 16): the oxygen bay in all three states over the full pose error of the
// SPEC (1 m, 20°), behind the goal `oxygen_bay.fnr<=0`. The goal is NOT met yet (README
// "Measured numbers"): one barely open door (2.4°) of the 12 cases is reported closed. So that the
// gate still fails the build on any NEW miss, every missed or not-found item must be one of the
// frozen records tests/data/frozen/walkaround_gate_*.json (which replay bit-for-bit, below) — a
// labelled regression bound as a set of cases, not a rate. When a frozen miss is fixed, delete its
// record; when none is left, this test asserts the goal itself.
TEST(WalkaroundLoop, GateSweepMissesNoIrregularDoorBeyondTheFrozenOnes) {
  const fs::path out = TempDir("walk_gate");
  const CliRun r = Preflight("sweep " + Src("scenarios/examples/walkaround_gate_sweep.yaml") + " --jobs 2 --out " +
                                 out.string() + " --gate \"oxygen_bay.fnr<=0\"",
                             "walkg");
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.out << r.err;
  const json m = json::parse(ReadFile(out / "metrics.json"));
  EXPECT_EQ(m["walkaround"]["totals"]["oxygen_bay.items"].get<double>(), 12);
  std::set<std::string> frozen;
  for (const auto& e : fs::directory_iterator(fs::path(PREFLIGHT_SOURCE_DIR) / "tests/data/frozen")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("walkaround_gate_", 0) != 0) continue;
    const json rec = json::parse(ReadFile(e.path()));
    frozen.insert(rec["case_id"].get<std::string>() + "/" + rec["checkpoint"].get<std::string>() + "/" +
                  rec["item_id"].get<std::string>());
  }
  int misses = 0;
  for (const auto& v : m["walkaround"]["verdicts"]) {
    const bool missed = v["fn"].get<bool>() || (v["truth_irregular"].get<bool>() && v["outcome"] == "not_found");
    if (!missed) continue;
    ++misses;
    const std::string key = v["case_id"].get<std::string>() + "/" + v["checkpoint"].get<std::string>() + "/" +
                            v["item_id"].get<std::string>();
    EXPECT_TRUE(frozen.count(key)) << "a NEW missed irregular door: " << key << " " << v["verification"] << " ("
                                   << v["true_state"] << "): " << v["reason"];
  }
  EXPECT_EQ(m["walkaround"]["totals"]["oxygen_bay.fp"].get<double>(), 0) << "a false alarm";
  if (frozen.empty()) {
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("gate passed"), std::string::npos) << r.out;
  } else {
    EXPECT_GT(misses, 0) << "the frozen misses are fixed: delete tests/data/frozen/walkaround_gate_*.json";
  }
  fs::remove_all(out);
}

TEST(WalkaroundLoop, JobCountChangesNoOutput) {
  const fs::path a = TempDir("walk_j1"), b = TempDir("walk_j2");
  const std::string sweep = Src("scenarios/examples/walkaround_gate_sweep.yaml");
  ASSERT_EQ(Preflight("sweep " + sweep + " --count 1 --jobs 1 --out " + a.string(), "walkj1").code, 0);
  ASSERT_EQ(Preflight("sweep " + sweep + " --count 1 --jobs 2 --out " + b.string(), "walkj2").code, 0);
  const json ma = Strip(json::parse(ReadFile(a / "metrics.json")));
  const json mb = Strip(json::parse(ReadFile(b / "metrics.json")));
  EXPECT_EQ(ma["walkaround"], mb["walkaround"]);
  EXPECT_EQ(ma["totals"], mb["totals"]);
  fs::remove_all(a);
  fs::remove_all(b);
}

// Thesis §3.6.1.9: blur from an unsettled auto-focus made the oxygen bay undetectable. With the
// thesis's loop (one image, --no-refocus) the harness reproduces it as "not found" (never a
// false OPEN), and the failure record replays bit-for-bit; preflight's loop takes the image again
// once the focus has settled and finds the door.
TEST(WalkaroundLoop, AutofocusBlurReproducesTheThesisFailureAndTheLoopDoesBetter) {
  const fs::path thesis = TempDir("walk_blur_thesis"), ours = TempDir("walk_blur_ours"), rep = TempDir("walk_blur_rep");
  const std::string sc = Src("scenarios/examples/failure_autofocus_blur.yaml");
  const CliRun t = Preflight("run " + sc + " --no-refocus --out " + thesis.string(), "walkbt");
  ASSERT_EQ(t.code, 0) << t.out << t.err;
  const json mt = json::parse(ReadFile(thesis / "metrics.json"));
  EXPECT_EQ(mt["walkaround"]["totals"]["oxygen_bay.not_found"].get<double>(), 1) << mt["walkaround"].dump(1);
  EXPECT_EQ(mt["walkaround"]["totals"]["oxygen_bay.fp"].get<double>(), 0);
  const fs::path record = thesis / "failures" / "failure_autofocus_blur__P3__oxygen_bay.json";
  ASSERT_TRUE(fs::exists(record));
  const CliRun r = Preflight("reproduce " + record.string() + " --out " + rep.string(), "walkbr");
  EXPECT_EQ(r.code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("reproduced:"), std::string::npos) << r.out;

  const CliRun o = Preflight("run " + sc + " --out " + ours.string(), "walkbo");
  ASSERT_EQ(o.code, 0) << o.out << o.err;
  const json mo = json::parse(ReadFile(ours / "metrics.json"));
  EXPECT_EQ(mo["walkaround"]["totals"]["oxygen_bay.detection"].get<double>(), 1) << mo["walkaround"].dump(1);
  EXPECT_EQ(mo["walkaround"]["totals"]["oxygen_bay.fp"].get<double>(), 0);
  fs::remove_all(thesis);
  fs::remove_all(ours);
  fs::remove_all(rep);
}

TEST(WalkaroundLoop, UnknownGateSectionIsBadInput) {
  const fs::path out = TempDir("walk_badgate");
  const CliRun r = Preflight("run " + Src("scenarios/examples/demo_oxygen_bay.yaml") + " --out " + out.string() +
                                 " --gate \"oxygen_baay.fnr<=0\"",
                             "walkbad");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown section 'oxygen_baay'"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {

// Frozen walk-around failures (issue 16 "a frozen walk-around failure stays a regression test"):
// every tests/data/frozen/walkaround_*.json replays bit-for-bit — the same images and the same
// verdict, hence the same failure. When an inspector change alters one legitimately, re-freeze it
// in that commit (`preflight reproduce RECORD --out DIR --refreeze`) or, if the failure is fixed,
// move it to a passing test.
TEST(WalkaroundFrozen, EveryFrozenViewFailureReplaysBitForBit) {
  namespace fs = std::filesystem;
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(PREFLIGHT_SOURCE_DIR) / "tests/data/frozen")) {
    const std::string name = e.path().filename().string();
    if (name.rfind("walkaround_", 0) != 0 || e.path().extension() != ".json") continue;
    ++n;
    const json rec = json::parse(ReadFile(e.path()));
    EXPECT_EQ(rec["kind"], "view") << name;
    EXPECT_FALSE(rec["failures"].empty()) << name;
    const fs::path out = TempDir("walk_frozen_" + std::to_string(n));
    const CliRun r = Preflight("reproduce " + e.path().string() + " --out " + out.string(), "walkfz");
    EXPECT_EQ(r.code, 0) << name << "\n" << r.out << r.err;
    EXPECT_NE(r.out.find("reproduced:"), std::string::npos) << name << "\n" << r.out;
    fs::remove_all(out);
  }
  EXPECT_GE(n, 1) << "no frozen walk-around record in tests/data/frozen/";
}

}  // namespace
}  // namespace preflight
