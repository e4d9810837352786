#include "inspect/cloud/closeup.h"

#include <cmath>
#include <limits>

namespace preflight {

bool CloseupPolicy::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(standoff >= 0.4 && standoff <= 1.0))
    return fail("closeup standoff " + std::to_string(standoff) + " m is outside the scanner's working range 0.4–1.0 m");
  if (!(max_size > 0 && std::isfinite(max_size)))
    return fail("closeup max_size " + std::to_string(max_size) + " m must be > 0");
  if (!(match_radius > 0 && std::isfinite(match_radius)))
    return fail("closeup match_radius " + std::to_string(match_radius) + " m must be > 0");
  return true;
}

std::vector<CloseupRequest> PlanCloseups(const CloudInspectionResult& survey, const CloseupPolicy& policy) {
  std::vector<CloseupRequest> out;
  if (!policy.enabled || survey.status != CloudInspectionStatus::kOk) return out;
  for (size_t k = 0; k < survey.defects.size(); ++k) {
    const CloudDefect& d = survey.defects[k];
    if (d.type != CloudDefectType::kDent && d.type != CloudDefectType::kProtrusion) continue;
    if (!(d.length <= policy.max_size)) continue;
    out.push_back({static_cast<int>(k), d.centre_A});
  }
  return out;
}

const char* ToString(CloseupOutcome o) {
  switch (o) {
    case CloseupOutcome::kMeasured: return "measured";
    case CloseupOutcome::kFeature: return "feature";
    case CloseupOutcome::kRefuted: return "refuted";
    case CloseupOutcome::kNotCovered: return "not_covered";
    case CloseupOutcome::kNoVerdict: return "no_verdict";
  }
  return "?";
}

CloseupOutcome MergeCloseup(const CloudInspectionResult& closeup, const std::vector<Eigen::Vector3d>& points_S,
                            const Eigen::Isometry3d& X_AS_believed, const CloseupPolicy& policy, CloudDefect* survey) {
  if (closeup.status != CloudInspectionStatus::kOk) return CloseupOutcome::kNoVerdict;
  const CloudDefect* best = nullptr;
  const double limit = policy.match_radius + 0.5 * survey->length;
  double best_d = std::numeric_limits<double>::infinity();
  for (const CloudDefect& c : closeup.defects) {
    if (c.type != survey->type && c.type != CloudDefectType::kFeature) continue;
    const double d = (c.centre_A - survey->centre_A).norm();
    if (d <= limit && d < best_d) best_d = d, best = &c;
  }
  if (!best) {
    // Did the close-up look there? Points within `limit` of the survey centre (a sphere: the
    // skin crosses it as a disk of about that radius).
    const Eigen::Vector3d c_S = X_AS_believed.inverse() * survey->centre_A;
    int near = 0;
    for (const Eigen::Vector3d& p : points_S) near += (p - c_S).squaredNorm() <= limit * limit;
    const double expected = closeup.spacing > 0 ? M_PI * limit * limit / (closeup.spacing * closeup.spacing) : 0;
    return expected > 0 && near >= 0.5 * expected ? CloseupOutcome::kRefuted : CloseupOutcome::kNotCovered;
  }
  survey->closeup = true;
  survey->survey_depth = survey->depth;
  survey->closeup_point_count = best->point_count;
  if (best->type == CloudDefectType::kFeature) {
    // Seen closer, the blob belongs to a row of fastener heads (E1) the sparse survey could not
    // complete: it is not a defect. Its depth stays the survey's.
    survey->type = CloudDefectType::kFeature;
    return CloseupOutcome::kFeature;
  }
  survey->depth = best->depth;
  survey->length = best->length;
  survey->width = best->width;
  survey->score = best->score;
  return CloseupOutcome::kMeasured;
}

}  // namespace preflight
