#pragma once
/// @file Metering auto-exposure of the PTZ camera (issue 23, SPEC §3 "auto-exposure may saturate").
///
/// The rasterizer renders every frame at the condition's nominal exposure (clear day −1 EV,
/// overcast 0, dusk +0.5, night +1.1, hangar −0.4; render/raster). A PTZ camera does not keep
/// that exposure: its auto-exposure loop meters the live video and moves shutter and gain until
/// the metered luminance sits in a band around its target. The robot takes its photos after the
/// pan/tilt/zoom move has finished, so the loop has settled on the view being taken; this step
/// models the settled state in one shot: it meters the nominal frame and returns the exposure
/// shift (EV) the camera would have applied, which the effects chain then applies as part of
/// `EffectsParams::exposure_ev` (render/effects.h, step 4), before noise (a longer shutter
/// gathers more light, so the relative shot noise falls as on a real sensor).
///
/// Meter: the centre-weighted average of linear luminance Y (Rec. 709 weights on linear sRGB),
/// as the factory "centre-weighted" zone of PTZ cameras: weight (1 − c) + c·exp(−½ρ²/σ²) with ρ
/// the distance from the image centre in half-width / half-height units, sampled on a regular
/// grid (every `step` px, cell centres), through the chain's vignetting and with its veiling
/// glare added (the sensor meters the light it receives), each channel clipped at full scale.
/// Saturated pixels count as full scale — the sensor cannot see above it,
/// which is why a frame with a large bright sky under-exposes the subject in front of it.
/// Settled state: error e = log2(target / meter); the loop stops inside ±tolerance_ev, so the
/// shift is sign(e)·max(|e| − tolerance_ev, 0), clamped to ±max_correction_ev (the shutter/gain
/// range the camera has around the nominal exposure).

#include <string>

#include "sim/image.h"

namespace preflight {

struct EffectsParams;

struct AutoExposureParams {
  bool enabled = false;
  double target = 0.18;            ///< metered linear luminance the loop drives to, (0, 1)
  double tolerance_ev = 0.5;       ///< dead band of the settled loop, [0, 4]
  double max_correction_ev = 3.0;  ///< largest shift from the nominal exposure, [0, 10]
  double centre_weight = 0.75;     ///< c above, [0, 1]; 0 = plain average
  double centre_sigma = 0.4;       ///< σ above, in half-size units, (0, 10]
  /// Checks every field; on failure returns false and sets *error (field, value, valid range).
  bool IsValid(std::string* error) const;
};

/// What the meter read on one frame, and the shift the settled loop applies.
struct AutoExposureReading {
  bool enabled = false;
  double meter = 0;             ///< centre-weighted mean linear luminance of the nominal frame
  double error_ev = 0;          ///< log2(target / meter)
  double correction_ev = 0;     ///< the applied shift (0 when disabled or inside the band)
  double clipped_fraction = 0;  ///< weighted fraction of metered samples at full scale (any channel 255)
};

/// Meters `image` (sRGB8, the rasterizer's output at the nominal exposure; 1 or 3 channels) with
/// the vignetting of `chain` and returns the reading. Disabled params give a reading with
/// correction 0 (the meter value is still reported). Deterministic; independent of threads.
/// @throws InputError when params are invalid or the image is malformed.
AutoExposureReading MeterExposure(const Image8& image, const EffectsParams& chain, const AutoExposureParams& params);

}  // namespace preflight
