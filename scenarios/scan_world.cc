#include "scenarios/scan_world.h"

#include <cmath>
#include <limits>

#include "assets/fuselage_shape.h"
#include "scenarios/skin_patches.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/frames.h"
#include "sim/localization.h"
#include "sim/rng.h"

namespace preflight {
namespace {

constexpr double kMm = 1e-3;
constexpr double kMaxSkinDistanceM = 0.5;

Eigen::Vector3d V(const Vec3& v) { return {v[0], v[1], v[2]}; }

// The feature's tangent frame on `shape` at p: origin the skin point, z the outward normal,
// x = +X_A projected (as every scan patch's x axis).
struct SkinFrame {
  Eigen::Vector3d o, x, y, n;
  Eigen::Vector2d Local(const Eigen::Vector3d& p) const { return {(p - o).dot(x), (p - o).dot(y)}; }
  Eigen::Vector3d Point(const Eigen::Vector2d& q) const { return o + q.x() * x + q.y() * y; }
};

SkinFrame FrameAt(const FuselageShape& shape, const Eigen::Vector3d& p_A, const std::string& key) {
  double xs = 0, phi = 0;
  const double d = shape.Project(p_A, &xs, &phi);
  if (!(std::abs(d) <= kMaxSkinDistanceM))
    throw InputError(key + ": the point (" + std::to_string(p_A.x()) + ", " + std::to_string(p_A.y()) + ", " +
                     std::to_string(p_A.z()) + ") is " + std::to_string(std::abs(d)) +
                     " m from the skin (valid: within 0.5 m of the fuselage skin)");
  SkinFrame f;
  f.o = shape.Point(xs, phi);
  f.n = shape.Normal(xs, phi);
  SkinFeatureAxes(f.n, &f.x, &f.y);
  return f;
}

// A location given as center_A or a patch position (exactly one is set: the loader checks).
template <class T>
Eigen::Vector3d Location(const T& e, const A320Params& params, const std::string& key) {
  if (e.center_A) return V(*e.center_A);
  if (e.patch) return SkinPatchPoint(e.patch->name, e.patch->u_mm, e.patch->v_mm, params);
  throw InputError(key + ": needs center_A or patch");
}

// Angle in the feature frame of a direction given in a patch's u–v plane (u ≈ +X_A projected).
double PatchAngleInFeatureFrame(const std::string& patch, double deg, const A320Params& params, const SkinFrame& f) {
  const Eigen::Isometry3d X_AP = SkinPatchFrame(patch, params);
  const double a = deg * kDegToRad;
  const Eigen::Vector3d d = X_AP.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  return std::atan2(d.dot(f.y), d.dot(f.x));
}

DefectProfile ProfileOf(const std::string& name) {
  if (name == "gaussian") return DefectProfile::kGaussian;
  if (name == "cosine") return DefectProfile::kCosine;
  return DefectProfile::kSphericalCap;  // "spherical" (the loader admits only these three)
}

}  // namespace

void SkinFeatureAxes(const Eigen::Vector3d& n, Eigen::Vector3d* x, Eigen::Vector3d* y) {
  *x = Eigen::Vector3d::UnitX() - n.x() * n;
  if (x->norm() < 1e-6) *x = Eigen::Vector3d::UnitZ() - n.z() * n;  // nose tip
  x->normalize();
  *y = n.cross(*x);
}

std::vector<WorldSkinFeature> WorldSkinFeatures(const ResolvedWorld& world) {
  const A320Params params = WorldA320Params(world);
  const FuselageShape shape(params);
  std::vector<WorldSkinFeature> out;
  uint32_t next_id = 1;
  auto push = [&](SkinDefect d, const std::string& key) {
    d.id = next_id++;
    std::string err;
    if (!d.IsValid(&err)) throw InputError(key + ": " + err);
    out.push_back({std::move(d), key});
  };

  auto add_dents = [&](const auto& list, SkinFeatureType type, const std::string& name) {
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string key = "skin." + name + "[" + std::to_string(i) + "]";
      const auto& e = list[i];
      const SkinFrame f = FrameAt(shape, Location(e, params, key), key);
      SkinDefect d;
      d.type = type;
      d.profile = ProfileOf(e.profile);
      d.p_A = f.o;
      d.size_x_m = e.diameter_mm * kMm;
      d.depth_m = e.depth_mm * kMm;
      push(d, key);
    }
  };
  add_dents(world.skin.dents, SkinFeatureType::kDent, "dents");
  add_dents(world.skin.protrusions, SkinFeatureType::kProtrusion, "protrusions");

