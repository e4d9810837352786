#include "inspect/cloud/survey.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace preflight {

namespace {
std::string M(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f m", v);
  return b;
}
}  // namespace

bool SurveyPolicy::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "survey." + m;
    return false;
  };
  if (max_shots < 1 || max_shots > 10) return fail("max_shots must be in [1, 10]");
  if (!(range_tolerance > 0 && range_tolerance <= 0.5)) return fail("range_tolerance_m must be in (0, 0.5]");
  if (min_points < 1) return fail("min_points must be >= 1");
  if (!(search_step > 0 && search_step <= 1.0)) return fail("search_step_m must be in (0, 1]");
  return true;
}

double MedianRange(const std::vector<Eigen::Vector3d>& points_S) {
  std::vector<double> z;
  z.reserve(points_S.size());
  for (const Eigen::Vector3d& p : points_S)
    if (p.allFinite()) z.push_back(p.z());
  if (z.empty()) return 0;
  auto mid = z.begin() + static_cast<std::ptrdiff_t>(z.size() / 2);
  std::nth_element(z.begin(), mid, z.end());
  return *mid;
}

SurveyDecision NextSurveyShot(const std::vector<SurveyShot>& shots, double cos_incidence, const SurveyPolicy& policy) {
  SurveyDecision d;
  if (shots.empty()) {
    d.reason = "no shot";
    return d;
  }
  const SurveyShot& last = shots.back();
  const bool budget = policy.enabled && static_cast<int>(shots.size()) < policy.max_shots;
  const double c = std::clamp(cos_incidence, 0.2, 1.0);
  if (last.points >= policy.min_points) {
    const double off = last.measured_range - last.commanded_standoff;  // + = the skin is farther than assumed
    if (std::abs(off) <= policy.range_tolerance) {
      d.reason = "range " + M(last.measured_range) + " (commanded " + M(last.commanded_standoff) + ")";
      return d;
    }
    d.skin_offset = last.skin_offset - off * c;
    d.reason = "range " + M(last.measured_range) + ", " + M(std::abs(off)) + (off > 0 ? " beyond" : " short of") +
               " the commanded " + M(last.commanded_standoff);
    if (!budget) {
      d.reason += "; kept (" + std::to_string(shots.size()) + " of " + std::to_string(policy.max_shots) + " shots)";
      return d;
    }
    d.retake = true;
    d.reason += ": taken again from the measured skin";
    return d;
  }
  // Nothing to measure: search. The offsets already tried decide the next one: back off first
  // (the skin nearer than believed), then close in, then give up.
  char head[96];
  std::snprintf(head, sizeof(head), "%d point%s (< %d)", last.points, last.points == 1 ? "" : "s", policy.min_points);
  d.reason = head;
  if (!budget) {
    d.reason += "; no shot left (" + std::to_string(policy.max_shots) + " taken)";
    return d;
  }
  bool tried_back = false, tried_in = false;
  for (const SurveyShot& s : shots) {
    if (s.skin_offset > 1e-9) tried_back = true;
    if (s.skin_offset < -1e-9) tried_in = true;
  }
  if (!tried_back) {
    d.retake = true;
    d.skin_offset = policy.search_step;
    d.reason += ": searching " + M(policy.search_step) + " farther back";
  } else if (!tried_in) {
    d.retake = true;
    d.skin_offset = -policy.search_step;
    d.reason += ": searching " + M(policy.search_step) + " closer in";
  } else {
    d.reason += "; searched both ways";
  }
  return d;
}

}  // namespace preflight
