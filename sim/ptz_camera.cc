#include "sim/ptz_camera.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "sim/error.h"
#include "sim/files.h"
#include "sim/rng.h"
#include "sim/yaml_strict.h"

namespace preflight {
namespace {

// ---------------------------------------------------------------------------------------------
// Strict YAML reading (HOUSE_STYLE: config structs are the schema, unknown keys are errors,
// errors name file:line:column, the key path, the bad value and what is valid).
// The shared helpers live in sim/yaml_strict.h.

using strict_yaml::Fail;
using strict_yaml::FormatExact;
using strict_yaml::ParseNumber;
using strict_yaml::Shown;
using strict_yaml::StrictMap;
using strict_yaml::Where;

// Reads a finite number in file units and converts it to SI by `scale`.
double ReadNumber(const YAML::Node& node, const std::string& path, const std::string& source,
                  double scale, const std::string& what) {
  double v = 0;
  if (!node.IsScalar() || !ParseNumber(node.Scalar(), &v))
    Fail(source, node, path, "expected " + what + ", got " + Shown(node));
  return v * scale;
}

int ReadInt(const YAML::Node& node, const std::string& path, const std::string& source, const std::string& what) {
  int v = 0;
  if (node.IsScalar()) {
    const std::string& t = node.Scalar();
    const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
    if (res.ec == std::errc() && res.ptr == t.data() + t.size()) return v;
  }
  Fail(source, node, path, "expected " + what + ", got " + Shown(node));
}

Eigen::Vector3d ReadVector3(const YAML::Node& node, const std::string& path, const std::string& source,
                            const std::string& what) {
  if (!node.IsSequence() || node.size() != 3)
    Fail(source, node, path, "expected [x, y, z] (" + what + "), got " + Shown(node));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i)
    v[i] = ReadNumber(node[i], path + "[" + std::to_string(i) + "]", source, 1.0, what);
  return v;
}

std::string ReadString(const YAML::Node& node, const std::string& path, const std::string& source) {
  if (!node.IsScalar() || node.Scalar().empty()) Fail(source, node, path, "expected a non-empty string, got " + Shown(node));
  return node.Scalar();
}


std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

YAML::Node ParseYamlText(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(Where(source, e.mark) + ": YAML syntax error: " + e.msg);
  }
}

constexpr int kPtzFormatVersion = 1;

// Published figures (SPEC §3) used to generate the built-in calibration.
constexpr double kWideHfovDeg = 55.8;
constexpr double kTeleHfovDeg = 3.2;
constexpr int kZoomSteps = 20;

// Rounds to `decimals` decimal places (dividing by the power of ten, so the result is the
// double nearest to the printed decimal).
double Round(double v, int decimals) {
  const double p = std::pow(10.0, decimals);
  return std::round(v * p) / p + 0.0;  // + 0.0 turns -0 into 0
}

// Wraps to (−pi, pi], leaving angles already in range bit-identical.
double WrapIfNeeded(double a) { return (a > -M_PI && a <= M_PI) ? a : WrapAngle(a); }

}  // namespace

// ---------------------------------------------------------------------------------------------

