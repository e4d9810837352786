#include "render/effects.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

// libjpeg is linked directly (render/CMakeLists.txt: JPEG::JPEG, Debian libjpeg62-turbo-dev,
// the library OpenCV's imgcodecs uses too).
#include <csetjmp>
#include <cstdio>  // jpeglib.h needs FILE and size_t
#include <jpeglib.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/error.h"
#include "sim/rng.h"

namespace preflight {

// ---------------------------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------------------------

namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// Sets *error to "<field> = <value> is invalid: <valid>" and returns false.
bool Fail(std::string* error, const char* field, double value, const std::string& valid) {
  if (error) *error = std::string(field) + " = " + Num(value) + " is invalid: " + valid;
  return false;
}

// Checks lo <= v <= hi (and finite); `valid` describes the range.
bool InRange(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

}  // namespace

bool EffectsParams::IsValid(std::string* error) const {
  // Defocus.
  if (defocus_mode == DefocusMode::kUniform && !(InRange(defocus_radius_px, 0, 100) && defocus_radius_px > 0))
    return Fail(error, "defocus_radius_px", defocus_radius_px,
                "valid range is (0, 100] px when defocus_mode is uniform");
  if (defocus_mode == DefocusMode::kDepth) {
    if (!(InRange(focus_distance_m, 0, 1e6) && focus_distance_m > 0))
      return Fail(error, "focus_distance_m", focus_distance_m,
                  "valid range is (0, 1e6] m when defocus_mode is depth");
    if (!(InRange(aperture_diameter_m, 0, 0.5) && aperture_diameter_m > 0))
      return Fail(error, "aperture_diameter_m", aperture_diameter_m,
                  "valid range is (0, 0.5] m when defocus_mode is depth");
    if (!(InRange(defocus_max_radius_px, 0, 100) && defocus_max_radius_px > 0))
      return Fail(error, "defocus_max_radius_px", defocus_max_radius_px,
                  "valid range is (0, 100] px when defocus_mode is depth");
  }
  const bool needs_focal = defocus_mode == DefocusMode::kDepth ||
                           vignetting_mode == VignettingMode::kCos4;
  if (needs_focal && !(InRange(focal_length_px, 0, 1e6) && focal_length_px > 0))
    return Fail(error, "focal_length_px", focal_length_px,
                "valid range is (0, 1e6] px when defocus_mode is depth or vignetting_mode is cos4");
  // Motion blur.
  if (!InRange(motion_length_px, 0, 200))
    return Fail(error, "motion_length_px", motion_length_px, "valid range is [0, 200] px (0 = off)");
  if (!InRange(motion_angle_deg, -3600, 3600))
    return Fail(error, "motion_angle_deg", motion_angle_deg, "valid range is [-3600, 3600] deg");
  // Exposure and saturation.
  if (!InRange(exposure_ev, -10, 10))
    return Fail(error, "exposure_ev", exposure_ev, "valid range is [-10, 10] EV (0 = off)");
  for (int i = 0; i < 3; ++i)
    if (!InRange(veil_rgb[i], 0, 4))
      return Fail(error, i == 0 ? "veil_rgb[0]" : i == 1 ? "veil_rgb[1]" : "veil_rgb[2]", veil_rgb[i],
                  "valid range is [0, 4] (linear, 0 = off)");
  if (!InRange(bloom_strength, 0, 10))
    return Fail(error, "bloom_strength", bloom_strength, "valid range is [0, 10] (0 = off)");
  if (bloom_strength > 0 && !(InRange(bloom_radius_px, 0, 200) && bloom_radius_px > 0))
    return Fail(error, "bloom_radius_px", bloom_radius_px,
                "valid range is (0, 200] px when bloom_strength > 0");
  // Noise.
  if (!(full_well_e == 0 || InRange(full_well_e, 1, 1e7)))
    return Fail(error, "full_well_e", full_well_e, "valid range is [1, 1e7] electrons (0 = off)");
  if (!InRange(read_noise_dn, 0, 4095))
    return Fail(error, "read_noise_dn", read_noise_dn,
                "valid range is [0, 4095] DN of a 12-bit raw ADC (0 = off)");
  if (!InRange(black_level_dn, 0, 4095))
    return Fail(error, "black_level_dn", black_level_dn,
                "valid range is [0, 4095] DN of a 12-bit raw ADC (0 = off)");
  // Vignetting.
  if (vignetting_mode == VignettingMode::kCos4 && !InRange(vignetting_strength, 0, 1))
    return Fail(error, "vignetting_strength", vignetting_strength, "valid range is [0, 1]");
  if (vignetting_mode == VignettingMode::kPolynomial) {
    if (!InRange(vignetting_k1, -10, 10))
      return Fail(error, "vignetting_k1", vignetting_k1, "valid range is [-10, 10]");
    if (!InRange(vignetting_k2, -10, 10))
      return Fail(error, "vignetting_k2", vignetting_k2, "valid range is [-10, 10]");
    if (!InRange(vignetting_k3, -10, 10))
      return Fail(error, "vignetting_k3", vignetting_k3, "valid range is [-10, 10]");
  }
  if (vignetting_mode != VignettingMode::kOff) {
    if (!InRange(vignetting_cx_px, -1e6, 1e6))
      return Fail(error, "vignetting_cx_px", vignetting_cx_px,
                  "must be finite (negative = image centre)");
    if (!InRange(vignetting_cy_px, -1e6, 1e6))
      return Fail(error, "vignetting_cy_px", vignetting_cy_px,
                  "must be finite (negative = image centre)");
  }
  // Bias / gain: a = 0 or 1 makes the curves degenerate (constant or a step).
  if (!(std::isfinite(bias) && bias > 0 && bias < 1))
    return Fail(error, "bias", bias, "valid range is (0, 1), 0.5 = off");
  if (!(std::isfinite(gain) && gain > 0 && gain < 1))
    return Fail(error, "gain", gain, "valid range is (0, 1), 0.5 = off");
  // JPEG.
  if (!(jpeg_quality == 0 || (jpeg_quality >= 1 && jpeg_quality <= 100)))
    return Fail(error, "jpeg_quality", jpeg_quality, "valid range is 1..100 (0 = off)");
  return true;
}

namespace {

bool DefocusOn(const EffectsParams& p) { return p.defocus_mode != DefocusMode::kOff; }
bool MotionOn(const EffectsParams& p) { return p.motion_length_px > 0; }
bool VeilOn(const EffectsParams& p) { return p.veil_rgb[0] != 0 || p.veil_rgb[1] != 0 || p.veil_rgb[2] != 0; }
bool ExposureOn(const EffectsParams& p) { return p.exposure_ev != 0 || p.bloom_strength > 0 || VeilOn(p); }
bool NoiseOn(const EffectsParams& p) {
  return p.full_well_e > 0 || p.read_noise_dn > 0 || p.black_level_dn > 0;
}
bool VignettingOn(const EffectsParams& p) {
  if (p.vignetting_mode == VignettingMode::kCos4) return p.vignetting_strength > 0;
  if (p.vignetting_mode == VignettingMode::kPolynomial)
    return p.vignetting_k1 != 0 || p.vignetting_k2 != 0 || p.vignetting_k3 != 0;
  return false;
}
bool BiasGainOn(const EffectsParams& p) { return p.bias != 0.5 || p.gain != 0.5; }
bool JpegOn(const EffectsParams& p) { return p.jpeg_quality > 0; }
bool LinearStageOn(const EffectsParams& p) {
  return DefocusOn(p) || MotionOn(p) || ExposureOn(p) || NoiseOn(p) || VignettingOn(p);
}

}  // namespace

bool EffectsParams::AllOff() const {
  return !LinearStageOn(*this) && !BiasGainOn(*this) && !JpegOn(*this);
}

// ---------------------------------------------------------------------------------------------
// Tone curves and transfer functions
// ---------------------------------------------------------------------------------------------

// §2.7.1: the dataset is extended with brightness/contrast changed by Schlick's fast
// alternatives [110] to Perlin's bias and gain [99]. The thesis gives no formula; these are
// Schlick's (Graphics Gems IV, pp. 401–403) as stated in SPEC §5.
double SchlickBias(double t, double a) { return t / ((1.0 / a - 2.0) * (1.0 - t) + 1.0); }

double SchlickGain(double t, double a) {
  if (t < 0.5) return SchlickBias(2.0 * t, a) / 2.0;
  return 1.0 - SchlickBias(2.0 - 2.0 * t, a) / 2.0;
}

std::vector<uint8_t> BiasGainTable(double bias_a, double gain_a) {
  std::vector<uint8_t> lut(256);
  for (int i = 0; i < 256; ++i) {
    const double t = SchlickGain(SchlickBias(i / 255.0, bias_a), gain_a);
    lut[i] = static_cast<uint8_t>(std::clamp(std::lround(255.0 * t), 0L, 255L));
  }
  return lut;
}

namespace {

double SrgbToLinearValue(double s) {
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}
double LinearToSrgbValue(double l) {
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

const std::array<float, 256>& DecodeLut() {
  static const std::array<float, 256> lut = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = static_cast<float>(SrgbToLinearValue(i / 255.0));
    return t;
  }();
  return lut;
}

// Linear -> sRGB8 through a 65536-entry table indexed by round(v · 65535). The table step is
// ≤ 0.03 DN even at the steep dark end of the curve (slope 12.92·255/65535 per step), so every
// decoded 8-bit level maps back to itself.
constexpr int kEncodeLutMax = 65535;
const std::vector<uint8_t>& EncodeLut() {
  static const std::vector<uint8_t> lut = [] {
    std::vector<uint8_t> t(kEncodeLutMax + 1);
    for (int i = 0; i <= kEncodeLutMax; ++i)
      t[i] = static_cast<uint8_t>(
          std::clamp(std::lround(255.0 * LinearToSrgbValue(double(i) / kEncodeLutMax)), 0L, 255L));
    return t;
  }();
  return lut;
}

inline int EncodeIndex(float v) {
  v = std::min(std::max(v, 0.0f), 1.0f);
  return static_cast<int>(v * float(kEncodeLutMax) + 0.5f);
}

// Standard-normal quantiles at (i + 0.5)/4096, rescaled to unit variance (exact symmetry gives
// mean 0). One 12-bit chunk of raw Rng output picks one entry: five draws per NextU64, ~20×
// cheaper than Box–Muller, which matters at 6 M samples per frame.
constexpr int kNormalBits = 12;
constexpr int kNormalSize = 1 << kNormalBits;
const std::array<float, kNormalSize>& NormalTable() {
  static const std::array<float, kNormalSize> table = [] {
    std::array<double, kNormalSize> q{};
    for (int i = 0; i < kNormalSize / 2; ++i) {
      const double p = (i + 0.5) / kNormalSize;  // < 0.5, quantile negative
      double lo = -10, hi = 0;                    // bisection on Φ(x) = erfc(-x/√2)/2
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      q[i] = 0.5 * (lo + hi);
      q[kNormalSize - 1 - i] = -q[i];
    }
    double var = 0;
    for (double v : q) var += v * v;
    var /= kNormalSize;
    const double scale = 1.0 / std::sqrt(var);
    std::array<float, kNormalSize> t{};
    for (int i = 0; i < kNormalSize; ++i) t[i] = static_cast<float>(q[i] * scale);
    return t;
  }();
  return table;
}

// ---------------------------------------------------------------------------------------------
// Kernels
// ---------------------------------------------------------------------------------------------

// Disc (bokeh) kernel of `radius` px: each tap is the fraction of its pixel square covered by
// the disc (16×16 supersampling), normalized to sum 1.
cv::Mat DiscKernel(double radius) {
  const int half = static_cast<int>(std::ceil(radius - 0.5 + 1e-9));
  const int size = 2 * std::max(half, 0) + 1;
  cv::Mat k(size, size, CV_32F, cv::Scalar(0));
  constexpr int kSub = 16;
  const double r2 = radius * radius;
  double sum = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      int in = 0;
      for (int sy = 0; sy < kSub; ++sy)
        for (int sx = 0; sx < kSub; ++sx) {
          const double dx = x - half - 0.5 + (sx + 0.5) / kSub;
          const double dy = y - half - 0.5 + (sy + 0.5) / kSub;
          in += dx * dx + dy * dy <= r2;
        }
      k.at<float>(y, x) = static_cast<float>(in);
      sum += in;
    }
  if (sum <= 0) {  // radius below a sub-sample: a delta
    k.setTo(0);
    k.at<float>(half, half) = 1;
    return k;
  }
  k /= sum;
  return k;
}

// Linear motion kernel: a segment of `length` px centred on the pixel, direction `angle_deg`
// from +u towards +v, rendered by splatting 8 samples per px bilinearly; cropped to its
// non-zero bounding box (kept centred) so filter2D's cost follows the segment's extent.
cv::Mat MotionKernel(double length, double angle_deg) {
  const double a = angle_deg * M_PI / 180.0;
  const double ux = std::cos(a), uy = std::sin(a);
  const int half = static_cast<int>(std::ceil(length / 2.0)) + 1;
  const int size = 2 * half + 1;
  cv::Mat k(size, size, CV_32F, cv::Scalar(0));
  const int n = std::max(2, static_cast<int>(std::ceil(length * 8)));
  for (int i = 0; i < n; ++i) {
    const double s = (-0.5 + (i + 0.5) / n) * length;
    const double x = half + s * ux, y = half + s * uy;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    k.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    k.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    k.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    k.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  k /= cv::sum(k)[0];
  // Symmetric crop to the non-zero extent (the segment is symmetric about the centre).
  int ex = 0, ey = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
      if (k.at<float>(y, x) > 0) {
        ex = std::max(ex, std::abs(x - half));
        ey = std::max(ey, std::abs(y - half));
      }
  return k(cv::Rect(half - ex, half - ey, 2 * ex + 1, 2 * ey + 1)).clone();
}

// ---------------------------------------------------------------------------------------------
// Pipeline plumbing
// ---------------------------------------------------------------------------------------------

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Sets OpenCV's thread count for one call and restores it.
class ThreadCountGuard {
 public:
  explicit ThreadCountGuard(int n) : previous_(cv::getNumThreads()), active_(n > 0) {
    if (active_) cv::setNumThreads(n);
  }
  ~ThreadCountGuard() {
    if (active_) cv::setNumThreads(previous_);
  }

 private:
  int previous_;
  bool active_;
};

// Row-parallel loop; each row's work is independent, so the split does not change results.
void ForRows(int height, const std::function<void(int)>& fn) {
  cv::parallel_for_(cv::Range(0, height), [&](const cv::Range& r) {
    for (int y = r.start; y < r.end; ++y) fn(y);
  }, std::max(1, height / 8));
}

// One step of the chain: either pointwise per row (fusable with its neighbours) or global.
struct Stage {
  double* timing_ms;                     // where its time is accumulated (may be null)
  std::function<void(int)> row;          // pointwise: process row y
  std::function<void()> global;          // whole-image step
};

void RunStages(const std::vector<Stage>& stages, int height, bool separate) {
  size_t i = 0;
  while (i < stages.size()) {
    if (stages[i].global) {
      const auto t0 = Clock::now();
      stages[i].global();
      if (stages[i].timing_ms) *stages[i].timing_ms += Ms(t0, Clock::now());
      ++i;
      continue;
    }
    size_t j = i + 1;  // [i, j) is a run of pointwise stages
    if (!separate)
      while (j < stages.size() && !stages[j].global) ++j;
    const auto t0 = Clock::now();
    ForRows(height, [&](int y) {
      for (size_t k = i; k < j; ++k) stages[k].row(y);
    });
    if (stages[i].timing_ms) *stages[i].timing_ms += Ms(t0, Clock::now());
    i = j;
  }
}

cv::Mat Wrap(LinearImage* im) {
  return cv::Mat(im->height, im->width, CV_32FC(im->channels), im->data.data());
}

// cv::filter2D in fixed row blocks on the worker threads (OpenCV runs one filter2D call on one
// thread). A block is a ROI of the whole image, and OpenCV reads the pixels outside a ROI from
// its parent before it applies the border rule (no BORDER_ISOLATED), so every block computes
// exactly the rows the whole-image call would: the output does not depend on the split.
constexpr int kFilterBlockRows = 64;
void ParallelFilter2D(LinearImage* src, LinearImage* dst, const cv::Mat& kernel) {
  const cv::Mat s = Wrap(src);
  cv::Mat d = Wrap(dst);
  const int h = src->height;
  constexpr int kBlockRows = kFilterBlockRows;
  const int blocks = (h + kBlockRows - 1) / kBlockRows;
  cv::parallel_for_(cv::Range(0, blocks), [&](const cv::Range& r) {
    for (int b = r.start; b < r.end; ++b) {
      const int y0 = b * kBlockRows, y1 = std::min(h, y0 + kBlockRows);
      cv::Mat dr = d.rowRange(y0, y1);
      cv::filter2D(s.rowRange(y0, y1), dr, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT_101);
    }
  });
}


#if defined(__x86_64__) && defined(__GNUC__)
#define PREFLIGHT_AVX2_DISPATCH 1
// AVX2 (no FMA: a separate multiply and add, as the SSE and scalar code) is chosen at run time.
std::atomic<bool> g_avx2_allowed{true};  // SetEffectsAvx2Enabled (tests)
bool CpuHasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}
bool HasAvx2() { return CpuHasAvx2() && g_avx2_allowed.load(std::memory_order_relaxed); }

// NoiseRow's arithmetic eight at a time; the same operations in the same order as its SSE loop
// (see there). Returns the number of values done (a multiple of 8).
__attribute__((target("avx2"))) int NoiseMathAvx2(float* row, const float* z, int n,
                                                   float inv_full_well, float read_var, float black) {
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 vifw = _mm256_set1_ps(inv_full_well), vrv = _mm256_set1_ps(read_var);
  const __m256 vb = _mm256_set1_ps(black);
  int j = 0;
  for (; j + 8 <= n; j += 8) {
    const __m256 x = _mm256_min_ps(one, _mm256_max_ps(zero, _mm256_loadu_ps(row + j)));
    const __m256 sigma = _mm256_sqrt_ps(_mm256_add_ps(_mm256_mul_ps(x, vifw), vrv));
    const __m256 xb = _mm256_add_ps(x, vb);
    const __m256 y = _mm256_min_ps(
        one, _mm256_max_ps(zero, _mm256_add_ps(xb, _mm256_mul_ps(sigma, _mm256_loadu_ps(z + j)))));
    const __m256 sat = _mm256_cmp_ps(x, one, _CMP_GE_OQ);
    _mm256_storeu_ps(row + j, _mm256_or_ps(_mm256_and_ps(sat, one), _mm256_andnot_ps(sat, y)));
  }
  return j;
}

// The encode's EncodeIndex eight at a time (same clamp, multiply, add and truncation), then the
// table lookups as 32-bit gathers at byte offsets: `lut` must be readable 3 bytes past its last
// entry; the low byte of each gathered word is the entry. Returns the number of values done.
__attribute__((target("avx2"))) size_t EncodeRowAvx2(const float* s, uint8_t* d, size_t n,
                                                     const uint8_t* lut) {
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 scale = _mm256_set1_ps(float(kEncodeLutMax)), half = _mm256_set1_ps(0.5f);
  const __m256i low = _mm256_set1_epi32(0xFF);
  const int* base = reinterpret_cast<const int*>(lut);
  size_t i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m256 v0 = _mm256_min_ps(one, _mm256_max_ps(zero, _mm256_loadu_ps(s + i)));
    const __m256 v1 = _mm256_min_ps(one, _mm256_max_ps(zero, _mm256_loadu_ps(s + i + 8)));
    const __m256i i0 = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(v0, scale), half));
    const __m256i i1 = _mm256_cvttps_epi32(_mm256_add_ps(_mm256_mul_ps(v1, scale), half));
    const __m256i g0 = _mm256_and_si256(_mm256_i32gather_epi32(base, i0, 1), low);
    const __m256i g1 = _mm256_and_si256(_mm256_i32gather_epi32(base, i1, 1), low);
    // 16-bit pack works per 128-bit lane: [g0 0-3, g1 0-3 | g0 4-7, g1 4-7] -> reorder.
    const __m256i w = _mm256_permute4x64_epi64(_mm256_packus_epi32(g0, g1), 0xD8);
    const __m128i bytes =
        _mm_packus_epi16(_mm256_castsi256_si128(w), _mm256_extracti128_si256(w, 1));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(d + i), bytes);
  }
  return i;
}

