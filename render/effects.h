#pragma once
/// @file PTZ camera effects chain applied after rendering (SPEC §5, issue 4 "Effects chain").
///
/// The rasterizer (render/raster) hands over an 8-bit sRGB image (lens distortion already
/// applied) and optionally a depth image; this chain then simulates, in this fixed order:
///
///   1. defocus blur     (auto-focus not settled: uniform disc, or depth-dependent thin lens)
///   2. motion blur      (linear kernel: length px + angle)
///   3. vignetting       (cos⁴ or polynomial falloff; optical, so before the sensor)
///   4. exposure         (veiling glare added to the irradiance, EV shift) and sensor saturation
///                        (clip at full well, optional bloom)
///   5. sensor noise     (black level offset; shot noise, Poisson-like, signal dependent; read
///                        noise, Gaussian)
///   6. bias / gain      (Schlick's brightness/contrast; the thesis's dataset augmentation §2.7.1)
///   7. JPEG compression (quality 1..100)
///
/// SPEC §5 lists vignetting after JPEG; it is applied here before exposure because it is a lens
/// effect on irradiance (a saturated corner must stay saturated, and noise is not attenuated).
///
/// Colour spaces: input and output are 8-bit, gamma-encoded with the sRGB transfer curve
/// (IEC 61966-2-1), channels in RGB order (or 1 grey channel). Steps 1–5 run in float *linear*
/// light (relative irradiance, 1.0 = sensor saturation = full well), because blur, exposure,
/// noise and vignetting are physical processes on irradiance; the result is re-encoded to sRGB8.
/// Steps 6–7 act on the encoded 8-bit values, as the thesis's augmentation did on stored images
/// and as the camera's encoder does. No colour (white balance / gamut) transform is modelled.
///
/// Every effect defaults to "off"; with all effects off the output equals the input bit for bit.
/// Randomness (only the noise) comes from sim/rng.h with one stream per image row derived from
/// DeriveSeed(DeriveSeed(seed, "noise"), row), so results are byte-identical whatever the thread
/// count.

#include <cstdint>
#include <string>
#include <vector>

#include "sim/image.h"

namespace preflight {

/// Float image in linear light (same layout as Image8); 1.0 = sensor saturation.
struct LinearImage {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> data;
};

/// How defocus blur is computed.
enum class DefocusMode {
  kOff,      ///< no defocus blur
  kUniform,  ///< one disc (bokeh) kernel of defocus_radius_px over the whole image
  kDepth,    ///< thin-lens circle of confusion per pixel from the depth image (see below)
};

/// Vignetting falloff model.
enum class VignettingMode {
  kOff,         ///< no vignetting
  kCos4,        ///< natural cos⁴θ falloff, θ = atan(r / focal_length_px), blended by strength
  kPolynomial,  ///< gain 1 + k1 ρ² + k2 ρ⁴ + k3 ρ⁶, ρ = r / (distance centre→image corner)
};

/// Parameters of the effects chain (one scenario parameter per field). Every default is "off".
/// Distances in pixels are image pixels of the processed image; angles in degrees.
struct EffectsParams {
  // --- 1. Defocus blur -------------------------------------------------------------------
  DefocusMode defocus_mode = DefocusMode::kOff;
  /// kUniform: disc radius in px, (0, 100].
  double defocus_radius_px = 0;
  /// kDepth: distance the lens is focused at, metres, > 0.
  double focus_distance_m = 0;
  /// kDepth: aperture (entrance pupil) diameter D = focal length / f-number, metres, (0, 0.5].
  double aperture_diameter_m = 0;
  /// kDepth and kCos4 vignetting: focal length in pixels (CameraIntrinsics::fx of the zoom step).
  double focal_length_px = 0;
  /// kDepth: largest circle-of-confusion radius simulated, px, (0, 100]; larger ones are clamped.
  double defocus_max_radius_px = 16;

  // --- 2. Motion blur ----------------------------------------------------------------------
  /// Length of the linear blur path in px, [0, 200]; 0 = off.
  double motion_length_px = 0;
  /// Direction of the path, degrees from the image +u axis (right) towards +v (down).
  double motion_angle_deg = 0;

  // --- 3. Exposure and saturation ----------------------------------------------------------
  /// Exposure shift in stops, [-10, 10]: linear values are multiplied by 2^exposure_ev; 0 = off.
  double exposure_ev = 0;
  /// Veiling glare: light scattered by the lens and dome (from the sun or another bright source
  /// near the field of view) spread uniformly over the sensor, in linear light at the input's
  /// exposure, per channel (RGB; a grey image uses the first); added before the EV shift.
  /// Each in [0, 4]; 0 = off.
  double veil_rgb[3] = {0, 0, 0};
  /// Bloom: fraction of the energy above saturation that bleeds into neighbours, [0, 10]; 0 = off.
  double bloom_strength = 0;
  /// Bloom spread (Gaussian sigma) in px, (0, 200].
  double bloom_radius_px = 8;

