#include "scenarios/runner.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "assets/a320.h"
#include "assets/fuselage_shape.h"
#include "scenarios/dial_gauge.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/frames.h"
#include "sim/scanner_rig.h"

namespace preflight {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// A report matches a true feature when its centre or deepest point is within this of the
/// feature's footprint (m): a few point spacings, well below the spacing of the features in the
/// examples (≥ 25 mm).
constexpr double kMatchToleranceM = 5e-3;
/// A defect counts (is scored) when the cloud covers it: a point within this distance (m) of
/// its centre (scratches: of at least half of their polyline, sampled every 2 mm).
constexpr double kCoverRadiusM = 2.0e-3;

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string Mm(double m, int prec = 2) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, m * 1e3);
  return b;
}


double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double L2 = ab.squaredNorm();
  const double t = L2 > 0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Geometry of one true feature in A (true airframe).
struct Truth {
  const ScanDefectRecord* record = nullptr;
  const SkinDefect* defect = nullptr;
  Eigen::Vector3d x, y;          // unrotated feature axes in A
  Eigen::Vector3d u, v;          // rotated (orientation) axes in A
  double length_m = 0;           // scratch polyline length / diameter
  Eigen::Vector3d dir_A = Eigen::Vector3d::UnitX();  // long axis (scratches: principal direction)

  Eigen::Vector2d LocalXY(const Eigen::Vector3d& p_A) const {
    const Eigen::Vector3d d = p_A - record->p_A;
    return {d.dot(x), d.dot(y)};
  }
  Eigen::Vector2d LocalUV(const Eigen::Vector3d& p_A) const {
    const Eigen::Vector3d d = p_A - record->p_A;
    return {d.dot(u), d.dot(v)};
  }
  // Distance (m) in the tangent plane from p_A to the feature's footprint (0 inside).
  double FootprintDistance(const Eigen::Vector3d& p_A) const {
    const SkinDefect& d = *defect;
    switch (d.type) {
      case SkinFeatureType::kDent:
      case SkinFeatureType::kProtrusion:
      case SkinFeatureType::kHole: {
        const double r = 0.5 * std::max(d.size_x_m, d.size_y_m);
        return std::max(0.0, LocalUV(p_A).norm() - r);
      }
      case SkinFeatureType::kScratch: {
        const Eigen::Vector2d q = LocalXY(p_A);
        double best = std::numeric_limits<double>::infinity();
        for (size_t i = 1; i < d.polyline_m.size(); ++i)
          best = std::min(best, SegmentDistance(q, d.polyline_m[i - 1], d.polyline_m[i]));
        return std::max(0.0, best - 0.5 * d.width_m);
      }
      case SkinFeatureType::kRivetRow: {
        const Eigen::Vector2d q = LocalUV(p_A);
        const double len = (d.count - 1) * d.pitch_m;
        return std::max(0.0, SegmentDistance(q, {0, 0}, {len, 0}) - 0.5 * d.size_x_m);
      }
      case SkinFeatureType::kRepairPatch: {
        const Eigen::Vector2d q = LocalUV(p_A).cwiseAbs() - Eigen::Vector2d(0.5 * d.size_x_m, 0.5 * d.size_y_m);
        return q.cwiseMax(0.0).norm();
      }
    }
    return std::numeric_limits<double>::infinity();
  }
};

