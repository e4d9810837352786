#pragma once
/// @file The walk-around acquisition loop on the robot's side (thesis §3.1, SPEC §6 "Acquisition"):
/// blind pointing from the believed pose → wide image → detect the item (or its larger landmark)
/// → re-centre pan/tilt on the detection → zoom to the catalog's inspection zoom → re-detect →
/// inspect. "Not found" is an outcome, after a bounded re-acquisition.
///
/// The loop is a pure step, `Next(observation) → PTZ request | done`, so that the robot's decisions
/// are testable without a renderer: the harness (scenarios/) renders each requested image from
/// the TRUE pose with the PTZ state the camera really reached and hands it back; this side sees
/// only what the robot has (SPEC invariant 1): the image, the PTZ state it commanded, the
/// calibrated intrinsics of that zoom step (from its own calibration file), its believed pose, the
/// catalog and the CAD prior. It never includes render/ or scenarios/.
///
/// Frames (sim/frames.h): A aircraft, R robot, C camera optical frame. Pixels: (0, 0) top-left.
/// SI units. No OpenCV type in this header (HOUSE_STYLE: heavy headers stay in .cc files).

#include <Eigen/Geometry>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "assets/catalog.h"
#include "assets/items.h"
#include "assets/mesh.h"
#include "sim/image.h"
#include "sim/ptz_camera.h"

