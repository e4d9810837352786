// Tests of the camera effects chain (render/effects.h; SPEC §5, issue 4 "Effects chain").
#include "render/effects.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "sim/error.h"
#include "sim/rng.h"

namespace preflight {
namespace {

constexpr uint64_t kSeed = 20240611;

Image8 Flat(int w, int h, uint8_t v, int channels = 3) {
  Image8 im{w, h, channels, std::vector<uint8_t>(static_cast<size_t>(w) * h * channels, v)};
  return im;
}

// Horizontal ramp: column u has value u (width 256), identical in every channel and row.
Image8 Ramp(int h = 4) {
  Image8 im = Flat(256, h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < 256; ++x)
      for (int c = 0; c < 3; ++c) im.data[(y * 256 + x) * 3 + c] = static_cast<uint8_t>(x);
  return im;
}

// Reference sRGB curves written out here, independent of the implementation's tables.
double RefDecode(double s) { return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4); }
double RefEncode(double l) {
  l = std::min(std::max(l, 0.0), 1.0);
  return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}
// Schlick's formulas as given in SPEC §5 (thesis §2.7.1 cites Schlick [110] without formulas).
double RefBias(double t, double a) { return t / ((1.0 / a - 2.0) * (1.0 - t) + 1.0); }
double RefGain(double t, double a) {
  return t < 0.5 ? RefBias(2 * t, a) / 2 : 1 - RefBias(2 - 2 * t, a) / 2;
}

// Linear-light moments of channel 0 of an image around (cx, cy): total, centroid, covariance.
struct Moments {
  double sum = 0, mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
};
Moments LinearMoments(const Image8& im) {
  Moments m;
  const LinearImage lin = SrgbToLinear(im);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const double v = lin.data[(static_cast<size_t>(y) * im.width + x) * im.channels];
      m.sum += v;
      m.mx += v * x;
      m.my += v * y;
    }
  m.mx /= m.sum;
  m.my /= m.sum;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const double v = lin.data[(static_cast<size_t>(y) * im.width + x) * im.channels];
      m.sxx += v * (x - m.mx) * (x - m.mx);
      m.syy += v * (y - m.my) * (y - m.my);
      m.sxy += v * (x - m.mx) * (y - m.my);
    }
  m.sxx /= m.sum;
  m.syy /= m.sum;
  m.sxy /= m.sum;
  return m;
}

// A single full-white pixel at the centre of a black square image.
Image8 Dot(int size) {
  Image8 im = Flat(size, size, 0);
  const int c = size / 2;
  for (int ch = 0; ch < 3; ++ch) im.data[(c * size + c) * 3 + ch] = 255;
  return im;
}

// Deterministic textured test image (gradients + edges + seeded speckle) for JPEG and chains.
Image8 Textured(int w, int h) {
  Image8 im = Flat(w, h, 0);
  Rng rng(7);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double base = 128 + 60 * std::sin(x * 0.05) * std::cos(y * 0.07) +
                          ((x / 16 + y / 16) % 2 ? 30 : -30);
      const double speckle = 25 * (rng.Uniform() - 0.5);  // luminance only: JPEG keeps chroma coarse
      for (int c = 0; c < 3; ++c) {
        const double v = base + speckle + 20 * c;
        im.data[(static_cast<size_t>(y) * w + x) * 3 + c] =
            static_cast<uint8_t>(std::min(255.0, std::max(0.0, v)));
      }
    }
  return im;
}

double Psnr(const Image8& a, const Image8& b) {
  double se = 0;
  for (size_t i = 0; i < a.data.size(); ++i) {
    const double d = double(a.data[i]) - b.data[i];
    se += d * d;
  }
  const double mse = se / a.data.size();
  return mse == 0 ? 1e9 : 10 * std::log10(255.0 * 255.0 / mse);
}

// ------------------------------------------------------------------------------------------

TEST(EffectsParams, DefaultsAreValidAndAllOff) {
  EffectsParams p;
  std::string err;
  EXPECT_TRUE(p.IsValid(&err)) << err;
  EXPECT_TRUE(p.AllOff());
}

TEST(EffectsChain, AllOffReturnsInputExactly) {
  const Image8 in = Textured(97, 61);
  EffectsParams p;
  EffectsTimings t;
  const Image8 out = ApplyEffects(in, nullptr, p, kSeed, &t);
  EXPECT_EQ(out.width, in.width);
  EXPECT_EQ(out.height, in.height);
  EXPECT_EQ(out.channels, in.channels);
  EXPECT_EQ(out.data, in.data);
}

TEST(EffectsChain, SrgbRoundTripIsIdentityForEveryLevel) {
  const Image8 in = Ramp(1);
  EXPECT_EQ(LinearToSrgb(SrgbToLinear(in)).data, in.data);
  const LinearImage lin = SrgbToLinear(in);
  constexpr double kTol = 1e-6;  // float storage of the exact curve
  for (int x = 0; x < 256; ++x) EXPECT_NEAR(lin.data[x * 3], RefDecode(x / 255.0), kTol) << x;
}

TEST(EffectsChain, LinearStageRoundTripIsLossless) {
  // A huge full well turns the noise stage on with σ ≤ √(1/1e7) = 3.2e-4 linear, which moves no
  // level by more than ~0.2 DN (worst at the steep dark end of the sRGB curve): the whole
  // decode -> linear -> encode path must then give the input back exactly.
  const Image8 in = Textured(128, 64);
  EffectsParams p;
  p.full_well_e = 1e7;
  EXPECT_EQ(ApplyEffects(in, nullptr, p, kSeed).data, in.data);
}

// ----------------------------------- bias / gain ------------------------------------------

