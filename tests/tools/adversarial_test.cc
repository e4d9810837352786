// Issue 24 acceptance re-run (session 12): what an adversarial user found still open, each case
// one test that fails without its fix. The README's issue 24 table lists them (finding -> now).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "scenarios/json_parse.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/resume.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;

using testing_cli::CliRun;
using testing_cli::Lines;

const std::string kEx = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/";

CliRun Preflight(const std::string& args) { return testing_cli::Preflight(args, "adversarial"); }

class Adversarial : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = testing_cli::TempDir("adversarial");
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  // One case record of `scenario` (sample is quick), as text.
  std::string CaseText(const std::string& scenario) {
    const CliRun r = Preflight("sample " + kEx + scenario + " --out " + (root_ / "cases").string());
    EXPECT_EQ(r.code, 0) << r.err;
    return ReadFile(root_ / "cases" / "case-000000.json");
  }
  void ExpectInputError(const CliRun& r, const std::string& expected, const std::string& what) {
    EXPECT_EQ(r.code, 2) << what << "\n" << r.out << r.err;
    EXPECT_EQ(Lines(r.err), 1u) << what << "\n" << r.err;
    EXPECT_NE(r.err.find(expected), std::string::npos) << what << "\nstderr: " << r.err;
  }
  // Runs `script` under bash (stderr of the command it runs into root_/err); returns what it
  // prints: the scripts below end with `echo $?`.
  std::string Bash(const std::string& script) {
    FILE* p = ::popen(("bash -c '" + script + "'").c_str(), "r");
    if (!p) return "popen failed";
    char buf[64] = {0};
    const size_t n = std::fread(buf, 1, sizeof(buf) - 1, p);
    ::pclose(p);
    return std::string(buf, n);
  }
  const std::string bin_ = std::string(PREFLIGHT_BINARY_DIR) + "/tools/preflight";
  fs::path root_;
};

// `--out link` with link -> / (or the current folder) wrote where the link points: the refusals
// of `--out /` and `--out .` were made on the path as typed.
TEST_F(Adversarial, AnOutThatIsASymlinkToTheRootOrTheCurrentFolderIsRefused) {
  fs::create_symlink("/", root_ / "rootlink");
  fs::create_symlink(fs::current_path(), root_ / "cwdlink");
  for (const char* link : {"rootlink", "cwdlink"}) {
    // The input does not exist: --out is checked first, so nothing can be written either way.
    const CliRun r = Preflight("render " + (root_ / "none.yaml").string() + " --checkpoint P3 --item oxygen_bay --out " +
                               (root_ / link).string());
    ExpectInputError(r, "is a symbolic link to ", link);
  }
  const CliRun r = Preflight("sample " + kEx + "nominal_transit.yaml --out " + (root_ / "rootlink").string());
  ExpectInputError(r, "a symbolic link to the filesystem root", "sample");
}

// `sample dir/in.yaml --out dir --overwrite` replaced dir whole: the input and everything beside
// it were deleted.
TEST_F(Adversarial, AnOutThatHoldsTheInputIsRefused) {
  const fs::path dir = root_ / "inputs";
  fs::create_directories(dir / "sub");
  fs::copy_file(kEx + "nominal_transit.yaml", dir / "in.yaml");
  WriteFileAtomic(dir / "precious.txt", "mine\n");
  for (const std::string& out : std::vector<std::string>{dir.string(), (dir / "sub" / "..").string()}) {
    for (const std::string cmd : {"sample", "sweep", "dataset"}) {
      const CliRun r = Preflight(cmd + " " + (dir / "in.yaml").string() + " --overwrite --out " + out);
      ExpectInputError(r, "holds the input '" + (dir / "in.yaml").string() + "'", cmd + " --out " + out);
    }
    const CliRun r = Preflight("run " + (dir / "in.yaml").string() + " --out " + out);
    ExpectInputError(r, "holds the input", "run --out " + out);
  }
  EXPECT_TRUE(fs::exists(dir / "in.yaml"));
  EXPECT_TRUE(fs::exists(dir / "precious.txt"));
  EXPECT_FALSE(fs::exists(dir / "command.json"));
}