// sRGB8 -> linear through the 256-entry table, eight values per gather. Returns values done.
__attribute__((target("avx2"))) size_t DecodeSpanAvx2(const uint8_t* s, float* d, size_t n,
                                                      const float* lut) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256i idx =
        _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(s + i)));
    _mm256_storeu_ps(d + i, _mm256_i32gather_ps(lut, idx, 4));
  }
  return i;
}

// cos⁴ vignetting gains g[x] = float(1 − s·(1 − q²)), q = f2 / (fdx[x] + dy2), for x < n, four
// at a time in double (the same IEEE operations in the same order as the scalar loop).
__attribute__((target("avx2"))) void Cos4GainsAvx2(float* g, const double* fdx, double f2,
                                                   double dy2, double s, int n) {
  const __m256d vf2 = _mm256_set1_pd(f2), vdy2 = _mm256_set1_pd(dy2), vs = _mm256_set1_pd(s);
  const __m256d one = _mm256_set1_pd(1.0);
  int x = 0;
  for (; x + 4 <= n; x += 4) {
    const __m256d q = _mm256_div_pd(vf2, _mm256_add_pd(_mm256_loadu_pd(fdx + x), vdy2));
    const __m256d gd = _mm256_sub_pd(one, _mm256_mul_pd(vs, _mm256_sub_pd(one, _mm256_mul_pd(q, q))));
    _mm_storeu_ps(g + x, _mm256_cvtpd_ps(gd));
  }
  for (; x < n; ++x) {
    const double q = f2 / (fdx[x] + dy2);
    g[x] = static_cast<float>(1.0 - s * (1.0 - q * q));
  }
}

