#include "sim/scanner_rig.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "sim/error.h"
#include "sim/files.h"
#include "sim/yaml_strict.h"

namespace preflight {
namespace {

constexpr double kMmToM = 1e-3;
constexpr int kRigFormatVersion = 1;

// ---------------------------------------------------------------------------------------------
// Strict YAML reading: the shared helpers of sim/yaml_strict.h. Errors read
// "file:line:column: key.path: message".

using strict_yaml::Fail;
using strict_yaml::FormatExact;
using strict_yaml::ParseNumber;
using strict_yaml::Shown;
using strict_yaml::StrictMap;
using strict_yaml::Where;

// Reads a number in file units, checks lo <= v <= hi (file units; open bounds when
// lo_open/hi_open), returns SI (v * scale).
struct Range {
  double lo, hi;
  bool lo_open = false, hi_open = false;
};

double ReadNumber(const YAML::Node& node, const std::string& path, const std::string& source, double scale,
                  const Range& range, const std::string& what) {
  double v = 0;
  const std::string valid = std::string(range.lo_open ? "(" : "[") + FormatExact(range.lo) + ", " +
                            FormatExact(range.hi) + (range.hi_open ? ")" : "]") + " " + what;
  if (!node.IsScalar() || !ParseNumber(node.Scalar(), &v)) Fail(source, node, path, "expected a number in " + valid + ", got " + Shown(node));
  const bool below = range.lo_open ? v <= range.lo : v < range.lo;
  const bool above = range.hi_open ? v >= range.hi : v > range.hi;
  if (below || above) Fail(source, node, path, "value " + Shown(node) + " out of range; valid: " + valid);
  return v * scale;
}

Eigen::Vector3d ReadVector3(const YAML::Node& node, const std::string& path, const std::string& source) {
  if (!node.IsSequence() || node.size() != 3)
    Fail(source, node, path, "expected [x, y, z] in metres, got " + Shown(node));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i)
    v[i] = ReadNumber(node[i], path + "[" + std::to_string(i) + "]", source, 1.0, {-10, 10}, "metres");
  return v;
}

std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// Optical axes at zero pan/tilt (as the PTZ camera's C): z = +X, x = −Y, y = −Z.
Eigen::Matrix3d OpticalAxes() {
  Eigen::Matrix3d R;
  R.col(0) = -Eigen::Vector3d::UnitY();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitX();
  return R;
}

std::string Fmt(const char* format, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), format, a, b, c);
  return buf;
}

}  // namespace

bool ScannerRigConfig::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (model.empty()) return fail("model: must not be empty");
  if (!t_RB.allFinite()) return fail("base_xyz_m: not finite");
  if (!t_PS.allFinite()) return fail("scanner_offset_xyz_m: not finite");
  const std::pair<const char*, double> fields[] = {
      {"elevation_min", elevation_min}, {"elevation_max", elevation_max}, {"pan_min", pan_min},
      {"pan_max", pan_max},             {"tilt_min", tilt_min},           {"tilt_max", tilt_max},
      {"range_min", range_min},         {"range_max", range_max},         {"hfov", hfov},
      {"vfov", vfov},                   {"resolution", resolution},       {"accuracy", accuracy},
      {"frame_rate", frame_rate},       {"projector_baseline", projector_baseline}};
  for (const auto& [name, v] : fields)
    if (!std::isfinite(v)) return fail(std::string(name) + ": not finite");
  constexpr double kSlack = 1e-12;
  if (!(elevation_min < elevation_max)) return fail(Fmt("elevation range [%g, %g] m is empty", elevation_min, elevation_max));
  if (pan_min < -M_PI - kSlack || pan_max > M_PI + kSlack || !(pan_min < pan_max))
    return fail(Fmt("pan limits [%g, %g] deg: need -180 <= pan_min < pan_max <= 180", pan_min * kRadToDeg, pan_max * kRadToDeg));
  if (tilt_min < -M_PI / 2 - kSlack || tilt_max > M_PI / 2 + kSlack || !(tilt_min < tilt_max))
    return fail(Fmt("tilt limits [%g, %g] deg: need -90 <= tilt_min < tilt_max <= 90", tilt_min * kRadToDeg, tilt_max * kRadToDeg));
  if (!(range_min > 0) || !(range_min < range_max))
    return fail(Fmt("working range [%g, %g] m: need 0 < range_min < range_max", range_min, range_max));
  if (!(hfov > 0 && hfov < M_PI)) return fail(Fmt("hfov %g deg: need 0 < hfov < 180", hfov * kRadToDeg));
  if (!(vfov > 0 && vfov < M_PI)) return fail(Fmt("vfov %g deg: need 0 < vfov < 180", vfov * kRadToDeg));
  if (!(resolution > 0)) return fail(Fmt("resolution %g m: need > 0", resolution));
  if (!(accuracy > 0)) return fail(Fmt("accuracy %g m: need > 0", accuracy));
  if (!(frame_rate > 0)) return fail(Fmt("frame_rate %g Hz: need > 0", frame_rate));
  if (!(projector_baseline > 0)) return fail(Fmt("projector_baseline %g m: need > 0", projector_baseline));
  return true;
}