bool PtzCameraConfig::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (model.empty()) return fail("model: must not be empty");
  if (!t_RM.allFinite()) return fail("mount_xyz_m: not finite");
  for (auto [name, v] : {std::pair<const char*, double>{"tilt_min", tilt_min}, {"tilt_max", tilt_max},
                         {"pan_step", pan_step}, {"tilt_step", tilt_step},
                         {"pan_repeatability", pan_repeatability}, {"tilt_repeatability", tilt_repeatability}}) {
    if (!std::isfinite(v)) return fail(std::string(name) + ": not finite");
  }
  if (tilt_min < -M_PI / 2 - 1e-12 || tilt_max > M_PI / 2 + 1e-12 || !(tilt_min < tilt_max))
    return fail("tilt limits [" + std::to_string(tilt_min * kRadToDeg) + ", " + std::to_string(tilt_max * kRadToDeg) +
                "] deg: need -90 <= tilt_min < tilt_max <= 90");
  for (auto [name, v] : {std::pair<const char*, double>{"pan_step", pan_step}, {"tilt_step", tilt_step},
                         {"pan_repeatability", pan_repeatability}, {"tilt_repeatability", tilt_repeatability}}) {
    if (v < 0) return fail(std::string(name) + ": " + std::to_string(v) + " is negative");
  }
  if (calibration.empty()) return fail("calibration: needs at least one zoom step");
  for (size_t i = 0; i < calibration.size(); ++i) {
    const ZoomCalibration& s = calibration[i];
    const std::string at = "calibration[" + std::to_string(i) + "]";
    if (!std::isfinite(s.zoom) || s.zoom <= 0) return fail(at + ".zoom: " + std::to_string(s.zoom) + " must be > 0");
    if (i > 0 && !(s.zoom > calibration[i - 1].zoom))
      return fail(at + ".zoom: " + std::to_string(s.zoom) + " must be greater than the previous step's " +
                  std::to_string(calibration[i - 1].zoom) + " (steps sorted by zoom)");
    const CameraIntrinsics& k = s.intrinsics;
    if (k.width <= 0 || k.height <= 0) return fail(at + ": image size must be positive");
    if (k.width != calibration[0].intrinsics.width || k.height != calibration[0].intrinsics.height)
      return fail(at + ": image size differs from calibration[0]");
    for (double v : {k.fx, k.fy, k.cx, k.cy, k.skew, k.k1, k.k2, k.p1, k.p2, k.k3})
      if (!std::isfinite(v)) return fail(at + ": an intrinsic is not finite");
    if (k.fx <= 0 || k.fy <= 0) return fail(at + ": fx and fy must be > 0");
  }
  return true;
}

namespace {
// Index of the calibrated step nearest to `zoom`; strictly closer only, so a tie keeps the
// lower (wider) zoom.
size_t NearestStep(const std::vector<ZoomCalibration>& steps, double zoom, const char* caller) {
  if (steps.empty()) throw std::logic_error(std::string(caller) + ": PTZ config has an empty calibration");
  size_t best = 0;
  for (size_t i = 1; i < steps.size(); ++i)
    if (std::abs(steps[i].zoom - zoom) < std::abs(steps[best].zoom - zoom)) best = i;
  return best;
}
}  // namespace

double PtzCameraConfig::SnapZoom(double zoom) const {
  return calibration[NearestStep(calibration, zoom, "SnapZoom")].zoom;
}

const CameraIntrinsics& PtzCameraConfig::IntrinsicsAt(double zoom) const {
  return calibration[NearestStep(calibration, zoom, "IntrinsicsAt")].intrinsics;
}

static bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy && a.skew == b.skew && a.k1 == b.k1 && a.k2 == b.k2 && a.p1 == b.p1 && a.p2 == b.p2 &&
         a.k3 == b.k3;
}

bool operator==(const PtzCameraConfig& a, const PtzCameraConfig& b) {
  if (a.model != b.model || a.t_RM != b.t_RM || a.tilt_min != b.tilt_min || a.tilt_max != b.tilt_max ||
      a.pan_step != b.pan_step || a.tilt_step != b.tilt_step || a.pan_repeatability != b.pan_repeatability ||
      a.tilt_repeatability != b.tilt_repeatability || a.calibration.size() != b.calibration.size())
    return false;
  for (size_t i = 0; i < a.calibration.size(); ++i) {
    if (a.calibration[i].zoom != b.calibration[i].zoom ||
        !SameIntrinsics(a.calibration[i].intrinsics, b.calibration[i].intrinsics))
      return false;
  }
  return true;
}

PtzCameraConfig BuiltinPtzCamera() {
  PtzCameraConfig c;  // mount, limits, steps and repeatability: the struct defaults
  const int width = 1920, height = 1080;
  // Pinhole focal lengths that give the published HFOVs at the ends of the zoom range.
  const double fx_wide = 0.5 * width / std::tan(0.5 * kWideHfovDeg * kDegToRad);
  const double fx_tele = 0.5 * width / std::tan(0.5 * kTeleHfovDeg * kDegToRad);
  const double gamma = std::log(fx_tele / fx_wide) / std::log(static_cast<double>(kZoomSteps));
  for (int z = 1; z <= kZoomSteps; ++z) {
    const double s = (z - 1.0) / (kZoomSteps - 1.0);  // 0 at wide, 1 at tele
    ZoomCalibration step;
    step.zoom = z;
    CameraIntrinsics& k = step.intrinsics;
    k.width = width;
    k.height = height;
    // Values rounded as a calibration tool would print them (mpx, 6).
    k.fx = Round(fx_wide * std::pow(static_cast<double>(z), gamma), 3);
    k.fy = Round(k.fx * 1.0004, 3);                       // near-square pixels
    k.cx = Round(959.5 + 4.2 * s - 1.4 * s * s, 3);       // principal point drifts a few px
    k.cy = Round(539.5 - 3.1 * s + 0.9 * s * s, 3);
    k.skew = 0;
    const double w = (1 - s) * (1 - s);                      // distortion fades towards tele
    k.k1 = Round(-0.25 * w, 6);
    k.k2 = Round(0.08 * w, 6);
    k.p1 = Round(2.0e-4 * (1 - s), 7);
    k.p2 = Round(-1.5e-4 * (1 - s), 7);
    k.k3 = 0;
    c.calibration.push_back(step);
  }
  return c;
}