Truth MakeTruth(const ScanDefectRecord& r, const SkinDefect& d) {
  Truth t;
  t.record = &r;
  t.defect = &d;
  SkinFeatureAxes(r.normal_A, &t.x, &t.y);
  const double c = std::cos(d.orientation_rad), s = std::sin(d.orientation_rad);
  t.u = c * t.x + s * t.y;
  t.v = -s * t.x + c * t.y;
  t.length_m = std::max(d.size_x_m, d.size_y_m);
  t.dir_A = t.u;
  if (d.type == SkinFeatureType::kScratch) {
    double L = 0;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (size_t i = 1; i < d.polyline_m.size(); ++i) L += (d.polyline_m[i] - d.polyline_m[i - 1]).norm();
    for (const auto& q : d.polyline_m) mean += q;
    mean /= static_cast<double>(d.polyline_m.size());
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    for (const auto& q : d.polyline_m) C += (q - mean) * (q - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
    const Eigen::Vector2d e = es.eigenvectors().col(1);
    t.length_m = L;
    t.dir_A = (e.x() * t.x + e.y() * t.y).normalized();
  }
  return t;
}

// Presence of cloud points near a query point (2D hash of the noise-free base points in S x/y).
class Coverage {
 public:
  explicit Coverage(const ScanCloud& cloud) {
    for (size_t i = 0; i < cloud.size(); ++i) {
      const Eigen::Vector3f& p = cloud.base_points_S[i];
      cells_[Key(p.x(), p.y())].push_back(static_cast<uint32_t>(i));
    }
    pts_ = &cloud.base_points_S;
  }
  bool Near(const Eigen::Vector3d& p_S, double r) const {
    const int64_t cx = Cell(p_S.x()), cy = Cell(p_S.y());
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = cells_.find(Pack(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (uint32_t i : it->second)
          if (((*pts_)[i].cast<double>() - p_S).norm() <= r) return true;
      }
    return false;
  }

 private:
  static constexpr double kCell = 2.5e-3;
  static int64_t Cell(double v) { return static_cast<int64_t>(std::floor(v / kCell)); }
  static uint64_t Pack(int64_t a, int64_t b) {
    return (static_cast<uint64_t>(a + (1 << 30)) << 32) ^ static_cast<uint64_t>(b + (1 << 30));
  }
  static uint64_t Key(float x, float y) { return Pack(Cell(x), Cell(y)); }
  std::unordered_map<uint64_t, std::vector<uint32_t>> cells_;
  const std::vector<Eigen::Vector3f>* pts_ = nullptr;
};

bool Covered(const Truth& t, const Coverage& cov, const Eigen::Isometry3d& X_SA) {
  const SkinDefect& d = *t.defect;
  if (d.type != SkinFeatureType::kScratch) return cov.Near(X_SA * t.record->p_A, kCoverRadiusM);
  int total = 0, hit = 0;
  for (size_t i = 1; i < d.polyline_m.size(); ++i) {
    const Eigen::Vector2d a = d.polyline_m[i - 1], b = d.polyline_m[i];
    const int n = std::max(1, static_cast<int>((b - a).norm() / 2e-3));
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d q = a + (b - a) * (k + 0.5) / n;
      ++total;
      hit += cov.Near(X_SA * (t.record->p_A + q.x() * t.x + q.y() * t.y), kCoverRadiusM);
    }
  }
  return total > 0 && 2 * hit >= total;
}

double LineAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& n) {
  // Angle between the lines of a and b projected on the plane of normal n, in [0, 90].
  const Eigen::Vector3d pa = (a - a.dot(n) * n).normalized(), pb = (b - b.dot(n) * n).normalized();
  const double c = std::min(1.0, std::abs(pa.dot(pb)));
  return std::acos(c) / kDegToRad;
}

const char* StatusName(CloudInspectionStatus s) {
  switch (s) {
    case CloudInspectionStatus::kOk:
      return "ok";
    case CloudInspectionStatus::kInvalidOptions:
      return "invalid_options";
    case CloudInspectionStatus::kInconclusive:
      return "inconclusive";
  }
  return "?";
}

// The cloud as the inspector takes it (points in S, double).
std::vector<Eigen::Vector3d> PointsOf(const ScanCloud& cloud) {
  std::vector<Eigen::Vector3d> pts(cloud.size());
  for (size_t i = 0; i < pts.size(); ++i) pts[i] = cloud.points_S[i].cast<double>();
  return pts;
}

}  // namespace

const char* ReferencePolicyName(ReferencePolicy p) {
  switch (p) {
    case ReferencePolicy::kNever:
      return "never";
    case ReferencePolicy::kRadome:
      return "radome";
    case ReferencePolicy::kAlways:
      return "always";
  }
  return "?";
}

ReferencePolicy ParseReferencePolicy(const std::string& text) {
  if (text == "never") return ReferencePolicy::kNever;
  if (text == "radome") return ReferencePolicy::kRadome;
  if (text == "always") return ReferencePolicy::kAlways;
  throw InputError("reference policy '" + text + "' is not valid (valid: never, radome, always)");
}

RunOptions::RunOptions() : inspector(OptionsForScanner(BuiltinScannerRig())) {
  walkaround_options.keep_images = true;  // the collector writes the views it needs, then drops them
}