TEST(BiasGain, MatchesSchlickFormulaOnRamp) {
  const Image8 ramp = Ramp();
  for (double bias : {0.2, 0.5, 0.65, 0.85}) {
    for (double gain : {0.25, 0.5, 0.8}) {
      EffectsParams p;
      p.bias = bias;
      p.gain = gain;
      const Image8 out = ApplyEffects(ramp, nullptr, p, kSeed);
      for (int y = 0; y < ramp.height; ++y)
        for (int x = 0; x < 256; ++x)
          for (int c = 0; c < 3; ++c) {
            const double want = 255.0 * RefGain(RefBias(x / 255.0, bias), gain);
            const int got = out.data[(y * 256 + x) * 3 + c];
            ASSERT_LE(std::abs(got - want), 1.0)
                << "bias " << bias << " gain " << gain << " level " << x;
          }
    }
  }
}

TEST(BiasGain, HalfIsIdentityAndBiasOfHalfIsA) {
  for (int i = 0; i <= 100; ++i) {
    const double t = i / 100.0;
    EXPECT_NEAR(SchlickBias(t, 0.5), t, 1e-12);
    EXPECT_NEAR(SchlickGain(t, 0.5), t, 1e-12);
  }
  for (double a : {0.1, 0.3, 0.7, 0.9}) {
    EXPECT_NEAR(SchlickBias(0.5, a), a, 1e-12);
    EXPECT_NEAR(SchlickGain(0.5, a), 0.5, 1e-12);
  }
  const std::vector<uint8_t> lut = BiasGainTable(0.5, 0.5);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(lut[i], i);
  // In the chain: bias 0.5 with a non-neutral gain equals gain alone.
  EffectsParams g;
  g.gain = 0.3;
  EffectsParams bg = g;
  bg.bias = 0.5;
  EXPECT_EQ(ApplyEffects(Ramp(), nullptr, g, kSeed).data,
            ApplyEffects(Ramp(), nullptr, bg, kSeed).data);
  // Direction: bias > 0.5 brightens mid-grey; gain < 0.5 increases contrast.
  EXPECT_GT(SchlickBias(0.3, 0.7), 0.3);
  EXPECT_LT(SchlickGain(0.3, 0.3), 0.3);
  EXPECT_GT(SchlickGain(0.7, 0.3), 0.7);
}

// ----------------------------------- blur --------------------------------------------------

TEST(DefocusBlur, DiscRadiusMatchesParameter) {
  for (double radius : {2.0, 4.5, 8.0}) {
    EffectsParams p;
    p.defocus_mode = DefocusMode::kUniform;
    p.defocus_radius_px = radius;
    const Image8 out = ApplyEffects(Dot(61), nullptr, p, kSeed);
    const Moments m = LinearMoments(out);
    // A uniform disc of radius R has E[r²] = R²/2; pixel-area sampling adds 1/12 per axis.
    const double r_est = std::sqrt(2.0 * (m.sxx + m.syy - 1.0 / 6.0));
    constexpr double kRadiusTol = 0.1;  // 8-bit quantization of the faint rim pixels (seen ≤ 0.03)
    EXPECT_NEAR(r_est, radius, kRadiusTol) << radius;
    EXPECT_NEAR(m.mx, 30, 0.01);
    EXPECT_NEAR(m.my, 30, 0.01);
    EXPECT_NEAR(m.sxx, m.syy, 0.02 * m.sxx) << "disc must be isotropic";
    // Support: nothing lit beyond R + half a pixel diagonal, the inner disc all lit.
    for (int y = 0; y < 61; ++y)
      for (int x = 0; x < 61; ++x) {
        const double d = std::hypot(x - 30.0, y - 30.0);
        const int v = out.data[(y * 61 + x) * 3];
        if (d > radius + std::sqrt(0.5)) {
          ASSERT_EQ(v, 0) << "radius " << radius << " lit at distance " << d;
        }
        if (d < radius - std::sqrt(0.5)) {
          ASSERT_GT(v, 0) << "radius " << radius << " dark at distance " << d;
        }
      }
  }
}

TEST(MotionBlur, LengthAndAngleMatchParameters) {
  for (double angle : {0.0, 30.0, 90.0, 135.0}) {
    constexpr double kLength = 20;
    EffectsParams p;
    p.motion_length_px = kLength;
    p.motion_angle_deg = angle;
    const Image8 out = ApplyEffects(Dot(61), nullptr, p, kSeed);
    const Moments m = LinearMoments(out);
    // Principal axis of the covariance = blur direction (image v down, angle towards +v).
    const double dir = 0.5 * std::atan2(2 * m.sxy, m.sxx - m.syy) * 180 / M_PI;
    double d_angle = std::fmod(dir - angle + 360 + 90, 180.0) - 90;  // modulo 180°
    constexpr double kAngleTolDeg = 1.0;
    EXPECT_NEAR(d_angle, 0, kAngleTolDeg) << angle;
    const double tr = m.sxx + m.syy;
    const double disc = std::sqrt(0.25 * (m.sxx - m.syy) * (m.sxx - m.syy) + m.sxy * m.sxy);
    const double var_along = 0.5 * tr + disc, var_across = 0.5 * tr - disc;
    // Uniform segment of length L: variance L²/12 (bilinear splat adds < 1/4 px²).
    const double length_est = std::sqrt(12 * var_along);
    constexpr double kLengthTol = 0.25;  // splat + quantization of the faint ends (seen ≤ 0.07)
    EXPECT_NEAR(length_est, kLength, kLengthTol) << angle;
    EXPECT_LT(std::sqrt(var_across), 0.6) << angle;
    EXPECT_NEAR(m.mx, 30, 0.05);
    EXPECT_NEAR(m.my, 30, 0.05);
  }
}

