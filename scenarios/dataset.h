#pragma once
/// @file Positive-defect datasets (issue 19): `preflight dataset` renders every sampled case's
/// PTZ views of its checkpoints' items (the acquisition zoom and the catalog zoom, by blind
/// pointing from the believed pose, rendered from the true one through the effects chain, as
/// `render` and the walk-around do: scenarios/view.h), and writes them with exact labels in the
/// formats vision tools read — COCO instances with compressed RLE masks (scenarios/coco_rle.h),
/// 16-bit instance images, float32 depth, optionally the scans of `scanner.targets` as labelled
/// PCD/PLY — plus a manifest of every file with its SHA-256.
///
/// Output folder (README "Datasets"):
///   images/<name>.png|jpg      the photo after the effects chain (8-bit RGB)
///   instance/<name>.png        16-bit instance ids (the id table is in samples/)
///   depth/<name>.tiff          float32 metres along +z_C, +inf where nothing was hit
///   clouds/<case>_<target>.pcd|.ply|.json   (--clouds) points in S with per-point labels, scan.json
///   cases/case-NNNNNN.json     the case record each sample was made from (`preflight render` reads it)
///   samples/case-NNNNNN.json   per sample: its images, annotations (without ids), clouds
///   annotations/instances.json COCO: info, licenses, images, annotations, categories
///   manifest.json              every file (path, sha256, size), each sample's case, versions,
///                              the command, requested and achieved positives
///   command.json               this run's identity (sim/resume.h; not in the manifest)
/// where <name> = case-NNNNNN_<checkpoint>_<item>_<view>.
///
/// instances.json and manifest.json are a function of the samples/ and cases/ files only, with
/// image and annotation ids numbered in sample order: `dataset merge` of the shards of a run gives
/// the bytes of the unsharded run. Sample k's files depend only on k (seeds derived from the
/// case seed and the view name), never on --jobs or --shard.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scenarios/case_record.h"

namespace preflight {

struct Catalog;

struct DatasetOptions {
  std::string file;                ///< scenario or sweep YAML
  std::optional<int64_t> count;    ///< overrides the sweep's samples: (plain scenario: default 1)
  std::string shard = "0/1";       ///< "i/n": the samples k with k ≡ i (mod n)
  int jobs = 1;                    ///< worker threads (one renderer each); bytes do not depend on it
  std::string out_dir;
  /// Views per (checkpoint, item), comma-separated: "acquisition" (the loop's first, wide zoom),
  /// "catalog" (the catalog's inspection zoom), "random=N" (N views at a random zoom with pan and
  /// tilt off the item by up to 0.4 of the field of view).
  std::string views = "acquisition,catalog";
  bool clouds = false;             ///< also scan every scanner.targets entry
  std::string image_format = "png";  ///< "png" or "jpg" (quality 95)
  /// Fraction (0..1) of the dataset's items, per item type, put in an irregular state drawn from
  /// the catalog's irregular states and parameter ranges; the others are set nominal. Unset: the
  /// scenario's own states.
  std::optional<double> positives;
  bool polygons = false;           ///< also write polygon segmentations (cv::findContours) in samples/
  bool overwrite = false;          ///< replace an --out written by another command whole
  bool force = false;              ///< run even when the estimate does not fit on the disk
  bool timings = false;            ///< print the per-stage split (render, effects, encode, RLE, write)
};

struct DatasetReport {
  int64_t samples = 0, images = 0, annotations = 0, clouds = 0;
  std::string summary;  ///< stdout: one line, then the achieved positives per category and state
};

/// The checks WriteDataset makes of `options` before reading the file (jobs, image format,
/// positives, views): for `slurm dataset … -- ARGS`, checked when the scripts are written.
/// @throws InputError naming the option, the value and what is valid.
void CheckDatasetOptions(const DatasetOptions& options);

/// Writes the dataset of `options` through a ResumableDir (sim/resume.h): atomic per sample;
/// killed, the same command resumes from the finished samples (their files verified by hash), a
/// different command on the same --out is refused unless `overwrite`. Progress on stderr.
/// @throws InputError for bad input (file, options, output folder); RuntimeFailure for the GL
/// backend or the disk.
DatasetReport WriteDataset(const DatasetOptions& options);

/// `dataset merge`: checks every input's manifest (each listed file's SHA-256 and size), that
/// they are shards of one dataset (same command but --shard) and together hold each sample once,
/// copies their files and writes instances.json and manifest.json as the unsharded run would.
/// @throws InputError naming the input and what does not match.
DatasetReport MergeDatasets(const std::vector<std::string>& inputs, const std::string& out_dir, bool overwrite);

/// The (checkpoint, item) pairs a sample photographs: the catalog's checkpoints the world visits
/// (robot.checkpoints), each with its items inspected from images (strategy not "cloud").
std::vector<std::pair<std::string, std::string>> DatasetItems(const CaseRecord& record, const Catalog& catalog);

/// --positives: each of `item_ids` independently irregular with probability `fraction`, its state
/// drawn uniformly among its type's irregular states and each parameter uniformly in its range
/// (integers for choices and indices); the others nominal. A type without an irregular state
/// stays nominal. Draws from DeriveSeed(case seed, "dataset.positives/<item>"), so an item's
/// state depends only on the case and the item. Each value is recorded in `sampled` as
/// `dataset.positives.<item>`.
void ApplyPositives(CaseRecord* record, const std::vector<std::string>& item_ids, double fraction);

/// Hex SHA-256 of bytes (OpenSSL).
std::string Sha256Hex(const std::string& bytes);

/// Polygon segmentation of a 0/1 row-major mask: the outer contours of its components
/// (cv::findContours RETR_EXTERNAL, CHAIN_APPROX_SIMPLE) as COCO [x1, y1, x2, y2, …] with pixel
/// centres at integer coordinates; components under 3 points are dropped.
std::vector<std::vector<double>> MaskPolygons(const std::vector<uint8_t>& mask, int width, int height);

}  // namespace preflight