PtzCameraConfig ParsePtzCamera(const std::string& yaml_text, const std::string& source) {
  const YAML::Node root = ParseYamlText(yaml_text, source);
  StrictMap top(root, "", source);
  const YAML::Node version = top.Required("version");
  if (ReadInt(version, "version", source, "an integer") != kPtzFormatVersion)
    Fail(source, version, "version", "unsupported version " + Shown(version) + "; valid: " + std::to_string(kPtzFormatVersion));

  PtzCameraConfig c;
  c.model = ReadString(top.Required("model"), "model", source);
  const YAML::Node wnode = top.Required("image_width");
  const int width = ReadInt(wnode, "image_width", source, "a positive integer (pixels)");
  if (width <= 0) Fail(source, wnode, "image_width", "expected a positive integer (pixels), got " + Shown(wnode));
  const YAML::Node hnode = top.Required("image_height");
  const int height = ReadInt(hnode, "image_height", source, "a positive integer (pixels)");
  if (height <= 0) Fail(source, hnode, "image_height", "expected a positive integer (pixels), got " + Shown(hnode));
  c.t_RM = ReadVector3(top.Required("mount_xyz_m"), "mount_xyz_m", source, "metres in the robot frame R");

  auto angle = [&](const char* key, double lo_deg, double hi_deg, const std::string& what) {
    const YAML::Node n = top.Required(key);
    const double v = ReadNumber(n, key, source, kDegToRad, what);
    if (v < lo_deg * kDegToRad - 1e-12 || v > hi_deg * kDegToRad + 1e-12)
      Fail(source, n, key, "value " + Shown(n) + " out of range; valid: " + FormatExact(lo_deg) + " to " +
                               FormatExact(hi_deg) + " (" + what + ")");
    return v;
  };
  c.tilt_min = angle("tilt_min_deg", -90, 90, "degrees");
  const YAML::Node tmax_node = top.Required("tilt_max_deg");
  c.tilt_max = ReadNumber(tmax_node, "tilt_max_deg", source, kDegToRad, "degrees");
  if (!(c.tilt_max > c.tilt_min) || c.tilt_max > M_PI / 2 + 1e-12)
    Fail(source, tmax_node, "tilt_max_deg",
         "value " + Shown(tmax_node) + " invalid; valid: greater than tilt_min_deg and at most 90");
  c.pan_step = angle("pan_step_deg", 0, 10, "degrees, 0 = no quantization");
  c.tilt_step = angle("tilt_step_deg", 0, 10, "degrees, 0 = no quantization");
  c.pan_repeatability = angle("pan_repeatability_deg", 0, 10, "degrees, 1-sigma");
  c.tilt_repeatability = angle("tilt_repeatability_deg", 0, 10, "degrees, 1-sigma");

  const YAML::Node steps = top.Required("calibration");
  if (!steps.IsSequence() || steps.size() == 0)
    Fail(source, steps, "calibration", "expected a non-empty sequence of zoom steps, got " + Shown(steps));
  for (size_t i = 0; i < steps.size(); ++i) {
    const std::string at = "calibration[" + std::to_string(i) + "]";
    StrictMap m(steps[i], at, source);
    ZoomCalibration step;
    const YAML::Node zoom_node = m.Required("zoom");
    step.zoom = ReadNumber(zoom_node, m.Child("zoom"), source, 1.0, "a zoom ratio > 0");
    if (step.zoom <= 0) Fail(source, zoom_node, m.Child("zoom"), "expected a zoom ratio > 0, got " + Shown(zoom_node));
    if (!c.calibration.empty() && !(step.zoom > c.calibration.back().zoom))
      Fail(source, zoom_node, m.Child("zoom"),
           "zoom " + Shown(zoom_node) + " must be greater than the previous step's " +
               FormatExact(c.calibration.back().zoom) + " (steps sorted by increasing zoom)");
    CameraIntrinsics& k = step.intrinsics;
    k.width = width;
    k.height = height;
    auto positive = [&](const char* key) {
      const YAML::Node n = m.Required(key);
      const double v = ReadNumber(n, m.Child(key), source, 1.0, "a positive number of pixels");
      if (v <= 0) Fail(source, n, m.Child(key), "expected a positive number of pixels, got " + Shown(n));
      return v;
    };
    auto number = [&](const char* key, const std::string& what) {
      return ReadNumber(m.Required(key), m.Child(key), source, 1.0, what);
    };
    k.fx = positive("fx");
    k.fy = positive("fy");
    k.cx = number("cx", "a number of pixels");
    k.cy = number("cy", "a number of pixels");
    k.skew = number("skew", "a number (pixels)");
    k.k1 = number("k1", "a distortion coefficient");
    k.k2 = number("k2", "a distortion coefficient");
    k.p1 = number("p1", "a distortion coefficient");
    k.p2 = number("p2", "a distortion coefficient");
    k.k3 = number("k3", "a distortion coefficient");
    m.Finish();
    c.calibration.push_back(step);
  }
  top.Finish();
  std::string error;
  if (!c.IsValid(&error)) throw InputError(source + ": " + error);
  return c;
}