bool operator==(const ScannerRigConfig& a, const ScannerRigConfig& b) {
  return a.model == b.model && a.t_RB == b.t_RB && a.elevation_min == b.elevation_min &&
         a.elevation_max == b.elevation_max && a.pan_min == b.pan_min && a.pan_max == b.pan_max &&
         a.tilt_min == b.tilt_min && a.tilt_max == b.tilt_max && a.t_PS == b.t_PS && a.range_min == b.range_min &&
         a.range_max == b.range_max && a.hfov == b.hfov && a.vfov == b.vfov && a.resolution == b.resolution &&
         a.accuracy == b.accuracy && a.frame_rate == b.frame_rate && a.projector_baseline == b.projector_baseline;
}

ScannerRigConfig BuiltinScannerRig() { return ScannerRigConfig{}; }

ScannerRigConfig ParseScannerRig(const std::string& yaml_text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw InputError(Where(source, e.mark) + ": YAML syntax error: " + e.msg);
  }
  StrictMap top(root, "", source);
  const YAML::Node version = top.Required("version");
  if (!version.IsScalar() || version.Scalar() != std::to_string(kRigFormatVersion))
    Fail(source, version, "version", "unsupported version " + Shown(version) + "; valid: " + std::to_string(kRigFormatVersion));
  ScannerRigConfig c;
  const YAML::Node model = top.Required("model");
  if (!model.IsScalar() || model.Scalar().empty()) Fail(source, model, "model", "expected a non-empty string, got " + Shown(model));
  c.model = model.Scalar();

  StrictMap rig(top.Required("rig"), "rig", source);
  auto num = [&](StrictMap& m, const char* key, double scale, const Range& range, const std::string& what) {
    return ReadNumber(m.Required(key), m.Child(key), source, scale, range, what);
  };
  c.t_RB = ReadVector3(rig.Required("base_xyz_m"), "rig.base_xyz_m", source);
  c.elevation_min = num(rig, "elevation_min_m", 1.0, {0, 10}, "metres");
  const YAML::Node emax = rig.Required("elevation_max_m");
  c.elevation_max = ReadNumber(emax, "rig.elevation_max_m", source, 1.0, {0, 10}, "metres");
  if (!(c.elevation_max > c.elevation_min))
    Fail(source, emax, "rig.elevation_max_m", "value " + Shown(emax) + " must be greater than elevation_min_m " + FormatExact(c.elevation_min));
  c.pan_min = num(rig, "pan_min_deg", kDegToRad, {-180, 180}, "degrees");
  const YAML::Node pmax = rig.Required("pan_max_deg");
  c.pan_max = ReadNumber(pmax, "rig.pan_max_deg", source, kDegToRad, {-180, 180}, "degrees");
  if (!(c.pan_max > c.pan_min))
    Fail(source, pmax, "rig.pan_max_deg", "value " + Shown(pmax) + " must be greater than pan_min_deg");
  c.tilt_min = num(rig, "tilt_min_deg", kDegToRad, {-90, 90}, "degrees");
  const YAML::Node tmax = rig.Required("tilt_max_deg");
  c.tilt_max = ReadNumber(tmax, "rig.tilt_max_deg", source, kDegToRad, {-90, 90}, "degrees");
  if (!(c.tilt_max > c.tilt_min))
    Fail(source, tmax, "rig.tilt_max_deg", "value " + Shown(tmax) + " must be greater than tilt_min_deg");
  c.t_PS = ReadVector3(rig.Required("scanner_offset_xyz_m"), "rig.scanner_offset_xyz_m", source);
  rig.Finish();

  StrictMap sc(top.Required("scanner"), "scanner", source);
  c.range_min = num(sc, "range_min_m", 1.0, {0, 100, true, false}, "metres");
  const YAML::Node rmax = sc.Required("range_max_m");
  c.range_max = ReadNumber(rmax, "scanner.range_max_m", source, 1.0, {0, 100, true, false}, "metres");
  if (!(c.range_max > c.range_min))
    Fail(source, rmax, "scanner.range_max_m", "value " + Shown(rmax) + " must be greater than range_min_m " + FormatExact(c.range_min));
  c.hfov = num(sc, "hfov_deg", kDegToRad, {0, 180, true, true}, "degrees");
  c.vfov = num(sc, "vfov_deg", kDegToRad, {0, 180, true, true}, "degrees");
  c.resolution = num(sc, "resolution_mm", kMmToM, {0, 1000, true, false}, "millimetres");
  c.accuracy = num(sc, "accuracy_mm", kMmToM, {0, 1000, true, false}, "millimetres");
  c.frame_rate = num(sc, "frame_rate_hz", 1.0, {0, 10000, true, false}, "hertz");
  c.projector_baseline = num(sc, "projector_baseline_m", 1.0, {0, 10, true, false}, "metres");
  sc.Finish();
  top.Finish();
  std::string error;
  if (!c.IsValid(&error)) throw InputError(source + ": " + error);
  return c;
}