TEST(DefocusBlur, DepthModeBlursOnlyOutOfFocus) {
  EffectsParams p;
  p.defocus_mode = DefocusMode::kDepth;
  p.focus_distance_m = 5;
  p.aperture_diameter_m = 0.02;
  p.focal_length_px = 1000;
  // r = ½·D·f·|1/5 − 1/20| = ½ · 0.02 · 1000 · 0.15 = 1.5 px.
  EXPECT_NEAR(CircleOfConfusionRadiusPx(p, 20), 1.5, 1e-12);
  EXPECT_NEAR(CircleOfConfusionRadiusPx(p, 5), 0, 1e-12);
  EXPECT_NEAR(CircleOfConfusionRadiusPx(p, 0), 0.5 * 0.02 * 1000 * 0.2, 1e-12);  // no hit = ∞
  p.defocus_max_radius_px = 1.0;
  EXPECT_NEAR(CircleOfConfusionRadiusPx(p, 20), 1.0, 1e-12);
  p.defocus_max_radius_px = 16;
  p.aperture_diameter_m = 0.08;  // far half: r = 6 px
  // Left half in focus (5 m), right half at 20 m; a dot on each side.
  const int w = 120, h = 61;
  Image8 in = Flat(w, h, 0);
  for (int ch = 0; ch < 3; ++ch) {
    in.data[(30 * w + 30) * 3 + ch] = 255;
    in.data[(30 * w + 90) * 3 + ch] = 255;
  }
  std::vector<float> depth(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) depth[y * w + x] = x < w / 2 ? 5.0f : 20.0f;
  const Image8 out = ApplyEffects(in, &depth, p, kSeed);
  // In focus: the left half except within the blur radius of the boundary is untouched.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 2 - 7; ++x)
      for (int ch = 0; ch < 3; ++ch)
        ASSERT_EQ(out.data[(y * w + x) * 3 + ch], in.data[(y * w + x) * 3 + ch]) << x << "," << y;
  // Out of focus: the right dot spreads to the disc of the predicted radius.
  Image8 right = Flat(w / 2, h, 0);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w / 2; ++x)
      for (int ch = 0; ch < 3; ++ch)
        right.data[(y * (w / 2) + x) * 3 + ch] = out.data[(y * w + (x + w / 2)) * 3 + ch];
  const Moments m = LinearMoments(right);
  const double r_est = std::sqrt(2.0 * (m.sxx + m.syy - 1.0 / 6.0));
  EXPECT_NEAR(r_est, CircleOfConfusionRadiusPx(p, 20), 0.2);
  EXPECT_THROW(ApplyEffects(in, nullptr, p, kSeed), InputError);
}

// ----------------------------------- noise -------------------------------------------------

TEST(SensorNoise, StatisticsMatchModelOnFlatPatches) {
  constexpr double kFullWell = 5000, kReadDn = 4;
  for (double level : {0.02, 0.1, 0.3, 0.6, 0.9}) {
    LinearImage im{200, 200, 3, std::vector<float>(200 * 200 * 3, static_cast<float>(level))};
    AddSensorNoise(&im, kFullWell, kReadDn, DeriveSeed(kSeed, "noise"));
    const double n = im.data.size();
    double mean = 0, var = 0, within1 = 0;
    for (float v : im.data) mean += v;
    mean /= n;
    const double var_model = level / kFullWell + (kReadDn / 4095) * (kReadDn / 4095);
    for (float v : im.data) {
      var += (v - mean) * (v - mean);
      within1 += std::abs(v - level) <= std::sqrt(var_model);
    }
    var /= n - 1;
    // 6 standard errors: mean s.e. = σ/√n, variance s.e. ≈ σ²·√(2/n) (0.4 % here).
    EXPECT_NEAR(mean, level, 6 * std::sqrt(var_model / n)) << level;
    EXPECT_NEAR(var / var_model, 1.0, 6 * std::sqrt(2.0 / n)) << level;
    // Gaussian shape: P(|z| ≤ 1) = 0.6827 (s.e. 0.0013; table quantization shifts it < 0.002).
    EXPECT_NEAR(within1 / n, 0.6827, 0.01) << level;
  }
}