// d[3x + k] *= g[x] for x < w (RGB rows), eight pixels per step. Returns pixels done.
__attribute__((target("avx2"))) int MulGains3Avx2(float* d, const float* g, int w) {
  const __m256i p0 = _mm256_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2);
  const __m256i p1 = _mm256_setr_epi32(2, 3, 3, 3, 4, 4, 4, 5);
  const __m256i p2 = _mm256_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7);
  int x = 0;
  for (; x + 8 <= w; x += 8) {
    const __m256 g8 = _mm256_loadu_ps(g + x);
    float* r = d + 3 * x;
    _mm256_storeu_ps(r, _mm256_mul_ps(_mm256_loadu_ps(r), _mm256_permutevar8x32_ps(g8, p0)));
    _mm256_storeu_ps(r + 8, _mm256_mul_ps(_mm256_loadu_ps(r + 8), _mm256_permutevar8x32_ps(g8, p1)));
    _mm256_storeu_ps(r + 16, _mm256_mul_ps(_mm256_loadu_ps(r + 16), _mm256_permutevar8x32_ps(g8, p2)));
  }
  return x;
}

// Bloom halo add and clip: d[i] = std::min(d[i] + s·(w0·b0[i] + w1·b1[i]), 1) (std::min(a, 1)
// is (1 < a ? 1 : a) == _mm256_min_ps(1, a)). Returns values done.
__attribute__((target("avx2"))) size_t HaloAddAvx2(float* d, const float* b0, const float* b1,
                                                   size_t n, float s, float w0, float w1) {
  const __m256 one = _mm256_set1_ps(1.0f), vs = _mm256_set1_ps(s);
  const __m256 vw0 = _mm256_set1_ps(w0), vw1 = _mm256_set1_ps(w1);
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    const __m256 h = _mm256_add_ps(_mm256_mul_ps(vw0, _mm256_loadu_ps(b0 + i)),
                                   _mm256_mul_ps(vw1, _mm256_loadu_ps(b1 + i)));
    _mm256_storeu_ps(d + i, _mm256_min_ps(one, _mm256_add_ps(_mm256_loadu_ps(d + i),
                                                             _mm256_mul_ps(vs, h))));
  }
  return i;
}
#endif

void DecodeSpan(const uint8_t* s, float* d, size_t n, const float* lut) {
  size_t i = 0;
#if PREFLIGHT_AVX2_DISPATCH
  if (HasAvx2()) i = DecodeSpanAvx2(s, d, n, lut);
#endif
  for (; i < n; ++i) d[i] = lut[s[i]];
}

// The noise model's per-image constants in the linear [0, 1] scale of the 12-bit ADC.
struct NoiseModel {
  float inv_full_well = 0;  // 1 / full well (0 = no shot noise)
  float read_var = 0;       // read-noise variance
  float black = 0;          // black level
  NoiseModel(double full_well_e, double read_noise_dn, double black_level_dn) {
    inv_full_well = full_well_e > 0 ? static_cast<float>(1.0 / full_well_e) : 0.0f;
    const float read_sigma = static_cast<float>(read_noise_dn / 4095.0);
    read_var = read_sigma * read_sigma;
    black = static_cast<float>(black_level_dn / 4095.0);
  }
};

void NoiseRow(float* row, int n, const NoiseModel& m, uint64_t row_seed) {
  const float inv_full_well = m.inv_full_well, read_var = m.read_var, black = m.black;
  const auto& table = NormalTable();
  thread_local std::vector<float> z;
  z.resize(n);
  Rng rng(row_seed);  // NextU64 is inline (sim/rng.h): 1.2 M draws per frame
  int i = 0;
  constexpr int kPerDraw = 64 / kNormalBits;
  float* zp = z.data();
  const float* tp = table.data();
  for (; i + kPerDraw <= n; i += kPerDraw) {
    uint64_t bits = rng.NextU64();
    for (int k = 0; k < kPerDraw; ++k, bits >>= kNormalBits) zp[i + k] = tp[bits & (kNormalSize - 1)];
  }
  if (i < n) {
    uint64_t bits = rng.NextU64();
    for (; i < n; ++i, bits >>= kNormalBits) zp[i] = tp[bits & (kNormalSize - 1)];
  }
  // Branch-free. A saturated pixel stays at full scale: the ADC range ends below the full well.
  // The black level b is added before the noise: y = clip((x + b) + σ(x)·z); b = 0 leaves
  // every value bit for bit as without it (x + 0 = x for x in [0, 1]).
  // The compiler does not vectorize std::sqrt (errno), so the bulk is written with AVX2 or SSE;
  // every operation is the same IEEE single-precision one as the scalar tail (sqrt is correctly
  // rounded, max/min operands ordered as std::max/std::min), so the bytes do not change.
  int j = 0;
#if PREFLIGHT_AVX2_DISPATCH
  if (HasAvx2()) j = NoiseMathAvx2(row, zp, n, inv_full_well, read_var, black);
#endif
#if defined(__SSE2__)
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
  const __m128 vifw = _mm_set1_ps(inv_full_well), vrv = _mm_set1_ps(read_var);
  const __m128 vb = _mm_set1_ps(black);
  for (; j + 4 <= n; j += 4) {
    // std::max(v, 0) == (0 > v ? 0 : v) == _mm_max_ps(0, v); std::min(v, 1) == _mm_min_ps(1, v).
    const __m128 x = _mm_min_ps(one, _mm_max_ps(zero, _mm_loadu_ps(row + j)));
    const __m128 sigma = _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(x, vifw), vrv));
    const __m128 xb = _mm_add_ps(x, vb);
    const __m128 y =
        _mm_min_ps(one, _mm_max_ps(zero, _mm_add_ps(xb, _mm_mul_ps(sigma, _mm_loadu_ps(zp + j)))));
    const __m128 sat = _mm_cmpge_ps(x, one);
    _mm_storeu_ps(row + j, _mm_or_ps(_mm_and_ps(sat, one), _mm_andnot_ps(sat, y)));
  }
#endif
  for (; j < n; ++j) {
    const float x = std::min(std::max(row[j], 0.0f), 1.0f);
    const float sigma = std::sqrt(x * inv_full_well + read_var);
    const float y = std::min(std::max((x + black) + sigma * zp[j], 0.0f), 1.0f);
    row[j] = x >= 1.0f ? 1.0f : y;
  }
}

