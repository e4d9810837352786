// The CLI contract other tools and tests rely on (issue: foundation): outputs parse, errors are
// one clear line naming the bad value and the valid choices, exit codes are as documented.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "assets/a320.h"
#include "assets/catalog.h"
#include "sim/files.h"
#include "tests/tools/cli_runner.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;

using testing_cli::CliRun;
using testing_cli::Lines;

CliRun Preflight(const std::string& args) { return testing_cli::Preflight(args, "cli"); }
std::filesystem::path TempDir(const std::string& name) { return testing_cli::TempDir("cli_" + name); }


TEST(Cli, VersionNamesPreflightAndDependencies) {
  const CliRun r = Preflight("--version");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out.rfind("preflight 0.", 0), 0u) << r.out;
  for (const char* dep : {"opencv", "pcl", "embree", "mesa", "assimp"})
    EXPECT_NE(r.out.find(std::string("  ") + dep + " "), std::string::npos) << dep << " missing in " << r.out;
}

// Every sub-command `preflight --help` lists (so a new one is covered without editing this test),
// and the nested ones of `model`.
TEST(Cli, EverySubcommandHasHelp) {
  const CliRun top = Preflight("--help");
  ASSERT_EQ(top.code, 0);
  const size_t at = top.out.find("Subcommands:");
  ASSERT_NE(at, std::string::npos) << top.out;
  std::vector<std::string> subs = {"model info", "model export"};
  std::istringstream lines(top.out.substr(at));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::istringstream w(line);
    std::string name;
    if (line.size() > 2 && line[0] == ' ' && (w >> name)) subs.push_back(name);
  }
  EXPECT_GE(subs.size(), 14u) << top.out;  // 12 listed + 2 nested
  for (const std::string& sub : subs) {
    const CliRun r = Preflight(sub + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << sub;
  }
}