// A black level lifts black by b and keeps its noise: without it half the noise around black
// clips to 0 DN (the night frames' crushed blacks); with b = 2σ only ~2.3 % does. It adds no
// noise of its own, and a saturated pixel stays saturated.
TEST(SensorNoise, BlackLevelKeepsTheNoiseAroundBlack) {
  constexpr double kReadDn = 24, kBlackDn = 48;  // the scenario mapping: b = 2 σ_read
  const double sigma = kReadDn / 4095, b = kBlackDn / 4095;
  LinearImage dark{200, 200, 1, std::vector<float>(200 * 200, 0.0f)};
  LinearImage lifted = dark;
  AddSensorNoise(&dark, 0, kReadDn, DeriveSeed(kSeed, "noise"));
  AddSensorNoise(&lifted, 0, kReadDn, DeriveSeed(kSeed, "noise"), kBlackDn);
  auto stats = [](const LinearImage& im, double* mean, double* sd, double* zeros) {
    double s = 0, s2 = 0, z = 0;
    for (float v : im.data) s += v, s2 += double(v) * v, z += v == 0.0f;
    const double n = im.data.size();
    *mean = s / n;
    *sd = std::sqrt(s2 / n - *mean * *mean);
    *zeros = z / n;
  };
  double m0, sd0, z0, m1, sd1, z1;
  stats(dark, &m0, &sd0, &z0);
  stats(lifted, &m1, &sd1, &z1);
  EXPECT_NEAR(z0, 0.5, 0.02);     // half the draws are negative
  EXPECT_NEAR(z1, 0.023, 0.006);  // P(z < -2) = 0.0228 (table tails: close)
  EXPECT_NEAR(m1, b, 0.02 * b);   // the clipped tail shifts the mean by < 0.01 σ
  EXPECT_NEAR(sd1, sigma, 0.03 * sigma);  // the read noise is kept, none added
  EXPECT_LT(sd0, 0.7 * sigma);    // clipping at 0 removes most of it
  // Without noise the level is a pure offset; full scale stays full scale.
  LinearImage flat{4, 1, 1, {0.0f, 0.25f, 0.999f, 1.0f}};
  AddSensorNoise(&flat, 0, 0, kSeed, kBlackDn);
  EXPECT_FLOAT_EQ(flat.data[0], static_cast<float>(b));
  EXPECT_FLOAT_EQ(flat.data[1], 0.25f + static_cast<float>(b));
  EXPECT_EQ(flat.data[2], 1.0f);  // 0.999 + b clips
  EXPECT_EQ(flat.data[3], 1.0f);
  // Through the chain: black input reads about 2σ above 0 DN after sRGB encoding, not 0.
  EffectsParams p;
  p.read_noise_dn = kReadDn;
  p.black_level_dn = kBlackDn;
  const Image8 out = ApplyEffects(Flat(64, 64, 0), nullptr, p, kSeed);
  int zeros = 0;
  for (uint8_t v : out.data) zeros += v == 0;
  EXPECT_LT(zeros, 0.05 * out.data.size());
}

TEST(SensorNoise, ChainOutputMatchesModelThroughSrgbEncoding) {
  // Flat sRGB patches through the chain: the predicted 8-bit mean and variance integrate the
  // model N(x, σ²) through clipping, the sRGB curve and rounding.
  constexpr double kFullWell = 2000, kReadDn = 8;
  EffectsParams p;
  p.full_well_e = kFullWell;
  p.read_noise_dn = kReadDn;
  for (int level : {40, 110, 200}) {
    const Image8 out = ApplyEffects(Flat(256, 256, static_cast<uint8_t>(level)), nullptr, p, kSeed);
    double mean = 0, var = 0;
    for (uint8_t v : out.data) mean += v;
    mean /= out.data.size();
    for (uint8_t v : out.data) var += (v - mean) * (v - mean);
    var /= out.data.size() - 1;
    const double x = RefDecode(level / 255.0);
    const double sigma = std::sqrt(x / kFullWell + std::pow(kReadDn / 4095, 2));
    double pm = 0, pm2 = 0, pw = 0;
    for (int i = -4000; i <= 4000; ++i) {  // z in [-4, 4], step 0.001
      const double z = i / 1000.0, wz = std::exp(-0.5 * z * z);
      const double dn = std::round(255 * RefEncode(x + sigma * z));
      pm += wz * dn;
      pm2 += wz * dn * dn;
      pw += wz;
    }
    pm /= pw;
    const double pvar = pm2 / pw - pm * pm;
    constexpr double kMeanTolDn = 0.1;   // s.e. of the mean is ~0.01 DN
    constexpr double kVarRelTol = 0.05;  // s.e. ~0.5 %; table tails truncated at 3.5σ
    EXPECT_NEAR(mean, pm, kMeanTolDn) << level;
    EXPECT_NEAR(var / pvar, 1.0, kVarRelTol) << level << " predicted var " << pvar;
  }
}

// ----------------------------------- exposure / vignetting ---------------------------------

TEST(Exposure, PlusOneEvDoublesLinearValuesClipped) {
  for (double ev : {1.0, -1.0, 2.5}) {
    EffectsParams p;
    p.exposure_ev = ev;
    const Image8 out = ApplyEffects(Ramp(), nullptr, p, kSeed);
    for (int x = 0; x < 256; ++x) {
      const double want = 255 * RefEncode(std::pow(2.0, ev) * RefDecode(x / 255.0));
      ASSERT_LE(std::abs(out.data[x * 3] - want), 0.5 + 1e-9) << "ev " << ev << " level " << x;
    }
  }
  EffectsParams p;
  p.exposure_ev = 1;
  const Image8 out = ApplyEffects(Ramp(), nullptr, p, kSeed);
  EXPECT_EQ(out.data[255 * 3], 255);
  EXPECT_EQ(out.data[200 * 3], 255);  // 2 · 0.578 > 1: saturated
}

TEST(Exposure, BloomSpreadsAroundSaturatedPixelsOnly) {
  Image8 in = Flat(101, 101, 40);
  for (int y = 45; y < 56; ++y)
    for (int x = 45; x < 56; ++x)
      for (int ch = 0; ch < 3; ++ch) in.data[(y * 101 + x) * 3 + ch] = 250;
  EffectsParams p;
  p.exposure_ev = 2;
  const Image8 plain = ApplyEffects(in, nullptr, p, kSeed);
  p.bloom_strength = 1;
  p.bloom_radius_px = 6;
  const Image8 bloom = ApplyEffects(in, nullptr, p, kSeed);
  // Next to the saturated block it is brighter than without bloom; far away it is unchanged.
  EXPECT_GT(bloom.data[(50 * 101 + 60) * 3], plain.data[(50 * 101 + 60) * 3] + 5);
  EXPECT_EQ(bloom.data[(5 * 101 + 5) * 3], plain.data[(5 * 101 + 5) * 3]);
  EXPECT_EQ(bloom.data[(50 * 101 + 50) * 3], 255);
}