  for (size_t i = 0; i < world.skin.scratches.size(); ++i) {
    const std::string key = "skin.scratches[" + std::to_string(i) + "]";
    const auto& e = world.skin.scratches[i];
    std::vector<Eigen::Vector3d> pts;
    for (const Vec3& p : e.polyline_A) pts.push_back(V(p));
    for (const Vec2& q : e.polyline_uv_mm) pts.push_back(SkinPatchPoint(e.patch, q[0], q[1], params));
    if (pts.size() < 2)
      throw InputError(key + ": the polyline has " + std::to_string(pts.size()) +
                       " point(s) (valid: at least 2, in polyline_A or polyline_uv_mm)");
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : pts) c += p;
    c /= static_cast<double>(pts.size());
    const SkinFrame f = FrameAt(shape, c, key);
    SkinDefect d;
    d.type = SkinFeatureType::kScratch;
    d.p_A = f.o;
    for (const auto& p : pts) d.polyline_m.push_back(f.Local(p));
    d.width_m = e.width_mm * kMm;
    d.depth_m = e.depth_mm * kMm;
    // Footprint (the polyline's extent) for the record; the groove itself is the polyline.
    Eigen::Vector2d lo = d.polyline_m.front(), hi = lo;
    for (const auto& q : d.polyline_m) lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    d.size_x_m = std::max((hi - lo).norm(), d.width_m);
    d.size_y_m = d.width_m;
    push(d, key);
  }

  for (size_t i = 0; i < world.skin.holes.size(); ++i) {
    const std::string key = "skin.holes[" + std::to_string(i) + "]";
    const auto& e = world.skin.holes[i];
    const SkinFrame f = FrameAt(shape, Location(e, params, key), key);
    SkinDefect d;
    d.type = SkinFeatureType::kHole;
    d.p_A = f.o;
    d.size_x_m = e.diameter_mm * kMm;
    push(d, key);
  }

  for (size_t i = 0; i < world.skin.fasteners.size(); ++i) {
    const std::string key = "skin.fasteners[" + std::to_string(i) + "]";
    const auto& e = world.skin.fasteners[i];
    const SkinFrame f = FrameAt(shape, Location(e, params, key), key);
    SkinDefect d;
    d.type = SkinFeatureType::kRivetRow;
    d.profile = DefectProfile::kSphericalCap;
    d.p_A = f.o;
    if (e.patch) {
      d.orientation_rad = PatchAngleInFeatureFrame(e.patch->name, e.direction_deg, params, f);
    } else {
      const Eigen::Vector3d dir = V(e.direction_A);
      const Eigen::Vector2d q(dir.dot(f.x), dir.dot(f.y));
      if (!(q.norm() > 1e-6))
        throw InputError(key + ".direction_A: the direction is normal to the skin (valid: a direction along the skin)");
      d.orientation_rad = std::atan2(q.y(), q.x());
    }
    d.count = static_cast<int>(e.count);
    d.pitch_m = e.pitch_mm * kMm;
    d.size_x_m = e.head_diameter_mm * kMm;
    d.countersunk = e.height_mm < 0;
    d.depth_m = std::abs(e.height_mm) * kMm;
    if (!(d.depth_m > 0))
      throw InputError(key + ".height_mm: 0 gives no head (valid: > 0 domed, < 0 countersunk recess)");
    push(d, key);
  }

  for (size_t i = 0; i < world.skin.repair_patches.size(); ++i) {
    const std::string key = "skin.repair_patches[" + std::to_string(i) + "]";
    const auto& e = world.skin.repair_patches[i];
    const SkinFrame f = FrameAt(shape, Location(e, params, key), key);
    double rot = e.rotation_deg * kDegToRad;
    if (e.patch) rot = PatchAngleInFeatureFrame(e.patch->name, e.rotation_deg, params, f);
    if (!(e.thickness_mm > 0)) continue;  // a flush doubler: nothing the scanner can see
    SkinDefect d;
    d.type = SkinFeatureType::kRepairPatch;
    d.p_A = f.o;
    d.orientation_rad = rot;
    d.size_x_m = e.width_mm * kMm;
    d.size_y_m = e.height_mm * kMm;
    d.depth_m = e.thickness_mm * kMm;
    d.bevel_m = std::min(0.004, 0.25 * std::min(d.size_x_m, d.size_y_m));
    push(d, key);
    if (!e.riveted) continue;
    // Four rows of domed rivets 10 mm inside the edges, running counter-clockwise.
    const double inset = 0.010, pitch = 0.025;
    const double hx = 0.5 * d.size_x_m - inset, hy = 0.5 * d.size_y_m - inset;
    if (hx <= 0 || hy <= 0) continue;
    const Eigen::Rotation2Dd R(rot);
    const Eigen::Vector2d corners[4] = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d a = corners[k], b = corners[(k + 1) % 4];
      SkinDefect r;
      r.type = SkinFeatureType::kRivetRow;
      r.profile = DefectProfile::kSphericalCap;
      r.p_A = FrameAt(shape, f.Point(R * a), key).o;  // on the skin, not the tangent plane
      const Eigen::Vector2d ab = R * (b - a);
      r.orientation_rad = std::atan2(ab.y(), ab.x());
      r.count = std::max(1, static_cast<int>(std::floor(ab.norm() / pitch)));
      r.pitch_m = ab.norm() / r.count;
      r.size_x_m = 0.005;
      r.depth_m = 0.15e-3;
      push(r, key + ".rivets[" + std::to_string(k) + "]");
    }
  }
  return out;
}