// nlohmann keeps one value of a repeated key: a case record or failure record with `seed` twice
// loaded while every YAML input rejects duplicates.
TEST_F(Adversarial, ARepeatedKeyInACaseOrFailureRecordIsAnError) {
  const std::string text = CaseText("nominal_transit.yaml");
  const size_t at = text.find("\"seed\":");
  ASSERT_NE(at, std::string::npos);
  std::string twice = text;
  twice.insert(at, "\"seed\": 1,\n  ");
  WriteFileAtomic(root_ / "dup.json", twice);
  ExpectInputError(Preflight("explain " + (root_ / "dup.json").string()), "dup.json: seed: duplicate key", "explain");
  // Nested, in a failure record's case.
  const std::string failure = ReadFile(fs::path(PREFLIGHT_SOURCE_DIR) / "tests/data/frozen/small_nose_dent_depth.json");
  std::string nested = failure;
  const size_t sun = nested.find("\"sun_elevation_deg\":");
  ASSERT_NE(sun, std::string::npos);
  nested.insert(sun, "\"sun_elevation_deg\": 80, ");
  WriteFileAtomic(root_ / "failure.json", nested);
  ExpectInputError(Preflight("reproduce " + (root_ / "failure.json").string() + " --out " + (root_ / "r").string()),
                   "case.world.environment.sun_elevation_deg: duplicate key", "reproduce");
  EXPECT_FALSE(fs::exists(root_ / "r"));
  // The parser itself: the key path of the second one.
  try {
    ParseJsonText(R"({"a": 1, "b": [{"c": 2}, {"c": 3, "c": 4}]})", "x.json");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "x.json: b[1].c: duplicate key (valid: each key once per object)");
  }
  EXPECT_NO_THROW(ParseJsonText(R"({"a": {"c": 1}, "b": {"c": 2}})", "x.json"));
}

// A hand-edited case record with one scan target twice was accepted (the scenario rejects it):
// the second scan overwrote the first's folder.
TEST_F(Adversarial, RepeatedScanTargetIdsInACaseRecordAreAnError) {
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(CaseText("hangar_skin_scan.yaml"));
  auto& targets = j["world"]["scanner"]["targets"];
  ASSERT_GE(targets.size(), 2u);
  targets[1]["id"] = targets[0]["id"];
  WriteFileAtomic(root_ / "twice.json", j.dump(2));
  ExpectInputError(Preflight("explain " + (root_ / "twice.json").string()),
                   "world.scanner.targets[1].id: target id 'S1' is already used by world.scanner.targets[0]", "explain");
}

// Two target ids that differ only in a character the folder name replaces ("a/b", "a_b") wrote
// one folder: the second scan replaced the first's files.
TEST_F(Adversarial, TargetIdsThatNameOneFolderAreAnError) {
  std::string text = ReadFile(kEx + "hangar_skin_scan.yaml");
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"id: S1,", "id: \"a/b\","}, {"id: S2,", "id: a_b,"}}) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  WriteFileAtomic(root_ / "collide.yaml", text);
  ExpectInputError(Preflight("validate " + (root_ / "collide.yaml").string()),
                   "scanner.targets[1]: target id 'a_b' is already used by another target (at scanner.targets[0] (line ",
                   "validate");
  EXPECT_NE(Preflight("validate " + (root_ / "collide.yaml").string()).err.find("both name the folder 'a_b'"),
            std::string::npos);
}

// A target id with a newline ran the whole scan, then failed drawing the height map's title
// ("CloudPictureOptions.title: only printable ASCII", exit 2 naming no file).
TEST_F(Adversarial, ATargetIdWithAControlCharacterIsAnError) {
  std::string text = ReadFile(kEx + "hangar_skin_scan.yaml");
  const size_t at = text.find("id: S2,");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 7, "id: \"a\\nb\",");
  WriteFileAtomic(root_ / "ctrl.yaml", text);
  ExpectInputError(Preflight("validate " + (root_ / "ctrl.yaml").string()),
                   "scanner.targets[1]: target id has a control character (byte 10; valid: printable characters)",
                   "validate");
}

