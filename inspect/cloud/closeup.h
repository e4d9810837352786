#pragma once
/// @file E9 (beyond the thesis): close-up characterization of small defects.
///
/// Why: the one-shot survey cloud (≈ 30 000 points over the 0.7 m field of view, 1.9 mm
/// spacing, σ = 0.1 mm) is enough to FIND every 0.3–3 mm × 15–100 mm dent, but a 0.3 mm ×
/// 15 mm dent has only ≈ 50 points in it, and the depth noise bound σ/√Σg² of a fit that
/// already knew the shape is then ≈ 8 % (1σ); the E6 bowl fit measures at 1.6× that bound
/// (tests/inspect/profile_fit_test.cc), so the survey's worst case over many small defects is
/// ≈ 15 %. The robot does what an inspector with a gauge does: it goes closer. Detection stays
/// the survey's job; for each small dent/protrusion the survey reports, the robot plans a second
/// one-shot scan aimed at the reported centre at the near end of the scanner's working range
/// (0.4–1.0 m, SPEC §3; 0.45 m leaves 5 cm for the pose error), where the same 30 000 points
/// cover a 2.4× smaller area and the triangulation noise (∝ range²) is 2.4× smaller.
///
/// This file is the decision half (what to re-scan, how to merge the result). It sees only the
/// survey verdict and the close-up verdict, both from the believed poses — never the truth.
/// The harness (scenarios/runner.cc) executes the plan: drives, aims the rig, scans.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "inspect/cloud/fuselage_inspector.h"

namespace preflight {

struct CloseupPolicy {
  bool enabled = true;
  /// Scanner standoff of the close-up (m): inside the working range 0.4–1.0 m with a margin
  /// for the robot's localization error along the normal (5 cm, SPEC §2).
  double standoff = 0.45;
  /// Dents and protrusions whose long side (PCA box) is at most this are re-scanned (m).
  /// Above 40 mm the survey's worst depth error is already ≤ 4 % (README, measured numbers).
  double max_size = 0.040;
  /// A close-up report matches the survey defect when its centre, located in A through the
  /// close-up's believed pose, is within this of the survey centre plus half the survey
  /// defect's long side (m). The two believed poses share the robot's localization error (a
  /// short drive adds only odometry error), so the offset is a few mm.
  double match_radius = 0.015;
  /// @return false and a message naming the field when invalid.
  bool IsValid(std::string* error) const;
};

/// One close-up the robot should make: re-scan survey defect `defect_index`, aiming the
/// scanner at `target_A` (the survey's believed centre of the defect, frame A).
struct CloseupRequest {
  int defect_index = -1;
  Eigen::Vector3d target_A = Eigen::Vector3d::Zero();
};

/// The close-ups a survey verdict calls for, in the verdict's order: every kDent / kProtrusion
/// with length ≤ policy.max_size. Empty when the policy is disabled or the verdict is not kOk.
std::vector<CloseupRequest> PlanCloseups(const CloudInspectionResult& survey, const CloseupPolicy& policy);

/// What a close-up made of its survey defect.
enum class CloseupOutcome {
  kMeasured,    ///< a same-type report matched: its depth, length, width, score replace the survey's
  kFeature,     ///< a kFeature report matched: a fastener head the sparse survey could not put in a row (E1)
  kRefuted,     ///< the close-up covers the spot and reports nothing there: the survey blob was noise
  kNotCovered,  ///< too few close-up points around the spot (aim, occlusion): survey kept
  kNoVerdict,   ///< the close-up inspection is not kOk: survey kept
};
const char* ToString(CloseupOutcome o);

/// Merges a close-up into the survey defect it was made for. `points_S` is the close-up cloud
/// (scanner frame), `X_AS_believed` the close-up's believed scanner pose, `spacing` the
/// close-up verdict's point spacing (m).
///
/// The match is the close-up report of the survey's type or of type kFeature nearest to the
/// survey centre in A, within r = policy.match_radius + survey->length / 2:
///  - same type → kMeasured: depth, length, width and score become the close-up's;
///  - kFeature → kFeature: the survey defect becomes kFeature (a fastener head, E1 needs 3 in
///    a row and the survey at 1.9 mm spacing detected fewer).
/// Either way closeup = true, survey_depth and closeup_point_count are set; location stays the
/// survey's. No match: when at least half the points expected at `spacing` lie within r of the
/// survey centre, the close-up has looked there with 2.4× the density and 2.4× less noise and
/// seen nothing → kRefuted (the caller drops the survey report); otherwise kNotCovered and the
/// survey's detection stands (a missed defect is worse than a false alarm).
CloseupOutcome MergeCloseup(const CloudInspectionResult& closeup, const std::vector<Eigen::Vector3d>& points_S,
                            const Eigen::Isometry3d& X_AS_believed, const CloseupPolicy& policy, CloudDefect* survey);

}  // namespace preflight