ScannerRigConfig LoadScannerRig(const std::filesystem::path& path) {
  return ParseScannerRig(ReadFile(path), path.string());
}

std::string ScannerRigToYaml(const ScannerRigConfig& c) {
  std::string error;
  if (!c.IsValid(&error)) throw std::logic_error("ScannerRigToYaml: invalid config: " + error);
  auto v3 = [](const Eigen::Vector3d& v) {
    return "[" + FormatExact(v.x()) + ", " + FormatExact(v.y()) + ", " + FormatExact(v.z()) + "]";
  };
  std::ostringstream o;
  o << "# preflight 3D scanner rig (SPEC §3, thesis §4.4.1): structured-light scanner on a pan-tilt\n"
       "# unit lifted by a pantograph. Chain: R robot -> B base (base_xyz_m) -> E (+elevation along\n"
       "# Z_R) -> P PTU head (pan right-positive, tilt up-positive) -> S scanner optical frame\n"
       "# (scanner_offset_xyz_m in P; z = viewing axis). Every key is required.\n"
    << "version: " << kRigFormatVersion << "\n"
    << "model: " << Quoted(c.model) << "\n"
    << "rig:\n"
    << "  base_xyz_m: " << v3(c.t_RB) << "\n"
    << "  elevation_min_m: " << FormatExact(c.elevation_min) << "\n"
    << "  elevation_max_m: " << FormatExact(c.elevation_max) << "\n"
    << "  pan_min_deg: " << FormatExact(c.pan_min, kDegToRad) << "\n"
    << "  pan_max_deg: " << FormatExact(c.pan_max, kDegToRad) << "\n"
    << "  tilt_min_deg: " << FormatExact(c.tilt_min, kDegToRad) << "\n"
    << "  tilt_max_deg: " << FormatExact(c.tilt_max, kDegToRad) << "\n"
    << "  scanner_offset_xyz_m: " << v3(c.t_PS) << "\n"
    << "scanner:\n"
    << "  range_min_m: " << FormatExact(c.range_min) << "      # working distance along the viewing axis\n"
    << "  range_max_m: " << FormatExact(c.range_max) << "\n"
    << "  hfov_deg: " << FormatExact(c.hfov, kDegToRad) << "          # 214 x 148 mm at 0.4 m, 536 x 371 mm at 1.0 m\n"
    << "  vfov_deg: " << FormatExact(c.vfov, kDegToRad) << "\n"
    << "  resolution_mm: " << FormatExact(c.resolution, kMmToM) << "\n"
    << "  accuracy_mm: " << FormatExact(c.accuracy, kMmToM) << "\n"
    << "  frame_rate_hz: " << FormatExact(c.frame_rate) << "\n"
    << "  projector_baseline_m: " << FormatExact(c.projector_baseline) << "\n";
  return o.str();
}

// ---------------------------------------------------------------------------------------------
// Kinematics

Eigen::Isometry3d X_RB(const ScannerRigConfig& config) { return MakePose(Eigen::Matrix3d::Identity(), config.t_RB); }

