// `preflight validate | sample | explain` (issue 3): scenario and sweep files, case records.
// The work is in scenarios/commands.h; this file only wires CLI11 options.
#include <memory>

#include "scenarios/commands.h"
#include "scenarios/sweep.h"
#include "tools/cli_util.h"
#include "tools/command.h"

namespace preflight::cli {
namespace {

void SetupValidate(CLI::App& root, int* exit_code) {
  auto file = std::make_shared<std::string>();
  CLI::App* cmd = root.add_subcommand(
      "validate", "Check a scenario or sweep file; prints a one-line summary (sections, distributions, samples) "
                  "or the error with file:line:column and key path (exit 2)");
  cmd->add_option("FILE", *file, "Scenario or sweep YAML")->required();
  cmd->callback([file, exit_code] {
    PrintOut(ValidateFile(*file));
    *exit_code = 0;
  });
}

void SetupSample(CLI::App& root, int* exit_code) {
  auto o = std::make_shared<SampleOptions>();
  auto count = std::make_shared<std::string>();
  CLI::App* cmd = root.add_subcommand(
      "sample",
      "Materialize the samples of a scenario or sweep as case records: OUT/case-NNNNNN.json + OUT/index.json, "
      "written atomically. Sample k uses seed DeriveSeed(sweep seed, k), so its bytes do not depend on "
      "--shard or --jobs.");
  cmd->add_option("FILE", o->file, "Scenario or sweep YAML")->required();
  cmd->add_option("--count", *count, "Number of samples (overrides the sweep's samples:; default 1 for a scenario)");
  cmd->add_option("--shard", o->shard,
                  "i/n: write only the samples k with k mod n == i (the n shards partition the sweep)")
      ->default_val("0/1");
  cmd->add_option("--jobs", o->jobs, "Worker threads (output is byte-identical for any value)")->default_val(1);
  cmd->add_option("--out", o->out_dir, "Output folder")->required();
  cmd->add_flag("--overwrite", o->overwrite,
                "Replace an --out folder written by another command whole (default: refused; the same command "
                "resumes a killed run)");
  cmd->add_flag("--force", o->force, "Run even when the estimated output does not fit on the disk");
  cmd->callback([o, count, cmd, exit_code] {
    CheckOutFolder(o->out_dir, o->file);
    if (cmd->count("--count")) o->count = ParseCount(*count);
    PrintOut(SampleToDir(*o).summary);
    *exit_code = 0;
  });
}

void SetupExplain(CLI::App& root, int* exit_code) {
  auto file = std::make_shared<std::string>();
  CLI::App* cmd = root.add_subcommand(
      "explain", "Readable summary of a case record: irregular items and skin defects, believed vs. true robot "
                 "pose per station, lighting, camera effects, scanner, sampled values");
  cmd->add_option("CASE", *file, "Case JSON written by `preflight sample`")->required();
  cmd->callback([file, exit_code] {
    PrintOut(ExplainCase(LoadCase(*file)));
    *exit_code = 0;
  });
}

}  // namespace

PREFLIGHT_COMMAND(30, "validate", SetupValidate);
PREFLIGHT_COMMAND(31, "sample", SetupSample);
PREFLIGHT_COMMAND(32, "explain", SetupExplain);

}  // namespace preflight::cli
