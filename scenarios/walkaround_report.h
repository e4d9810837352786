#pragma once
/// @file Walk-around outputs (issue 16): the named totals per item type and verification (thesis
/// §3.2: detection success / false detection / not found, TP/FP/TN/FN, FPR, FNR), the
/// "walkaround" section of metrics.json, JUnit testcases per item, the report.html section laid
/// out like thesis Tables 3.2–3.8 with the thesis's figures beside ours, the per-item folders
/// (images, overlays, verdict) and the failure records of kind "view".

#include <map>
#include <string>
#include <vector>

#include "scenarios/metrics.h"
#include "scenarios/walkaround.h"

namespace preflight {

class StagedDir;

/// Named values "<section>.<metric>" (metrics.h SectionMetricNames) over `items`, sections
/// "walkaround" and every item type present. Rates are NaN when their denominator is 0 (the
/// gate fails an undefined value).
std::map<std::string, double> WalkaroundValues(const std::vector<const ItemOutcome*>& items);

/// The "walkaround" object of metrics.json (JSON text): totals (WalkaroundValues), one row per
/// verification score, the items that have no inspector yet. No timings outside "timings" keys.
std::string WalkaroundJson(const std::map<std::string, double>& values, const std::vector<const ItemOutcome*>& items,
                           const std::vector<std::string>& not_inspected);

/// One JUnit testcase per item (classname case id, name "CHECKPOINT/ITEM").
std::vector<JUnitCase> WalkaroundJUnit(const std::vector<std::pair<std::string, const ItemOutcome*>>& items);

/// Hashes `reproduce` compares for a view failure: every photo's, and the verdict's.
struct ViewHashes {
  std::vector<std::string> images;
  std::string verdict;
};
ViewHashes HashesOf(const ItemOutcome& item);

/// The overlay picture of one image (JPEG bytes, half size): the photo with the CAD outline
/// projected from the BELIEVED pose (yellow), the outline re-projected from the re-estimated pose
/// (cyan), the detected contour (green, red when the detection was false), the true mask's bounding
/// box (thin white) and the verdicts.
std::string ItemOverlayJpeg(const ItemOutcome& item, size_t image_index);

/// Writes views/<case>/<checkpoint>/<item>/: image_<k>.png (the photos), overlay_<k>.jpg,
/// item.json (the robot's verdict JSON, the per-image plan and truth, the scores). Needs the
/// photos (WalkaroundOptions::keep_images). @return the folder relative to the run folder.
std::string WriteItemFolder(StagedDir* dir, const std::string& prefix, const std::string& case_id,
                            const ItemOutcome& item);

/// The report.html section (HTML), pictures linked relative to the run folder; `pictures` maps an
/// item row index to its overlay paths.
std::string WalkaroundHtml(const std::map<std::string, double>& values,
                           const std::vector<std::pair<std::string, const ItemOutcome*>>& items,
                           const std::vector<std::vector<std::string>>& pictures,
                           const std::vector<std::string>& failure_records,
                           const std::vector<std::string>& not_inspected);

}  // namespace preflight