TEST(Vignetting, Cos4CornerFalloffMatches) {
  const int w = 640, h = 360;
  constexpr double kFocal = 500;
  EffectsParams p;
  p.vignetting_mode = VignettingMode::kCos4;
  p.focal_length_px = kFocal;
  const Image8 in = Flat(w, h, 230);
  const LinearImage out = SrgbToLinear(ApplyEffects(in, nullptr, p, kSeed));
  const double x0 = RefDecode(230 / 255.0);
  auto at = [&](int x, int y) { return out.data[(static_cast<size_t>(y) * w + x) * 3]; };
  const double rc = std::hypot(0.5 * (w - 1), 0.5 * (h - 1));
  const double cos4 = std::pow(std::cos(std::atan(rc / kFocal)), 4);
  constexpr double kRelTol = 0.015;  // half a DN of 8-bit sRGB at the corner level (≈0.6 %), ×2
  EXPECT_NEAR(at(0, 0) / x0, cos4, kRelTol);
  EXPECT_NEAR(at(w - 1, h - 1) / x0, cos4, kRelTol);
  EXPECT_NEAR(at(w / 2, h / 2) / x0, 1.0, kRelTol);
  // Half strength: halfway between no falloff and cos⁴.
  p.vignetting_strength = 0.5;
  const LinearImage half = SrgbToLinear(ApplyEffects(in, nullptr, p, kSeed));
  EXPECT_NEAR(half.data[0] / x0, 1 - 0.5 * (1 - cos4), kRelTol);
  // Polynomial: gain 1 + k1 ρ², ρ = r / half-diagonal.
  EffectsParams q;
  q.vignetting_mode = VignettingMode::kPolynomial;
  q.vignetting_k1 = -0.4;
  const LinearImage poly = SrgbToLinear(ApplyEffects(in, nullptr, q, kSeed));
  const double rho2 = rc * rc / (0.25 * (w * w + h * h));
  EXPECT_NEAR(poly.data[0] / x0, 1 - 0.4 * rho2, kRelTol);
}

// ----------------------------------- JPEG ---------------------------------------------------

TEST(Jpeg, LowerQualityLowersPsnrMonotonically) {
  const Image8 in = Textured(256, 192);
  double last = 0;
  for (int q : {5, 20, 40, 60, 80, 95, 100}) {
    EffectsParams p;
    p.jpeg_quality = q;
    const double psnr = Psnr(in, ApplyEffects(in, nullptr, p, kSeed));
    EXPECT_GT(psnr, last) << "quality " << q;
    last = psnr;
  }
  EXPECT_GT(last, 40) << "quality 100 should be near-lossless";
  // Grey images work too.
  EffectsParams p;
  p.jpeg_quality = 50;
  const Image8 grey = Flat(64, 48, 90, 1);
  EXPECT_EQ(ApplyEffects(grey, nullptr, p, kSeed).channels, 1);
}

// ----------------------------------- determinism --------------------------------------------

EffectsParams FullChain() {
  EffectsParams p;
  p.defocus_mode = DefocusMode::kUniform;
  p.defocus_radius_px = 2.5;
  p.motion_length_px = 6;
  p.motion_angle_deg = 20;
  p.exposure_ev = 0.7;
  p.bloom_strength = 0.5;
  p.bloom_radius_px = 6;
  p.full_well_e = 3000;
  p.read_noise_dn = 6;
  p.vignetting_mode = VignettingMode::kCos4;
  p.focal_length_px = 900;
  p.vignetting_strength = 0.6;
  p.bias = 0.45;
  p.gain = 0.4;
  p.jpeg_quality = 85;
  return p;
}

TEST(Determinism, SameSeedSameBytesDifferentSeedDifferentNoise) {
  const Image8 in = Textured(320, 200);
  const EffectsParams p = FullChain();
  const Image8 a = ApplyEffects(in, nullptr, p, kSeed);
  const Image8 b = ApplyEffects(in, nullptr, p, kSeed);
  const Image8 c = ApplyEffects(in, nullptr, p, kSeed + 1);
  EXPECT_EQ(a.data, b.data);
  EXPECT_NE(a.data, c.data);
  size_t differing = 0;
  for (size_t i = 0; i < a.data.size(); ++i) differing += a.data[i] != c.data[i];
  EXPECT_GT(differing, a.data.size() / 4) << "a new seed must redraw the noise everywhere";
}

TEST(Determinism, ThreadCountAndTimingModeDoNotChangeBytes) {
  const Image8 in = Textured(333, 211);
  const EffectsParams p = FullChain();
  const Image8 one = ApplyEffects(in, nullptr, p, kSeed, nullptr, 1);
  const Image8 two = ApplyEffects(in, nullptr, p, kSeed, nullptr, 2);
  EffectsTimings t;
  const Image8 timed = ApplyEffects(in, nullptr, p, kSeed, &t, 2);
  EXPECT_EQ(one.data, two.data);
  EXPECT_EQ(one.data, timed.data);
  EXPECT_GT(t.total_ms, 0);
  EXPECT_GT(t.noise_ms, 0);
  EXPECT_GT(t.jpeg_ms, 0);
}