bool RunOptions::IsValid(std::string* error) const {
  if (!inspector.IsValid(error)) return false;
  if (!closeup.IsValid(error)) return false;
  if (!survey.IsValid(error)) return false;
  if (!walkaround_options.IsValid(error)) return false;
  if (!(depth_err_limit_pct > 0 && std::isfinite(depth_err_limit_pct))) {
    if (error) *error = "depth error limit " + std::to_string(depth_err_limit_pct) + " % must be > 0";
    return false;
  }
  for (double a : alpha_study_deg)
    if (!(a > 0 && a < 90)) {
      if (error) *error = "alpha study value " + std::to_string(a) + " deg must be in (0, 90)";
      return false;
    }
  return true;
}

void ScoreScan(const std::string& case_id, const ScanPlan& plan, const ScanResult& scan,
               const CloudInspectionResult& verdict, const RunOptions& options, const AircraftScanner* scanner,
               CloudScore* score, std::vector<DefectScore>* defects, std::vector<std::string>* failures) {
  const Eigen::Isometry3d& X_AS_true = scan.metadata.X_AS_true;
  const Eigen::Isometry3d& X_AS_believed = plan.request.X_AS_believed;
  const Eigen::Isometry3d X_SA = X_AS_true.inverse();
  *score = CloudScore{};
  score->case_id = case_id;
  score->scan_id = plan.target.id;
  score->seed = plan.request.seed;
  score->mode = ScanModeName(plan.request.mode);
  score->points = static_cast<int>(scan.cloud.size());
  score->status = StatusName(verdict.status);
  score->angle_threshold_deg = verdict.options.angle_threshold / kDegToRad;
  const CloudStageTimings& tm = verdict.timings;
  score->d1_s = tm.d1_smoothing, score->d2_s = tm.d2_normals, score->d3_s = tm.d3_segmentation;
  score->d4_s = tm.d4_labelling, score->c1_s = tm.c1_projection, score->c2_s = tm.c2_preparation;
  score->c3_s = tm.c3_reconstruction, score->c4_s = tm.c4_extraction, score->inspect_s = tm.total;
  defects->clear();
  failures->clear();

  // Truths with points in the cloud.
  std::vector<Truth> truths;
  for (const ScanDefectRecord& r : scan.metadata.defects) {
    if (r.points == 0) continue;
    for (const SkinDefect& d : plan.request.defects)
      if (d.id == r.id) truths.push_back(MakeTruth(r, d));
  }
  const Coverage coverage(scan.cloud);
  std::vector<bool> scored(truths.size());
  for (size_t t = 0; t < truths.size(); ++t)
    scored[t] = !truths[t].defect->IsDefect() || Covered(truths[t], coverage, X_SA);

  // Match reports to truths (report points are in the true S: map with the TRUE pose here).
  const auto& reps = verdict.defects;
  std::vector<std::vector<size_t>> matches(reps.size());
  for (size_t k = 0; k < reps.size(); ++k) {
    const Eigen::Vector3d c = X_AS_true * reps[k].centre_S, e = X_AS_true * reps[k].deepest_S;
    for (size_t t = 0; t < truths.size(); ++t)
      if (std::min(truths[t].FootprintDistance(c), truths[t].FootprintDistance(e)) <= kMatchToleranceM)
        matches[k].push_back(t);
  }
  for (size_t k = 0; k < reps.size(); ++k) {
    if (reps[k].type == CloudDefectType::kFeature) continue;
    ++score->reported_defects;
    bool real = false, feature = false, ignored = false;
    for (size_t t : matches[k]) {
      if (!truths[t].defect->IsDefect())
        feature = true;
      else if (scored[t])
        real = true;
      else
        ignored = true;  // a partly scanned defect at the cloud's edge: neither hit nor false
    }
    if (real || ignored) continue;
    if (feature) {
      ++score->features_as_defects;
      failures->push_back("feature reported as a defect: " + std::string(ToString(reps[k].type)) + " at S (" +
                          Mm(reps[k].centre_S.x(), 1) + ", " + Mm(reps[k].centre_S.y(), 1) + ") mm, depth " +
                          Mm(-reps[k].depth) + " mm (< 0 inward)");
    } else {
      ++score->false_defects;
      failures->push_back("false defect: " + std::string(ToString(reps[k].type)) + " at S (" +
                          Mm(reps[k].centre_S.x(), 1) + ", " + Mm(reps[k].centre_S.y(), 1) + ") mm, depth " +
                          Mm(-reps[k].depth) + " mm (< 0 inward), " + std::to_string(reps[k].point_count) + " points");
    }
  }

  // Each real report counts for one defect: the nearest matching scored one (the distance used to
  // pick the best report below). More than one report on a defect: the others are duplicates.
  std::vector<int> reports_on(truths.size(), 0);
  for (size_t k = 0; k < reps.size(); ++k) {
    if (reps[k].type == CloudDefectType::kFeature) continue;
    int nearest = -1;
    double nearest_d = std::numeric_limits<double>::infinity();
    for (size_t t : matches[k]) {
      if (!scored[t] || !truths[t].defect->IsDefect()) continue;
      const Truth& tr = truths[t];
      const double dist = tr.defect->type == SkinFeatureType::kScratch
                              ? tr.FootprintDistance(X_AS_true * reps[k].centre_S)
                              : (X_AS_true * reps[k].deepest_S - tr.record->p_A).norm();
      if (dist < nearest_d) nearest_d = dist, nearest = static_cast<int>(t);
    }
    if (nearest >= 0) ++reports_on[nearest];
  }

  // The dial gauge needs the scan's fine patch (the true geometry).
  DefectPatch patch(Eigen::Isometry3d::Identity(), BaseSurface::Plane(), 1, 1, {});
  const bool has_patch = scanner && scan.metadata.has_patch && scanner->PatchFor(plan.request, &patch, nullptr);

  for (size_t t = 0; t < truths.size(); ++t) {
    if (!scored[t]) continue;
    const Truth& tr = truths[t];
    const ScanDefectRecord& r = *tr.record;
    const SkinDefect& d = *tr.defect;
    DefectScore s;
    s.case_id = case_id;
    s.scan_id = plan.target.id;
    s.truth_id = r.id;
    s.type = r.type;
    s.is_defect = d.IsDefect();
    s.true_depth_mm = r.depth_m * 1e3;
    s.true_size_mm = tr.length_m * 1e3;
    s.true_width_mm = (d.type == SkinFeatureType::kScratch ? d.width_m : r.size_y_m) * 1e3;
    s.points = static_cast<int>(r.points);
    // Best real report: the matching non-feature report whose deepest point is nearest the
    // truth's centre (scratches: nearest the polyline).
    const CloudDefect* best = nullptr;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < reps.size(); ++k) {
      if (std::find(matches[k].begin(), matches[k].end(), t) == matches[k].end()) continue;
      if (reps[k].type == CloudDefectType::kFeature) {
        s.reported_as_feature = true;
        continue;
      }
      const double dist = d.type == SkinFeatureType::kScratch
                              ? tr.FootprintDistance(X_AS_true * reps[k].centre_S)
                              : (X_AS_true * reps[k].deepest_S - r.p_A).norm();
      if (dist < best_d) best_d = dist, best = &reps[k];
    }
    s.detected = best != nullptr;
    s.reports = reports_on[t];
    if (best) {
      s.reported_as_feature = false;
      s.measured_depth_mm = -best->depth * 1e3;
      s.measured_length_mm = best->length * 1e3;
      s.measured_width_mm = best->width * 1e3;
      // The report's type must be the truth's (a hole may read as a dent: its points are missing).
      const bool type_ok = (d.type == SkinFeatureType::kDent && best->type == CloudDefectType::kDent) ||
                           (d.type == SkinFeatureType::kProtrusion && best->type == CloudDefectType::kProtrusion) ||
                           (d.type == SkinFeatureType::kScratch && best->type == CloudDefectType::kScratch) ||
                           d.type == SkinFeatureType::kHole;
      s.type_mismatch = !type_ok;
      if (d.type != SkinFeatureType::kHole && std::abs(s.true_depth_mm) > 0) {
        // sign(true)·(measured − true): |measured| − |true| when the senses agree; a report of the
        // wrong sense counts its whole distance from the truth.
        s.depth_error_mm = (s.true_depth_mm < 0 ? -1.0 : 1.0) * (s.measured_depth_mm - s.true_depth_mm);
        s.depth_error_pct = 100.0 * s.depth_error_mm / std::abs(s.true_depth_mm);
      }
      s.closeup = best->closeup;
      s.survey_depth_mm = -(best->closeup ? best->survey_depth : best->depth) * 1e3;
      if (std::isfinite(s.depth_error_pct))
        s.survey_depth_error_pct =
            100.0 * (std::abs(s.survey_depth_mm) - std::abs(s.true_depth_mm)) / std::abs(s.true_depth_mm);
      if (d.type == SkinFeatureType::kScratch)
        s.orientation_error_deg = LineAngleDeg(X_AS_true.linear() * best->direction_S, tr.dir_A, r.normal_A);
      // Location: the reported centre in A (believed pose) against the true centre; the pose
      // error alone moves the same scanner-frame point by |X_AS_believed·c − X_AS_true·c|.
      const Eigen::Vector3d c_S = d.type == SkinFeatureType::kScratch ? best->centre_S : best->deepest_S;
      s.location_error_mm = ((X_AS_believed * c_S) - r.p_A).norm() * 1e3;
      s.pose_explained_location_error_mm = ((X_AS_believed * c_S) - (X_AS_true * c_S)).norm() * 1e3;
      if (d.type == SkinFeatureType::kScratch) {
        // A scratch's centre is not a point of the polyline: locate against the footprint.
        const double off = tr.FootprintDistance(X_AS_true * c_S);
        s.location_error_mm = s.pose_explained_location_error_mm + off * 1e3;
      }
    }
    if (has_patch && (d.type == SkinFeatureType::kDent || d.type == SkinFeatureType::kProtrusion)) {
      const Eigen::Vector3d q = patch.X_AP().inverse() * r.p_A;
      const HeightFunction h = [&patch](double x, double y) { return patch.Height(x, y); };
      const HeightFunction b = [&patch](double x, double y) { return patch.base().Height(x, y); };
      const DialGaugeResult g = DialGaugeMax(h, b, q.head<2>(),
                                             d.type == SkinFeatureType::kDent ? DialGaugeSense::kDent
                                                                              : DialGaugeSense::kProtrusion);
      s.dial_gauge_depth_mm = g.value_m * 1e3;
    }
    if (s.is_defect) {
      ++score->true_defects;
      if (s.reports > 1) {
        score->duplicate_reports += s.reports - 1;
        failures->push_back(std::to_string(s.reports) + " reports on " + s.type + " #" + std::to_string(s.truth_id) +
                            " (one expected)");
      }
      if (s.detected && s.type_mismatch) {
        ++score->wrong_type;
        failures->push_back(s.type + " #" + std::to_string(s.truth_id) + " reported as a " + ToString(best->type) +
                            " (true depth " + Mm(r.depth_m) + " mm, measured " + Mm(-best->depth) + " mm; < 0 inward)");
      }
      if (s.detected) {
        ++score->detected_defects;
        if (std::isfinite(s.depth_error_pct) && std::abs(s.depth_error_pct) > options.depth_err_limit_pct)
          failures->push_back("depth error " + std::to_string(static_cast<int>(std::lround(s.depth_error_pct))) +
                              " % on " + s.type + " #" + std::to_string(s.truth_id) + " (true " +
                              Mm(std::abs(r.depth_m)) + " mm, measured " + Mm(std::abs(best->depth)) + " mm)");
      } else {
        failures->push_back("missed " + s.type + " #" + std::to_string(s.truth_id) + " (" + Mm(std::abs(r.depth_m)) +
                            " mm deep, " + Mm(tr.length_m, 0) + " mm" +
                            (s.reported_as_feature ? ", reported as a screw/rivet feature" : "") + ")");
      }
    }
    defects->push_back(std::move(s));
  }
}