TEST(Cli, ModelInfoJsonHasDimensionsPartsItemsCheckpoints) {
  const CliRun r = Preflight("model info --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["length_m"].get<double>(), 37.57, 0.4);
  EXPECT_NEAR(j["wingspan_m"].get<double>(), 34.1, 0.35);
  EXPECT_NEAR(j["fuselage_width_m"].get<double>(), 3.95, 0.03);
  EXPECT_NEAR(j["fuselage_height_m"].get<double>(), 4.14, 0.03);
  size_t tris = 0;
  for (const auto& p : j["parts"]) {
    EXPECT_FALSE(p["material"].get<std::string>().empty());
    tris += p["triangles"].get<size_t>();
  }
  EXPECT_EQ(tris, j["triangles"].get<size_t>());
  EXPECT_EQ(j["items"].size(), BuiltinItemIds().size());
  EXPECT_GE(j["checkpoints"].size(), 12u);
}

TEST(Cli, CatalogJsonIsTheCatalogFileFormat) {
  const CliRun r = Preflight("catalog --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const Catalog c = CatalogFromJson(r.out, "stdout");
  EXPECT_EQ(CatalogToJson(c), CatalogToJson(BuildA320Catalog()));
}

TEST(Cli, PointCentresTheItem) {
  const CliRun r = Preflight("point --checkpoint P3 --item oxygen_bay --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["reachable"].get<bool>());
  // Within the pointing quantization (0.1 deg) at the item's zoom: fx * tan(0.05 deg) per axis.
  const double fx_bound = 1920.0 / (2 * std::tan(0.5 * 55.8 * M_PI / 180)) * j["zoom"].get<double>() *
                          std::tan(0.05 * M_PI / 180) + 1.0;
  EXPECT_NEAR(j["pixel"][0].get<double>(), j["principal_point"][0].get<double>(), fx_bound);
  EXPECT_NEAR(j["pixel"][1].get<double>(), j["principal_point"][1].get<double>(), fx_bound);
}

TEST(Cli, ExportWithStateWritesTheFileAtomically) {
  const fs::path dir = TempDir("export");
  const fs::path out = dir / "open_door.glb";
  const CliRun r = Preflight("model export --out " + out.string() + " --state oxygen_bay=open:open_angle_deg=30");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(fs::file_size(out), 1000000u);
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u) << "temporary files left behind";
}

TEST(Cli, ExternalModelWithCatalog) {
  const std::string src = PREFLIGHT_SOURCE_DIR;
  const CliRun r = Preflight("model info --json --model " + src + "/assets/examples/box_fuselage.obj --catalog " + src +
                          "/assets/examples/box_catalog.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["items"].size(), 1u);
  EXPECT_EQ(j["items"][0]["id"], "probe_left");
}

// Errors: exit code 2, exactly one line on stderr, naming the bad value and the valid choices.
struct ErrorCase {
  std::string args;
  std::string expected;  // substring of the one stderr line
};

TEST(Cli, BadInputIsOneClearLineAndExitCodeTwo) {
  const std::string src = PREFLIGHT_SOURCE_DIR;
  const std::vector<ErrorCase> cases = {
      {"point --checkpoint P3 --item pitot_middle", "unknown item 'pitot_middle' (valid: radome_latch_left, "},
      {"point --checkpoint P99 --item oxygen_bay", "unknown checkpoint 'P99' (valid: P1, P2, "},
      {"point --checkpoint P3 --item oxygen_bay --zoom 40", "--zoom 40.000 is out of range (valid: 1 .. 20)"},
      {"model export --out /tmp/x.glb --state oxygen_bay=ajar",
       "unknown state 'ajar' for oxygen_bay (valid: closed_latched, closed_unlatched, open)"},
      {"model export --out /tmp/x.glb --state oxygen_bay", "--state 'oxygen_bay': expected ITEM=STATE"},
      {"model export --out /tmp/x.glb --state nose=open", "unknown item 'nose' (valid: "},
      {"model export --out /tmp/x.abc", "'.abc'"},
      {"model export --out /proc/preflight/x.glb", "/proc/preflight/x.glb"},
      {"model info --height-offset 0.9", "aircraft parameter 'height_offset_m' = 0.9"},
      {"model info --model " + src + "/assets/examples/box_fuselage.obj", "needs --catalog FILE"},
      {"model info --model /nonexistent.obj --catalog " + src + "/assets/examples/box_catalog.json", "/nonexistent.obj"},
      {"point --checkpoint P3 --item oxygen_bay --camera /nonexistent.yaml", "/nonexistent.yaml"},
  };
  for (const auto& c : cases) {
    const CliRun r = Preflight(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1u) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\nstderr: " << r.err;
  }
  // Unknown options and sub-commands are parse errors (exit 2, pointing at --help).
  const CliRun r = Preflight("model info --colour red");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--colour"), std::string::npos) << r.err;
}

TEST(Cli, DemoWritesAReport) {
  const fs::path dir = TempDir("demo");
  const CliRun r = Preflight("demo --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string html = ReadFile(dir / "report.html");
  EXPECT_NE(html.find("Item catalog"), std::string::npos);
  EXPECT_NE(html.find("Blind pointing"), std::string::npos);
  for (const char* f : {"a320_nominal.glb", "a320_irregular.glb", "catalog.json", "pointing.json"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  // The pointing table covers every item at each of its checkpoints.
  const auto pointing = nlohmann::json::parse(ReadFile(dir / "pointing.json"));
  size_t pairs = 0;
  for (const auto& it : BuildA320Catalog().items) pairs += it.checkpoints.size();
  EXPECT_EQ(pointing.size(), pairs);
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {

// Exit code 3 (environment failure, README "CLI"): a GL without the extension the rasterizer needs
// (Mesa's MESA_EXTENSION_OVERRIDE takes it away) is reported in one line, and nothing is written.
TEST(Cli, EnvironmentFailureIsExitThreeAndWritesNothing) {
  namespace fs = std::filesystem;
  const fs::path out = testing_cli::TempDir("exit3");
  ::setenv("MESA_EXTENSION_OVERRIDE", "-GL_ARB_shader_stencil_export", 1);
  const testing_cli::CliRun r =
      testing_cli::Preflight("render " + std::string(PREFLIGHT_SOURCE_DIR) +
                                 "/scenarios/examples/demo_oxygen_bay.yaml --checkpoint P3 --item oxygen_bay --out " +
                                 out.string(),
                             "exit3");
  ::unsetenv("MESA_EXTENSION_OVERRIDE");
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_EQ(testing_cli::Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("GL_ARB_shader_stencil_export"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace preflight

namespace preflight {
namespace {
namespace fs = std::filesystem;

// `preflight ARGS` under `timeout` (a FIFO must not hang the test) and, when given, `ulimit -v`.
testing_cli::CliRun Bounded(const std::string& args, const std::string& ulimit_kb = "") {
  const fs::path dir = testing_cli::TempDir("bounded_io");
  fs::create_directories(dir);
  const std::string cmd = "bash -c '" + (ulimit_kb.empty() ? std::string() : "ulimit -v " + ulimit_kb + "; ") +
                          "exec timeout 60 " + PREFLIGHT_BINARY_DIR + "/tools/preflight " + args + "' 2>" +
                          (dir / "err").string();
  testing_cli::CliRun r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = ReadFile(dir / "err");
  fs::remove_all(dir);
  return r;
}

// Issue 24 §10: each of these was accepted, hung, or named the wrong thing.
TEST(Cli, Issue24InputsAreOneClearLineAndExitTwo) {
  const std::string ex = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/";
  const fs::path dir = testing_cli::TempDir("issue24");
  fs::create_directories(dir);
  const std::string fifo = (dir / "fifo.yaml").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  WriteFileAtomic(dir / "a_file", "x");
  const std::string out = (dir / "out").string(), file = (dir / "a_file").string();
  const std::vector<ErrorCase> cases = {
      {"bogus", "unknown command 'bogus' (valid: "},
      {"point --checkpoint P3 --item oxygen_bay --zoom 0", "--zoom 0.000 is out of range (valid: 1 .. 20)"},
      {"render " + ex + "all_defects_walkaround.yaml --checkpoint P3 --pan 0 --tilt 1e308 --out " + out,
       "--tilt 1e+308 is out of range (valid: -180 .. 180 degrees)"},
      {"run " + ex + "hangar_skin_scan.yaml --seed -1 --out " + out, "'-1' is not a seed"},
      {"render " + ex + "hangar_skin_scan.yaml --checkpoint P3 --item oxygen_bay --seed 18446744073709551616 --out " + out,
       "'18446744073709551616' is not a seed"},
      {"validate " + fifo, "cannot read '" + fifo + "': it is a FIFO (valid: a regular file)"},
      {"validate " + dir.string(), "cannot read '" + dir.string() + "': it is a folder"},
      // --out is checked before the input is even read (it used to be refused after the render).
      {"render /nonexistent/in.yaml --checkpoint P3 --item oxygen_bay --out " + file,
       "output path '" + file + "' exists and is not a folder"},
      {"scan /nonexistent/in.yaml --out " + file, "output path '" + file + "' exists and is not a folder"},
      {"sample " + ex + "nominal_transit.yaml --count 99999999999999999999 --out " + out,
       "--count 99999999999999999999: expected an integer 1 .. 100000000"},
      {"sweep " + ex + "hangar_clean_sweep.yaml --count 0 --out " + out, "--count 0: expected an integer 1 .. 100000000"},
  };
  for (const auto& c : cases) {
    const testing_cli::CliRun r = Bounded(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_EQ(Lines(r.err), 1u) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  fs::remove_all(dir);
}

// Issue 24: out of memory is an environment failure (exit 3, one line), never "internal error"
// exit 4. 10^8 samples need ~2 GB of bookkeeping; under a 1 GB address-space limit that fails.
// (--force: past the disk check, which comes before the bookkeeping and would refuse first.)
TEST(Cli, OutOfMemoryIsExitThree) {
  const fs::path out = testing_cli::TempDir("oom");
  const testing_cli::CliRun r =
      Bounded("sample " + std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/nominal_transit.yaml --count 100000000 --force --out " +
                  out.string(),
              "1000000");
  EXPECT_EQ(r.code, 3) << r.out << r.err;
  EXPECT_EQ(Lines(r.err), 1u) << r.err;
  EXPECT_NE(r.err.find("out of memory"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
}  // namespace preflight
