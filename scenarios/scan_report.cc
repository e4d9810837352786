#include "scenarios/scan_report.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace {
using nlohmann::ordered_json;

ordered_json Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }


}  // namespace

std::string ScanRecordJson(const CaseRecord& rec, const ScanPlan& plan, const ScanResult& scan,
                           const std::string& input) {
  ordered_json j;
  j["format"] = "preflight-scan/1";
  j["preflight_version"] = VersionString();
  j["input"] = input;
  j["case_hash"] = Hex64(HashBytes(CaseToJson(rec)));
  j["source_hash"] = rec.source_hash;
  j["seed"] = rec.seed;
  j["target"] = {{"id", plan.target.id}, {"p_A", Vec(plan.target.p_A)}, {"n_A", Vec(plan.target.n_A)}};
  j["station"] = plan.station_id.empty() ? ordered_json(nullptr) : ordered_json(plan.station_id);
  j["aim"] = {{"reachable", plan.aim.reachable},
              {"reason", plan.aim.reason},
              {"range_m", plan.aim.range},
              {"incidence_deg", plan.aim.incidence / kDegToRad},
              {"elevation_m", plan.aim.state.elevation},
              {"pan_deg", plan.aim.state.pan / kDegToRad},
              {"tilt_deg", plan.aim.state.tilt / kDegToRad}};
  const Eigen::AngleAxisd rot(plan.pose_error.linear());
  j["pose_error"] = {{"translation_mm", plan.pose_error.translation().norm() * 1e3},
                     {"rotation_deg", rot.angle() / kDegToRad}};
  j["files"] = {{"cloud.pcd", "x y z float32, scanner frame S of X_AS_true, metres; no labels"},
                {"cloud.ply", "same points"},
                {"labels.bin", "PFTRUTH1 per-point truth (render/ray/cloud_io.h)"},
                {"height.png", "height map with the true features outlined"}};
  ordered_json keys = ordered_json::array();
  const auto features = WorldSkinFeatures(rec.world);
  for (const auto& f : features) keys.push_back({{"id", f.defect.id}, {"key", f.key}});
  j["feature_keys"] = keys;
  j["scan"] = ordered_json::parse(ScanMetadataJson(scan.metadata));
  return j.dump(2) + "\n";
}

std::vector<CloudPictureMark> TruthMarks(const ScanPlan& plan, const ScanResult& scan) {
  std::vector<CloudPictureMark> marks;
  const Eigen::Isometry3d X_SA = scan.metadata.X_AS_true.inverse();
  for (const ScanDefectRecord& r : scan.metadata.defects) {
    if (r.points == 0) continue;
    const SkinDefect* d = nullptr;
    for (const SkinDefect& s : plan.request.defects)
      if (s.id == r.id) d = &s;
    if (!d) continue;
    Eigen::Vector3d x, y;
    SkinFeatureAxes(r.normal_A, &x, &y);
    const double c = std::cos(d->orientation_rad), s = std::sin(d->orientation_rad);
    const Eigen::Vector3d u = c * x + s * y, v = -s * x + c * y;  // feature axes in A
    auto at = [&](double a, double b) { return X_SA * (r.p_A + a * u + b * v); };
    CloudPictureMark m;
    m.label = "#" + std::to_string(r.id) + " " + r.type;
    switch (d->type) {
      case SkinFeatureType::kDent:
      case SkinFeatureType::kProtrusion:
      case SkinFeatureType::kHole: {
        const double ax = 0.5 * d->size_x_m, ay = 0.5 * (d->size_y_m > 0 ? d->size_y_m : d->size_x_m);
        for (int k = 0; k < 48; ++k) {
          const double t = 2 * M_PI * k / 48;
          m.outline_S.push_back(at(ax * std::cos(t), ay * std::sin(t)));
        }
        m.rgb = d->type == SkinFeatureType::kDent         ? std::array<uint8_t, 3>{40, 200, 60}
                : d->type == SkinFeatureType::kProtrusion ? std::array<uint8_t, 3>{255, 150, 30}
                                                          : std::array<uint8_t, 3>{160, 160, 160};
        break;
      }
      case SkinFeatureType::kScratch:
        // The polyline is in the feature frame (x = +X_A projected), not rotated.
        for (const auto& q : d->polyline_m) m.outline_S.push_back(X_SA * (r.p_A + q.x() * x + q.y() * y));
        m.rgb = {0, 220, 230};
        m.thickness_px = 1;
        break;
      case SkinFeatureType::kRivetRow: {
        const double len = (d->count - 1) * d->pitch_m, h = 0.5 * d->size_x_m + 0.003;
        m.outline_S = {at(-h, -h), at(len + h, -h), at(len + h, h), at(-h, h)};
        m.rgb = {240, 220, 40};
        m.dashed = true;
        m.thickness_px = 1;
        break;
      }
      case SkinFeatureType::kRepairPatch: {
        const double hx = 0.5 * d->size_x_m, hy = 0.5 * d->size_y_m;
        m.outline_S = {at(-hx, -hy), at(hx, -hy), at(hx, hy), at(-hx, hy)};
        m.rgb = {240, 220, 40};
        m.dashed = true;
        break;
      }
    }
    marks.push_back(std::move(m));
  }
  return marks;
}

std::string ScanHeightMapPng(const ScanPlan& plan, const ScanResult& scan, const std::string& title,
                             const std::vector<CloudPictureMark>& extra) {
  std::vector<CloudPictureMark> marks = TruthMarks(plan, scan);
  marks.insert(marks.end(), extra.begin(), extra.end());
  CloudPictureOptions o;
  o.title = title;
  return CloudHeightMapPng(scan.cloud.points_S, marks, o);
}

}  // namespace preflight
