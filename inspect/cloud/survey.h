#pragma once
/// @file The survey shot's own re-plan (issue 22): the robot parks where it BELIEVES the scan
/// station is, and its navigation error along the skin's normal (up to 1 m along X_A and 0.5 m
/// along Y_A, SPEC §2) is larger than the scanner's 0.6 m deep working range (0.4–1.0 m, SPEC §3):
/// a survey planned at 0.70 m can end 0.26 m or 1.14 m from the skin with an empty cloud, and a
/// cloud that has points may sit at the edge of the range, where the noise (∝ range²) is worst.
/// The robot does what an operator would: it reads the range in the cloud it got, and moves.
///
/// This file is the decision half: from the survey cloud (in S, the robot's data) and the
/// standoff it commanded, where the skin is relative to the one it assumed, and whether to
/// take the survey again from a station planned on that measured skin. With no point at all
/// there is nothing to measure: the robot searches, first backing off (a robot too close is
/// the likely and the dangerous case) and then closing in, by `search_step` each. It sees
/// only the cloud and its own plan — never the truth. The harness (scenarios/runner.cc)
/// drives, aims and scans.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/scanner_rig.h"

namespace preflight {

struct SurveyPolicy {
  bool enabled = true;
  /// Survey shots per target, the first included (each retake is a drive + a scan).
  int max_shots = 3;
  /// A cloud whose median range along the viewing axis is off the commanded standoff by more
  /// than this is taken again from the measured skin (m). 8 cm: twice the range noise's
  /// doubling distance at 0.7 m would be larger; this keeps the survey within ±12 % of the
  /// standoff it was planned for, where its measured depth errors were established (README).
  double range_tolerance = 0.08;
  /// Fewer points than this is "saw nothing" (a few grazing points at the edge of the range
  /// do not measure the skin): the next shot searches.
  int min_points = 500;
  /// The search step with an empty cloud (m): 0.45 m shifts the 0.6 m deep working range by
  /// three quarters of its depth, so two steps (back, then in) cover a normal error of ±0.75 m
  /// around the commanded 0.70 m with overlap.
  double search_step = 0.45;
  /// @return false and a message naming the field when invalid.
  bool IsValid(std::string* error) const;
};

/// One survey shot as the robot judged it.
struct SurveyShot {
  int points = 0;                  ///< finite points in the cloud
  double commanded_standoff = 0;   ///< m
  double measured_range = 0;       ///< median z_S of the points (m); 0 when none
  /// Where the skin was assumed for this shot, along the target's outward normal, relative to
  /// the CAD skin (m): 0 for the first shot; the measured or searched offset for a retake.
  double skin_offset = 0;
};

/// What to do after the shots so far.
struct SurveyDecision {
  bool retake = false;
  /// Skin offset (m, along the outward normal, relative to the CAD skin) to plan the next shot
  /// on: the station is planned at the commanded standoff from the CAD skin moved by this.
  double skin_offset = 0;
  /// One line: why (or why not) — "range 0.93 m, 0.23 m beyond the commanded 0.70 m: taken again
  /// from the measured skin", "no point (0 < 500): searching 0.45 m farther back".
  std::string reason;
};

/// Median range along the viewing axis of the finite points of `points_S` (m); 0 when none.
double MedianRange(const std::vector<Eigen::Vector3d>& points_S);

/// The decision after `shots` (in order, the last one just taken; at least one). `cos_incidence`
/// is the cosine of the angle between the viewing axis and the target's normal as planned (the
/// offset along the normal is the range offset times it). The skin offset measured by a shot is
/// its own assumed offset plus (commanded − measured range)·cos_incidence (the skin nearer than
/// believed is a positive offset, toward the robot).
SurveyDecision NextSurveyShot(const std::vector<SurveyShot>& shots, double cos_incidence, const SurveyPolicy& policy);

}  // namespace preflight
