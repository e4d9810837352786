#pragma once
/// @file One PTZ view of a case: the harness's twin of PlanScan (scenarios/scan_world.h) for the
/// camera. PlanView decides everything that is not the robot's choice — the believed and true
/// robot pose of the station, the PTZ state the camera really reaches for a commanded one
/// (limits, quantization, the repeatability draw), the intrinsics of that zoom step, the true and
/// believed camera poses, the effects chain and its seed. ViewRenderer renders it from the TRUE
/// pose through the effects chain. Used by `render`, the walk-around loop, the demo and the bench.
///
/// Seeds: the repeatability draw comes from Rng(DeriveSeed(case seed, "ptz/<station>/<view>")),
/// the effects chain from DeriveSeed(case seed, "camera/<station>/<view>"), where <view> is the
/// caller's stable name of the view (`render`: the item id or "pan=…,tilt=…"; the walk-around:
/// "<item>/<k>" for its k-th image). Same case + seed + view name ⇒ same bytes.
///
/// Frames: A aircraft, R robot, C camera optical frame (sim/ptz_camera.h). SI units.

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>

#include "render/auto_exposure.h"
#include "render/effects.h"
#include "render/raster/rasterizer.h"
#include "scenarios/case_record.h"
#include "sim/image.h"
#include "sim/ptz_camera.h"

namespace preflight {

struct Aircraft;

/// Everything about one view that the harness decides (the robot decides only `desired`).
struct ViewPlan {
  std::string station_id;
  std::string view;                 ///< the view's stable name (seeds, folders)
  Eigen::Isometry3d X_AR_believed = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_AR_true = Eigen::Isometry3d::Identity();
  PtzState desired;                 ///< what the robot commanded
  PtzCommandResult command;         ///< what the camera reached (true state) and whether reachable
  CameraIntrinsics K;               ///< intrinsics of the reached zoom step
  Eigen::Isometry3d X_AC_true = Eigen::Isometry3d::Identity();      ///< renders the image
  Eigen::Isometry3d X_AC_believed = Eigen::Isometry3d::Identity();  ///< the commanded state from the believed pose
  EffectsParams effects;            ///< the world's camera section (nominal exposure)
  uint64_t effects_seed = 0;
  /// camera.auto_exposure: the settled metering loop shifts effects.exposure_ev per frame.
  AutoExposureParams auto_exposure;
  /// The sun for the veiling glare: direction (unit, A) and its irradiance × nominal exposure
  /// (linear RGB, SunAtNominalExposure), times camera.veiling_glare; zero = no glare.
  Eigen::Vector3d sun_dir_A = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d sun_glare_rgb = Eigen::Vector3d::Zero();
  /// The auto-focus has settled: defocus blur is off for this capture (camera.defocus_settles_after).
  bool focus_settled = false;
};

/// Plans a view commanded at `desired` from station `station_id` of the case.
/// `capture` counts the captures at this same commanded state (0 = the first after a move): with
/// camera.defocus_settles_after = n > 0, captures n, n+1, … are taken with the focus settled.
/// @throws InputError for an unknown station or a world the harness cannot render (names the key).
ViewPlan PlanView(const CaseRecord& record, const PtzCameraConfig& camera, const std::string& station_id,
                  const std::string& view, const PtzState& desired, int capture = 0);

/// A rendered view: the photo the robot gets and the renderer's exact ground truth.
struct RenderedView {
  Image8 photo;        ///< after the effects chain
  RasterFrame frame;   ///< rgb before effects, instance ids, depth, visible items
  EffectsParams effects;  ///< the effects chain exactly as applied to this photo
  uint64_t effects_seed = 0;
  AutoExposureReading auto_exposure;  ///< what the meter read; its shift is in effects.exposure_ev
  /// The veiling glare of this photo (its veil is effects.veil_rgb): the sun's angle from the
  /// optical axis and the fraction of the sun's disc the camera sees past the aircraft.
  double sun_angle_deg = 180;
  double sun_visible_fraction = 0;
  double effects_ms = 0;
  EffectsTimings effects_timings;
};

/// Renders views of one world. Builds the aircraft and the rasterizer once per airframe and item
/// states (a later case with the same ones reuses them). Not thread-safe (one GL context).
class ViewRenderer {
 public:
  explicit ViewRenderer(RasterOptions options = {});
  ~ViewRenderer();
  /// Makes `record`'s world current (rebuilds only what changed). @throws InputError as PlanView.
  void SetCase(const CaseRecord& record);
  /// The current world's true aircraft (its catalog is the TRUE one).
  const Aircraft& aircraft() const;
  const Rasterizer& rasterizer() const;
  /// Renders `plan` from its true camera pose and applies its effects chain.
  RenderedView Render(const ViewPlan& plan, bool timings = false);
  /// Wall time (ms) of the last SetCase that rebuilt the model.
  double build_ms() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The frame.json of a view (format "preflight-frame/1"; README "Render output"): camera, poses,
/// visible items with their ground truth and states, instance id table, seed, case hash; and
/// every value the frame was made with, so that it can be labelled and reproduced from its own
/// files: `world` (the fully resolved world of the case: environment with the sun and spots,
/// camera with blur, noise, exposure …, items, robot), `sampled` (every value drawn from a
/// distribution, by key path), `camera_effects` (the effects chain as applied to this photo, in
/// the chain's units: blur radius px, exposure EV, full well e-, 12-bit read noise and black
/// level, …, and its noise seed). `input` is the path the user gave; `item_id` is the item the
/// view was pointed at ("" for none).
std::string FrameJson(const CaseRecord& record, const std::string& input, const ViewPlan& plan,
                      const RenderedView& view, const Aircraft& aircraft, const Model& environment,
                      const std::string& item_id);

/// Baseline little-endian float32 TIFF (one channel, one strip, no compression), readable by
/// libtiff and cv::imread(IMREAD_UNCHANGED) as CV_32FC1.
std::string EncodeFloatTiff(int width, int height, const std::vector<float>& data);

}  // namespace preflight