ScannerModel WorldScannerModel(const ResolvedWorld& world) {
  const auto& s = world.scanner;
  ScannerModel m = ScannerModelFromRig(BuiltinScannerRig());
  m.sigma_m = s.noise_sigma_mm * kMm;
  m.sigma_ref_range_m = s.standoff_m;  // σ is stated at the standoff: what the scan gets there
  m.target_points = static_cast<int>(s.points);
  m.max_incidence_rad = std::max(1e-3, s.dropouts.grazing_deg * kDegToRad);
  m.min_signal = s.dropouts.dark_albedo;
  m.full_signal = std::max(m.full_signal, m.min_signal + 0.05);
  m.random_dropout = std::min(s.dropouts.random_fraction, 0.99);
  std::string err;
  if (!m.IsValid(&err)) throw InputError("scanner: " + err);
  return m;
}

SweepOptions WorldSweepOptions(const ResolvedWorld& world) {
  const auto& s = world.scanner;
  SweepOptions o;
  o.frames = static_cast<int>(s.frames);
  o.pan_range_rad = s.sweep_pan_deg * kDegToRad;
  o.registration_sigma_m = s.registration_error_mm * kMm;
  std::string err;
  if (!o.IsValid(&err)) throw InputError("scanner: " + err);
  return o;
}

namespace {

A320Params AssumedParams(const ResolvedWorld& world) {
  A320Params p = WorldA320Params(world);
  p.height_offset = world.aircraft.prior.assumed_height_offset_m;
  return p;
}

WorldScanTarget TargetOn(const FuselageShape& shape, const Eigen::Vector3d& p_A, const std::string& id,
                         double max_distance) {
  double xs = 0, phi = 0;
  const double d = shape.Project(p_A, &xs, &phi);
  if (!(std::abs(d) <= max_distance))
    throw InputError("scan target '" + id + "': (" + std::to_string(p_A.x()) + ", " + std::to_string(p_A.y()) + ", " +
                     std::to_string(p_A.z()) + ") is " + std::to_string(std::abs(d)) +
                     " m from the skin (valid: within " + std::to_string(max_distance) + " m of the fuselage skin)");
  return {id, shape.Point(xs, phi), shape.Normal(xs, phi)};
}

}  // namespace

std::vector<WorldScanTarget> WorldScanTargets(const ResolvedWorld& world) {
  const A320Params params = AssumedParams(world);
  const FuselageShape shape(params);
  std::vector<WorldScanTarget> out;
  for (size_t i = 0; i < world.scanner.targets.size(); ++i) {
    const auto& t = world.scanner.targets[i];
    const std::string id = t.id.empty() ? "S" + std::to_string(i + 1) : t.id;
    const Eigen::Vector3d p = Location(t, params, "scanner.targets[" + std::to_string(i) + "]");
    out.push_back(TargetOn(shape, p, id, kMaxSkinDistanceM));
  }
  return out;
}

