#pragma once
/// @file The harness mapping from a ResolvedWorld (scenarios/scenario.h, file units) to the inputs
/// of the generator and the renderers (SI units): the A320 parameters and item states, the
/// rasterizer's environment, the camera effects chain, the PTZ camera configuration and the
/// robot stations with their believed and true poses (SPEC §1, §5, §7; issue 4).
///
/// Frames: A aircraft (X aft, Y starboard, Z up), R robot. Poses X_AR are planar (on the ground).
/// Nothing here draws random numbers except through seeds derived from the case seed, so the
/// mapping is a pure function of (world, seed).

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "assets/a320.h"
#include "render/auto_exposure.h"
#include "render/effects.h"
#include "render/raster/rasterizer.h"
#include "scenarios/scenario.h"
#include "sim/ptz_camera.h"

namespace preflight {

/// Irradiance of the clear-day sun at high elevation in the rasterizer's relative units
/// (render/raster: sun_e = 2.3 · colour). A scenario spot of `intensity` 1 gives this
/// irradiance on its axis at its target point.
constexpr double kClearDaySunIrradiance = 2.3;

/// Full-well capacity (electrons) of the nominal PTZ sensor, used for `camera.noise.shot_scale`
/// = 1 (a 1/2.8" 2 MP CMOS holds roughly 6–12 ke⁻; 10 ke⁻ gives ≈ 1 % shot noise at full scale).
/// shot_scale s multiplies the shot-noise σ by s, i.e. full well = kNominalFullWellE / s².
constexpr double kNominalFullWellE = 10000.0;

/// Generator parameters of the true aircraft: the built-in A320 with the world's height offset
/// (metres) and tessellation.
/// @throws InputError "aircraft.model: ..." when the world uses an external model (the render
/// harness supports the built-in A320 only so far).
A320Params WorldA320Params(const ResolvedWorld& world);

/// The robot's prior catalog (SPEC invariant 3: prior knowledge is perturbed on purpose): the
/// built-in A320 catalog for the airframe the robot ASSUMES (height offset
/// aircraft.prior.assumed_height_offset_m instead of the true one), with every item's centre
/// p_AI and key points shifted together by one normal draw of σ = aircraft.prior.catalog_sigma_m
/// per axis, from Rng(DeriveSeed(seed, "prior/catalog/<item id>")). Blind pointing uses this;
/// ground truth uses the true catalog (BuildA320Catalog(WorldA320Params(world))).
/// @throws InputError as WorldA320Params.
Catalog WorldBelievedCatalog(const ResolvedWorld& world, uint64_t seed);

/// The rasterizer environment of the world's `environment:` section: site, sky, time, sun
/// (degrees -> radians, same azimuth convention), the user spots (intensity relative to the
/// clear-day sun at the spot's target, full cone -> half angle, colour temperature -> linear RGB
/// tint; none on the tarmac by day, where daylight swamps them) and the clutter density (tarmac: vehicles + staff + buildings, so the scenario defaults
/// 0.3 + 0.2 + 0.5 give the rasterizer's "busy apron" density 1; hangar: hangar_equipment).
/// The clutter layout seed is DeriveSeed(seed, "environment/clutter").
RasterEnvironment WorldRasterEnvironment(const ResolvedWorld& world, uint64_t seed);

/// The effects chain of the world's `camera:` section (SPEC §5):
/// defocus_blur_px -> uniform disc radius; motion_blur_px/angle -> linear motion blur;
/// exposure_ev and saturation_level -> exposure shift exposure_ev + log2(1/saturation_level)
/// (a sensor that clips at a fraction s of full scale reads like one exposed 1/s brighter);
/// noise.shot_scale -> full well kNominalFullWellE / shot_scale² (0 = off); noise.read_sigma_dn
/// (8-bit DN) -> 12-bit DN (× 4095/255), and a black level of twice that; vignetting v -> polynomial gain 1 − v·ρ² (1 − v at the
/// corner); bias, gain, jpeg_quality as is. `focal_length_px` is recorded for depth defocus and
/// cos⁴ vignetting (unused by the modes chosen here, kept for completeness).
/// The exposure here is the condition's nominal one (the rasterizer's, RasterEnvironment::exposure
/// = 1) shifted by exposure_ev; with camera.auto_exposure the harness adds, per frame, the shift
/// of the camera's metering loop (WorldAutoExposure, render/auto_exposure.h).
/// @throws InputError "camera.<key>: <problem>" when the mapped parameters are invalid.
EffectsParams WorldEffectsParams(const ResolvedWorld& world, double focal_length_px);

/// The camera's metering auto-exposure (render/auto_exposure.h): enabled by camera.auto_exposure;
/// target, band and range are the camera's (kAutoExposure* in world.cc, with their calibration).
AutoExposureParams WorldAutoExposure(const ResolvedWorld& world);

/// The built-in PTZ camera mounted at the world's camera height (robot.camera_height_m), with the
/// world's pointing error: pan/tilt quantization step robot.pointing_error.quantization_deg and
/// repeatability σ pan_sigma_deg / tilt_sigma_deg. With camera.distortion = false every zoom
/// step's distortion coefficients are zero (the image is then an ideal pinhole).
PtzCameraConfig WorldPtzCamera(const ResolvedWorld& world);

/// Zoom the camera will use for a request: clamped to [1, camera.max_zoom], then snapped to the
/// nearest calibrated step of `camera`.
double WorldZoom(const ResolvedWorld& world, const PtzCameraConfig& camera, double requested_zoom);

/// A robot station with both poses.
struct StationPoses {
  std::string id;
  Eigen::Isometry3d X_AR_believed = Eigen::Isometry3d::Identity();  ///< what the robot thinks
  Eigen::Isometry3d X_AR_true = Eigen::Isometry3d::Identity();      ///< where it is (renders)
};

/// Every station of the world (checkpoints then explicit poses) with believed and true poses.
std::vector<StationPoses> WorldStations(const ResolvedWorld& world);

/// The station with id `id`.
/// @throws InputError "unknown checkpoint 'X' (valid: P1, P2, ...)" when there is none.
const Station& FindStation(const ResolvedWorld& world, const std::string& id);

}  // namespace preflight