// Grey frames, polynomial vignetting and a width that is not a multiple of the bloom grid step
// take the other branches of the fused row passes (c == 1, the narrow last bloom cell).
TEST(Determinism, GreyPolynomialBloomSameBytesFusedOrTimed) {
  const Image8 rgb = Textured(331, 97);
  Image8 in{rgb.width, rgb.height, 1, std::vector<uint8_t>(static_cast<size_t>(331) * 97)};
  for (size_t i = 0; i < in.data.size(); ++i) in.data[i] = rgb.data[i * 3 + 2];
  EffectsParams p = FullChain();
  p.vignetting_mode = VignettingMode::kPolynomial;
  p.vignetting_k1 = -0.3;
  p.vignetting_k2 = 0.1;
  p.exposure_ev = 1.2;  // plenty of pixels above full scale, so the halo is not empty
  p.bloom_radius_px = 8;  // bloom grid step 4: 331 = 82·4 + 3
  const Image8 one = ApplyEffects(in, nullptr, p, kSeed, nullptr, 1);
  const Image8 two = ApplyEffects(in, nullptr, p, kSeed, nullptr, 2);
  EffectsTimings t;
  const Image8 timed = ApplyEffects(in, nullptr, p, kSeed, &t, 2);
  ASSERT_EQ(one.channels, 1);
  EXPECT_EQ(one.data, two.data);
  EXPECT_EQ(one.data, timed.data);
  EXPECT_NE(one.data, in.data);
}

// The fused chain filters band by band (decode, defocus, motion, vignetting, exposure, bloom box
// average per band of rows, the filters reading margin rows); the timed path runs each effect
// over the whole frame. Both, at any thread count, must give the same bytes. The cases cover
// many bands and a single band (height <= 64), kernels long enough that OpenCV would switch to
// its DFT filter on a whole frame (1x153 motion), a tall motion kernel, a bloom grid step of 3
// with height and width not multiples of it, and a saturated spot far from most rows (rows
// whose halo is exactly zero are only clipped).
TEST(Determinism, BandPassSameBytesAsWholeFramePassesAnyThreadCount) {
  struct Case {
    const char* name;
    int w, h;
    void (*set)(EffectsParams*);
  };
  const std::vector<Case> cases = {
      {"full chain", 400, 300, [](EffectsParams*) {}},
      {"single band", 200, 50, [](EffectsParams*) {}},
      {"long horizontal motion", 333, 211,
       [](EffectsParams* p) { p->motion_length_px = 150; p->motion_angle_deg = 0; }},
      {"tall motion, big disc", 256, 190,
       [](EffectsParams* p) {
         p->motion_length_px = 30; p->motion_angle_deg = 80; p->defocus_radius_px = 6;
       }},
      {"no defocus, grid step 3", 301, 199,
       [](EffectsParams* p) {
         p->defocus_mode = DefocusMode::kOff; p->bloom_radius_px = 6; p->exposure_ev = 1.5;
       }},
      {"no filters", 320, 150,
       [](EffectsParams* p) { p->defocus_mode = DefocusMode::kOff; p->motion_length_px = 0; }},
  };
  for (const Case& k : cases) {
    Image8 in = Textured(k.w, k.h);
    EffectsParams p = FullChain();
    k.set(&p);
    const Image8 one = ApplyEffects(in, nullptr, p, kSeed, nullptr, 1);
    const Image8 two = ApplyEffects(in, nullptr, p, kSeed, nullptr, 2);
    const Image8 three = ApplyEffects(in, nullptr, p, kSeed, nullptr, 3);
    EffectsTimings t;
    const Image8 timed = ApplyEffects(in, nullptr, p, kSeed, &t, 2);
    EXPECT_EQ(one.data, two.data) << k.name;
    EXPECT_EQ(one.data, three.data) << k.name;
    EXPECT_EQ(one.data, timed.data) << k.name;
    EXPECT_NE(one.data, in.data) << k.name;
  }
  // A saturated spot in a dark frame: the halo exists near it only.
  Image8 spot = Flat(300, 280, 30);
  for (int y = 40; y < 52; ++y)
    for (int x = 100; x < 112; ++x)
      for (int ch = 0; ch < 3; ++ch) spot.data[(y * 300 + x) * 3 + ch] = 250;
  EffectsParams p = FullChain();
  p.exposure_ev = 2;
  p.bloom_strength = 2;
  p.jpeg_quality = 0;
  const Image8 fused = ApplyEffects(spot, nullptr, p, kSeed, nullptr, 2);
  EffectsTimings t;
  const Image8 timed = ApplyEffects(spot, nullptr, p, kSeed, &t, 1);
  EXPECT_EQ(fused.data, timed.data);
  EffectsParams no_bloom = p;
  no_bloom.bloom_strength = 0;
  const Image8 plain = ApplyEffects(spot, nullptr, no_bloom, kSeed, nullptr, 2);
  EXPECT_GT(fused.data[(46 * 300 + 118) * 3], plain.data[(46 * 300 + 118) * 3] + 5)
      << "bloom must brighten next to the spot";
  EXPECT_EQ(fused.data[(250 * 300 + 20) * 3], plain.data[(250 * 300 + 20) * 3])
      << "far from the spot there is no halo";
}

// Forces the SSE2/scalar kernels for its lifetime (restored even when an expectation fails).
class NoAvx2Scope {
 public:
  NoAvx2Scope() { SetEffectsAvx2Enabled(false); }
  ~NoAvx2Scope() { SetEffectsAvx2Enabled(true); }
};