std::string VerdictJson(const CloudInspectionResult& v) {
  using nlohmann::ordered_json;
  auto vec = [](const Eigen::Vector3d& p) { return ordered_json{p.x(), p.y(), p.z()}; };
  ordered_json j;
  j["format"] = "preflight-verdict/1";
  j["status"] = StatusName(v.status);
  j["reason"] = v.reason;
  const CloudInspectorOptions& o = v.options;
  j["options"] = {{"backend", o.backend == CloudBackend::kGrid ? "grid" : "pcl"},
                  {"angle_threshold_deg", o.angle_threshold / kDegToRad},
                  {"curvature_threshold", o.curvature_threshold},
                  {"mls_radius_m", o.mls_radius},
                  {"normal_radius_m", o.normal_radius},
                  {"residual_detection", o.residual_detection},
                  {"surface_fit_order", o.surface_fit_order},
                  {"detect_features", o.detect_features},
                  {"noise_sigma_m", o.noise_sigma},
                  {"min_defect_depth_m", o.min_defect_depth}};
  j["num_points"] = v.num_points;
  j["num_candidate_points"] = v.num_candidate_points;
  j["num_regions"] = v.num_regions;
  j["spacing_m"] = v.spacing;
  j["smoothed_noise_m"] = v.smoothed_noise;
  j["mean_normal_S"] = vec(v.mean_normal_S);
  if (v.reference_registered)  // only then: earlier verdicts keep their bytes
    j["reference_registration"] = {{"translation_m", v.registration_translation},
                                   {"rotation_deg", v.registration_rotation / kDegToRad}};
  ordered_json ds = ordered_json::array();
  for (const CloudDefect& d : v.defects) {
    ordered_json e;
    e["type"] = ToString(d.type);
    e["depth_m"] = d.depth;
    e["length_m"] = d.length;
    e["width_m"] = d.width;
    e["orientation_rad"] = d.orientation;
    e["direction_S"] = vec(d.direction_S);
    e["direction_A"] = vec(d.direction_A);
    e["centre_S"] = vec(d.centre_S);
    e["centre_A"] = vec(d.centre_A);
    e["deepest_S"] = vec(d.deepest_S);
    e["deepest_A"] = vec(d.deepest_A);
    ordered_json hull = ordered_json::array();
    for (const auto& q : d.hull_Q) hull.push_back({q.x(), q.y()});
    e["hull_Q"] = hull;
    e["point_count"] = d.point_count;
    e["score"] = d.score;
    e["found_by_region_growing"] = d.found_by_region_growing;
    e["found_by_residual"] = d.found_by_residual;
    // Only when E9 merged a close-up, so verdicts without close-ups keep their bytes.
    if (d.closeup) e["closeup"] = {{"survey_depth_m", d.survey_depth}, {"closeup_point_count", d.closeup_point_count}};
    ds.push_back(std::move(e));
  }
  j["defects"] = ds;
  return j.dump(2) + "\n";
}

