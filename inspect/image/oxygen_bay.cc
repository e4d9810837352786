// The oxygen bay inspector (thesis §3.6.1): CAD-guided watershed detection (§3.6.1.4), contour
// refinement (§3.6.1.5), 9-point PnP (§3.6.1.6), CLOSED/OPEN by the sliding window along the
// contour (§3.6.1.7), LATCHED/UNLATCHED on the zoomed image (§3.6.1.8).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/inspector_internal.h"
#include "inspect/image/item_inspector.h"
#include "sim/pointing.h"

namespace preflight {
namespace {

using image::Clock;
using image::Seconds;

using image::ToCvPoints;
using image::ToEigen;

/// Parameters: the thesis's where it gives them, else ours with the reason.
struct OxygenBayParams {
  int binarize_threshold = 40;      ///< §3.6.1.4
  double max_area_ratio = 3.0;      ///< §3.6.1.4 "regions too large compared to the projection"
  double min_area_ratio = 0.25;     ///< smaller regions cannot be the door at any plausible range
  /// Accepted area of the detection relative to the projection: the range to the door is known to
  /// about ±30 % at the checkpoints (1 m of 3–4 m), area ∝ 1/range².
  double min_area_fraction = 0.4, max_area_fraction = 2.5;
  /// Eq. 3.9 score above which the best region is "not found" (§3.6.1.9: when segmentation fails
  /// every region scores very high). A clean door scores ≲ 0.3 (measured on renders).
  double max_shape_score = 1.0;
  double refine_depth_frac = 0.04;  ///< §3.6.1.5 significant defect depth, × sqrt(area)
  double pnp_max_rms_frac = 0.02;   ///< PnP accepted when rms ≤ this × sqrt(area) (≥ 2 px)
  /// §3.6.1.6 as published (6-DOF PnP). Off (default): the robot's 4-DOF pose fit, see
  /// image_internal.h SolveRobotPose — on renders the 6-DOF PnP made a 0.6 m error 1.0 m.
  bool six_dof_pnp = false;
  double max_pose_correction_m = 3.0, max_pose_correction_rad = 45 * M_PI / 180;  ///< 3× the navigation bound
  double window_frac = 0.12;        ///< §3.6.1.7 "small" window side, × the door's smaller extent
  /// §3.6.1.7 mean |inner − outer| (normalized grey). "Empirically set" in the thesis; on our
  /// renders closed doors read 0.06–0.12 by day but up to 0.24 at dusk / over-exposed (the
  /// equalization stretches a near-saturated skin), wide-open ones 0.39–0.65: 0.35.
  double closed_open_threshold = 0.35;
  /// |panel − skin| / skin beyond the seam (ours): closed −0.04…+0.024, wide open −0.70.
  double panel_step_threshold = 0.25;
  double band_ratio_threshold = 1.7;    ///< dark-band widest run / median (ours); closed ≤ 1.62 on renders (≤ 1.55 zoomed), open 5° ≥ 2.4 zoomed
  /// Seam missing on this fraction of the worst 15 % run of the contour (ours): a door swung
  /// toward the camera hides its seam under the raised edge (open 5° seen from aft: 0.29, no
  /// other cue). Closed doors read 0.00 on every render we looked at.
  double seam_missing_threshold = 0.2;
  /// Median seam contrast (of the skin) required for the missing-seam test. 0 (off): at 0.35 it
  /// removed one false OPEN but made an open door at night (contrast 0.18) a missed defect.
  double seam_min_contrast = 0;
  double band_depth_frac = 0.08;        ///< band measured up to this × the door's smaller extent inward
  double latch_threshold = 0.5;         ///< §3.6.1.8 black-area ratio of the handle ROI (latched ≤ 0.43 on renders)
  double handle_margin_frac = 0.06;     ///< erosion of the door region before the handle edges, × smaller extent
  std::string recess_part = "oxygen_bay/handle_recess";  ///< CAD part bounding the handle ROI (when in the prior)
  std::string handle_part = "oxygen_bay/handle";
  double handle_length_tolerance = 0.05;  ///< |handle/recess length − CAD flush ratio| beyond this = unlatched
};

double RotationAngle(const Eigen::Matrix3d& R) { return Eigen::AngleAxisd(R).angle(); }

class OxygenBayInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kOxygenBay; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;
  std::vector<Verdict> Decide(const ItemContext& ctx, const std::vector<ViewAnalysis>& analyses) const override;