Eigen::Isometry3d X_BE(double elevation) {
  return MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, elevation));
}

Eigen::Isometry3d X_EP(double pan, double tilt) {
  return MakePose(RotZ(-pan) * RotY(-tilt), Eigen::Vector3d::Zero());
}

Eigen::Isometry3d X_PS(const ScannerRigConfig& config) { return MakePose(OpticalAxes(), config.t_PS); }

Eigen::Isometry3d X_SL(const ScannerRigConfig& config) {
  return MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(config.projector_baseline, 0, 0));
}

Eigen::Isometry3d X_RS(const ScannerRigConfig& config, const ScannerRigState& s) {
  return X_RB(config) * X_BE(s.elevation) * X_EP(s.pan, s.tilt) * X_PS(config);
}

bool InWorkingVolume(const ScannerRigConfig& config, const Eigen::Vector3d& p_S) {
  const double z = p_S.z();
  if (z < config.range_min || z > config.range_max) return false;
  return std::abs(p_S.x()) <= z * std::tan(0.5 * config.hfov) && std::abs(p_S.y()) <= z * std::tan(0.5 * config.vfov);
}

Eigen::Vector2d LinearFov(const ScannerRigConfig& config, double range) {
  return {2 * range * std::tan(0.5 * config.hfov), 2 * range * std::tan(0.5 * config.vfov)};
}

std::array<Eigen::Vector3d, 4> FrustumCorners(const ScannerRigConfig& config, double range) {
  const double hx = range * std::tan(0.5 * config.hfov), hy = range * std::tan(0.5 * config.vfov);
  return {Eigen::Vector3d(-hx, -hy, range), Eigen::Vector3d(hx, -hy, range), Eigen::Vector3d(hx, hy, range),
          Eigen::Vector3d(-hx, hy, range)};
}

namespace {

// Pan/tilt that put the target q_B (in B) on the viewing axis for a given elevation, the range
// left free. In P the axis is {(a + r, b, c)}: after tilt (a rotation in the x–z plane) and pan
// (about z) the target must match. @return false when no forward-looking solution exists (the
// target inside the lateral-offset cylinder, or behind the scanner). `branch` = +1 keeps the
// target in front of the tilt axis in the panned head (the usual case); −1 is the solution
// panned by ≈ 180° that looks back over the top, needed near the zenith when the scanner sits
// above the tilt axis (t_PS.z > 0).
bool PointAt(const ScannerRigConfig& config, const Eigen::Vector3d& q_B, double elevation, int branch,
             double* pan, double* tilt, double* range) {
  const double a = config.t_PS.x(), b = config.t_PS.y(), c = config.t_PS.z();
  const Eigen::Vector3d q = q_B - Eigen::Vector3d(0, 0, elevation);  // target in E
  const double hq = std::hypot(q.x(), q.y());
  if (hq < std::abs(b)) return false;
  const double xp = branch * std::sqrt(hq * hq - b * b);  // forward component in the panned head
  *pan = WrapAngle(std::atan2(b, xp) - std::atan2(q.y(), q.x()));
  const double r0 = std::hypot(xp, q.z());
  if (r0 < std::abs(c)) return false;
  *tilt = WrapAngle(std::atan2(q.z(), xp) - std::asin(c / r0));
  *range = std::sqrt(r0 * r0 - c * c) - a;
  return *range > 0;
}

struct Candidate {
  ScannerAim aim;
  double standoff_error = 1e300;
};

}  // namespace

