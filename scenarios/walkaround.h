#pragma once
/// @file The harness's side of the walk-around loop (issue 16; thesis §3.1–3.2): for one item at
/// one checkpoint, the robot's acquisition (inspect/image/walkaround.h) asks for PTZ images; the
/// harness renders each from the TRUE pose with the state the camera really reaches (PlanView),
/// through the effects chain, and hands it back. Then every verdict is scored against the truth:
/// detection success / false detection / not found (§3.2.1), TP/FP/TN/FN per verification
/// (§3.2.2), and the re-estimated camera pose against the true one (a figure no real dataset has).
///
/// Deterministic: the images, verdicts and scores (timings aside) are a pure function of the case
/// and the options.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "inspect/image/walkaround.h"
#include "scenarios/case_record.h"
#include "scenarios/view.h"

namespace preflight {

/// Detection category of §3.2.1.
enum class DetectionClass { kSuccess, kFalse, kNotFound };
/// "success", "false", "not_found".
const char* DetectionClassName(DetectionClass c);

/// A detection counts as a success when its region overlaps the item's true visible mask with at
/// least this IoU (issue 16 "Scores").
constexpr double kDetectionIou = 0.5;

/// Whether `verification` of an item in `state` should be reported irregular (the truth). The
/// oxygen bay: an open door is both OPEN and UNLATCHED; a closed unlatched one only UNLATCHED.
/// A covered Pitot probe counts as intact (its tube cannot be seen). Other items: the state's
/// regular flag. @throws std::logic_error for a verification the type does not have.
bool TruthIrregular(ItemType type, const ItemState& state, Verification verification);

/// One image the loop took, with the harness's truth for the item in it.
struct WalkImage {
  ViewPlan plan;                  ///< what the harness did (true state reached, seeds)
  std::string purpose;            ///< the robot's reason for the image
  std::string image_hash;         ///< Hex64 of the photo's bytes
  int item_pixels = 0;            ///< visible pixels of the item (true mask)
  std::array<int, 4> item_bbox{{0, 0, -1, -1}};
  double detection_iou = std::numeric_limits<double>::quiet_NaN();  ///< NaN when nothing was detected
  /// The exposure the photo was taken with (EV on the condition's rendering, the metering loop's
  /// shift included), the meter's reading, and the veiling glare (RenderedView).
  double exposure_ev = 0;
  AutoExposureReading auto_exposure;
  double sun_angle_deg = 180, sun_visible_fraction = 0;
  std::array<double, 3> veil_rgb{{0, 0, 0}};
  Image8 photo;                   ///< kept only when WalkaroundOptions::keep_images
};

/// The score of one verification of one item.
struct VerdictScore {
  std::string case_id;
  std::string checkpoint_id;
  std::string item_id;
  std::string item_type;          ///< ToString(ItemType)
  std::string verification;       ///< VerificationSlug
  std::string true_state;         ///< ItemState::ToString()
  bool truth_irregular = false;
  std::string outcome;            ///< OutcomeName of the verdict
  std::string detection;          ///< DetectionClassName of the image the verdict was made on
  double detection_iou = std::numeric_limits<double>::quiet_NaN();
  bool tp = false, fp = false, tn = false, fn = false;  ///< all false when not found
  double score = 0, threshold = 0;
  int images = 0;                 ///< images the loop took for the item
  /// Camera pose error (true camera of the decision image vs the robot's estimate): before
  /// (believed pose, commanded state) and after the PnP re-estimation (NaN when none).
  double believed_translation_err_mm = std::numeric_limits<double>::quiet_NaN();
  double believed_rotation_err_deg = std::numeric_limits<double>::quiet_NaN();
  double pose_translation_err_mm = std::numeric_limits<double>::quiet_NaN();
  double pose_rotation_err_deg = std::numeric_limits<double>::quiet_NaN();
  std::string reason;             ///< the verdict's reason
};

/// One item at one checkpoint: what the robot did and how it scored.
struct ItemOutcome {
  std::string checkpoint_id;
  std::string item_id;
  ItemType type = ItemType::kOxygenBay;
  ItemInspection result;            ///< the robot's own record
  std::vector<WalkImage> images;    ///< one per image the robot took, in order
  std::vector<VerdictScore> scores; ///< one per verification
  std::vector<std::string> failures;  ///< "missed OPEN (open:open_angle_deg=5)", "false detection", …
  double render_s = 0, inspect_s = 0;  ///< wall time; never hashed
};

struct WalkaroundOptions {
  AcquisitionOptions acquisition;
  /// Keep every photo in the outcome (for view folders and pictures).
  bool keep_images = false;
  bool IsValid(std::string* error) const;
};

/// What the robot knows, owned (WalkaroundPrior points into it). Built from the case, never from
/// the rendered world: the catalog is WorldBelievedCatalog (assumed airframe height, perturbed item
/// centres); the CAD is the nominal A320 (every item in its nominal state) for the assumed height,
/// each item's parts moved with its perturbed catalog centre, without the items that are not in the
/// CAD (in_cad_prior = false: the radome latches, §3.6.2); the calibration is the world's camera
/// (the robot's calibration is exact: a calibration error is not modelled yet).
struct RobotPrior {
  PtzCameraConfig camera;
  Catalog catalog;
  Model cad;
  WalkaroundPrior View() const { return WalkaroundPrior{&camera, &catalog, &cad}; }
};
/// @throws InputError as WorldA320Params (external models are not rendered yet).
RobotPrior MakeRobotPrior(const CaseRecord& record);

/// Hex64 of a deterministic JSON of the robot's result (verdicts, detections, pose; no timings):
/// what `reproduce` compares.
std::string ItemVerdictJson(const ItemInspection& result);

/// Drives one item's acquisition with `renderer` (made current for `record`) and scores it.
/// `prior` is the robot's (catalog, calibration, CAD); `camera` the true camera.
/// @throws InputError for an unknown station or item.
ItemOutcome RunItem(ViewRenderer& renderer, const CaseRecord& record, const std::string& case_id,
                    const WalkaroundPrior& prior, const PtzCameraConfig& camera, const std::string& station_id,
                    const std::string& item_id, const WalkaroundOptions& options);

/// The (checkpoint, item) pairs a case's walk-around visits: every world station that is a catalog
/// checkpoint, and every item of that checkpoint with an image inspector (HasImageInspector), in
/// catalog order. Items without an inspector are listed in `not_inspected` ("P6/engine_left").
std::vector<std::pair<std::string, std::string>> WalkaroundPlan(const CaseRecord& record, const Catalog& catalog,
                                                                std::vector<std::string>* not_inspected = nullptr);

}  // namespace preflight