PtzCameraConfig LoadPtzCamera(const std::filesystem::path& path) {
  return ParsePtzCamera(ReadFile(path), path.string());
}

std::string PtzCameraToYaml(const PtzCameraConfig& c) {
  std::string error;
  if (!c.IsValid(&error)) throw std::logic_error("PtzCameraToYaml: invalid config: " + error);
  std::ostringstream o;
  o << "# preflight PTZ camera calibration (SPEC §3, thesis §2.1.1.1).\n"
       "# Intrinsics per predefined zoom step, OpenCV pinhole + distortion (k1, k2, p1, p2, k3);\n"
       "# a requested zoom snaps to the nearest step. Frames: R robot (X forward, Y left, Z up);\n"
       "# mount_xyz_m = pan/tilt rotation centre (= optical centre) in R. PAN = TILT = 0 looks\n"
       "# along +X_R; positive pan turns right, positive tilt looks up. Every key is required.\n"
       "version: "
    << kPtzFormatVersion << "\n"
    << "model: " << Quoted(c.model) << "\n"
    << "image_width: " << c.calibration[0].intrinsics.width << "\n"
    << "image_height: " << c.calibration[0].intrinsics.height << "\n"
    << "mount_xyz_m: [" << FormatExact(c.t_RM.x()) << ", " << FormatExact(c.t_RM.y()) << ", "
    << FormatExact(c.t_RM.z()) << "]\n"
    << "tilt_min_deg: " << FormatExact(c.tilt_min, kDegToRad) << "\n"
    << "tilt_max_deg: " << FormatExact(c.tilt_max, kDegToRad) << "\n"
    << "pan_step_deg: " << FormatExact(c.pan_step, kDegToRad) << "      # pointing quantization\n"
    << "tilt_step_deg: " << FormatExact(c.tilt_step, kDegToRad) << "\n"
    << "pan_repeatability_deg: " << FormatExact(c.pan_repeatability, kDegToRad) << "   # 1-sigma\n"
    << "tilt_repeatability_deg: " << FormatExact(c.tilt_repeatability, kDegToRad) << "\n"
    << "calibration:\n";
  for (const ZoomCalibration& s : c.calibration) {
    const CameraIntrinsics& k = s.intrinsics;
    o << "  - zoom: " << FormatExact(s.zoom) << "\n"
      << "    fx: " << FormatExact(k.fx) << "\n"
      << "    fy: " << FormatExact(k.fy) << "\n"
      << "    cx: " << FormatExact(k.cx) << "\n"
      << "    cy: " << FormatExact(k.cy) << "\n"
      << "    skew: " << FormatExact(k.skew) << "\n"
      << "    k1: " << FormatExact(k.k1) << "\n"
      << "    k2: " << FormatExact(k.k2) << "\n"
      << "    p1: " << FormatExact(k.p1) << "\n"
      << "    p2: " << FormatExact(k.p2) << "\n"
      << "    k3: " << FormatExact(k.k3) << "\n";
  }
  return o.str();
}