// A grid axis inside a `set:` path (hangar_navigation_error_sweep.yaml: set robot.pose_error,
// grid robot.pose_error.max_dx_m) was replaced by the set: every case ran with the set's value
// while its sweep_point recorded the grid's. The inner path refines the outer one.
TEST_F(Adversarial, AGridAxisInsideASetPathIsWhatTheCaseRuns) {
  const CliRun r = Preflight("sample " + kEx + "hangar_navigation_error_sweep.yaml --out " + (root_ / "nav").string());
  ASSERT_EQ(r.code, 0) << r.err;
  int checked = 0;
  for (const auto& e : fs::directory_iterator(root_ / "nav")) {
    if (e.path().filename().string().rfind("case-", 0) != 0) continue;
    const auto j = nlohmann::json::parse(ReadFile(e.path()));
    const auto& pe = j["world"]["robot"]["pose_error"];
    EXPECT_EQ(pe["shape"], "box");  // the set's
    EXPECT_EQ(pe["max_heading_deg"].get<double>(), 5.0);
    EXPECT_EQ(pe["max_dx_m"].get<double>(), j["sweep_point"]["robot.pose_error.max_dx_m"].get<double>()) << e.path();
    EXPECT_EQ(pe["max_dy_m"].get<double>(), j["sweep_point"]["robot.pose_error.max_dy_m"].get<double>()) << e.path();
    ++checked;
  }
  EXPECT_EQ(checked, 27);
}

// An external model's catalog with a key twice loaded (one value kept silently).
TEST_F(Adversarial, ARepeatedKeyInACatalogIsAnError) {
  const std::string ex = std::string(PREFLIGHT_SOURCE_DIR) + "/assets/examples/";
  std::string text = ReadFile(ex + "box_catalog.json");
  const size_t at = text.find("\"model_name\"");
  ASSERT_NE(at, std::string::npos);
  text.insert(at, "\"model_name\": \"x\", ");
  WriteFileAtomic(root_ / "cat.json", text);
  ExpectInputError(Preflight("model info --model " + ex + "box_fuselage.obj --catalog " + (root_ / "cat.json").string()),
                   "cat.json: duplicate key 'model_name' (valid: each key once per object)", "model info");
}

// A 300-character id failed with "File name too long" after the whole scan.
TEST(AdversarialIds, ALongIdIsAShortFolderNameOfItsOwn) {
  const std::string a(300, 'A'), b = std::string(299, 'A') + "B";
  EXPECT_LE(SafePathComponent(a).size(), kMaxPathComponent);
  EXPECT_NE(SafePathComponent(a), SafePathComponent(b));
  EXPECT_EQ(SafePathComponent(a), SafePathComponent(a));
  EXPECT_EQ(SafePathComponent(a).substr(0, 63), std::string(63, 'A'));
  const std::string at_limit(kMaxPathComponent, 'x');
  EXPECT_EQ(SafePathComponent(at_limit), at_limit);  // short ids are unchanged
  EXPECT_EQ(SafePathComponent("S1"), "S1");
  // Three ids joined (a view failure record) still fit a file name.
  EXPECT_LT(3 * SafePathComponent(a).size() + 9, 255u);
}

