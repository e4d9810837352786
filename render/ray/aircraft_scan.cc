#include "render/ray/aircraft_scan.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "assets/mesh_builder.h"
#include "sim/error.h"

namespace preflight {
namespace {

// Largest patch half size: a 1 m working distance gives a 536 x 371 mm field (SPEC §3).
constexpr double kMaxHalfM = 0.45;
// How far the patch footprint shrinks when the skin is not a height field over it.
constexpr double kShrink = 0.8;
// An item hit by the optical axis counts as "on the skin" within this distance of it (the
// Pitot probes stand ≈ 0.15 m off).
constexpr double kMaxItemStandoffM = 0.3;

}  // namespace

const char* ScanModeName(ScanMode mode) { return mode == ScanMode::kOneShot ? "one-shot" : "scanning"; }

RayCasterOptions AircraftScanner::DefaultOptions() {
  RayCasterOptions o;
  o.ground_plane = true;
  o.ground_z_m = 0;
  return o;
}

AircraftScanner::AircraftScanner(const Aircraft& aircraft, const RayCasterOptions& options)
    : shape_(aircraft.params), caster_(aircraft.model, options), radome_x_(aircraft.params.radome_length) {
  for (const Part& p : aircraft.model.parts) part_names_.push_back(p.name);
  for (const char* name : {"radome/skin", "fuselage/skin", "fuselage/belly"}) {
    const int i = aircraft.model.PartIndex(name);
    if (i >= 0) skin_parts_.push_back(i);
  }
  if (skin_parts_.empty())
    throw InputError("aircraft scanner: the model has none of the skin parts radome/skin, fuselage/skin, fuselage/belly");
}

bool AircraftScanner::PatchFor(const ScanRequest& req, DefectPatch* patch,
                               std::vector<ScanDefectRecord>* records) const {
  // Patch centre: where the optical axis of the true pose meets the skin.
  Ray axis;
  axis.origin_A = req.X_AS_true.translation();
  axis.dir_A = req.X_AS_true.linear().col(2);
  axis.tfar = req.scanner.max_range_m * 1.5;
  const RayHit h = caster_.Intersect(axis);
  if (!h.hit || h.part_index == kGroundPart) return false;
  double xs = 0, phi = 0;
  // The axis may meet an item standing on the skin (static-port plate, probe): the patch goes
  // on the skin under it, if the skin is that close.
  if (!(std::abs(shape_.Project(h.p_A, &xs, &phi)) < kMaxItemStandoffM)) return false;
  const Eigen::Vector3d p0 = shape_.Point(xs, phi), n0 = shape_.Normal(xs, phi);
  const Eigen::Isometry3d X_AP0 = FrameFromNormal(p0, n0, Eigen::Vector3d::UnitX());
  const Eigen::Isometry3d X_PA0 = X_AP0.inverse();
  // Footprint: the FOV corner rays of every frame pose met with the tangent plane (capped at
  // the far range), in P coordinates.
  std::vector<Eigen::Isometry3d> poses = {req.X_AS_true};
  if (req.mode == ScanMode::kScanning) {
    const auto all = PanSweepPoses(req.X_AS_true, req.sweep);
    poses = {all.front(), all[all.size() / 2], all.back()};
  }
  const double tx = std::tan(0.5 * req.scanner.hfov_rad), ty = std::tan(0.5 * req.scanner.vfov_rad);
  double hx = 0, hy = 0;
  for (const auto& X : poses)
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector3d d_S((c & 1) ? tx : -tx, (c & 2) ? ty : -ty, 1.0);
      const Eigen::Vector3d o = X_PA0 * X.translation(), d = X_PA0.linear() * (X.linear() * d_S);
      double t = d.z() < -1e-9 ? -o.z() / d.z() : req.scanner.max_range_m;
      t = std::min(t, req.scanner.max_range_m);
      const Eigen::Vector3d q = o + t * d;
      hx = std::max(hx, std::abs(q.x()));
      hy = std::max(hy, std::abs(q.y()));
    }
  hx = std::min(kMaxHalfM, hx + req.patch_margin_m);
  hy = std::min(kMaxHalfM, hy + req.patch_margin_m);
  // Defects inside the footprint.
  std::vector<SkinDefect> inside;
  if (records) records->clear();
  for (const SkinDefect& d : req.defects) {
    std::string err;
    if (!d.IsValid(&err)) throw InputError("scan request: " + err);
    const Eigen::Vector3d q = X_PA0 * d.p_A;
    const bool in = std::abs(q.x()) < hx && std::abs(q.y()) < hy;
    if (in) inside.push_back(d);
    if (records) {
      ScanDefectRecord r;
      r.id = d.id;
      r.type = SkinFeatureTypeName(d.type);
      r.profile = DefectProfileName(d.profile);
      r.is_defect = d.IsDefect();
      r.rendered = in;
      double x = 0, ph = 0;
      shape_.Project(d.p_A, &x, &ph);
      r.p_A = shape_.Point(x, ph);
      r.normal_A = shape_.Normal(x, ph);
      r.major_axis_A = X_AP0.linear() * Eigen::Vector3d(std::cos(d.orientation_rad), std::sin(d.orientation_rad), 0);
      const bool inward = d.type == SkinFeatureType::kDent || d.type == SkinFeatureType::kScratch ||
                          (d.type == SkinFeatureType::kRivetRow && d.countersunk);
      r.depth_m = d.type == SkinFeatureType::kHole ? 0.0 : (inward ? -d.depth_m : d.depth_m);
      r.size_x_m = d.size_x_m;
      r.size_y_m = d.size_y_m > 0 ? d.size_y_m : d.size_x_m;
      r.orientation_rad = d.orientation_rad;
      records->push_back(r);
    }
  }
  int base_part = h.part_index;
  if (std::find(skin_parts_.begin(), skin_parts_.end(), base_part) == skin_parts_.end()) {
    const bool radome = xs < radome_x_ && std::find(part_names_.begin(), part_names_.end(), "radome/skin") != part_names_.end();
    const std::string want = radome ? "radome/skin" : "fuselage/skin";
    base_part = skin_parts_.front();
    for (int p : skin_parts_)
      if (part_names_[p] == want) base_part = p;
  }
  for (int attempt = 0; attempt < 8; ++attempt) {
    try {
      *patch = DefectPatch::OverFuselage(shape_, base_part, p0, Eigen::Vector3d::UnitX(), hx, hy, inside, skin_parts_);
      return true;
    } catch (const InputError&) {
      hx *= kShrink;
      hy *= kShrink;
    }
  }
  return false;
}

