// The harness mapping ResolvedWorld -> generator / renderer inputs (scenarios/world.h).
#include "scenarios/world.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "sim/error.h"
#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Linear-RGB tint of a black body at `kelvin`, normalized to a maximum channel of 1. Tanner
// Helland's fit of the CIE black-body locus in sRGB (1000–40000 K), decoded to linear light.
Eigen::Vector3d ColorTemperatureRgb(double kelvin) {
  const double t = std::clamp(kelvin, 1000.0, 40000.0) / 100.0;
  double r, g, b;
  if (t <= 66) {
    r = 255;
    g = 99.4708025861 * std::log(t) - 161.1195681661;
  } else {
    r = 329.698727446 * std::pow(t - 60, -0.1332047592);
    g = 288.1221695283 * std::pow(t - 60, -0.0755148492);
  }
  if (t >= 66)
    b = 255;
  else if (t <= 19)
    b = 0;
  else
    b = 138.5177312231 * std::log(t - 10) - 305.0447927307;
  auto lin = [](double v) {
    const double c = std::clamp(v, 0.0, 255.0) / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  };
  Eigen::Vector3d rgb(lin(r), lin(g), lin(b));
  const double m = rgb.maxCoeff();
  return m > 0 ? Eigen::Vector3d(rgb / m) : Eigen::Vector3d(1, 1, 1);
}

// Maps an EffectsParams field name (as IsValid names it) back to the scenario key it came from.
std::string ScenarioKeyOf(const std::string& field) {
  static const std::pair<const char*, const char*> kMap[] = {
      {"defocus_radius_px", "camera.defocus_blur_px"},
      {"motion_length_px", "camera.motion_blur_px"},
      {"motion_angle_deg", "camera.motion_blur_angle_deg"},
      {"exposure_ev", "camera.exposure_ev (with camera.saturation_level)"},
      {"full_well_e", "camera.noise.shot_scale"},
      {"read_noise_dn", "camera.noise.read_sigma_dn"},
      {"vignetting_k1", "camera.vignetting"},
      {"bias", "camera.bias"},
      {"gain", "camera.gain"},
      {"jpeg_quality", "camera.jpeg_quality"},
  };
  for (const auto& [f, k] : kMap)
    if (field == f) return k;
  return "camera";
}

}  // namespace

A320Params WorldA320Params(const ResolvedWorld& world) {
  if (world.aircraft.model != "a320")
    throw InputError("aircraft.model: '" + world.aircraft.model +
                     "' is not supported by the render harness yet (valid: a320)");
  A320Params p;
  p.height_offset = world.aircraft.height_offset_m;
  p.tessellation = static_cast<int>(world.aircraft.tessellation);
  std::string err;
  if (!p.IsValid(&err)) throw InputError("aircraft: " + err);
  return p;
}

Catalog WorldBelievedCatalog(const ResolvedWorld& world, uint64_t seed) {
  A320Params p = WorldA320Params(world);
  p.height_offset = world.aircraft.prior.assumed_height_offset_m;
  Catalog c = BuildA320Catalog(p);
  const double sigma = world.aircraft.prior.catalog_sigma_m;
  if (sigma > 0)
    for (CatalogItem& it : c.items) {
      Rng rng(DeriveSeed(seed, "prior/catalog/" + it.id));
      const double dx = rng.Normal(0, sigma), dy = rng.Normal(0, sigma), dz = rng.Normal(0, sigma);
      const Eigen::Vector3d d(dx, dy, dz);
      it.p_AI += d;
      for (KeyPoint& k : it.key_points) k.p_A += d;
    }
  return c;
}