// Full-frame float buffers reused across calls on the same thread: a 1920×1080×3 float image
// is 25 MB, and touching fresh pages for every frame costs more than several filter passes.
// The JPEG strips' buffers are kept too: on this machine fresh pages are so expensive that a
// codec round trip allocating ~12 MB per call costs several times the coding itself.
struct JpegStripBuffers {
  cv::Mat bgr, dec;
  std::vector<uchar> code;
  std::vector<JSAMPROW> rows;
};
// JPEG through libjpeg itself instead of cv::imencode / cv::imdecode. OpenCV's codec wants BGR
// and swaps it back to RGB row by row in plain scalar code (plus our two cvtColor passes); on a
// 1920×1080 frame that is about 40 % of the round trip. Coded here with the same library and the
// settings OpenCV uses (jpeg_set_defaults, baseline jpeg_set_quality, 4:2:0, no restart markers,
// no Huffman optimization; decoder defaults), the decoded pixels are the same bytes (a test
// compares them with cv::imencode / cv::imdecode).
struct JpegError {
  struct jpeg_error_mgr pub;
  std::jmp_buf jump;
  bool out_of_memory = false;
};

[[noreturn]] void JpegErrorExit(j_common_ptr cinfo) {
  std::longjmp(reinterpret_cast<JpegError*>(cinfo->err)->jump, 1);
}
void JpegSilent(j_common_ptr, int) {}  // warnings (e.g. corrupt data) are not printed

// Routes libjpeg's errors to a longjmp back to the caller's setjmp, and silences its warnings.
struct jpeg_error_mgr* JpegErrors(JpegError* err) {
  struct jpeg_error_mgr* e = jpeg_std_error(&err->pub);
  e->error_exit = JpegErrorExit;
  e->emit_message = JpegSilent;
  return e;
}

// Destination manager appending to a reused std::vector.
struct JpegVectorDest {
  struct jpeg_destination_mgr pub;
  std::vector<uchar>* buf;
};
void JpegDestInit(j_compress_ptr cinfo) {
  auto* d = reinterpret_cast<JpegVectorDest*>(cinfo->dest);
  if (d->buf->size() < 65536) d->buf->resize(65536);
  d->pub.next_output_byte = d->buf->data();
  d->pub.free_in_buffer = d->buf->size();
}
boolean JpegDestGrow(j_compress_ptr cinfo) {
  auto* d = reinterpret_cast<JpegVectorDest*>(cinfo->dest);
  const size_t used = d->buf->size();
  try {
    d->buf->resize(2 * used);
  } catch (const std::bad_alloc&) {
    reinterpret_cast<JpegError*>(cinfo->err)->out_of_memory = true;
    std::longjmp(reinterpret_cast<JpegError*>(cinfo->err)->jump, 1);
  }
  d->pub.next_output_byte = d->buf->data() + used;
  d->pub.free_in_buffer = d->buf->size() - used;
  return TRUE;
}
void JpegDestTerm(j_compress_ptr) {}

// Encodes `rows` rows of `w` pixels (c = 1 grey or 3 RGB, no padding) at `quality` and decodes
// the stream back in place. Returns "" or an error message. No C++ object with a destructor
// lives between setjmp and a longjmp.
std::string JpegRoundTripDirect(uint8_t* pixels, int w, int rows, int c,
                                int quality, std::vector<uchar>* code,
                                std::vector<JSAMPROW>* row_ptrs) {
  const size_t row_len = static_cast<size_t>(w) * c;
  row_ptrs->resize(rows);
  for (int y = 0; y < rows; ++y) (*row_ptrs)[y] = pixels + y * row_len;
  JSAMPROW* rp = row_ptrs->data();
  size_t code_size = 0;
  {
    struct jpeg_compress_struct cinfo;
    JpegError err;
    JpegVectorDest dest;
    cinfo.err = JpegErrors(&err);
    if (setjmp(err.jump)) {
      jpeg_destroy_compress(&cinfo);
      return err.out_of_memory ? "JPEG encoding failed: out of memory" : "JPEG encoding failed";
    }
    jpeg_CreateCompress(&cinfo, JPEG_LIB_VERSION, sizeof(cinfo));
    dest.pub.init_destination = JpegDestInit;
    dest.pub.empty_output_buffer = JpegDestGrow;
    dest.pub.term_destination = JpegDestTerm;
    dest.buf = code;
    cinfo.dest = &dest.pub;
    cinfo.image_width = static_cast<JDIMENSION>(w);
    cinfo.image_height = static_cast<JDIMENSION>(rows);
    cinfo.input_components = c;
    cinfo.in_color_space = c == 3 ? JCS_RGB : JCS_GRAYSCALE;
    jpeg_set_defaults(&cinfo);
    cinfo.restart_interval = 0;
    jpeg_set_quality(&cinfo, quality, TRUE /* baseline tables, as OpenCV */);
    jpeg_start_compress(&cinfo, TRUE);
    while (cinfo.next_scanline < cinfo.image_height)
      jpeg_write_scanlines(&cinfo, rp + cinfo.next_scanline, cinfo.image_height - cinfo.next_scanline);
    jpeg_finish_compress(&cinfo);
    code_size = code->size() - dest.pub.free_in_buffer;
    jpeg_destroy_compress(&cinfo);
  }
  {
    struct jpeg_decompress_struct dinfo;
    JpegError err;
    dinfo.err = JpegErrors(&err);
    if (setjmp(err.jump)) {
      jpeg_destroy_decompress(&dinfo);
      return "JPEG decoding failed";
    }
    jpeg_CreateDecompress(&dinfo, JPEG_LIB_VERSION, sizeof(dinfo));
    jpeg_mem_src(&dinfo, code->data(), static_cast<unsigned long>(code_size));
    jpeg_read_header(&dinfo, TRUE);
    dinfo.out_color_space = c == 3 ? JCS_RGB : JCS_GRAYSCALE;
    jpeg_start_decompress(&dinfo);
    if (dinfo.output_width != static_cast<JDIMENSION>(w) ||
        dinfo.output_height != static_cast<JDIMENSION>(rows) || dinfo.output_components != c) {
      jpeg_destroy_decompress(&dinfo);
      return "JPEG decoding failed";
    }
    while (dinfo.output_scanline < dinfo.output_height)
      jpeg_read_scanlines(&dinfo, rp + dinfo.output_scanline,
                         dinfo.output_height - dinfo.output_scanline);
    jpeg_finish_decompress(&dinfo);
    jpeg_destroy_decompress(&dinfo);
  }
  return "";
}

struct Workspace {
  std::vector<float> lin, tmp, acc;
  cv::Mat small, blurred, halo_rows;  // bloom grid, blurred grid, grid rows at full width
  std::array<JpegStripBuffers, 2> jpeg;  // one per strip (strips run on different threads)
};
Workspace& ThreadWorkspace() {
  thread_local Workspace ws;
  return ws;
}

// Bilinear interpolation tap: value = (1 − w1)·src[i0] + w1·src[i1].
struct Tap {
  int i0, i1;
  float w1;
};

// Band pass (fused chain): rows per band (one task), and rows per chunk within a band (a chunk's
// float rows in the three band buffers stay in a core's L2 cache); both are rounded to
// multiples of the bloom grid step. Larger bands recompute fewer margin rows.
constexpr int kBandRows = 64;
constexpr int kChunkRows = 16;
// Largest defocus + motion kernel half-height (rows) filtered band by band; longer kernels
// would recompute too many margin rows per band and take the whole-frame passes instead.
constexpr int kMaxBandMargin = 24;

// Gives `im` the size (w, h, c) using `storage`'s capacity; contents unspecified.
void Borrow(LinearImage* im, std::vector<float>* storage, int w, int h, int c) {
  im->width = w;
  im->height = h;
  im->channels = c;
  im->data.swap(*storage);
  im->data.resize(static_cast<size_t>(w) * h * c);
}


// One strip's JPEG round trip in place (`rows` rows of RGB or grey pixels). Returns "" or the
// error. `opencv_codec` uses cv::imencode / cv::imdecode instead (the reference the tests compare with).
std::string JpegStripRoundTrip(uint8_t* pixels, int w, int rows, int c, int quality,
                               bool opencv_codec, JpegStripBuffers* jb) {
  if (!opencv_codec) return JpegRoundTripDirect(pixels, w, rows, c, quality, &jb->code, &jb->rows);
  try {
    cv::Mat m(rows, w, c == 3 ? CV_8UC3 : CV_8UC1, pixels);
    cv::Mat bgr;
    if (c == 3) {
      cv::cvtColor(m, jb->bgr, cv::COLOR_RGB2BGR);  // OpenCV's codec expects BGR order
      bgr = jb->bgr;
    } else {
      bgr = m;
    }
    if (!cv::imencode(".jpg", bgr, jb->code, {cv::IMWRITE_JPEG_QUALITY, quality}))
      return "JPEG encoding failed";
    const cv::Mat code(1, static_cast<int>(jb->code.size()), CV_8UC1, jb->code.data());
    cv::Mat dec = cv::imdecode(code, c == 3 ? cv::IMREAD_COLOR : cv::IMREAD_GRAYSCALE, &jb->dec);
    if (dec.empty() || dec.cols != w || dec.rows != rows || dec.channels() != c)
      return "JPEG decoding failed";
    if (c == 3)
      cv::cvtColor(dec, m, cv::COLOR_BGR2RGB);  // writes into `pixels`
    else
      dec.copyTo(m);
  } catch (const cv::Exception& e) {
    return std::string("OpenCV JPEG codec: ") + e.what();
  }
  return "";
}