ScanResult AircraftScanner::Scan(const ScanRequest& req) const {
  std::string err;
  if (!req.scanner.IsValid(&err)) throw InputError(err);
  if (req.mode == ScanMode::kScanning && !req.sweep.IsValid(&err)) throw InputError(err);
  ScanResult out;
  ScanMetadata& md = out.metadata;
  md.mode = req.mode;
  md.seed = req.seed;
  md.X_AS_true = req.X_AS_true;
  md.X_AS_believed = req.X_AS_believed;
  md.scanner = req.scanner;
  md.sweep = req.sweep;
  DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 1, 1, {});
  const bool has_patch = req.fine_skin && PatchFor(req, &patch, &md.defects);
  if (!req.fine_skin) {
    DefectPatch unused(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 1, 1, {});
    ScanRequest r2 = req;
    r2.fine_skin = true;
    PatchFor(r2, &unused, &md.defects);  // records only
    for (auto& r : md.defects) r.rendered = false;
  }
  const RayCaster scene = caster_.WithPatches(has_patch ? std::vector<DefectPatch>{patch} : std::vector<DefectPatch>{});
  if (req.mode == ScanMode::kOneShot) {
    out.cloud = ScanOneShot(scene, req.scanner, req.X_AS_true, req.seed, req.num_threads);
  } else {
    const auto poses = PanSweepPoses(req.X_AS_true, req.sweep);
    out.cloud = ScanSweep(scene, req.scanner, req.X_AS_true, poses, req.sweep, req.seed, req.num_threads);
  }
  md.frames = static_cast<int>(out.cloud.X_AS_frames_true.size());
  md.points = out.cloud.size();
  md.has_patch = has_patch;
  if (has_patch) {
    md.X_AP = patch.X_AP();
    md.patch_half_x_m = patch.half_x();
    md.patch_half_y_m = patch.half_y();
    md.patch_base_part = part_names_.at(static_cast<size_t>(patch.base_part()));
  }
  std::map<uint32_t, size_t> counts;
  for (uint32_t l : out.cloud.labels)
    if (l) ++counts[l];
  for (auto& r : md.defects) r.points = counts.count(r.id) ? counts[r.id] : 0;
  return out;
}

Eigen::Isometry3d ScannerPoseFacing(const Eigen::Vector3d& p_A, const Eigen::Vector3d& n_A, double standoff_m,
                                    const Eigen::Vector3d& x_hint_A) {
  if (!(n_A.norm() > 0)) throw InputError("ScannerPoseFacing: the normal must be non-zero");
  const Eigen::Vector3d z = -n_A.normalized();
  Eigen::Vector3d x = x_hint_A - x_hint_A.dot(z) * z;
  if (!(x.norm() > 1e-9)) throw InputError("ScannerPoseFacing: x_hint_A is parallel to the normal");
  x.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = p_A - standoff_m * z;
  return X;
}