// Same seed => same bytes on any CPU: the AVX2 row kernels chosen at run time must give the
// bytes of the SSE2/scalar ones (odd row lengths exercise their tails).
TEST(Determinism, Avx2AndSse2KernelsSameBytes) {
  if (!SetEffectsAvx2Enabled(true)) GTEST_SKIP() << "CPU without AVX2: one kernel set only";
  const Image8 rgb = Textured(333, 211);
  Image8 grey{rgb.width, rgb.height, 1, {}};
  for (size_t i = 0; i < rgb.data.size(); i += 3) grey.data.push_back(rgb.data[i + 1]);
  struct Case {
    const char* name;
    const Image8* in;
    void (*set)(EffectsParams*);
  };
  const std::vector<Case> cases = {
      {"full chain, no JPEG", &rgb, [](EffectsParams* p) { p->jpeg_quality = 0; }},
      {"full chain", &rgb, [](EffectsParams*) {}},
      {"offset vignetting, strong bloom", &rgb,
       [](EffectsParams* p) {
         p->jpeg_quality = 0; p->vignetting_cx_px = 40.5; p->vignetting_cy_px = 150;
         p->vignetting_strength = 1; p->exposure_ev = 1.5; p->bloom_strength = 2;
       }},
      {"bloom on the image grid", &rgb,
       [](EffectsParams* p) { p->jpeg_quality = 0; p->bloom_radius_px = 1; p->exposure_ev = 1.5; }},
      {"grey", &grey, [](EffectsParams* p) { p->jpeg_quality = 0; p->exposure_ev = 1.2; }},
      {"noise and encode only", &rgb,
       [](EffectsParams* p) {
         *p = EffectsParams();
         p->full_well_e = 200; p->read_noise_dn = 30;
       }},
      {"black level, noise and encode", &rgb,
       [](EffectsParams* p) {
         *p = EffectsParams();
         p->full_well_e = 200; p->read_noise_dn = 30; p->black_level_dn = 60;
       }},
  };
  for (const Case& k : cases) {
    EffectsParams p = FullChain();
    k.set(&p);
    for (bool timed : {false, true}) {
      EffectsTimings t;
      const Image8 avx2 = ApplyEffects(*k.in, nullptr, p, kSeed, timed ? &t : nullptr, 2);
      Image8 sse2;
      {
        NoAvx2Scope scope;
        sse2 = ApplyEffects(*k.in, nullptr, p, kSeed, timed ? &t : nullptr, 2);
      }
      EXPECT_EQ(avx2.data, sse2.data) << k.name << (timed ? " (timed)" : "");
      EXPECT_NE(avx2.data, k.in->data) << k.name;
    }
  }
  LinearImage a{101, 7, 3, std::vector<float>(101 * 7 * 3)};
  for (size_t i = 0; i < a.data.size(); ++i) a.data[i] = static_cast<float>(i % 97) / 90.0f - 0.02f;
  LinearImage b = a;
  AddSensorNoise(&a, 500, 20, kSeed, 40);
  {
    NoAvx2Scope scope;
    AddSensorNoise(&b, 500, 20, kSeed, 40);
  }
  EXPECT_EQ(a.data, b.data);
}

// The noise of row v comes from sim/rng.h's stream DeriveSeed(noise_seed, v), five 12-bit
// draws per NextU64 (low bits first), as effects.h documents: on a flat patch the noisy value
// orders exactly as the draw does (the quantile table is increasing).
TEST(SensorNoise, DrawsComeFromSimRngRowStreams) {
  constexpr int kW = 67, kC = 3, kH = 3, kN = kW * kC;  // 201 values: not a multiple of 5
  LinearImage im{kW, kH, kC, std::vector<float>(kN * kH, 0.5f)};
  const uint64_t noise_seed = DeriveSeed(kSeed, "noise");
  AddSensorNoise(&im, 1e4, 0, noise_seed);
  for (int v = 0; v < kH; ++v) {
    Rng rng(DeriveSeed(noise_seed, static_cast<uint64_t>(v)));
    std::vector<std::pair<int, float>> draws(kN);  // (12-bit draw, noisy value)
    uint64_t bits = 0;
    for (int i = 0; i < kN; ++i, bits >>= 12) {
      if (i % 5 == 0) bits = rng.NextU64();
      draws[i] = {static_cast<int>(bits & 4095), im.data[static_cast<size_t>(v) * kN + i]};
    }
    std::sort(draws.begin(), draws.end());
    for (int i = 1; i < kN; ++i) {
      if (draws[i].first == draws[i - 1].first)
        EXPECT_EQ(draws[i].second, draws[i - 1].second) << "row " << v;
      else
        EXPECT_LT(draws[i - 1].second, draws[i].second) << "row " << v << " draw " << draws[i].first;
    }
    EXPECT_LT(draws.front().second, 0.5f);
    EXPECT_GT(draws.back().second, 0.5f);
  }
}

// ApplyEffectsInto gives ApplyEffects' bytes whatever `out` held, reusing a buffer of the right
// size (a video loop allocates it once) and handling out == &image.
TEST(EffectsChain, ApplyEffectsIntoSameBytesAndReusesBuffer) {
  const Image8 in = Textured(320, 200);
  EffectsParams jpeg_only, bias_only, off;
  jpeg_only.jpeg_quality = 80;
  bias_only.bias = 0.6;
  for (const EffectsParams& p : {FullChain(), jpeg_only, bias_only, off}) {
    const Image8 ref = ApplyEffects(in, nullptr, p, kSeed);
    Image8 out = Flat(320, 200, 77);  // right size, stale contents
    const uint8_t* buffer = out.data.data();
    ApplyEffectsInto(in, nullptr, p, kSeed, &out);
    EXPECT_EQ(out.data, ref.data);
    EXPECT_EQ(out.data.data(), buffer) << "a buffer of the right size is reused";
    EXPECT_EQ(out.width, 320);
    EXPECT_EQ(out.height, 200);
    EXPECT_EQ(out.channels, 3);
    Image8 small = Flat(10, 10, 5, 1);  // wrong size and channel count
    ApplyEffectsInto(in, nullptr, p, kSeed, &small);
    EXPECT_EQ(small.data, ref.data);
    EXPECT_EQ(small.channels, 3);
    Image8 self = in;
    ApplyEffectsInto(self, nullptr, p, kSeed, &self);
    EXPECT_EQ(self.data, ref.data);
  }
  Image8 out;
  EXPECT_THROW(ApplyEffectsInto(in, nullptr, FullChain(), kSeed, nullptr), InputError);
  EffectsParams bad;
  bad.jpeg_quality = 150;
  EXPECT_THROW(ApplyEffectsInto(in, nullptr, bad, kSeed, &out), InputError);
}