// 7. JPEG (the camera's encoder, then the consumer's decoder) in place. The frame is coded as
// two independent horizontal strips split on a 16-row MCU boundary, in parallel: DCT blocks,
// quantization and 4:2:0 chroma averaging are identical to one whole-frame stream; only the
// decoder's chroma upsampling at the one seam row pair uses edge replication instead of the
// neighbouring strip. The split depends on the image height only, never on the thread count.
void JpegStrips(Image8* im, int quality, bool opencv_codec, Workspace* ws) {
  const int w = im->width, h = im->height, c = im->channels;
  const size_t row_len = static_cast<size_t>(w) * c;
  const int seam = h >= 64 ? (h / 2) / 16 * 16 : h;
  const int strips = seam < h ? 2 : 1;
  std::vector<std::string> errors(strips);
  cv::parallel_for_(cv::Range(0, strips), [&](const cv::Range& r) {
    for (int sidx = r.start; sidx < r.end; ++sidx) {
      const int y0 = sidx == 0 ? 0 : seam, y1 = sidx == 0 ? seam : h;
      // Buffers reused across calls (same size => no realloc).
      errors[sidx] = JpegStripRoundTrip(im->data.data() + y0 * row_len, w, y1 - y0, c, quality,
                                        opencv_codec, &ws->jpeg[sidx]);
    }
  }, strips);
  for (const std::string& e : errors)
    if (!e.empty()) throw RuntimeFailure("camera effects: " + e);
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// Public helpers
// ---------------------------------------------------------------------------------------------

LinearImage SrgbToLinear(const Image8& image) {
  LinearImage out{image.width, image.height, image.channels, {}};
  out.data.resize(image.data.size());
  const auto& lut = DecodeLut();
  for (size_t i = 0; i < image.data.size(); ++i) out.data[i] = lut[image.data[i]];
  return out;
}

Image8 LinearToSrgb(const LinearImage& image) {
  Image8 out{image.width, image.height, image.channels, {}};
  out.data.resize(image.data.size());
  const auto& lut = EncodeLut();
  for (size_t i = 0; i < image.data.size(); ++i) out.data[i] = lut[EncodeIndex(image.data[i])];
  return out;
}

double CircleOfConfusionRadiusPx(const EffectsParams& p, double depth_m) {
  const double inv_d = (std::isfinite(depth_m) && depth_m > 0) ? 1.0 / depth_m : 0.0;
  // Thin lens: blur-circle diameter on the sensor b = D·f/(d_f − f)·|d − d_f|/d
  // ≈ D·f·|1/d_f − 1/d| for f << d_f; in px with f in px.
  const double r = 0.5 * p.aperture_diameter_m * p.focal_length_px *
                   std::abs(1.0 / p.focus_distance_m - inv_d);
  return std::min(r, p.defocus_max_radius_px);
}

Image8 JpegRoundTrip(const Image8& image, int quality, JpegCodec codec) {
  if (!image.IsWellFormed()) throw InputError("JpegRoundTrip: image is not well formed");
  if (quality < 1 || quality > 100)
    throw InputError("JpegRoundTrip: quality = " + std::to_string(quality) +
                     " is invalid: valid range is 1..100");
  Image8 out = image;
  JpegStrips(&out, quality, codec == JpegCodec::kOpenCv, &ThreadWorkspace());
  return out;
}

void AddSensorNoise(LinearImage* image, double full_well_e, double read_noise_dn,
                    uint64_t noise_seed, double black_level_dn) {
  const int n = image->width * image->channels;
  const NoiseModel model(full_well_e, read_noise_dn, black_level_dn);
  float* data = image->data.data();
  ForRows(image->height, [&](int y) {
    NoiseRow(data + static_cast<size_t>(y) * n, n, model, DeriveSeed(noise_seed, static_cast<uint64_t>(y)));
  });
}

bool SetEffectsAvx2Enabled(bool enabled) {
#if PREFLIGHT_AVX2_DISPATCH
  g_avx2_allowed.store(enabled, std::memory_order_relaxed);
  return CpuHasAvx2();
#else
  (void)enabled;
  return false;
#endif
}

// ---------------------------------------------------------------------------------------------
// The chain
// ---------------------------------------------------------------------------------------------

Image8 ApplyEffects(const Image8& image, const std::vector<float>* depth_m,
                    const EffectsParams& p, uint64_t seed, EffectsTimings* timings,
                    int num_threads) {
  Image8 out;
  ApplyEffectsInto(image, depth_m, p, seed, &out, timings, num_threads);
  return out;
}

void ApplyEffectsInto(const Image8& image, const std::vector<float>* depth_m,
                      const EffectsParams& p, uint64_t seed, Image8* out_image,
                      EffectsTimings* timings, int num_threads) {
  if (out_image == nullptr) throw InputError("camera effects: output image is null");
  if (out_image == &image) {  // the chain reads the input while it writes the output
    Image8 result;
    ApplyEffectsInto(image, depth_m, p, seed, &result, timings, num_threads);
    *out_image = std::move(result);
    return;
  }
  std::string error;
  if (!p.IsValid(&error)) throw InputError("camera effects: " + error);
  if (!image.IsWellFormed())
    throw InputError("camera effects: image is not well formed (" + std::to_string(image.width) +
                     "x" + std::to_string(image.height) + "x" + std::to_string(image.channels) +
                     ", " + std::to_string(image.data.size()) +
                     " bytes); need channels 1 or 3 and width*height*channels bytes");
  const int w = image.width, h = image.height, c = image.channels;
  const size_t npix = static_cast<size_t>(w) * h;
  if (p.defocus_mode == DefocusMode::kDepth && (!depth_m || depth_m->size() != npix))
    throw InputError("camera effects: defocus_mode depth needs a depth image of " +
                     std::to_string(w) + "x" + std::to_string(h) + " values, got " +
                     (depth_m ? std::to_string(depth_m->size()) : std::string("none")));

  const auto t_start = Clock::now();
  EffectsTimings t;
  if (p.AllOff()) {
    if (timings) *timings = t;
    *out_image = image;  // copy-assignment: reuses the output's buffer when it is large enough
    return;
  }
  ThreadCountGuard thread_guard(num_threads);
  const bool separate = timings != nullptr;
  const size_t row_len = static_cast<size_t>(w) * c;

  // Every byte of the output is written below, so a reused buffer of the right size is neither
  // cleared nor reallocated (a fresh 6 MB vector costs a serial memset and page faults).
  Image8& out = *out_image;
  out.width = w;
  out.height = h;
  out.channels = c;
  out.data.resize(image.data.size());
  std::vector<Stage> stages;

  // Bias/gain table; fused into the sRGB encode table when the passes are fused.
  const bool bias_gain_on = BiasGainOn(p);
  const std::vector<uint8_t> bg = bias_gain_on ? BiasGainTable(p.bias, p.gain) : std::vector<uint8_t>();

  Workspace& ws = ThreadWorkspace();
  LinearImage lin, tmp;
  // Fused calls run decode, defocus, motion blur, vignetting, exposure and the bloom's box
  // average band by band (BandPass below) when the filter margins are small; the timed path,
  // kDepth and very long kernels run them as whole-frame passes. Same bytes either way.
  const cv::Mat defocus_kernel =
      p.defocus_mode == DefocusMode::kUniform ? DiscKernel(p.defocus_radius_px) : cv::Mat();
  const cv::Mat motion_kernel =
      MotionOn(p) ? MotionKernel(p.motion_length_px, p.motion_angle_deg) : cv::Mat();
  const int rd = defocus_kernel.empty() ? 0 : defocus_kernel.rows / 2;
  const int rm = motion_kernel.empty() ? 0 : motion_kernel.rows / 2;
  const bool banded = LinearStageOn(p) && !separate && p.defocus_mode != DefocusMode::kDepth &&
                      rd + rm <= kMaxBandMargin;
  const bool needs_tmp = !banded && (DefocusOn(p) || MotionOn(p));
  std::vector<uint8_t> encode_lut_v;
  // Row steps and bloom state referenced by the stages (they run after this block's scope).
  std::function<void(int)> vignetting_row, exposure_row, box_row;
  std::vector<char> row_any;  // bloom: grid row has energy above full scale
  bool bloom_any = false;     // bloom: some pixel exceeds full scale (else no halo is computed)
  std::vector<Tap> xtaps, ytaps;           // bloom: bilinear taps, grid -> image
  int gauss_r = 0;                         // bloom: Gaussian reach in grid rows
  std::vector<char> halo_nz;               // bloom: blurred grid row is not exactly 0
  std::vector<float> zero_row;             // bloom: a row of zeros
  std::function<void(int, int)> blur_rows; // bloom: blur grid rows [g0, g1), interpolate them
  // Bloom: blur_rows over the whole grid in kBlurBlocks blocks of rows on the workers (one
  // cv::GaussianBlur call runs on one thread). The split depends on the grid height only, and
  // each block is a ROI whose border rows come from the parent: the bytes of one whole-grid call.
  auto blur_grid = [&](int sh) {
    constexpr int kBlurBlocks = 4;
    const int blocks = std::min(kBlurBlocks, sh);
    cv::parallel_for_(cv::Range(0, blocks), [&](const cv::Range& r) {
      for (int b = r.start; b < r.end; ++b)
        blur_rows(static_cast<int>(int64_t(sh) * b / blocks),
                  static_cast<int>(int64_t(sh) * (b + 1) / blocks));
    }, blocks);
  };
  std::function<void(int)> band_a;         // band pass part A for one band
  int band_rows = 0;                       // band pass: rows per band
  std::vector<std::function<void(int)>> tail_rows;  // band pass part C: row steps
  if (LinearStageOn(p)) {
    Borrow(&lin, &ws.lin, w, h, c);
    // The second full-frame buffer only serves the whole-frame filters (defocus, motion): a
    // call without them does not touch (page-fault in) another 25 MB for nothing.
    if (needs_tmp) Borrow(&tmp, &ws.tmp, w, h, c);
    const auto& dec = DecodeLut();

    // 3. Vignetting: optical falloff, so it acts on the irradiance before the sensor saturates
    // and adds noise (a deliberate change of SPEC §5's listing order, which put it after JPEG).
    if (VignettingOn(p)) {
      const double cx = p.vignetting_cx_px < 0 ? 0.5 * (w - 1) : p.vignetting_cx_px;
      const double cy = p.vignetting_cy_px < 0 ? 0.5 * (h - 1) : p.vignetting_cy_px;
      // cos⁴ per column: f² + dx² (the first addition of f² + dx² + dy², same IEEE ops).
      auto f2_plus_dx2 = std::make_shared<std::vector<double>>(w);
      for (int x = 0; x < w; ++x) {
        const double dx = x - cx;
        (*f2_plus_dx2)[x] = p.focal_length_px * p.focal_length_px + dx * dx;
      }
      const bool mirrored_x = cx == 0.5 * (w - 1);
      vignetting_row = [&, cx, cy, f2_plus_dx2, mirrored_x](int y) {
        float* d = lin.data.data() + y * row_len;
        const double dy = y - cy;
        if (p.vignetting_mode == VignettingMode::kCos4) {
          // cos θ = f / √(f² + r²) ⇒ cos⁴θ = (f² / (f² + r²))².
          const double f2 = p.focal_length_px * p.focal_length_px;
          const double s = p.vignetting_strength;
          // Gains first (a plain loop the compiler vectorizes; same IEEE ops), then applied.
          // The division dominates; about the default centre column the gains are mirror
          // images (x − cx and (w−1−x) − cx are exact negatives), so half a row is computed.
          thread_local std::vector<float> gains;
          gains.resize(w);
          float* g = gains.data();
          const double dy2 = dy * dy;
          const int xn = mirrored_x ? (w + 1) / 2 : w;
          const double* fdx = f2_plus_dx2->data();  // f2 + dx², as the sum's first addition
#if PREFLIGHT_AVX2_DISPATCH
          if (HasAvx2()) {
            Cos4GainsAvx2(g, fdx, f2, dy2, s, xn);
          } else
#endif
          for (int x = 0; x < xn; ++x) {
            const double q = f2 / (fdx[x] + dy2);
            g[x] = static_cast<float>(1.0 - s * (1.0 - q * q));
          }
          for (int x = xn; x < w; ++x) g[x] = g[w - 1 - x];
#if PREFLIGHT_AVX2_DISPATCH
          if (c == 3 && HasAvx2()) {
            const int done = MulGains3Avx2(d, g, w);
            for (int x = done; x < w; ++x)
              for (int ch = 0; ch < 3; ++ch) d[3 * x + ch] *= g[x];
          } else
#endif
          if (c == 3) {
            // Per channel, so the multiply is one contiguous loop (the stride-3 form is not
            // vectorized).
            thread_local std::vector<float> gains3;
            gains3.resize(row_len);
            float* g3 = gains3.data();
            for (int x = 0; x < w; ++x) g3[3 * x] = g3[3 * x + 1] = g3[3 * x + 2] = g[x];
            for (size_t i = 0; i < row_len; ++i) d[i] *= g3[i];
          } else {
            for (int x = 0; x < w; ++x) d[x] *= g[x];
          }
        } else {
          const double inv_r2 = 1.0 / (0.25 * (double(w) * w + double(h) * h));
          for (int x = 0; x < w; ++x) {
            const double dx = x - cx;
            const double rho2 = (dx * dx + dy * dy) * inv_r2;
            const double g = 1.0 + rho2 * (p.vignetting_k1 + rho2 * (p.vignetting_k2 +
                                                                     rho2 * p.vignetting_k3));
            const float gf = static_cast<float>(std::max(g, 0.0));
            for (int ch = 0; ch < c; ++ch) d[x * c + ch] *= gf;
          }
        }
      };
    }

    // 4. Exposure and saturation: scale in linear light, bloom the energy above full scale,
    // then clip at full scale (the full well).
    const bool bloom = ExposureOn(p) && p.bloom_strength > 0;
    if (ExposureOn(p)) {
      const float k = static_cast<float>(std::exp2(p.exposure_ev));
      const std::array<float, 3> veil = {static_cast<float>(p.veil_rgb[0]), static_cast<float>(p.veil_rgb[1]),
                                         static_cast<float>(p.veil_rgb[2])};
      const bool veiled = VeilOn(p);
      exposure_row = [&, k, bloom, veil, veiled](int y) {
        float* d = lin.data.data() + y * row_len;
        if (veiled) {
          const float hi = bloom ? std::numeric_limits<float>::infinity() : 1.0f;
          for (int x = 0; x < w; ++x)
            for (int ch = 0; ch < c; ++ch) d[x * c + ch] = std::min((d[x * c + ch] + veil[ch]) * k, hi);
        } else if (bloom)
          for (size_t i = 0; i < row_len; ++i) d[i] *= k;
        else
          for (size_t i = 0; i < row_len; ++i) d[i] = std::min(d[i] * k, 1.0f);
      };
    }
    // Bloom: the energy above full scale is box-averaged onto a grid bf times coarser (the halo
    // is smooth, so it is blurred at reduced resolution and interpolated back bilinearly).
    const int bf = bloom ? std::clamp(static_cast<int>(p.bloom_radius_px / 2), 1, 8) : 1;
    const int sw = (w + bf - 1) / bf, sh = (h + bf - 1) / bf;
    if (bloom) {
      ws.small.create(sh, sw, CV_32FC(c));
      row_any.assign(sh, 0);
      // Grid row ys from image rows [ys·bf, ys·bf + bf) (already vignetted and scaled). Each
      // cell sums its rows in order and, within a row, its columns in order (as one double
      // loop per cell would); the cells of one grid row are accumulated side by side. A row
      // with nothing above full scale only adds +0 to sums that are +0 or positive, which
      // changes no bit, so it is skipped.
      box_row = [&, bf, sw](int ys) {
        float* d = ws.small.ptr<float>(ys);
        const int y0 = ys * bf, y1 = std::min(h, y0 + bf);
        std::fill(d, d + static_cast<size_t>(sw) * c, 0.0f);
        thread_local std::vector<float> excess;
        excess.resize(row_len);
        float* e = excess.data();
        for (int y = y0; y < y1; ++y) {
          const float* r = lin.data.data() + static_cast<size_t>(y) * row_len;
          // e = std::max(r − 1, 0) ≥ +0; `any` ORs the bit patterns (only +0 has none), which
          // keeps the loop free of a serial max chain.
          size_t i = 0;
          uint32_t any = 0;
#if defined(__SSE2__)
          const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
          __m128 bits = zero;
          for (; i + 4 <= row_len; i += 4) {
            // std::max(v, 0) == (0 > v ? 0 : v) == _mm_max_ps(0, v).
            const __m128 v = _mm_max_ps(zero, _mm_sub_ps(_mm_loadu_ps(r + i), one));
            _mm_storeu_ps(e + i, v);
            bits = _mm_or_ps(bits, v);
          }
          any = _mm_movemask_epi8(_mm_cmpeq_epi32(_mm_castps_si128(bits), _mm_setzero_si128())) !=
                0xFFFF;
#endif
          for (; i < row_len; ++i) {
            e[i] = std::max(r[i] - 1.0f, 0.0f);
            any |= e[i] > 0.0f;
          }
          if (!any) continue;
          for (int xs = 0; xs < sw; ++xs) {
            const int x0 = xs * bf, x1 = std::min(w, x0 + bf);
            float* cell = d + xs * c;
            if (c == 3) {
              float a0 = cell[0], a1 = cell[1], a2 = cell[2];
              for (int x = x0; x < x1; ++x) {
                a0 += e[3 * x];
                a1 += e[3 * x + 1];
                a2 += e[3 * x + 2];
              }
              cell[0] = a0, cell[1] = a1, cell[2] = a2;
            } else {
              float a = cell[0];
              for (int x = x0; x < x1; ++x) a += e[x];
              cell[0] = a;
            }
          }
        }
        char any = 0;
        for (int xs = 0; xs < sw; ++xs) {
          const int x0 = xs * bf, x1 = std::min(w, x0 + bf);
          const float inv = 1.0f / ((y1 - y0) * (x1 - x0));
          for (int ch = 0; ch < c; ++ch) {
            const float sum = d[xs * c + ch];
            d[xs * c + ch] = sum * inv;
            any |= sum > 0;
          }
        }
        row_any[ys] = any;
      };
    }

    if (banded) {
      // Band pass, part A: every band of rows is decoded with the filters' margin rows into a
      // per-thread buffer, defocused and motion-blurred there, and only its own rows reach
      // `lin`, where vignetting, exposure and the box average follow while they are in cache.
      // Each filter's source is a ROI of its margin buffer, and OpenCV reads the pixels outside
      // a ROI from its parent before it applies the border rule, so a band gets exactly the
      // rows the whole-frame filter gives (as in ParallelFilter2D); at the true image edges the
      // margin is cut, the parent ends there and BORDER_REFLECT_101 applies as for the whole
      // frame. The margin is at least one row, so a band is always a strict ROI and OpenCV
      // uses its direct (not DFT) filter, as ParallelFilter2D's blocks do; a frame of at most
      // kFilterBlockRows rows is one band, as it is one block there. Bands hold whole bloom
      // grid rows. The layout depends on the image and the parameters only.
      const int band = h <= kFilterBlockRows ? h : bf * std::max(1, kBandRows / bf);
      const int md = defocus_kernel.empty() ? 0 : std::max(rd, 1);
      const int mm = motion_kernel.empty() ? 0 : std::max(rm, 1);
      band_rows = band;
      // Within a band, rows go through in chunks of about kChunkRows, each decoded, filtered
      // and scaled only as far as the next chunk needs, so the rows a step reads were written
      // moments before (the band's three buffers together would not stay in L2). Each filter
      // call is again a ROI of its band buffer; the rows beyond the ones it needs are not read.
      const int chunk = h <= kFilterBlockRows ? h : bf * std::max(1, kChunkRows / bf);
      band_a = [&, band, chunk, md, mm, bf](int b) {
        const int type = CV_32FC(c);
        const bool has_d = !defocus_kernel.empty(), has_m = !motion_kernel.empty();
        thread_local std::vector<float> decoded, defocused;
        const int y0 = b * band, y1 = std::min(h, y0 + band);
        const int ma = has_m ? std::max(0, y0 - mm) : y0;  // motion input rows [ma, mb)
        const int mb = has_m ? std::min(h, y1 + mm) : y1;
        const int da = std::max(0, ma - md), db = std::min(h, mb + md);  // decoded rows
        cv::Mat dec_m, def_m;  // decoded rows [da, db); defocused rows [ma, mb) (both filters)
        if (has_d || has_m) {
          decoded.resize(static_cast<size_t>(db - da) * row_len);
          dec_m = cv::Mat(db - da, w, type, decoded.data());
        }
        if (has_d && has_m) {
          defocused.resize(static_cast<size_t>(mb - ma) * row_len);
          def_m = cv::Mat(mb - ma, w, type, defocused.data());
        }
        auto decode = [&](int r0, int r1, float* d) {
          DecodeSpan(image.data.data() + static_cast<size_t>(r0) * row_len, d,
                     static_cast<size_t>(r1 - r0) * row_len, dec.data());
        };
        int dec_done = da, def_done = ma;
        for (int cy0 = y0; cy0 < y1; cy0 += chunk) {
          const int cy1 = std::min(y1, cy0 + chunk);
          float* rows = lin.data.data() + static_cast<size_t>(cy0) * row_len;
          if (!has_d && !has_m) {
            decode(cy0, cy1, rows);
          } else {
            const int need_m = has_m ? std::min(mb, cy1 + mm) : cy1;  // motion input rows
            const int need_dec = has_d ? std::min(db, need_m + md) : need_m;
            if (need_dec > dec_done) {
              decode(dec_done, need_dec, decoded.data() + (dec_done - da) * row_len);
              dec_done = need_dec;
            }
            if (has_d && !has_m) {
              cv::Mat dst(cy1 - cy0, w, type, rows);
              cv::filter2D(dec_m.rowRange(cy0 - da, cy1 - da), dst, -1, defocus_kernel,
                           cv::Point(-1, -1), 0, cv::BORDER_REFLECT_101);
            }
            if (has_d && has_m && need_m > def_done) {
              cv::Mat dst = def_m.rowRange(def_done - ma, need_m - ma);
              cv::filter2D(dec_m.rowRange(def_done - da, need_m - da), dst, -1, defocus_kernel,
                           cv::Point(-1, -1), 0, cv::BORDER_REFLECT_101);
              def_done = need_m;
            }
            if (has_m) {
              const cv::Mat& src = has_d ? def_m : dec_m;
              const int base = has_d ? ma : da;
              cv::Mat dst(cy1 - cy0, w, type, rows);
              cv::filter2D(src.rowRange(cy0 - base, cy1 - base), dst, -1, motion_kernel,
                           cv::Point(-1, -1), 0, cv::BORDER_REFLECT_101);
            }
          }
          for (int y = cy0; y < cy1; ++y) {
            if (vignetting_row) vignetting_row(y);
            if (exposure_row) exposure_row(y);
          }
          if (box_row)
            for (int ys = cy0 / bf; ys < (cy1 + bf - 1) / bf; ++ys) box_row(ys);
        }
      };
    } else {
      stages.push_back({&t.decode_ms, [&](int y) {
        const uint8_t* s = image.data.data() + y * row_len;
        float* d = lin.data.data() + y * row_len;
        DecodeSpan(s, d, row_len, dec.data());
      }, nullptr});

      // 1. Defocus.
      if (p.defocus_mode == DefocusMode::kUniform) {
        stages.push_back({&t.defocus_ms, nullptr, [&] {
          ParallelFilter2D(&lin, &tmp, defocus_kernel);
          std::swap(lin.data, tmp.data);
        }});
      } else if (p.defocus_mode == DefocusMode::kDepth) {
        // Layered gather: blur with discs of radius k·step (k = 0..K) and blend, per pixel, the
        // two layers bracketing its circle of confusion (tent weights). An approximation: it
        // does not model occlusion at depth edges (a blurred background leaks over a sharp
        // foreground edge and vice versa).
        stages.push_back({&t.defocus_ms, nullptr, [&] {
          std::vector<float> coc(npix);
          float cmax = 0;
          for (size_t i = 0; i < npix; ++i) {
            coc[i] = static_cast<float>(CircleOfConfusionRadiusPx(p, (*depth_m)[i]));
            cmax = std::max(cmax, coc[i]);
          }
          constexpr int kMaxLayers = 8;  // cost grows with the layer count; 8 keeps step ≤ R/8
          const int layers = std::max(1, std::min(kMaxLayers, static_cast<int>(std::ceil(cmax))));
          const float step = cmax > 0 ? cmax / layers : 1.0f;
          for (float& v : coc) v /= step;  // in layer units
          std::vector<float> acc;
          acc.swap(ws.acc);
          acc.assign(lin.data.size(), 0.0f);
          for (int k = 0; k <= layers; ++k) {
            const float* src = lin.data.data();
            if (k > 0) {
              ParallelFilter2D(&lin, &tmp, DiscKernel(k * step));
              src = tmp.data.data();
            }
            ForRows(h, [&](int y) {
              for (int x = 0; x < w; ++x) {
                const size_t pi = static_cast<size_t>(y) * w + x;
                const float wk = std::max(0.0f, 1.0f - std::abs(coc[pi] - k));
                if (wk == 0) continue;
                for (int ch = 0; ch < c; ++ch) acc[pi * c + ch] += wk * src[pi * c + ch];
              }
            });
          }
          std::swap(lin.data, acc);
          acc.swap(ws.acc);
        }});
      }

      // 2. Motion blur.
      if (MotionOn(p)) {
        stages.push_back({&t.motion_ms, nullptr, [&] {
          ParallelFilter2D(&lin, &tmp, motion_kernel);
          std::swap(lin.data, tmp.data);
        }});
      }

      // With bloom and fused passes, vignetting and the exposure scale run inside the bloom's
      // box average, on each block of rows just before it is averaged (the rows are still in
      // cache), instead of as a separate pass over the frame. Same operations on the same values.
      const bool scale_in_box = bloom && !separate;
      if (vignetting_row && !scale_in_box)
        stages.push_back({&t.vignetting_ms, vignetting_row, nullptr});
      if (exposure_row && !scale_in_box) stages.push_back({&t.exposure_ms, exposure_row, nullptr});
      if (bloom)
        stages.push_back({&t.exposure_ms, nullptr, [&, scale_in_box, bf, sh] {
          ForRows(sh, [&](int ys) {
            if (scale_in_box)
              for (int y = ys * bf; y < std::min(h, ys * bf + bf); ++y) {
                if (vignetting_row) vignetting_row(y);
                exposure_row(y);
              }
            box_row(ys);
          });
        }});
    }

    // Row steps after the bloom's box average. The whole-frame paths run them as stages (fused
    // per row unless timed); the band pass runs them itself, a few bands behind part A (below).
    auto push_row = [&](double* timing, std::function<void(int)> fn) {
      if (banded)
        tail_rows.push_back(std::move(fn));
      else
        stages.push_back({timing, std::move(fn), nullptr});
    };

    if (bloom) {
      // Blur the grid, then interpolate it bilinearly back to full resolution inside the add
      // and clip row step (pixel centres aligned as cv::resize's INTER_LINEAR: source coordinate
      // (x + ½)·sw/w − ½, clamped at the edges). The horizontal half is done once per grid row
      // (ws.halo_rows, full width); each image row then blends two of those rows.
      auto taps = [](int dst, int src) {
        std::vector<Tap> t(dst);
        const double scale = static_cast<double>(src) / dst;
        for (int i = 0; i < dst; ++i) {
          const double f = (i + 0.5) * scale - 0.5;
          int i0 = static_cast<int>(std::floor(f));
          double frac = f - i0;
          if (i0 < 0) i0 = 0, frac = 0;
          if (i0 >= src - 1) i0 = src - 1, frac = 0;
          t[i] = {i0, std::min(i0 + 1, src - 1), static_cast<float>(frac)};
        }
        return t;
      };
      if (bf > 1) xtaps = taps(w, sw), ytaps = taps(h, sh);
      // Gaussian size as OpenCV derives it from sigma for float images, given explicitly so the
      // reach `gauss_r` (grid rows) is known: a grid row farther than that from every cell with
      // energy above full scale blurs to exactly 0 (`halo_nz` false), and the band pass knows
      // which rows of the box average a block of blurred rows needs.
      const double sigma = p.bloom_radius_px / bf;
      const int gk = cvRound(sigma * 4 * 2 + 1) | 1;
      gauss_r = gk / 2;
      ws.blurred.create(sh, sw, CV_32FC(c));
      if (bf > 1) ws.halo_rows.create(sh, w, CV_32FC(c));
      halo_nz.assign(sh, 0);
      zero_row.assign(row_len, 0.0f);
      // Blurred grid rows [g0, g1) (their box-average rows within gauss_r must be done). A ROI
      // of the grid reads the rows around it from its parent, so blocks of rows give the bytes
      // of one whole-grid call.
      blur_rows = [&, gk, sigma, bf, sh](int g0, int g1) {
        cv::Mat dst = ws.blurred.rowRange(g0, g1);
        cv::GaussianBlur(ws.small.rowRange(g0, g1), dst, cv::Size(gk, gk), sigma, sigma,
                         cv::BORDER_REFLECT_101);
        for (int g = g0; g < g1; ++g) {
          char nz = 0;
          for (int k = std::max(0, g - gauss_r); k <= std::min(sh - 1, g + gauss_r); ++k)
            nz |= row_any[k];
          halo_nz[g] = nz;
        }
        if (bf == 1) return;  // the grid is the image: no interpolation
        ForRows(g1 - g0, [&](int i) {
          const int ys = g0 + i;
          if (!halo_nz[ys]) return;
          const float* s = ws.blurred.ptr<float>(ys);
          float* d = ws.halo_rows.ptr<float>(ys);
          const Tap* tx = xtaps.data();
          if (c == 3)
            for (int x = 0; x < w; ++x) {
              const float w1 = tx[x].w1, w0 = 1.0f - w1;
              const float* a = s + tx[x].i0 * 3;
              const float* b = s + tx[x].i1 * 3;
              d[3 * x] = w0 * a[0] + w1 * b[0];
              d[3 * x + 1] = w0 * a[1] + w1 * b[1];
              d[3 * x + 2] = w0 * a[2] + w1 * b[2];
            }
          else
            for (int x = 0; x < w; ++x) {
              const float w1 = tx[x].w1;
              d[x] = (1.0f - w1) * s[tx[x].i0] + w1 * s[tx[x].i1];
            }
        });
      };
      if (!banded)
        stages.push_back({&t.exposure_ms, nullptr, [&, sh] {
          bloom_any = std::find(row_any.begin(), row_any.end(), 1) != row_any.end();
          if (bloom_any) blur_grid(sh);
        }});
      // Adding the halo and clipping is pointwise: it fuses with noise and encode. A row whose
      // halo is exactly 0 is only clipped (d + s·0 = d: d is never −0 here).
      const float s = static_cast<float>(p.bloom_strength);
      push_row(&t.exposure_ms, [&, s, bf](int y) {
        float* d = lin.data.data() + y * row_len;
        const Tap ty = bf > 1 ? ytaps[y] : Tap{y, y, 0.0f};
        if (!bloom_any || (!halo_nz[ty.i0] && !halo_nz[ty.i1])) {
          for (size_t i = 0; i < row_len; ++i) d[i] = std::min(d[i], 1.0f);
        } else if (bf == 1) {
          const float* b = ws.blurred.ptr<float>(y);
          for (size_t i = 0; i < row_len; ++i) d[i] = std::min(d[i] + s * b[i], 1.0f);
        } else {
          const float* b0 = halo_nz[ty.i0] ? ws.halo_rows.ptr<float>(ty.i0) : zero_row.data();
          const float* b1 = halo_nz[ty.i1] ? ws.halo_rows.ptr<float>(ty.i1) : zero_row.data();
          const float w1 = ty.w1, w0 = 1.0f - w1;
          size_t i = 0;
#if PREFLIGHT_AVX2_DISPATCH
          if (HasAvx2()) i = HaloAddAvx2(d, b0, b1, row_len, s, w0, w1);
#endif
          for (; i < row_len; ++i) d[i] = std::min(d[i] + s * (w0 * b0[i] + w1 * b1[i]), 1.0f);
        }
      });
    }
    // 5. Black level, shot and read noise.
    if (NoiseOn(p)) {
      const uint64_t noise_seed = DeriveSeed(seed, "noise");
      const NoiseModel model(p.full_well_e, p.read_noise_dn, p.black_level_dn);
      push_row(&t.noise_ms, [&, noise_seed, model](int y) {
        NoiseRow(lin.data.data() + y * row_len, static_cast<int>(row_len), model,
                 DeriveSeed(noise_seed, static_cast<uint64_t>(y)));
      });
    }

    // Encode to sRGB8 (fused with the bias/gain table unless the stages are timed apart).
    const bool fuse_bg = bias_gain_on && !separate;
    encode_lut_v = EncodeLut();
    if (fuse_bg)
      for (auto& v : encode_lut_v) v = bg[v];
    encode_lut_v.resize(kEncodeLutMax + 1 + 3, 0);  // EncodeRowAvx2 reads 4 bytes per entry
    push_row(&t.encode_ms, [&](int y) {
      const float* s = lin.data.data() + y * row_len;
      uint8_t* d = out.data.data() + y * row_len;
      // A local pointer: the byte stores below may alias anything, so the vector's data
      // pointer would be reloaded for every lookup.
      const uint8_t* const encode_lut = encode_lut_v.data();
      size_t i = 0;
#if PREFLIGHT_AVX2_DISPATCH
      if (HasAvx2()) i = EncodeRowAvx2(s, d, row_len, encode_lut);
#endif
#if defined(__SSE2__)
      // EncodeIndex four at a time (same clamp, multiply, add and truncation), then the lookups.
      const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
      const __m128 scale = _mm_set1_ps(float(kEncodeLutMax)), half = _mm_set1_ps(0.5f);
      alignas(16) int idx[4];
      for (; i + 4 <= row_len; i += 4) {
        const __m128 v = _mm_min_ps(one, _mm_max_ps(zero, _mm_loadu_ps(s + i)));
        _mm_store_si128(reinterpret_cast<__m128i*>(idx),
                        _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(v, scale), half)));
        d[i] = encode_lut[idx[0]];
        d[i + 1] = encode_lut[idx[1]];
        d[i + 2] = encode_lut[idx[2]];
        d[i + 3] = encode_lut[idx[3]];
      }
#endif
      for (; i < row_len; ++i) d[i] = encode_lut[EncodeIndex(s[i])];
    });
    if (banded) {
      // Band pass: part A on all bands, the bloom's blur, then the row steps (adding the halo,
      // noise, encoding) in blocks of rows. (Running the row steps a few bands behind part A,
      // while the rows are still in cache, was tried: the extra synchronization cost more than
      // the memory traffic it saved on this 2-core machine.)
      stages.push_back({nullptr, nullptr, [&, bloom, sh] {
        const int subs = (h + band_rows - 1) / band_rows;
        cv::parallel_for_(cv::Range(0, subs), [&](const cv::Range& r) {
          for (int b = r.start; b < r.end; ++b) band_a(b);
        }, subs);
        if (bloom) {
          bloom_any = std::find(row_any.begin(), row_any.end(), 1) != row_any.end();
          if (bloom_any) blur_grid(sh);
        }
        ForRows(h, [&](int y) {
          for (const auto& fn : tail_rows) fn(y);
        });
      }});
    }
    if (bias_gain_on && separate)
      stages.push_back({&t.bias_gain_ms, [&](int y) {
        uint8_t* d = out.data.data() + y * row_len;
        for (size_t i = 0; i < row_len; ++i) d[i] = bg[d[i]];
      }, nullptr});
  } else if (bias_gain_on) {
    stages.push_back({&t.bias_gain_ms, [&](int y) {
      const uint8_t* s = image.data.data() + y * row_len;
      uint8_t* d = out.data.data() + y * row_len;
      for (size_t i = 0; i < row_len; ++i) d[i] = bg[s[i]];
    }, nullptr});
  } else {
    out.data = image.data;
  }

  // 7. JPEG (the camera's encoder, then the consumer's decoder). The frame is coded as two
  // independent horizontal strips split on a 16-row MCU boundary, in parallel: DCT blocks,
  // quantization and 4:2:0 chroma averaging are identical to one whole-frame stream; only the
  // decoder's chroma upsampling at the one seam row pair uses edge replication instead of the
  // neighbouring strip. The split depends on the image height only, never on the thread count.
  if (JpegOn(p)) {
    stages.push_back({&t.jpeg_ms, nullptr, [&] {
      JpegStrips(&out, p.jpeg_quality, /*opencv_codec=*/false, &ws);
    }});
  }

  try {
    RunStages(stages, h, separate);
  } catch (const cv::Exception& e) {
    throw RuntimeFailure(std::string("camera effects: OpenCV: ") + e.what());
  }
  if (LinearStageOn(p)) {  // keep the buffers for the next frame (only those borrowed)
    lin.data.swap(ws.lin);
    if (needs_tmp) tmp.data.swap(ws.tmp);
  }
  t.total_ms = Ms(t_start, Clock::now());
  if (timings) *timings = t;
}

}  // namespace preflight