namespace {

std::string J(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream o;
  o << std::setprecision(17) << v;
  return o.str();
}
std::string JV(const Eigen::Vector3d& v) { return "[" + J(v.x()) + ", " + J(v.y()) + ", " + J(v.z()) + "]"; }
std::string JPose(const Eigen::Isometry3d& X) {
  std::string s = "[";
  for (int r = 0; r < 4; ++r) {
    s += r ? ", [" : "[";
    for (int c = 0; c < 4; ++c) s += (c ? ", " : "") + J(X.matrix()(r, c));
    s += "]";
  }
  return s + "]";
}
std::string Q(const std::string& s) { return "\"" + s + "\""; }

}  // namespace

std::string ScanMetadataJson(const ScanMetadata& m) {
  std::ostringstream o;
  const ScannerModel& s = m.scanner;
  o << "{\n";
  o << "  \"mode\": " << Q(ScanModeName(m.mode)) << ",\n";
  o << "  \"seed\": " << m.seed << ",\n";
  o << "  \"frames\": " << m.frames << ",\n";
  o << "  \"points\": " << m.points << ",\n";
  o << "  \"X_AS_true\": " << JPose(m.X_AS_true) << ",\n";
  o << "  \"X_AS_believed\": " << JPose(m.X_AS_believed) << ",\n";
  o << "  \"scanner\": {\"hfov_rad\": " << J(s.hfov_rad) << ", \"vfov_rad\": " << J(s.vfov_rad)
    << ", \"min_range_m\": " << J(s.min_range_m) << ", \"max_range_m\": " << J(s.max_range_m)
    << ", \"resolution_m\": " << J(s.resolution_m) << ", \"sigma_m\": " << J(s.sigma_m)
    << ", \"sigma_ref_range_m\": " << J(s.sigma_ref_range_m) << ", \"sigma_range_exponent\": " << J(s.sigma_range_exponent)
    << ", \"sigma_incidence_exponent\": " << J(s.sigma_incidence_exponent)
    << ", \"max_incidence_rad\": " << J(s.max_incidence_rad) << ", \"min_signal\": " << J(s.min_signal)
    << ", \"full_signal\": " << J(s.full_signal) << ", \"random_dropout\": " << J(s.random_dropout)
    << ", \"target_points\": " << s.target_points
    << ", \"p_SP\": " << JV(s.p_SP) << "},\n";
  if (m.mode == ScanMode::kScanning) {
    const SweepOptions& w = m.sweep;
    o << "  \"sweep\": {\"frames\": " << w.frames << ", \"pan_range_rad\": " << J(w.pan_range_rad)
      << ", \"p_S_pivot\": " << JV(w.p_S_pivot) << ", \"axis_S\": " << JV(w.axis_S)
      << ", \"target_points\": " << w.target_points << ", \"registration_sigma_rad\": " << J(w.registration_sigma_rad)
      << ", \"registration_sigma_m\": " << J(w.registration_sigma_m) << "},\n";
  }
  o << "  \"patch\": ";
  if (m.has_patch)
    o << "{\"X_AP\": " << JPose(m.X_AP) << ", \"half_x_m\": " << J(m.patch_half_x_m) << ", \"half_y_m\": "
      << J(m.patch_half_y_m) << ", \"base_part\": " << Q(m.patch_base_part) << "},\n";
  else
    o << "null,\n";
  o << "  \"defects\": [";
  for (size_t i = 0; i < m.defects.size(); ++i) {
    const ScanDefectRecord& d = m.defects[i];
    o << (i ? ",\n" : "\n") << "    {\"id\": " << d.id << ", \"type\": " << Q(d.type) << ", \"profile\": " << Q(d.profile)
      << ", \"is_defect\": " << (d.is_defect ? "true" : "false") << ", \"rendered\": " << (d.rendered ? "true" : "false")
      << ", \"p_A\": " << JV(d.p_A) << ", \"normal_A\": " << JV(d.normal_A) << ", \"major_axis_A\": "
      << JV(d.major_axis_A) << ", \"depth_m\": " << J(d.depth_m) << ", \"size_x_m\": " << J(d.size_x_m)
      << ", \"size_y_m\": " << J(d.size_y_m) << ", \"orientation_rad\": " << J(d.orientation_rad)
      << ", \"points\": " << d.points << "}";
  }
  o << (m.defects.empty() ? "]\n" : "\n  ]\n");
  o << "}\n";
  return o.str();
}

}  // namespace preflight