// The chain codes JPEG with libjpeg directly (not through OpenCV's BGR round trip); it must give
// the bytes of cv::imencode / cv::imdecode with the same settings.
TEST(Jpeg, DirectCodecSameBytesAsOpenCv) {
  for (int c : {3, 1}) {
    for (const auto& size : std::vector<std::pair<int, int>>{{256, 192}, {97, 61}, {331, 150}}) {
      const Image8 rgb = Textured(size.first, size.second);
      Image8 in = rgb;
      if (c == 1) {
        in = Flat(size.first, size.second, 0, 1);
        for (size_t i = 0; i < in.data.size(); ++i) in.data[i] = rgb.data[i * 3 + 1];
      }
      for (int q : {5, 50, 90, 100}) {
        const Image8 direct = JpegRoundTrip(in, q, JpegCodec::kAuto);
        const Image8 opencv = JpegRoundTrip(in, q, JpegCodec::kOpenCv);
        ASSERT_EQ(direct.channels, c);
        EXPECT_EQ(direct.data, opencv.data) << "channels " << c << " size " << size.first << "x"
                                            << size.second << " quality " << q;
        EXPECT_NE(direct.data, in.data);
      }
    }
  }
  // The chain's step 7 is this round trip.
  const Image8 in = Textured(200, 130);
  EffectsParams p;
  p.jpeg_quality = 70;
  EXPECT_EQ(ApplyEffects(in, nullptr, p, kSeed).data,
            JpegRoundTrip(in, 70, JpegCodec::kOpenCv).data);
  try {
    JpegRoundTrip(in, 0);
    ADD_FAILURE() << "no throw for quality 0";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("quality = 0 is invalid: valid range is 1..100"),
              std::string::npos)
        << e.what();
  }
}

// ----------------------------------- invalid parameters ------------------------------------

TEST(EffectsParams, InvalidFieldsGiveSpecificMessages) {
  struct Case {
    void (*set)(EffectsParams*);
    std::string want;
  };
  const std::vector<Case> cases = {
      {[](EffectsParams* p) { p->jpeg_quality = 150; }, "jpeg_quality = 150 is invalid: valid range is 1..100 (0 = off)"},
      {[](EffectsParams* p) { p->jpeg_quality = -1; }, "jpeg_quality = -1 is invalid"},
      {[](EffectsParams* p) { p->bias = 1.5; }, "bias = 1.5 is invalid: valid range is (0, 1), 0.5 = off"},
      {[](EffectsParams* p) { p->gain = 0; }, "gain = 0 is invalid: valid range is (0, 1)"},
      {[](EffectsParams* p) { p->motion_length_px = -3; }, "motion_length_px = -3 is invalid: valid range is [0, 200] px"},
      {[](EffectsParams* p) { p->exposure_ev = 12; }, "exposure_ev = 12 is invalid: valid range is [-10, 10] EV"},
      {[](EffectsParams* p) { p->exposure_ev = NAN; }, "exposure_ev = nan is invalid"},
      {[](EffectsParams* p) { p->full_well_e = 0.5; }, "full_well_e = 0.5 is invalid: valid range is [1, 1e7] electrons"},
      {[](EffectsParams* p) { p->read_noise_dn = -1; }, "read_noise_dn = -1 is invalid: valid range is [0, 4095] DN"},
      {[](EffectsParams* p) { p->black_level_dn = 5000; }, "black_level_dn = 5000 is invalid: valid range is [0, 4095] DN"},
      {[](EffectsParams* p) { p->bloom_strength = 1; p->bloom_radius_px = 0; }, "bloom_radius_px = 0 is invalid"},
      {[](EffectsParams* p) { p->defocus_mode = DefocusMode::kUniform; }, "defocus_radius_px = 0 is invalid: valid range is (0, 100] px"},
      {[](EffectsParams* p) { p->defocus_mode = DefocusMode::kDepth; p->focus_distance_m = 3; p->aperture_diameter_m = 0.01; }, "focal_length_px = 0 is invalid"},
      {[](EffectsParams* p) { p->defocus_mode = DefocusMode::kDepth; p->focus_distance_m = -2; }, "focus_distance_m = -2 is invalid"},
      {[](EffectsParams* p) { p->vignetting_mode = VignettingMode::kCos4; p->focal_length_px = 800; p->vignetting_strength = 2; }, "vignetting_strength = 2 is invalid: valid range is [0, 1]"},
      {[](EffectsParams* p) { p->vignetting_mode = VignettingMode::kPolynomial; p->vignetting_k2 = 11; }, "vignetting_k2 = 11 is invalid: valid range is [-10, 10]"},
  };
  for (const Case& c : cases) {
    EffectsParams p;
    c.set(&p);
    std::string err;
    EXPECT_FALSE(p.IsValid(&err)) << c.want;
    EXPECT_NE(err.find(c.want), std::string::npos) << "got: " << err << "\nwant: " << c.want;
    try {
      ApplyEffects(Flat(8, 8, 100), nullptr, p, kSeed);
      ADD_FAILURE() << "no throw for " << c.want;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(c.want), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(EffectsParams().IsValid(nullptr));  // null error pointer is allowed
  Image8 bad = Flat(8, 8, 0);
  bad.data.pop_back();
  EXPECT_THROW(ApplyEffects(bad, nullptr, EffectsParams(), kSeed), InputError);
}

}  // namespace
}  // namespace preflight