WorldScanTarget FindScanTarget(const ResolvedWorld& world, const std::string& id) {
  std::string valid;
  for (const WorldScanTarget& t : WorldScanTargets(world)) {
    if (t.id == id) return t;
    valid += (valid.empty() ? "" : ", ") + t.id;
  }
  throw InputError("unknown scan target '" + id + "' (valid: " + (valid.empty() ? "none: scanner.targets is empty" : valid) +
                   ")");
}

WorldScanTarget ScanTargetAt(const ResolvedWorld& world, const Eigen::Vector3d& p_A, const std::string& id) {
  const FuselageShape shape(AssumedParams(world));
  return TargetOn(shape, p_A, id, 1.0);
}

StationPose PlanScanStation(const WorldScanTarget& target, double standoff_m, ScannerAim* aim_out) {
  const ScannerRigConfig rig = BuiltinScannerRig();
  // Horizontal direction from the target towards the robot: the skin normal's ground
  // projection (under the belly or over the top: towards port, -Y).
  Eigen::Vector2d nh(target.n_A.x(), target.n_A.y());
  if (nh.norm() < 0.2) nh = Eigen::Vector2d(0.0, target.p_A.y() >= 0 ? 1.0 : -1.0);
  nh.normalize();
  const double heading = std::atan2(-nh.y(), -nh.x());  // the robot faces the skin
  StationPose best;
  ScannerAim best_aim;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= 140; ++i) {
    const double d = 0.2 + 0.02 * i;
    const Eigen::Vector2d xy = target.p_A.head<2>() + d * nh;
    const Eigen::Isometry3d X_AR = PlanarPose(xy.x(), xy.y(), heading);
    const ScannerAim aim = AimScanner(rig, X_AR, target.p_A, target.n_A, standoff_m);
    // Reachable poses first, then the smallest incidence; unreachable ones by how far off the
    // range is (so a best effort still points at the target).
    const double cost = aim.reachable ? aim.incidence : 10.0 + std::abs(aim.range - standoff_m) + aim.incidence;
    if (cost < best_cost - 1e-12) {
      best_cost = cost;
      best = {xy.x(), xy.y(), heading};
      best_aim = aim;
    }
  }
  if (aim_out) *aim_out = best_aim;
  return best;
}

namespace {

// The rig aimed at plan->target from the believed robot pose; the same joint state on the true
// pose gives the true scanner pose (the robot does not know its localization error).
void AimFromBelievedPose(double standoff_m, ScanPlan* plan) {
  const ScannerRigConfig rig = BuiltinScannerRig();
  plan->aim = AimScanner(rig, plan->X_AR_believed, plan->target.p_A, plan->target.n_A, standoff_m);
  const Eigen::Isometry3d X_RS_cmd = X_RS(rig, plan->aim.state);
  plan->request.X_AS_believed = plan->X_AR_believed * X_RS_cmd;
  plan->request.X_AS_true = plan->X_AR_true * X_RS_cmd;
  plan->pose_error = plan->request.X_AS_believed.inverse() * plan->request.X_AS_true;
}

}  // namespace

ScanPlan PlanScan(const ResolvedWorld& world, uint64_t seed, const WorldScanTarget& target,
                  std::optional<ScanMode> mode) {
  ScanPlan plan;
  plan.target = target;
  ScanRequest& req = plan.request;
  req.mode = mode ? *mode : ParseScanMode(world.scanner.mode);
  req.scanner = WorldScannerModel(world);
  req.sweep = WorldSweepOptions(world);
  for (WorldSkinFeature& f : WorldSkinFeatures(world)) req.defects.push_back(std::move(f.defect));
  req.seed = DeriveSeed(seed, "scan/" + target.id);
  const double standoff = world.scanner.standoff_m;

  // The station: an explicit robot pose with the target's id, else the planned scan station
  // with its own localization error draw.
  Eigen::Isometry3d X_AR_believed, X_AR_true;
  const Station* explicit_station = nullptr;
  for (const Station& s : world.stations)
    if (s.id == target.id) explicit_station = &s;
  if (explicit_station) {
    plan.station_id = explicit_station->id;
    plan.station_planned = false;
    X_AR_believed = BelievedPoseOf(*explicit_station);
    X_AR_true = TruePoseOf(*explicit_station);
  } else {
    const StationPose p = PlanScanStation(target, standoff, nullptr);
    plan.station_id = "scan/" + target.id;
    plan.station_planned = true;
    X_AR_believed = PlanarPose(p.x_m, p.y_m, p.heading_rad);
    const LocalizationError e = SampleLocalizationError(ToLocalizationModel(world.robot.pose_error),
                                                        DeriveSeed(seed, "robot.pose_error/scan/" + target.id));
    X_AR_true = TruePose(X_AR_believed, e);
  }
  plan.X_AR_believed = X_AR_believed;
  plan.X_AR_true = X_AR_true;
  AimFromBelievedPose(standoff, &plan);
  return plan;
}

