// Tests of the camera's metering auto-exposure (render/auto_exposure.h; issue 23).
#include "render/auto_exposure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "render/effects.h"
#include "sim/error.h"

namespace preflight {
namespace {

// sRGB encode of a linear value, written out here (not the implementation's table).
uint8_t Encode(double l) {
  const double s = l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::lround(255.0 * std::min(std::max(s, 0.0), 1.0)));
}
double Decode(uint8_t v) {
  const double s = v / 255.0;
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

Image8 Flat(int w, int h, uint8_t v, int channels = 3) {
  return Image8{w, h, channels, std::vector<uint8_t>(static_cast<size_t>(w) * h * channels, v)};
}

// A frame whose centre third (in both axes) is `inner`, the rest `outer`.
Image8 CentreBox(int w, int h, uint8_t inner, uint8_t outer) {
  Image8 im = Flat(w, h, outer);
  for (int y = h / 3; y < 2 * h / 3; ++y)
    for (int x = w / 3; x < 2 * w / 3; ++x)
      for (int c = 0; c < 3; ++c) im.data[(static_cast<size_t>(y) * w + x) * 3 + c] = inner;
  return im;
}

AutoExposureParams On(double tolerance_ev = 0.5) {
  AutoExposureParams a;
  a.enabled = true;
  a.tolerance_ev = tolerance_ev;
  return a;
}

TEST(AutoExposure, AUniformFrameMetersItsOwnLuminance) {
  const uint8_t v = Encode(0.18);
  const AutoExposureReading r = MeterExposure(Flat(320, 180, v), EffectsParams{}, On());
  EXPECT_NEAR(r.meter, Decode(v), 1e-12);
  EXPECT_NEAR(r.error_ev, std::log2(0.18 / Decode(v)), 1e-9);
  EXPECT_EQ(r.correction_ev, 0.0);  // inside the band
  EXPECT_EQ(r.clipped_fraction, 0.0);
}

TEST(AutoExposure, TheSettledLoopStopsAtTheEdgeOfItsBand) {
  // Two stops under: the loop brightens until it is 0.5 EV under the target.
  const uint8_t v = Encode(0.045);
  const double err = std::log2(0.18 / Decode(v));
  ASSERT_NEAR(err, 2.0, 0.02);
  EXPECT_NEAR(MeterExposure(Flat(320, 180, v), EffectsParams{}, On(0.5)).correction_ev, err - 0.5, 1e-9);
  EXPECT_NEAR(MeterExposure(Flat(320, 180, v), EffectsParams{}, On(0.0)).correction_ev, err, 1e-9);
  // Two stops over (the band is symmetric).
  const uint8_t b = Encode(0.72);
  const double errb = std::log2(0.18 / Decode(b));
  ASSERT_NEAR(errb, -2.0, 0.02);
  EXPECT_NEAR(MeterExposure(Flat(320, 180, b), EffectsParams{}, On(0.5)).correction_ev, errb + 0.5, 1e-9);
}

TEST(AutoExposure, TheShiftIsBoundedByTheCameraRange) {
  AutoExposureParams a = On(0.0);
  a.max_correction_ev = 1.5;
  EXPECT_DOUBLE_EQ(MeterExposure(Flat(64, 64, 3), EffectsParams{}, a).correction_ev, 1.5);
  EXPECT_DOUBLE_EQ(MeterExposure(Flat(64, 64, 255), EffectsParams{}, a).correction_ev, -1.5);
}

TEST(AutoExposure, DisabledReportsTheMeterButDoesNotShift) {
  AutoExposureParams a = On(0.0);
  a.enabled = false;
  const AutoExposureReading r = MeterExposure(Flat(64, 64, 20), EffectsParams{}, a);
  EXPECT_FALSE(r.enabled);
  EXPECT_GT(r.error_ev, 2.0);
  EXPECT_EQ(r.correction_ev, 0.0);
}

TEST(AutoExposure, TheCentreWeighsMoreThanTheBorder) {
  // A dark subject in front of a bright background (the backlit tyre's layout).
  const Image8 im = CentreBox(384, 216, Encode(0.02), Encode(0.6));
  const double inner = Decode(Encode(0.02)), outer = Decode(Encode(0.6));
  AutoExposureParams plain = On();
  plain.centre_weight = 0;
  const double avg = MeterExposure(im, EffectsParams{}, plain).meter;
  EXPECT_NEAR(avg, (inner + 8 * outer) / 9, 0.01);  // the box is 1/9 of the frame
  const double centre = MeterExposure(im, EffectsParams{}, On()).meter;
  EXPECT_LT(centre, avg - 0.05);
  EXPECT_GT(centre, inner);
}

TEST(AutoExposure, TheMeterSeesTheVignettedLightAndClipsAtFullScale) {
  EffectsParams chain;
  chain.vignetting_mode = VignettingMode::kPolynomial;
  chain.vignetting_k1 = -0.5;
  const Image8 grey = Flat(320, 180, Encode(0.18));
  EXPECT_LT(MeterExposure(grey, chain, On()).meter, MeterExposure(grey, EffectsParams{}, On()).meter);
  const AutoExposureReading sat = MeterExposure(Flat(320, 180, 255), EffectsParams{}, On());
  EXPECT_DOUBLE_EQ(sat.clipped_fraction, 1.0);
  EXPECT_NEAR(sat.meter, 1.0, 1e-12);  // a saturated sensor cannot read above full scale
}

TEST(AutoExposure, TheMeterSeesTheVeilingGlare) {
  EffectsParams chain;
  chain.veil_rgb[0] = chain.veil_rgb[1] = chain.veil_rgb[2] = 0.1;
  const Image8 dark = Flat(320, 180, Encode(0.02));
  EXPECT_NEAR(MeterExposure(dark, chain, On()).meter, Decode(Encode(0.02)) + 0.1, 1e-9);
}

TEST(AutoExposure, VeilingGlareLiftsTheBlacksBeforeTheExposureShift) {
  // The chain adds the veil to the irradiance, then scales by the EV shift: black with a veil
  // of 0.05 at +1 EV reads 0.1.
  EffectsParams chain;
  chain.veil_rgb[0] = chain.veil_rgb[1] = chain.veil_rgb[2] = 0.05;
  chain.exposure_ev = 1;
  const Image8 out = ApplyEffects(Flat(64, 32, 0), nullptr, chain, 1);
  for (uint8_t v : out.data) ASSERT_EQ(v, Encode(0.1));
  EffectsParams bad;
  bad.veil_rgb[1] = -0.1;
  std::string err;
  EXPECT_FALSE(bad.IsValid(&err));
  EXPECT_NE(err.find("veil_rgb[1]"), std::string::npos) << err;
}

TEST(AutoExposure, GreyImagesMeterLikeTheirRgbTwin) {
  const AutoExposureReading g = MeterExposure(Flat(100, 60, 90, 1), EffectsParams{}, On());
  const AutoExposureReading c = MeterExposure(Flat(100, 60, 90, 3), EffectsParams{}, On());
  EXPECT_NEAR(g.meter, c.meter, 1e-12);
}

TEST(AutoExposure, BadParametersAndImagesAreInputErrors) {
  AutoExposureParams a = On();
  a.target = 1.5;
  EXPECT_THROW(MeterExposure(Flat(8, 8, 1), EffectsParams{}, a), InputError);
  a = On();
  a.tolerance_ev = -1;
  EXPECT_THROW(MeterExposure(Flat(8, 8, 1), EffectsParams{}, a), InputError);
  Image8 bad = Flat(8, 8, 1);
  bad.data.pop_back();
  EXPECT_THROW(MeterExposure(bad, EffectsParams{}, On()), InputError);
}

}  // namespace
}  // namespace preflight