// ---------------------------------------------------------------------------------------------

struct Runner::Cache {
  std::unique_ptr<ViewRenderer> views;  // created on the first walk-around (one GL context)
  A320Params params;
  ItemStates items;
  bool valid = false;
  std::unique_ptr<Aircraft> aircraft;
  std::unique_ptr<AircraftScanner> scanner;
};

Runner::Runner(RunOptions options) : options_(std::move(options)), cache_(std::make_unique<Cache>()) {
  std::string err;
  if (!options_.IsValid(&err)) throw InputError("run options: " + err);
}
Runner::~Runner() = default;

CaseOutcome Runner::Run(const CaseRecord& record, const std::string& case_id, const std::string& only) {
  CaseOutcome out;
  out.case_id = case_id;
  out.record = record;
  const bool only_item = only.find('/') != std::string::npos;
  if (!only_item) RunScans(record, case_id, only, &out);
  if (options_.walkaround && (only.empty() || only_item)) RunWalkaround(record, case_id, only, &out);
  return out;
}

void Runner::RunWalkaround(const CaseRecord& record, const std::string& case_id, const std::string& only,
                           CaseOutcome* out) {
  if (record.world.robot.checkpoints.empty() && only.empty()) return;
  const RobotPrior prior = MakeRobotPrior(record);
  std::vector<std::pair<std::string, std::string>> plan = WalkaroundPlan(record, prior.catalog, &out->not_inspected);
  if (!only.empty()) {
    const std::string cp = only.substr(0, only.find('/')), item = only.substr(only.find('/') + 1);
    FindStation(record.world, cp);  // throws for an unknown checkpoint
    prior.catalog.Item(item);       // throws for an unknown item
    plan = {{cp, item}};
    out->not_inspected.clear();
  }
  if (plan.empty()) return;
  Cache& c = *cache_;
  if (!c.views) {
    // The loop scores with the instance ids; the per-item occlusion statistics (an extra
    // coverage pass) are not needed here and do not change the image, ids or depth.
    RasterOptions ro;
    ro.compute_occlusion = false;
    c.views = std::make_unique<ViewRenderer>(ro);
  }
  c.views->SetCase(record);
  const PtzCameraConfig camera = WorldPtzCamera(record.world);
  for (const auto& [cp, item] : plan)
    out->items.push_back(
        RunItem(*c.views, record, case_id, prior.View(), camera, cp, item, options_.walkaround_options));
}