RasterEnvironment WorldRasterEnvironment(const ResolvedWorld& world, uint64_t seed) {
  const EnvironmentT<false>& e = world.environment;
  RasterEnvironment r;
  r.site = e.site == "hangar" ? RasterSite::kHangar : RasterSite::kTarmac;
  r.sky = e.sky == "overcast" ? RasterSky::kOvercast : RasterSky::kClear;
  r.time = e.time == "night" ? RasterTime::kNight : e.time == "dusk" ? RasterTime::kDusk : RasterTime::kDay;
  r.sun_elevation_rad = e.sun_elevation_deg * kDeg;
  r.sun_azimuth_rad = e.sun_azimuth_deg * kDeg;
  // An apron flood light gives a few hundred lux against ~100 klx of daylight, so on the tarmac
  // by day the user spots are left out (SpotT: "night on the tarmac, hangar lights"); their
  // intensity, relative to the clear-day sun, is chosen for the night exposure.
  const bool daylight_outdoors = r.site == RasterSite::kTarmac && r.time == RasterTime::kDay;
  if (!daylight_outdoors)
    for (const SpotT<false>& s : e.spots) {
      SpotLight l;
      l.p_A = Eigen::Vector3d(s.position_A[0], s.position_A[1], s.position_A[2]);
      const Eigen::Vector3d target(s.target_A[0], s.target_A[1], s.target_A[2]);
      Eigen::Vector3d axis = target - l.p_A;
      const double d = axis.norm();
      l.direction_A = d > 1e-9 ? Eigen::Vector3d(axis / d) : Eigen::Vector3d(0, 0, -1);
      l.cone_half_angle_rad = 0.5 * s.cone_deg * kDeg;
      l.softness_rad = 0.25 * l.cone_half_angle_rad;
      // Irradiance on the axis at the target = intensity × clear-day sun.
      l.intensity = s.intensity * kClearDaySunIrradiance * std::max(d * d, 1.0);
      l.color = ColorTemperatureRgb(s.color_temperature_k);
      r.spots.push_back(l);
    }
  // Scenario defaults (0.3 + 0.2 + 0.5 = 1) give the rasterizer's "busy apron" density 1.
  r.clutter_density = r.site == RasterSite::kHangar
                          ? e.clutter.hangar_equipment
                          : e.clutter.vehicles + e.clutter.staff + e.clutter.buildings;
  r.seed = DeriveSeed(seed, "environment/clutter");
  return r;
}

EffectsParams WorldEffectsParams(const ResolvedWorld& world, double focal_length_px) {
  const CameraT<false>& c = world.camera;
  EffectsParams p;
  p.focal_length_px = focal_length_px;
  if (c.defocus_blur_px > 0) {
    p.defocus_mode = DefocusMode::kUniform;
    p.defocus_radius_px = c.defocus_blur_px;
  }
  p.motion_length_px = c.motion_blur_px;
  p.motion_angle_deg = c.motion_blur_angle_deg;
  p.exposure_ev = c.exposure_ev + std::log2(1.0 / c.saturation_level);
  p.full_well_e = c.noise.shot_scale > 0 ? kNominalFullWellE / (c.noise.shot_scale * c.noise.shot_scale) : 0.0;
  p.read_noise_dn = c.noise.read_sigma_dn * 4095.0 / 255.0;
  // The camera keeps black two read-noise sigmas above zero (a pedestal), so that only ~2 % of
  // the noise around black is clipped and night shadows read as noisy dark grey, not 0 DN.
  p.black_level_dn = 2.0 * p.read_noise_dn;
  if (c.vignetting > 0) {
    p.vignetting_mode = VignettingMode::kPolynomial;
    p.vignetting_k1 = -c.vignetting;
  }
  p.bias = c.bias;
  p.gain = c.gain;
  p.jpeg_quality = static_cast<int>(c.jpeg_quality);
  std::string err;
  if (!p.IsValid(&err)) {
    const std::string field = err.substr(0, err.find_first_of(" ="));
    throw InputError(ScenarioKeyOf(field) + ": " + err);
  }
  return p;
}

AutoExposureParams WorldAutoExposure(const ResolvedWorld& world) {
  AutoExposureParams a;
  a.enabled = world.camera.auto_exposure;
  return a;
}

PtzCameraConfig WorldPtzCamera(const ResolvedWorld& world) {
  PtzCameraConfig cam = BuiltinPtzCamera();
  cam.t_RM.z() = world.robot.camera_height_m;
  const PointingErrorT<false>& pe = world.robot.pointing_error;
  cam.pan_step = cam.tilt_step = pe.quantization_deg * kDeg;
  cam.pan_repeatability = pe.pan_sigma_deg * kDeg;
  cam.tilt_repeatability = pe.tilt_sigma_deg * kDeg;
  if (!world.camera.distortion)
    for (ZoomCalibration& z : cam.calibration) {
      CameraIntrinsics& k = z.intrinsics;
      k.k1 = k.k2 = k.p1 = k.p2 = k.k3 = 0;
    }
  return cam;
}

double WorldZoom(const ResolvedWorld& world, const PtzCameraConfig& camera, double requested_zoom) {
  return camera.SnapZoom(std::clamp(requested_zoom, 1.0, world.camera.max_zoom));
}

std::vector<StationPoses> WorldStations(const ResolvedWorld& world) {
  std::vector<StationPoses> out;
  for (const Station& s : world.stations) out.push_back({s.id, BelievedPoseOf(s), TruePoseOf(s)});
  return out;
}

const Station& FindStation(const ResolvedWorld& world, const std::string& id) {
  std::string valid;
  for (const Station& s : world.stations) {
    if (s.id == id) return s;
    valid += (valid.empty() ? "" : ", ") + s.id;
  }
  throw InputError("unknown checkpoint '" + id + "' (valid: " + valid + ")");
}

}  // namespace preflight
