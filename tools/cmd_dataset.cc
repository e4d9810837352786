// `preflight dataset` and `preflight dataset merge` (issue 19): positive-defect datasets in the
// formats vision tools read. The work is in scenarios/dataset.h; this file only wires CLI11.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "scenarios/dataset.h"
#include "scenarios/sweep.h"
#include "sim/error.h"
#include "tools/cli_util.h"
#include "tools/command.h"

namespace preflight::cli {
namespace {

double ParseFraction(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < 0 || v > 1)
    throw InputError("--positives '" + text + "' (valid: a fraction 0 .. 1, e.g. 0.5)");
  return v;
}

// The dataset's options, on `preflight dataset` and on the parser that checks the ARGS of
// `preflight slurm dataset … -- ARGS` (CheckDatasetArgs).
void AddDatasetOptions(CLI::App* cmd, DatasetOptions* o, std::string* count, std::string* positives) {
  cmd->add_option("SCENARIO_OR_SWEEP", o->file, "Scenario or sweep YAML");
  cmd->add_option("--out", o->out_dir, "Output folder");
  cmd->add_option("--count", *count, "Number of samples (overrides the sweep's samples:; default 1 for a scenario)");
  cmd->add_option("--shard", o->shard, "i/n: write only the samples k with k mod n == i")->default_val("0/1");
  cmd->add_option("--jobs", o->jobs, "Worker threads, one renderer each (output is byte-identical for any value)")
      ->default_val(1);
  cmd->add_option("--views", o->views,
                  "Views per checkpoint item: acquisition (the loop's wide zoom), catalog (the inspection zoom), "
                  "random=N (N views at random zoom, pan/tilt off the item); comma-separated")
      ->default_val("acquisition,catalog");
  cmd->add_flag("--clouds", o->clouds, "Also scan every scanner.targets entry: clouds/*.pcd, *.ply (labelled), *.json");
  cmd->add_option("--image-format", o->image_format, "png or jpg (quality 95)")->default_val("png");
  cmd->add_option("--positives", *positives,
                  "Fraction 0..1 of the dataset's items per item type put in an irregular state drawn from the "
                  "catalog's irregular states and parameter ranges (the others nominal)");
  cmd->add_flag("--polygons", o->polygons, "COCO polygon segmentations (cv::findContours) instead of RLE (RLE kept in attributes.rle)");
  cmd->add_flag("--overwrite", o->overwrite,
                "Replace an --out folder written by another command whole (default: refused; the same command "
                "resumes a killed run)");
  cmd->add_flag("--force", o->force, "Run even when the estimated output does not fit on the disk");
  cmd->add_flag("--timings", o->timings, "Print frames/s and the per-frame split (render, effects, encode, RLE, write)");
}

void SetupDataset(CLI::App& root, int* exit_code) {
  auto o = std::make_shared<DatasetOptions>();
  auto count = std::make_shared<std::string>();
  auto positives = std::make_shared<std::string>();
  CLI::App* cmd = root.add_subcommand(
      "dataset",
      "Write a labelled dataset of a scenario or sweep: for every sample, the PTZ views of its checkpoints' "
      "items after the effects chain (images/), 16-bit instance ids (instance/), depth (depth/), COCO "
      "annotations/instances.json with RLE masks, the case records (cases/), manifest.json with every file's "
      "sha256; resumes after a kill; `dataset merge` joins shards");
  AddDatasetOptions(cmd, o.get(), count.get(), positives.get());

  auto inputs = std::make_shared<std::vector<std::string>>();
  auto merge_out = std::make_shared<std::string>();
  auto merge_overwrite = std::make_shared<bool>(false);
  CLI::App* merge = cmd->add_subcommand(
      "merge", "Join the shards of one dataset run (--shard i/n) into one dataset whose instances.json and "
               "manifest.json are byte-identical to the unsharded run's; every file is checked against its "
               "shard's manifest");
  merge->add_option("DIR", *inputs, "Shard folders")->required();
  merge->add_option("--out", *merge_out, "Output folder")->required();
  merge->add_flag("--overwrite", *merge_overwrite, "Replace a non-empty --out whole");
  merge->callback([inputs, merge_out, merge_overwrite, exit_code] {
    CheckOutFolder(*merge_out);
    PrintOut(MergeDatasets(*inputs, *merge_out, *merge_overwrite).summary);
    *exit_code = 0;
  });

  cmd->callback([o, count, positives, cmd, merge, exit_code] {
    if (merge->parsed()) return;
    if (o->file.empty()) throw InputError("dataset: SCENARIO_OR_SWEEP is required (or: dataset merge DIR... --out DIR)");
    if (o->out_dir.empty()) throw InputError("dataset: --out is required");
    CheckOutFolder(o->out_dir, o->file);
    if (cmd->count("--count")) o->count = ParseCount(*count);
    if (cmd->count("--positives")) o->positives = ParseFraction(*positives);
    PrintOut(WriteDataset(*o).summary);
    *exit_code = 0;
  });
}

}  // namespace

void CheckDatasetArgs(const std::string& file, const std::vector<std::string>& args) {
  for (const std::string& x : args)
    for (const char* own : {"--shard", "--out", "--jobs"})
      if (x == own || x.rfind(std::string(own) + "=", 0) == 0)
        throw InputError(std::string("dataset argument '") + x + "': set by the job script itself (valid after --: "
                         "the dataset's other options, e.g. --count N --views catalog --clouds)");
  CLI::App app("preflight dataset");
  DatasetOptions o;
  std::string count, positives;
  AddDatasetOptions(&app, &o, &count, &positives);
  std::vector<std::string> argv = {file};
  argv.insert(argv.end(), args.begin(), args.end());
  argv.insert(argv.end(), {"--out", "unused"});
  std::reverse(argv.begin(), argv.end());  // CLI11 takes them last first
  try {
    app.parse(argv);
  } catch (const CLI::ParseError& e) {
    throw InputError(std::string("dataset arguments: ") + e.what() + " (valid: the options of `preflight dataset --help`)");
  }
  if (app.count("--count")) o.count = ParseCount(count);
  if (app.count("--positives")) o.positives = ParseFraction(positives);
  CheckDatasetOptions(o);
}

PREFLIGHT_COMMAND(45, "dataset", SetupDataset);

}  // namespace preflight::cli