namespace preflight {

/// The robot's prior knowledge for the walk-around. Non-owning; everything must outlive the loop.
struct WalkaroundPrior {
  const PtzCameraConfig* camera = nullptr;  ///< the robot's calibration file (per-zoom intrinsics)
  const Catalog* catalog = nullptr;         ///< the believed catalog (perturbed prior, SPEC invariant 3)
  /// The robot's CAD model in A (nominal item states, assumed airframe height). Items with
  /// in_cad_prior = false have no part here (radome latches, §3.6.2). May differ from the world.
  const Model* cad = nullptr;
};

/// Outcome of one verification (HOUSE_STYLE "Errors"): thesis negative / positive / no ROI.
enum class Outcome { kRegular, kIrregular, kNotFound };
/// "regular", "irregular", "not_found".
const char* OutcomeName(Outcome o);

/// One verification of one item (e.g. CLOSED/OPEN of the oxygen bay).
struct Verdict {
  std::string item_id;
  Verification type = Verification::kClosedOpen;
  Outcome outcome = Outcome::kNotFound;
  double score = 0;                  ///< the method's own statistic (mean difference, ratio, …)
  double threshold = 0;              ///< the decision threshold the score was compared with
  int image_index = -1;              ///< the image (ItemInspection::images) it was decided on
  std::vector<Eigen::Vector2d> roi;  ///< evidence polygon, pixels of that image
  std::string reason;                ///< one line a maintenance engineer can read
};

/// What a detector returned on one image.
struct Detection {
  bool found = false;
  std::vector<Eigen::Vector2d> contour_px;  ///< the detected region's outline (pixels), empty if not found
  Eigen::Vector2d centre_px{0, 0};          ///< the region's centre (pixels)
  double score = 0;                         ///< the detector's own score (e.g. Eq. 3.9, lower is better)
  std::string reason;                       ///< why not found / how found, one line
};

/// The camera (and robot) pose re-estimated from one image (thesis §3.6.1.6, PnP).
struct PoseEstimate {
  bool ok = false;
  int image_index = -1;
  Eigen::Isometry3d X_AC = Eigen::Isometry3d::Identity();  ///< re-estimated camera pose in A
  Eigen::Isometry3d X_AR = Eigen::Isometry3d::Identity();  ///< robot pose implied by it (the commanded PTZ state)
  double reprojection_rms_px = 0;
  int points = 0;
  std::string reason;
};

/// One image the loop asked for and what it made of it.
struct ImageRecord {
  std::string purpose;          ///< "blind", "recentre", "zoom", "reacquire", "refocus"
  PtzState commanded;           ///< the PTZ state the robot commanded
  Detection detection;          ///< detection run on this image (found = false if none was run)
  /// The item's CAD outline projected from the BELIEVED pose into this image (pixels; empty
  /// when the item is not in the CAD prior or out of view), for reports.
  std::vector<Eigen::Vector2d> projected_outline_px;
  /// The same outline from the re-estimated pose (empty when no pose was re-estimated on it).
  std::vector<Eigen::Vector2d> reprojected_outline_px;
  std::map<std::string, double> timings_s;  ///< per stage (wall seconds); never hashed
};

/// The robot's result for one item at one checkpoint.
struct ItemInspection {
  std::string item_id;
  ItemType type = ItemType::kOxygenBay;
  std::string checkpoint_id;
  bool found = false;            ///< the item was detected on the image the verdicts were made on
  std::vector<Verdict> verdicts; ///< one per catalog verification of the item, in catalog order
  std::vector<ImageRecord> images;
  PoseEstimate pose;
  std::string reason;            ///< summary line (e.g. "not found after 3 images: …")
};

/// Knobs of the acquisition strategy (thesis §3.1). IsValid names a bad field.
struct AcquisitionOptions {
  /// Zoom of the first (blind-pointing) image; the catalog zoom is used for the inspection image.
  double wide_zoom = 1.0;
  /// Re-centre pan/tilt on the detection before zooming (thesis §3.1). Off: zoom on the blind pointing.
  bool recentre = true;
  /// Images the loop may take for one item in all (blind + recentre + zoom + re-acquisitions).
  int max_images = 6;
  /// When detection fails on a blurred image (sharpness below `min_sharpness`), take the same
  /// image again (the auto-focus settles) instead of giving up — the improvement over the
  /// thesis, which had no such step. At most this many times per view (per new PTZ state: the
  /// zoomed view needs its own focus). 0 disables it.
  int refocus_retries = 1;
  double min_sharpness = 0;      ///< variance of the Laplacian below which an image counts as blurred; 0 = method default
  /// The navigation error the robot assumes (thesis §3.6.1.9: 1 m, ±20°): sets how far from its
  /// projection the item may be (δ of Eq. 3.8) on images projected from the believed pose.
  double pose_error_m = 1.0;
  double heading_error_rad = 20.0 * 0.017453292519943295;
  /// Re-acquisition when the item is not found on the wide image (after any refocus): the blind
  /// pointing repeated from heading hypotheses ±`reacquire_pan_rad` (the item may be out of the
  /// wide view), at the widest calibrated zoom; at most `max_reacquisitions` images (and within
  /// max_images). 0 = one full wide field of view's half.
  double reacquire_pan_rad = 0;
  int max_reacquisitions = 2;
  bool IsValid(std::string* error) const;
};

/// One item's acquisition and inspection as a pure step machine.
///
/// Usage (the harness, or the robot's executive):
///   ItemAcquisition acq(prior, X_AR_believed, "P3", "oxygen_bay", options);
///   ImageRequest r = acq.Next(nullptr);               // blind pointing
///   while (!r.done) { Image8 img = Capture(r.ptz); r = acq.Next(&img); }
///   const ItemInspection& result = acq.result();
///
/// Deterministic: the same sequence of images gives the same requests and result (timings aside).
class ItemAcquisition {
 public:
  /// @throws InputError when the item is not in the catalog or the prior is incomplete (null members).
  ItemAcquisition(const WalkaroundPrior& prior, const Eigen::Isometry3d& X_AR_believed, const std::string& checkpoint_id,
                  const std::string& item_id, const AcquisitionOptions& options = {});
  ~ItemAcquisition();
  ItemAcquisition(const ItemAcquisition&) = delete;
  ItemAcquisition& operator=(const ItemAcquisition&) = delete;

  struct ImageRequest {
    bool done = false;
    PtzState ptz;          ///< when !done: the state to command
    std::string purpose;   ///< when !done: see ImageRecord::purpose
  };
  /// nullptr on the first call; afterwards the image taken at the last request's PTZ state.
  /// After done, further calls return done again.
  ImageRequest Next(const Image8* image);
  /// The result so far (complete once Next returned done).
  const ItemInspection& result() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Whether the robot has an image inspector for this item type (the loop reports the others as
/// not inspected instead of inventing a verdict).
bool HasImageInspector(ItemType type);

}  // namespace preflight