 private:
  OxygenBayParams p_;
};

ViewAnalysis OxygenBayInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const PtzCameraConfig& cam = *ctx.prior->camera;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  image::OpenedView opened;
  if (!image::OpenView(ctx, view, /*need_rgb=*/false, &a, &opened)) return a;
  const CameraIntrinsics& K = *opened.K;
  const cv::Mat& gray = opened.gray;
  auto t = Clock::now();

  // §2.6 / §3.6.1.4: the query shape, the CAD door + handle projected from the prior pose.
  t = Clock::now();
  const ProjectedItem proj = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded);
  a.projected_outline_px = proj.outline_px;
  a.timings_s["project"] = Seconds(t);
  if (!proj.in_view || proj.outline_px.size() < 3 || proj.area_px < 50) {
    det.reason = "the CAD projection is not in the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const std::vector<cv::Point> query = ToCvPoints(proj.outline_px);

  // §3.6.1.4: segmentation and Eq. 3.9 scores.
  t = Clock::now();
  image::WatershedOptions wo;
  wo.binarize_threshold = p_.binarize_threshold;
  wo.max_area_ratio = p_.max_area_ratio;
  wo.min_area_ratio = p_.min_area_ratio;
  wo.delta_px = view.position_uncertainty_px;
  const std::vector<image::RegionCandidate> cands = image::SegmentCandidates(gray, query, proj.area_px, wo);
  a.timings_s["segment"] = Seconds(t);
  const image::RegionCandidate* best = nullptr;
  int rejected_area = 0;
  for (const auto& c : cands) {
    if (!std::isfinite(c.score)) continue;
    const double f = c.area / proj.area_px;
    if (f < p_.min_area_fraction || f > p_.max_area_fraction) {
      ++rejected_area;
      continue;
    }
    best = &c;
    break;
  }
  if (!best || best->score > p_.max_shape_score) {
    char buf[160];
    if (!best)
      std::snprintf(buf, sizeof buf, "no region like the projection (%zu candidates, %d of implausible area)",
                    cands.size(), rejected_area);
    else
      std::snprintf(buf, sizeof buf, "best region scores %.3g (Eq. 3.9) above %.3g: segmentation failed",
                    best->score, p_.max_shape_score);
    det.reason = buf;
    det.score = best ? best->score : std::numeric_limits<double>::infinity();
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }

  // §3.6.1.5: convexity-defect refinement (markers across the seam).
  t = Clock::now();
  const std::vector<cv::Point> contour =
      image::RefineConvexContour(best->contour, p_.refine_depth_frac * std::sqrt(best->area));
  const cv::Point2d centroid = image::ContourCentroid(contour);
  const cv::RotatedRect rr = cv::minAreaRect(contour);
  const double minor = std::max(4.0, static_cast<double>(std::min(rr.size.width, rr.size.height)));
  det.found = true;
  det.contour_px = ToEigen(contour);
  det.centre_px = Eigen::Vector2d(centroid.x, centroid.y);
  det.score = best->score;
  char buf[480];
  std::snprintf(buf, sizeof buf, "Eq. 3.9 score %.3f, area %.2f x projection, %.0f px from it", best->score,
                best->area / proj.area_px,
                cv::norm(centroid - image::ContourCentroid(query)));
  det.reason = buf;
  a.timings_s["refine"] = Seconds(t);

  // §3.6.1.6: 9 points — the centroid, and where the rays toward the projected side mid-points
  // and corners leave the detected contour (the thesis's bounding-box mid-points and diagonal
  // intersections, taken along the projected directions so that perspective shear is followed).
  t = Clock::now();
  {
    std::vector<Eigen::Vector3d> p3;
    std::vector<cv::Point2d> dirs;
    const ProjectedKeyPoint* centre = nullptr;
    for (const auto& kp : proj.key_points)
      if (kp.name == "centre" && kp.in_front) centre = &kp;
    PoseEstimate& pe = a.pose;
    pe.image_index = view.image_index;
    if (!centre) {
      pe.reason = "no 'centre' key point in the catalog";
    } else {
      p3.push_back(centre->p_A);
      for (const auto& kp : proj.key_points) {
        if (&kp == centre || !kp.in_front) continue;
        const Eigen::Vector2d d = kp.px - centre->px;
        if (d.norm() < 1) continue;
        dirs.emplace_back(d.x(), d.y());
        p3.push_back(kp.p_A);
      }
      std::vector<cv::Point2d> pts;
      if (dirs.size() >= 3 && image::ContourRayPoints(contour, centroid, dirs, &pts)) {
        std::vector<Eigen::Vector2d> px{Eigen::Vector2d(centroid.x, centroid.y)};
        for (const auto& q : pts) px.emplace_back(q.x, q.y);
        const double max_rms = std::max(2.0, p_.pnp_max_rms_frac * std::sqrt(best->area));
        bool ok = false;
        Eigen::Isometry3d X_AC_est, X_AR;
        double rms = 0;
        std::string why;
        if (p_.six_dof_pnp) {
          // The thesis as published: 6-DOF PnP (LM) with the prior camera pose as the guess.
          const image::PnpResult pnp =
              image::SolvePnp(p3, px, K, X_AC(cam, view.X_AR_prior, view.commanded), max_rms);
          ok = pnp.ok;
          X_AC_est = pnp.X_AC;
          X_AR = RobotPoseFromCamera(cam, pnp.X_AC, view.commanded);
          rms = pnp.rms_px;
          why = pnp.reason;
        } else {
          // Ours: the same LM fit over the robot's 4 DOF on the ground (image_internal.h).
          const image::RobotPoseResult rp =
              image::SolveRobotPose(p3, px, cam, view.commanded, view.X_AR_prior, max_rms);
          ok = rp.ok;
          X_AC_est = rp.X_AC;
          X_AR = rp.X_AR;
          rms = rp.rms_px;
          why = rp.reason;
        }
        pe.points = static_cast<int>(p3.size());
        pe.reprojection_rms_px = rms;
        if (!ok) {
          pe.reason = why;
        } else {
          const double dt = (X_AR.translation() - view.X_AR_prior.translation()).norm();
          const double dr = RotationAngle(X_AR.linear() * view.X_AR_prior.linear().transpose());
          if (dt > p_.max_pose_correction_m || dr > p_.max_pose_correction_rad) {
            std::snprintf(buf, sizeof buf, "pose implausible: robot moved %.2f m / %.1f deg from the prior", dt,
                          dr / kDegToRad);
            pe.reason = buf;
          } else {
            pe.ok = true;
            pe.X_AC = X_AC_est;
            pe.X_AR = X_AR;
            std::snprintf(buf, sizeof buf, "9-point %s, rms %.2f px; robot corrected by %.2f m / %.1f deg",
                          p_.six_dof_pnp ? "6-DOF PnP" : "4-DOF robot pose fit", rms, dt, dr / kDegToRad);
            pe.reason = buf;
          }
        }
      } else {
        pe.reason = "key-point rays do not cross the detected contour";
      }
    }
    if (pe.ok) {
      const ProjectedItem re = ProjectItem(cam, *ctx.prior->cad, item, pe.X_AR, view.commanded);
      a.reprojected_outline_px = re.outline_px;
    }
  }
  a.timings_s["pnp"] = Seconds(t);

  // §3.6.1.7 CLOSED/OPEN: histogram equalization, sliding window along the contour, mean
  // |inner − outer| against the threshold (the thesis's statistic, kept: it catches a door whose
  // whole outline shows the cavity). Our addition for barely open doors: the dark band inside
  // the contour, widest run vs its median (image_internal.h DarkBandAlongContour). On renders
  // at the inspection zoom the thesis statistic reads 0.08–0.09 for closed doors and only 0.107
  // for a door open 3° (the opening is one edge of the contour, diluted by the average); the
  // band ratio reads ≤ 1.3 closed and ≥ 2 at 3°. A door swung toward the camera hides its seam
  // under its raised edge instead: the fraction of the worst run where no seam is seen. OPEN
  // when any statistic exceeds its threshold; the verdict's score is the largest statistic over
  // its threshold (threshold 1).
  t = Clock::now();
  {
    cv::Mat eq;
    cv::equalizeHist(gray, eq);
    const int window = std::max(7, static_cast<int>(std::lround(p_.window_frac * minor)) | 1);
    const image::SlidingWindowResult sw = image::SlidingWindowContrast(eq, contour, window, 0.5 * window);
    const image::DarkBandResult band =
        image::DarkBandAlongContour(gray, contour, std::max(2.0, 0.01 * minor), p_.band_depth_frac * minor);
    Verdict v;
    v.item_id = item.id;
    v.type = Verification::kClosedOpen;
    v.image_index = view.image_index;
    v.roi = det.contour_px;
    v.threshold = 1.0;
    const double s_mean = sw.mean_difference / p_.closed_open_threshold;
    const double s_band = band.widths_px.empty() ? 0.0 : band.ratio / p_.band_ratio_threshold;
    // The missing-seam evidence only where the seam is clearly visible elsewhere (a low-contrast
    // night image loses parts of a closed door's seam: a false OPEN on a render).
    const double s_missing = band.widths_px.empty() || band.seam_contrast < p_.seam_min_contrast
                                 ? 0.0
                                 : band.missing_run / p_.seam_missing_threshold;
    const double s_panel = band.widths_px.empty() ? 0.0 : std::abs(band.panel_step) / p_.panel_step_threshold;
    v.score = std::max({s_mean, s_band, s_missing, s_panel});
    if (sw.differences.empty()) {
      v.outcome = Outcome::kNotFound;
      v.reason = "no sliding-window position along the contour";
    } else {
      v.outcome = v.score > v.threshold ? Outcome::kIrregular : Outcome::kRegular;
      std::snprintf(buf, sizeof buf,
                    "%s: window mean |inner-outer| %.3f (thesis, threshold %.3f; %zu windows of %d px); dark band "
                    "widest run %.1f px vs median %.1f px = %.2f (threshold %.2f); seam missing on %.2f of the "
                    "worst run (threshold %.2f, seam contrast %.2f); panel step %+.3f (threshold %.2f)",
                    v.outcome == Outcome::kIrregular ? "OPEN" : "CLOSED", sw.mean_difference,
                    p_.closed_open_threshold, sw.differences.size(), window, band.max_run_px, band.median_px,
                    band.ratio, p_.band_ratio_threshold, band.missing_run, p_.seam_missing_threshold, band.seam_contrast, band.panel_step,
                    p_.panel_step_threshold);
      v.reason = buf;
    }
    a.evidence.push_back(v);
  }
  a.timings_s["closed_open"] = Seconds(t);

  // §3.6.1.8 LATCHED/UNLATCHED, on the zoomed image only: handle ROI = convex hull of the edges
  // in the upper half of the door, Otsu, black-area ratio.
  if (view.zoomed) {
    t = Clock::now();
    const int margin = std::max(2, static_cast<int>(std::lround(p_.handle_margin_frac * minor)));
    // Our addition: once the pose is re-estimated, the handle's edges are looked for only near
    // the reprojected CAD recess (grown by 25 %): a drain streak crossing the upper half of the
    // door made the thesis's hull 2× the handle on a render, and a missed unlatched handle.
    std::vector<cv::Point> within;
    if (a.pose.ok) {
      const ProjectedItem rec =
          ProjectItem(cam, *ctx.prior->cad, item, a.pose.X_AR, view.commanded, {p_.recess_part});
      if (rec.in_view && rec.outline_px.size() >= 3) {
        const cv::Point2d rc = image::ContourCentroid(ToCvPoints(rec.outline_px));
        for (const auto& q : rec.outline_px)
          within.emplace_back(static_cast<int>(std::lround(rc.x + 1.25 * (q.x() - rc.x))),
                              static_cast<int>(std::lround(rc.y + 1.25 * (q.y() - rc.y))));
      }
    }
    std::vector<cv::Point> roi = image::HandleRoiFromEdges(gray, contour, margin, within);
    if (roi.size() >= 3 && within.size() >= 3) {
      // …and clipped to the recess grown by 10 % (a streak's edges inside the search area must not
      // widen the hull over the skin: on a render the ROI then read 0.34 black for a handle out).
      const cv::Point2d rc = image::ContourCentroid(within);
      std::vector<cv::Point2f> clip, hull_f(roi.begin(), roi.end()), inter;
      for (const auto& q : within)
        clip.emplace_back(static_cast<float>(rc.x + (q.x - rc.x) * 1.10 / 1.25),
                          static_cast<float>(rc.y + (q.y - rc.y) * 1.10 / 1.25));
      std::vector<cv::Point2f> clip_hull;
      cv::convexHull(clip, clip_hull);
      if (cv::intersectConvexConvex(hull_f, clip_hull, inter, true) > 0 && inter.size() >= 3) {
        roi.clear();
        for (const auto& q : inter) roi.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
      }
    }
    Verdict v;
    v.item_id = item.id;
    v.type = Verification::kLatchedUnlatched;
    v.image_index = view.image_index;
    v.threshold = p_.latch_threshold;
    if (roi.size() < 3) {
      v.outcome = Outcome::kNotFound;
      v.reason = "no handle edges in the upper half of the door";
    } else {
      double otsu = 0;
      const double black = image::BlackAreaRatio(gray, roi, &otsu);
      v.roi = ToEigen(roi);
      // Ours: the handle's length within its recess against the CAD's flush ratio (the handle
      // and recess parts projected from the best pose). On renders the thesis's black-area ratio
      // read 0.38–0.43 latched and 0.44–0.60 unlatched (overlapping by view); the length ratio
      // read 0.83–0.85 latched (CAD 0.85) and 0.55–0.76 unlatched.
      const double len = image::BrightBlobLengthRatio(gray, roi, otsu);
      const Eigen::Isometry3d& X_AR_best = a.pose.ok ? a.pose.X_AR : view.X_AR_prior;
      const ProjectedItem ph = ProjectItem(cam, *ctx.prior->cad, item, X_AR_best, view.commanded, {p_.handle_part});
      const ProjectedItem pr = ProjectItem(cam, *ctx.prior->cad, item, X_AR_best, view.commanded, {p_.recess_part});
      double expected = 0;
      if (ph.outline_px.size() >= 3 && pr.outline_px.size() >= 3) {
        const cv::RotatedRect a1 = cv::minAreaRect(ToCvPoints(ph.outline_px)), a2 = cv::minAreaRect(ToCvPoints(pr.outline_px));
        expected = std::max(a1.size.width, a1.size.height) / std::max(1.0f, std::max(a2.size.width, a2.size.height));
      }
      const double s_black = black / p_.latch_threshold;
      const double s_len = expected > 0 ? std::abs(len - expected) / p_.handle_length_tolerance : 0.0;
      v.score = std::max(s_black, s_len);
      v.threshold = 1.0;
      v.outcome = v.score > v.threshold ? Outcome::kIrregular : Outcome::kRegular;
      std::snprintf(buf, sizeof buf,
                    "%s: black-area ratio of the handle ROI %.3f (thesis, threshold %.3f, Otsu %.0f); handle length "
                    "%.3f of the recess vs %.3f flush (CAD), tolerance %.3f",
                    v.outcome == Outcome::kIrregular ? "UNLATCHED" : "LATCHED", black, p_.latch_threshold, otsu, len,
                    expected, p_.handle_length_tolerance);
      v.reason = buf;
    }
    a.evidence.push_back(v);
    a.timings_s["latch"] = Seconds(t);
  }
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

std::vector<Verdict> OxygenBayInspector::Decide(const ItemContext& ctx, const std::vector<ViewAnalysis>& analyses) const {
  std::vector<Verdict> v = ItemInspector::Decide(ctx, analyses);
  // §3.6.1: CLOSED/OPEN first; an open door is not latched (irregular on both).
  const Verdict* co = nullptr;
  for (const Verdict& x : v)
    if (x.type == Verification::kClosedOpen) co = &x;
  if (co && co->outcome == Outcome::kIrregular) {
    const Verdict open = *co;
    for (Verdict& x : v)
      if (x.type == Verification::kLatchedUnlatched) {
        x.outcome = Outcome::kIrregular;
        x.image_index = open.image_index;
        x.roi = open.roi;
        x.reason = "door OPEN, hence not latched (" + open.reason + ")";
      }
  }
  return v;
}

}  // namespace

std::unique_ptr<ItemInspector> MakeOxygenBayInspector() { return std::make_unique<OxygenBayInspector>(); }

}  // namespace preflight