// A crash (Mesa dereferencing a failed malloc under `ulimit -v 600000` in `render`) was exit 139:
// it is an environment failure, exit 3 with one line. A SIGSEGV sent to a running command stands
// in for the library's crash (sent once the command is writing: its staging folder exists).
TEST_F(Adversarial, ACrashIsExitThreeWithOneLine) {
  EXPECT_EQ(Bash(bin_ + " sample " + kEx + "nominal_transit.yaml --count 2000000 --force --out " + (root_ / "crash").string() +
                 " 2>" + (root_ / "err").string() + " & p=$!; for i in $(seq 600); do ls -d " +
                 (root_ / ".crash.staging-*").string() + " >/dev/null 2>&1 && break; sleep 0.1; done; kill -SEGV $p; " +
                 "wait $p; echo $?"),
            "3\n");
  const std::string err = ReadFile(root_ / "err");
  EXPECT_EQ(Lines(err), 1u) << err;
  EXPECT_NE(err.find("preflight: failure: the process crashed (SIGSEGV)"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(root_ / "crash"));
}

// `slurm dataset … -- --bogus` wrote the scripts (exit 0): every task would have failed on the
// cluster; the sweep's ARGS were already checked.
TEST_F(Adversarial, SlurmDatasetArgumentsAreCheckedWhenTheScriptsAreWritten) {
  const std::string head = "slurm dataset " + kEx + "dataset_small.yaml --tasks 2 --out " + (root_ / "s").string() + " -- ";
  ExpectInputError(Preflight(head + "--bogus"), "dataset arguments: ", "--bogus");
  ExpectInputError(Preflight(head + "--views nope"), "--views 'nope': unknown view 'nope'", "--views");
  ExpectInputError(Preflight(head + "--positives 2"), "--positives '2'", "--positives");
  ExpectInputError(Preflight(head + "--shard 0/2"), "dataset argument '--shard': set by the job script", "--shard");
  EXPECT_FALSE(fs::exists(root_ / "s"));
  const CliRun ok = Preflight(head + "--views catalog --count 4");
  EXPECT_EQ(ok.code, 0) << ok.err;
}

// `sample --count 100000000` allocated 2.6 GB of per-case arrays and took 39 s before the disk
// check refused it: the check now comes first (under a 1 GB limit it used to be out of memory).
TEST_F(Adversarial, ASampleTheDiskCannotHoldIsRefusedBeforeItsArrays) {
  if (ProgressMeter::FreeBytes(root_ / "big") > 5e11) GTEST_SKIP() << "the disk could hold 10^8 cases";
  EXPECT_EQ(Bash("ulimit -v 1000000; " + bin_ + " sample " + kEx + "nominal_transit.yaml --count 100000000 --out " +
                 (root_ / "big").string() + " 2>" + (root_ / "err").string() + "; echo $?"),
            "3\n");
  const std::string err = ReadFile(root_ / "err");
  EXPECT_NE(err.find("sample: the 99999999 cases left need about"), std::string::npos) << err;
  EXPECT_TRUE(StagedDir::StagingFolders(root_ / "big").empty()) << "nothing finished, nothing kept";
}

// Leftover (b): an exception mid-run (exit 3: the disk check, out of memory) deleted the staging
// folder with its finished cases; now they stay for the same command to resume, as after a kill.
TEST_F(Adversarial, AnExceptionAfterAFinishedCaseKeepsItForTheSameCommand) {
  const fs::path out = root_ / "out";
  const CommandIdentity id{"sweep", R"({"file":"a.yaml","count":3})"};
  try {
    ResumableDir d(out, id, false);
    d.dir().Write("case-0.txt", "zero");
    d.FinishCase("case-0", {{"case-0.txt", ""}}, "payload 0");
    throw RuntimeFailure("the disk cannot hold the rest");
  } catch (const RuntimeFailure&) {
  }
  // Kept, under this process's PID: a new run adopts only the staging of a process that is gone,
  // so it gets the name an exited process leaves (a PID above pid_max is never running).
  ASSERT_EQ(StagedDir::StagingFolders(out).size(), 1u);
  fs::rename(StagedDir::StagingFolders(out)[0].first, root_ / ".out.staging-999999999-1");
  {
    ResumableDir again(out, id, false);
    ASSERT_EQ(again.finished().size(), 1u);
    EXPECT_EQ(again.finished().at("case-0"), "payload 0");
    again.Commit();
  }
  EXPECT_EQ(ReadFile(out / "case-0.txt"), "zero");
  // With no finished case there is nothing to resume: the staging goes.
  fs::remove_all(out);
  try {
    ResumableDir d(out, id, false);
    throw std::bad_alloc();
  } catch (const std::bad_alloc&) {
  }
  EXPECT_TRUE(StagedDir::StagingFolders(out).empty());
}

}  // namespace
}  // namespace preflight