  // --- 4. Sensor noise ---------------------------------------------------------------------
  /// Full-well capacity in electrons (electrons at linear value 1.0), [0 or 1, 1e7]; 0 = no shot
  /// noise. Shot noise: Gaussian with variance = signal electrons (Poisson-like).
  double full_well_e = 0;
  /// Read noise standard deviation in DN of a 12-bit raw ADC (4095 DN = full scale), [0, 4095];
  /// 0 = off. Needs no full well: without one, 1 DN = 1/4095 of full scale.
  double read_noise_dn = 0;
  /// Black level (pedestal) in the same 12-bit DN, [0, 4095]; 0 = off. Added to every value
  /// before the noise (it carries no shot noise), so the noise around black is not clipped at
  /// zero: dark regions keep a mean above 0 DN and their noise.
  double black_level_dn = 0;

  // --- 5. Vignetting -----------------------------------------------------------------------
  VignettingMode vignetting_mode = VignettingMode::kOff;
  /// kCos4: blend 0..1 between no falloff and the full cos⁴ law (real lenses compensate part).
  double vignetting_strength = 1;
  /// kPolynomial coefficients, each in [-10, 10]; the gain is clamped at 0.
  double vignetting_k1 = 0, vignetting_k2 = 0, vignetting_k3 = 0;
  /// Optical centre in px for vignetting; negative = image centre ((w-1)/2, (h-1)/2).
  double vignetting_cx_px = -1, vignetting_cy_px = -1;

  // --- 6. Schlick bias / gain (§2.7.1, Schlick 1994 [110]) ---------------------------------
  /// Brightness: bias parameter a in (0, 1); 0.5 = identity (off), > 0.5 brightens.
  double bias = 0.5;
  /// Contrast: gain parameter a in (0, 1); 0.5 = identity (off), < 0.5 raises contrast.
  double gain = 0.5;

  // --- 7. JPEG -----------------------------------------------------------------------------
  /// JPEG quality 1..100 (cv::imencode, libjpeg defaults: 4:2:0 chroma); 0 = off. Frames of
  /// height >= 64 are coded as two strips split on a 16-row MCU boundary, in parallel; this
  /// differs from one whole-frame stream only in the decoder's chroma upsampling at the seam.
  int jpeg_quality = 0;

