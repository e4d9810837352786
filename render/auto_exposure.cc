#include "render/auto_exposure.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "render/effects.h"
#include "sim/error.h"

namespace preflight {

namespace {

bool Bad(std::string* error, const char* field, double value, const char* valid) {
  if (error) {
    std::ostringstream s;
    s << field << " = " << value << " is invalid: valid range is " << valid;
    *error = s.str();
  }
  return false;
}

bool In(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

// sRGB8 -> linear (IEC 61966-2-1), as the chain decodes.
const std::array<double, 256>& Decode() {
  static const std::array<double, 256> t = [] {
    std::array<double, 256> d{};
    for (int i = 0; i < 256; ++i) {
      const double s = i / 255.0;
      d[i] = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
    }
    return d;
  }();
  return t;
}

// The chain's vignetting gain at pixel (x, y) (render/effects.cc, step 3).
double VignettingGain(const EffectsParams& p, int w, int h, double x, double y) {
  const double cx = p.vignetting_cx_px >= 0 ? p.vignetting_cx_px : 0.5 * (w - 1);
  const double cy = p.vignetting_cy_px >= 0 ? p.vignetting_cy_px : 0.5 * (h - 1);
  const double dx = x - cx, dy = y - cy;
  switch (p.vignetting_mode) {
    case VignettingMode::kOff: return 1.0;
    case VignettingMode::kCos4: {
      const double f2 = p.focal_length_px * p.focal_length_px;
      const double c = f2 / (f2 + dx * dx + dy * dy);
      return 1.0 - p.vignetting_strength * (1.0 - c * c);
    }
    case VignettingMode::kPolynomial: {
      const double rho2 = (dx * dx + dy * dy) / (0.25 * (double(w) * w + double(h) * h));
      return std::max(0.0, 1.0 + rho2 * (p.vignetting_k1 + rho2 * (p.vignetting_k2 + rho2 * p.vignetting_k3)));
    }
  }
  return 1.0;
}

}  // namespace

bool AutoExposureParams::IsValid(std::string* error) const {
  if (!(target > 0 && target < 1)) return Bad(error, "target", target, "(0, 1) linear luminance");
  if (!In(tolerance_ev, 0, 4)) return Bad(error, "tolerance_ev", tolerance_ev, "[0, 4] EV");
  if (!In(max_correction_ev, 0, 10)) return Bad(error, "max_correction_ev", max_correction_ev, "[0, 10] EV");
  if (!In(centre_weight, 0, 1)) return Bad(error, "centre_weight", centre_weight, "[0, 1]");
  if (!(centre_sigma > 0 && centre_sigma <= 10)) return Bad(error, "centre_sigma", centre_sigma, "(0, 10]");
  return true;
}

AutoExposureReading MeterExposure(const Image8& image, const EffectsParams& chain, const AutoExposureParams& params) {
  std::string err;
  if (!params.IsValid(&err)) throw InputError("auto exposure: " + err);
  if (!image.IsWellFormed()) throw InputError("auto exposure: the image is not well formed");
  const int w = image.width, h = image.height, c = image.channels;
  // ~128 samples across the short side (every 8 px at 1080p): the meter is a low-resolution
  // zone grid on a real camera too; cell centres, so the grid is symmetric about the centre.
  const int step = std::max(1, std::min(w, h) / 128);
  const double hw = 0.5 * w, hh = 0.5 * h, inv2s2 = 0.5 / (params.centre_sigma * params.centre_sigma);
  const std::array<double, 256>& lut = Decode();
  double sw = 0, sy = 0, sclip = 0;
  for (int y = step / 2; y < h; y += step) {
    const double ry = (y + 0.5 - hh) / hh;
    for (int x = step / 2; x < w; x += step) {
      const double rx = (x + 0.5 - hw) / hw;
      const double wt = (1.0 - params.centre_weight) + params.centre_weight * std::exp(-(rx * rx + ry * ry) * inv2s2);
      const uint8_t* px = image.data.data() + (static_cast<size_t>(y) * w + x) * c;
      const double g = VignettingGain(chain, w, h, x, y);
      // The light on the sensor: the vignetted image plus the veiling glare, each channel
      // clipped at full scale (as the sensor reads it).
      double ch[3];
      bool clipped = false;
      for (int k = 0; k < c; ++k) {
        const double v = px[k] == 255 ? 1.0 : lut[px[k]] * g + chain.veil_rgb[k];
        clipped = clipped || px[k] == 255 || v >= 1.0;
        ch[k] = std::min(v, 1.0);
      }
      const double Y = c == 3 ? 0.2126 * ch[0] + 0.7152 * ch[1] + 0.0722 * ch[2] : ch[0];
      sw += wt;
      sy += wt * Y;
      if (clipped) sclip += wt;
    }
  }
  AutoExposureReading r;
  r.enabled = params.enabled;
  r.meter = sy / sw;
  r.clipped_fraction = sclip / sw;
  r.error_ev = std::log2(params.target / std::max(r.meter, 1e-6));
  if (params.enabled) {
    const double excess = std::max(std::abs(r.error_ev) - params.tolerance_ev, 0.0);
    r.correction_ev = std::clamp(std::copysign(excess, r.error_ev), -params.max_correction_ev, params.max_correction_ev);
    if (r.correction_ev == 0) r.correction_ev = 0;  // no -0 in the records
  }
  return r;
}

}  // namespace preflight