namespace {

// A scan from a station the robot drives to from `from`'s (the close-ups', the survey retakes'):
// `target` at `standoff_m`, planned on the believed pose; the localization error there is
// `from`'s (a localizer's error persists over a short drive) plus the odometry of the drive.
// `id` names the station and draws the seeds (the target keeps the id reports use).
ScanPlan PlanDriveAndScan(const ResolvedWorld& world, uint64_t seed, const ScanPlan& from, WorldScanTarget target,
                          const std::string& id, double standoff_m, ScanMode mode) {
  ScanPlan plan;
  plan.target = std::move(target);
  ScanRequest& req = plan.request;
  req.mode = mode;
  req.scanner = from.request.scanner;
  req.sweep = from.request.sweep;
  req.defects = from.request.defects;
  req.seed = DeriveSeed(seed, "scan/" + id);

  const StationPose p = PlanScanStation(plan.target, standoff_m, nullptr);
  plan.station_id = "scan/" + id;
  plan.station_planned = true;
  plan.X_AR_believed = PlanarPose(p.x_m, p.y_m, p.heading_rad);
  // The first station's error (true − believed position in A, heading about the robot's Z)...
  const Eigen::Vector3d dt = from.X_AR_true.translation() - from.X_AR_believed.translation();
  const Eigen::Matrix3d dR = from.X_AR_believed.linear().transpose() * from.X_AR_true.linear();
  LocalizationError e;
  e.dx = dt.x();
  e.dy = dt.y();
  e.dheading = std::atan2(dR(1, 0), dR(0, 0));
  // ...plus the odometry of the drive between the two stations.
  const double driven = (plan.X_AR_believed.translation() - from.X_AR_believed.translation()).head<2>().norm();
  Rng rng(DeriveSeed(seed, "robot.odometry/" + id));
  e.dx += rng.Normal(0.0, 0.01 * driven);
  e.dy += rng.Normal(0.0, 0.01 * driven);
  e.dheading += rng.Normal(0.0, 0.3 * kDegToRad * driven);
  plan.X_AR_true = TruePose(plan.X_AR_believed, e);

  AimFromBelievedPose(standoff_m, &plan);
  return plan;
}

}  // namespace

ScanPlan PlanCloseupScan(const ResolvedWorld& world, uint64_t seed, const ScanPlan& survey,
                         const Eigen::Vector3d& target_A, double standoff_m, int index) {
  WorldScanTarget target = ScanTargetAt(world, target_A, survey.target.id + "/closeup/" + std::to_string(index));
  // The skin where the survey measured it (issue 22): the reported point lies off the assumed
  // skin by the survey station's pose error along the normal (plus the CAD's own deviation).
  // Planned from the assumed skin, a robot 10 cm closer than it believes ended its close-up
  // under the scanner's minimum range with an empty cloud; planned from the measured one, the
  // close-up's true standoff is the commanded one, since that error persists over the drive.
  const double measured_off = (target_A - target.p_A).dot(target.n_A);
  target.p_A += measured_off * target.n_A;
  const std::string id = target.id;
  return PlanDriveAndScan(world, seed, survey, std::move(target), id, standoff_m, ScanMode::kOneShot);
}

ScanPlan PlanSurveyRetake(const ResolvedWorld& world, uint64_t seed, const ScanPlan& first, double skin_offset_m,
                          int index) {
  WorldScanTarget target = first.target;
  target.p_A += skin_offset_m * target.n_A;
  return PlanDriveAndScan(world, seed, first, std::move(target), first.target.id + "/survey/" + std::to_string(index),
                          world.scanner.standoff_m, first.request.mode);
}

ScanMode ParseScanMode(const std::string& text) {
  if (text == "one-shot") return ScanMode::kOneShot;
  if (text == "scanning") return ScanMode::kScanning;
  throw InputError("scan mode '" + text + "' is not valid (valid: one-shot, scanning)");
}

}  // namespace preflight