  /// Checks every field. On failure returns false and, if error != nullptr, sets *error to one
  /// line naming the field, the bad value and the valid range, e.g.
  /// "jpeg_quality = 150 is invalid: valid range is 1..100 (0 = off)".
  bool IsValid(std::string* error) const;
  /// True when no effect would change the image (the chain then returns the input unchanged).
  bool AllOff() const;
};

/// Wall-clock time per effect of one ApplyEffects call, in milliseconds. Stages that are off
/// read 0. Pointwise stages (decode, exposure, noise, vignetting, encode, bias/gain) are fused
/// per row when no timings are requested; passing a timings struct runs them as separate passes
/// so each can be timed (output bytes are identical either way, total is slightly higher).
struct EffectsTimings {
  double decode_ms = 0;      ///< sRGB8 -> linear float
  double defocus_ms = 0;
  double motion_ms = 0;
  double exposure_ms = 0;    ///< EV shift, bloom and saturation clip
  double noise_ms = 0;
  double vignetting_ms = 0;
  double encode_ms = 0;      ///< linear float -> sRGB8
  double bias_gain_ms = 0;
  double jpeg_ms = 0;        ///< encode + decode
  double total_ms = 0;
};

/// Runs the effects chain (order in the file comment) on `image`.
/// @param depth_m  depth per pixel in metres (width*height, row-major), required only for
///                 DefocusMode::kDepth, otherwise ignored (may be null). Values <= 0, NaN or
///                 infinite mean "nothing hit" and are treated as infinitely far.
/// @param seed     scenario seed; the noise stream is DeriveSeed(seed, "noise").
/// @param timings  optional per-effect timing breakdown (for `--timings`).
/// @param num_threads  worker threads for this call (0 = OpenCV's current setting). It sets
///                 OpenCV's global thread count for the duration of the call. Results do not
///                 depend on it.
/// @throws InputError if params.IsValid() fails (its message), if the image is not well formed,
///         or if kDepth is requested without a depth image of the image's size.
/// @throws RuntimeFailure if OpenCV fails (JPEG codec).
Image8 ApplyEffects(const Image8& image, const std::vector<float>* depth_m,
                    const EffectsParams& params, uint64_t seed,
                    EffectsTimings* timings = nullptr, int num_threads = 0);

/// ApplyEffects writing into `*out` (same bytes as ApplyEffects). When out->data already has
/// the output's size (width·height·channels bytes, e.g. the previous frame of a video loop), its
/// buffer is reused: no allocation, no clearing, no page faults for a fresh 6 MB per 1080p
/// frame. `out` may be `&image` (then a temporary is used). Throws as ApplyEffects; after an
/// exception, *out is unspecified (but valid).
void ApplyEffectsInto(const Image8& image, const std::vector<float>* depth_m,
                      const EffectsParams& params, uint64_t seed, Image8* out,
                      EffectsTimings* timings = nullptr, int num_threads = 0);

/// Kernel selection, for tests: on x86-64 CPUs with AVX2 the row kernels (decode, vignetting,
/// bloom halo, noise, encode) use AVX2 code chosen at run time, with the same IEEE operations in
/// the same order as the SSE2/scalar code, so the bytes do not depend on the CPU. false forces
/// the SSE2/scalar kernels (process-wide; default true). Returns whether the CPU has AVX2 (so
/// whether `enabled` changes anything). Not meant to be toggled while a chain runs.
bool SetEffectsAvx2Enabled(bool enabled);

/// Schlick's fast bias (Graphics Gems IV, 1994; thesis §2.7.1 ref [110]):
/// bias(t, a) = t / ((1/a − 2)(1 − t) + 1), t in [0, 1], a in (0, 1). bias(0.5, a) = a,
/// bias(t, 0.5) = t.
double SchlickBias(double t, double a);

/// Schlick's fast gain: gain(t, a) = bias(2t, a)/2 for t < 0.5, else 1 − bias(2 − 2t, a)/2.
/// gain(0.5, a) = 0.5; a < 0.5 steepens the curve around mid-grey (more contrast).
double SchlickGain(double t, double a);

/// The bias/gain tone curve the chain applies to encoded values, as a 256-entry table:
/// out = round(255 · gain(bias(in/255, bias_a), gain_a)).
std::vector<uint8_t> BiasGainTable(double bias_a, double gain_a);

/// sRGB8 -> linear light (exact sRGB transfer function per value).
LinearImage SrgbToLinear(const Image8& image);

/// Linear light -> sRGB8 (values clamped to [0, 1], rounded to nearest; SrgbToLinear followed by
/// LinearToSrgb is the identity).
Image8 LinearToSrgb(const LinearImage& image);

/// Circle-of-confusion radius in px of a point at depth_m for DefocusMode::kDepth (thin lens,
/// focal length << focus distance): r = ½ · D · f_px · |1/focus − 1/depth|, clamped to
/// defocus_max_radius_px. Non-positive or non-finite depth counts as infinity.
double CircleOfConfusionRadiusPx(const EffectsParams& params, double depth_m);

/// Implementation of the JPEG step (both give the same bytes: the same libjpeg, same settings).
enum class JpegCodec {
  kAuto,    ///< libjpeg called directly (linked; the same bytes as kOpenCv, without its BGR swaps)
  kOpenCv,  ///< cv::imencode / cv::imdecode (BGR round trip); the reference
};

/// Step 7 of the chain alone: JPEG-encodes `image` at `quality` (libjpeg defaults: 4:2:0,
/// baseline tables) and decodes it back, in the same two strips as ApplyEffects (see
/// EffectsParams::jpeg_quality).
/// @throws InputError if the image is not well formed or quality is outside 1..100.
/// @throws RuntimeFailure if the codec fails.
Image8 JpegRoundTrip(const Image8& image, int quality, JpegCodec codec = JpegCodec::kAuto);

/// Adds shot and read noise to a linear image in place, exactly as step 5 of the chain does for
/// each row v: x' = clip(x + b + σ(x)·z, 0, 1) with x = clip(x, 0, 1) and b = black_level_dn/4095
/// (x = 1 stays 1), σ² = x/full_well + (read_noise_dn/4095)², z from the
/// row stream DeriveSeed(noise_seed, v). z is a standard normal via a 4096-quantile table (exact
/// mean 0 and variance 1, tails truncated at ≈ 3.5σ), drawn from sim/rng.h's raw bits.
/// `noise_seed` is the already-derived stream seed (ApplyEffects passes DeriveSeed(seed,"noise")).
void AddSensorNoise(LinearImage* image, double full_well_e, double read_noise_dn,
                    uint64_t noise_seed, double black_level_dn = 0);

}  // namespace preflight