ScannerAim AimScanner(const ScannerRigConfig& config, const Eigen::Isometry3d& X_AR, const Eigen::Vector3d& p_A,
                      const Eigen::Vector3d& n_A, double standoff) {
  if (!p_A.allFinite()) throw InputError("AimScanner: target is not finite");
  if (!n_A.allFinite() || n_A.norm() == 0) throw InputError("AimScanner: surface normal must be finite and non-zero");
  if (!(standoff > 0)) throw InputError("AimScanner: standoff " + std::to_string(standoff) + " m must be > 0");
  const Eigen::Isometry3d X_AB = X_AR * X_RB(config);
  const Eigen::Vector3d q_B = X_AB.inverse() * p_A;
  const Eigen::Vector3d n_B = (X_AB.linear().transpose() * n_A).normalized();
  const double a = config.t_PS.x(), b = config.t_PS.y(), c = config.t_PS.z();
  const double hq = std::hypot(q_B.x(), q_B.y());
  // Target on the axis at range s <=> |q_E| = rho (the axis point at s is rho from the PTU
  // centre) <=> hq^2 + (q_z - e)^2 = rho^2: two elevations, PTU below or above the target.
  const double rho2 = (a + standoff) * (a + standoff) + b * b + c * c;
  const double disc = rho2 - hq * hq;
  std::vector<double> elevations;
  std::string geometry_reason;
  if (disc >= 0) {
    elevations = {q_B.z() - std::sqrt(disc), q_B.z() + std::sqrt(disc)};
  } else {
    geometry_reason = Fmt("target %.3f m horizontally from the pantograph column, beyond the %.3f m the axis reaches "
                          "at a %.3f m standoff",
                          hq, std::sqrt(rho2), standoff);
    elevations = {q_B.z()};  // best effort: the elevation of the shortest range
  }

  constexpr double kOnAxisTolerance = 1e-6;  // metres; the solution is analytic
  std::vector<Candidate> candidates;
  // Candidates: each elevation root × both pan branches (see PointAt).
  std::vector<std::pair<double, int>> tries;
  for (const double e_needed : elevations)
    for (const int branch : {+1, -1}) tries.emplace_back(e_needed, branch);
  for (const auto& [e_needed, branch] : tries) {
    Candidate cand;
    ScannerAim& aim = cand.aim;
    std::vector<std::string> why;
    if (!geometry_reason.empty()) why.push_back(geometry_reason);
    const double e = std::clamp(e_needed, config.elevation_min, config.elevation_max);
    if (e != e_needed)
      why.push_back(Fmt("elevation %.3f m needed, outside [%.3f, %.3f] m", e_needed, config.elevation_min,
                        config.elevation_max));
    double pan = 0, tilt = 0, range = 0;
    if (!PointAt(config, q_B, e, branch, &pan, &tilt, &range)) {
      why.push_back("the target cannot be put on the viewing axis from this elevation");
      pan = WrapAngle(-std::atan2(q_B.y(), q_B.x()));
      tilt = std::atan2(q_B.z() - e, hq);
    }
    if (tilt < config.tilt_min || tilt > config.tilt_max)
      why.push_back(Fmt("tilt %.2f deg needed, outside [%.2f, %.2f] deg", tilt * kRadToDeg, config.tilt_min * kRadToDeg,
                        config.tilt_max * kRadToDeg));
    if (pan < config.pan_min || pan > config.pan_max)
      why.push_back(Fmt("pan %.2f deg needed, outside [%.2f, %.2f] deg", pan * kRadToDeg, config.pan_min * kRadToDeg,
                        config.pan_max * kRadToDeg));
    aim.state = {e, std::clamp(pan, config.pan_min, config.pan_max), std::clamp(tilt, config.tilt_min, config.tilt_max)};
    // Measure what the clamped state really does.
    const Eigen::Isometry3d X_BS = X_BE(aim.state.elevation) * X_EP(aim.state.pan, aim.state.tilt) * X_PS(config);
    const Eigen::Vector3d p_S = X_BS.inverse() * q_B;
    aim.range = p_S.z();
    const Eigen::Vector3d axis_B = X_BS.linear().col(2);
    aim.incidence = std::acos(std::clamp(axis_B.dot(-n_B), -1.0, 1.0));
    const double off_axis = std::hypot(p_S.x(), p_S.y());
    cand.standoff_error = std::abs(aim.range - standoff) + off_axis;
    aim.reachable = why.empty() && cand.standoff_error <= kOnAxisTolerance;
    if (why.empty() && !aim.reachable) why.push_back(Fmt("target %.6f m off the standoff point", cand.standoff_error));
    for (const auto& w : why) aim.reason += (aim.reason.empty() ? "" : "; ") + w;
    candidates.push_back(std::move(cand));
  }
  // Reachable first, smaller incidence among them; otherwise the closest to the standoff point.
  const auto better = [](const Candidate& x, const Candidate& y) {
    if (x.aim.reachable != y.aim.reachable) return x.aim.reachable;
    if (x.aim.reachable) return x.aim.incidence < y.aim.incidence;
    if (x.standoff_error != y.standoff_error) return x.standoff_error < y.standoff_error;
    return x.aim.incidence < y.aim.incidence;
  };
  return std::min_element(candidates.begin(), candidates.end(), better)->aim;
}

}  // namespace preflight