Eigen::Isometry3d X_RC(const PtzCameraConfig& config, const PtzState& state) {
  // Optical frame at pan = tilt = 0, expressed in M (= axes of R): columns are x_C, y_C, z_C.
  Eigen::Matrix3d R_MC0;
  R_MC0.col(0) = -Eigen::Vector3d::UnitY();  // image right = −Y_R (robot's right)
  R_MC0.col(1) = -Eigen::Vector3d::UnitZ();  // image down  = −Z_R
  R_MC0.col(2) = Eigen::Vector3d::UnitX();   // optical axis = +X_R
  // Positive pan turns right (about −Z), positive tilt looks up (about −Y of the panned head).
  const Eigen::Matrix3d R_RC = RotZ(-state.pan) * RotY(-state.tilt) * R_MC0;
  return MakePose(R_RC, config.t_RM);
}

namespace {

std::string Deg(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.2f", rad * kRadToDeg);
  return buf;
}

// Rounds `v` to a multiple of `step` and keeps it inside [lo, hi] (stepping inwards when the
// rounded value falls just outside a limit that is not a multiple of the step).
double QuantizeWithin(double v, double step, double lo, double hi) {
  if (step <= 0) return std::clamp(v, lo, hi);
  double q = std::round(v / step) * step;
  constexpr double kLimitSlack = 1e-12;  // rad; absorbs rounding of limit = n * step
  if (q > hi + kLimitSlack) q -= step;
  if (q < lo - kLimitSlack) q += step;
  return std::clamp(q, lo, hi);
}

}  // namespace

PtzCommandResult Command(const PtzCameraConfig& config, const PtzState& desired, Rng* rng) {
  if (config.calibration.empty()) throw std::logic_error("Command: PTZ config has no calibration");
  if (!std::isfinite(desired.pan) || !std::isfinite(desired.tilt) || !std::isfinite(desired.zoom))
    throw InputError("PTZ command: pan, tilt and zoom must be finite (got pan " + std::to_string(desired.pan) +
                     ", tilt " + std::to_string(desired.tilt) + ", zoom " + std::to_string(desired.zoom) + ")");
  PtzCommandResult r;
  constexpr double kTiltSlack = 1e-9;  // rad; a target exactly at a limit is reachable
  auto add_reason = [&](const std::string& why) {
    r.reachable = false;
    r.reason += (r.reason.empty() ? "" : "; ") + why;
  };
  if (desired.tilt > config.tilt_max + kTiltSlack)
    add_reason("tilt " + Deg(desired.tilt) + " deg above limit " + Deg(config.tilt_max) + " deg");
  if (desired.tilt < config.tilt_min - kTiltSlack)
    add_reason("tilt " + Deg(desired.tilt) + " deg below limit " + Deg(config.tilt_min) + " deg");
  const double zmin = config.calibration.front().zoom, zmax = config.calibration.back().zoom;
  constexpr double kZoomSlack = 1e-9;
  if (desired.zoom < zmin - kZoomSlack || desired.zoom > zmax + kZoomSlack) {
    char buf[96];
    std::snprintf(buf, sizeof(buf), "zoom %.3g outside the calibrated range [%.3g, %.3g]", desired.zoom, zmin, zmax);
    add_reason(buf);
  }
  r.state.zoom = config.SnapZoom(desired.zoom);
  r.state.pan = WrapIfNeeded(QuantizeWithin(WrapIfNeeded(desired.pan), config.pan_step, -1e300, 1e300));
  r.state.tilt = QuantizeWithin(desired.tilt, config.tilt_step, config.tilt_min, config.tilt_max);
  if (rng != nullptr) {
    // Fixed draw order: pan, then tilt (two draws whatever the sigmas).
    const double e_pan = rng->Normal(0.0, config.pan_repeatability);
    const double e_tilt = rng->Normal(0.0, config.tilt_repeatability);
    r.state.pan = WrapIfNeeded(r.state.pan + e_pan);
    r.state.tilt = std::clamp(r.state.tilt + e_tilt, config.tilt_min, config.tilt_max);
  }
  return r;
}

}  // namespace preflight