void Runner::RunScans(const CaseRecord& record, const std::string& case_id, const std::string& only_target,
                      CaseOutcome* out_case) {
  CaseOutcome& out = *out_case;
  const ResolvedWorld& world = record.world;
  std::vector<WorldScanTarget> targets = WorldScanTargets(world);
  if (!only_target.empty()) targets = {FindScanTarget(world, only_target)};
  if (targets.empty()) return;

  const A320Params params = WorldA320Params(world);
  Cache& c = *cache_;
  if (!c.valid || c.params.height_offset != params.height_offset || c.params.tessellation != params.tessellation ||
      c.items != world.items) {
    c.scanner.reset();
    c.aircraft = std::make_unique<Aircraft>(BuildA320(params, world.items));
    c.scanner = std::make_unique<AircraftScanner>(*c.aircraft);
    c.params = params;
    c.items = world.items;
    c.valid = true;
  }

  // The prior the inspector may use (E2): the skin of the airframe the robot assumes.
  A320Params assumed = params;
  assumed.height_offset = world.aircraft.prior.assumed_height_offset_m;
  const auto cad = std::make_shared<FuselageShape>(assumed);
  const FuselageInspector inspector(options_.inspector);

  for (const WorldScanTarget& target : targets) {
    ScanOutcome so;
    so.plan = PlanScan(world, record.seed, target, options_.mode);
    so.plan.request.num_threads = options_.scan_threads;
    auto t0 = Clock::now();
    so.scan = c.scanner->Scan(so.plan.request);

    // What the robot has: the cloud in S, the believed pose, the scanner datasheet, the CAD.
    std::vector<Eigen::Vector3d> pts = PointsOf(so.scan.cloud);
    // Issue 22: the survey re-planned from the range it measured (inspect/cloud/survey.h decides;
    // the harness drives and scans). The last shot is the survey that is inspected and scored.
    {
      const ScanPlan first = so.plan;
      const double cos_incidence = std::cos(first.aim.incidence);
      auto shot_of = [&](const ScanPlan& p, double skin_offset) {
        SurveyShot s;
        s.points = static_cast<int>(pts.size());
        s.commanded_standoff = p.aim.range;
        s.measured_range = MedianRange(pts);
        s.skin_offset = skin_offset;
        return s;
      };
      std::vector<SurveyShot> shots{shot_of(first, 0.0)};
      for (;;) {
        const SurveyDecision d = NextSurveyShot(shots, cos_incidence, options_.survey);
        if (!d.retake) {
          if (shots.size() > 1 || static_cast<int>(pts.size()) < options_.survey.min_points)
            so.score.survey_notes.push_back("shot " + std::to_string(shots.size()) + ": " + d.reason);
          break;
        }
        ScanPlan next = PlanSurveyRetake(world, record.seed, first, d.skin_offset, static_cast<int>(shots.size()));
        so.score.survey_notes.push_back("shot " + std::to_string(shots.size()) + ": " + d.reason);
        if (!next.aim.reachable) {
          so.score.survey_notes.push_back("shot " + std::to_string(shots.size() + 1) + " not taken: " + next.aim.reason);
          break;
        }
        next.request.num_threads = options_.scan_threads;
        so.plan = std::move(next);
        so.scan = c.scanner->Scan(so.plan.request);
        pts = PointsOf(so.scan.cloud);
        shots.push_back(shot_of(so.plan, d.skin_offset));
      }
      so.survey_shots = shots;
    }
    const double scan_s = Seconds(t0);
    const bool use_ref = options_.reference == ReferencePolicy::kAlways ||
                         (options_.reference == ReferencePolicy::kRadome && target.p_A.x() < cad->nose_end_x());
    ReferenceSurface ref;
    if (use_ref)
      ref = [cad](const Eigen::Vector3d& p_A) -> std::optional<double> {
        const double d = cad->SignedDistance(p_A);
        // Out to 0.6 m: the inspector takes heights within 0.1 m and registers a believed pose
        // that is farther off (E2b, issue 22).
        if (!(std::abs(d) < 0.6)) return std::nullopt;
        return d;
      };
    so.verdict = inspector.Inspect(pts, so.plan.request.X_AS_believed, ref);

    // E9: the robot re-scans the small defects it found from close up (inspect/cloud/closeup.h
    // decides what and merges; the harness drives, aims and scans).
    const auto t_cu = Clock::now();
    const std::vector<CloseupRequest> requests = PlanCloseups(so.verdict, options_.closeup);
    std::vector<int> refuted;
    for (size_t k = 0; k < requests.size(); ++k) {
      ScanOutcome::Closeup cu;
      cu.defect_index = requests[k].defect_index;
      cu.plan = PlanCloseupScan(world, record.seed, so.plan, requests[k].target_A, options_.closeup.standoff,
                                static_cast<int>(k));
      if (!cu.plan.aim.reachable) {
        cu.outcome = CloseupOutcome::kNotCovered;
        cu.note = "not scanned: " + cu.plan.aim.reason;
        so.closeups.push_back(std::move(cu));
        continue;
      }
      cu.plan.request.num_threads = options_.scan_threads;
      cu.scan = c.scanner->Scan(cu.plan.request);
      const std::vector<Eigen::Vector3d> cpts = PointsOf(cu.scan.cloud);
      cu.verdict = inspector.Inspect(cpts, cu.plan.request.X_AS_believed, ref);
      cu.outcome = MergeCloseup(cu.verdict, cpts, cu.plan.request.X_AS_believed, options_.closeup,
                                &so.verdict.defects[cu.defect_index]);
      if (cu.outcome == CloseupOutcome::kNotCovered || cu.outcome == CloseupOutcome::kNoVerdict)
        cu.note = cpts.empty() ? "scanned, but the cloud is empty (the skin outside the scanner's working range "
                                 "from the close-up station)"
                               : "scanned (" + std::to_string(cpts.size()) + " points), " +
                                     (cu.outcome == CloseupOutcome::kNoVerdict
                                          ? "no verdict: " + cu.verdict.reason
                                          : std::string("too few points around the survey defect"));
      if (cu.outcome == CloseupOutcome::kRefuted) refuted.push_back(cu.defect_index);
      so.closeups.push_back(std::move(cu));
    }
    // Refuted survey reports are dropped (descending indices: the others stay valid until here).
    std::sort(refuted.rbegin(), refuted.rend());
    for (int i : refuted) so.verdict.defects.erase(so.verdict.defects.begin() + i);
    const double closeup_s = Seconds(t_cu);
    std::vector<std::string> survey_notes = std::move(so.score.survey_notes);
    ScoreScan(case_id, so.plan, so.scan, so.verdict, options_, c.scanner.get(), &so.score, &so.defects,
              &so.failures);
    so.score.survey_shots = static_cast<int>(so.survey_shots.size());
    so.score.survey_notes = std::move(survey_notes);
    so.score.scan_s = scan_s;
    so.score.closeup_s = closeup_s;
    so.score.closeups = static_cast<int>(so.closeups.size());
    for (const auto& cu : so.closeups) {
      so.score.closeups_merged += cu.outcome == CloseupOutcome::kMeasured || cu.outcome == CloseupOutcome::kFeature;
      so.score.closeups_refuted += cu.outcome == CloseupOutcome::kRefuted;
      if (!cu.note.empty())
        so.score.closeup_notes.push_back("survey defect " + std::to_string(cu.defect_index) + " (" +
                                         cu.plan.target.id + "): " + ToString(cu.outcome) + ", " + cu.note);
    }

    for (double a : options_.alpha_study_deg) {
      CloudInspectorOptions o = options_.inspector;
      o.angle_threshold = a * kDegToRad;
      const CloudInspectionResult v = FuselageInspector(o).Inspect(pts, so.plan.request.X_AS_believed, ref);
      CloudScore cs;
      std::vector<DefectScore> ds;
      std::vector<std::string> fs;
      ScoreScan(case_id, so.plan, so.scan, v, options_, nullptr, &cs, &ds, &fs);
      ScanOutcome::AlphaPoint p;
      p.alpha_deg = a;
      p.defects = cs.true_defects;
      p.detected = cs.detected_defects;
      p.false_reports = cs.false_defects + cs.features_as_defects;
      int n = 0;
      for (const DefectScore& d : ds)
        if (d.is_defect && std::isfinite(d.depth_error_pct)) p.depth_err_mean_pct += std::abs(d.depth_error_pct), ++n;
      p.depth_err_mean_pct = n ? p.depth_err_mean_pct / n : kNaN;
      so.alpha_study.push_back(p);
    }
    out.scans.push_back(std::move(so));
  }
}

}  // namespace preflight
