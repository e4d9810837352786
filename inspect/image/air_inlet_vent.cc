// The air inlet vent inspector (thesis §3.6.3): detection by EDCircles ellipses matched to the
// projected CAD ellipse (§3.5 similarity, Eq. 3.2–3.4, mutual best match in the bipartite graph),
// then CLOSED/OPEN by the sliding window along the detected ellipse (§3.6.3.2, the oxygen bay's
// §3.6.1.7 statistic), plus our cues for a flap opened by a few degrees.
//
// The vent is a 0.22 × 0.11 m elliptical flap, hinged at its forward edge; open, its aft part
// swings into the duct and the dark duct shows through a crescent along the aft edge.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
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
struct AirInletVentParams {
  /// §3.5.1.2: edges of the bipartite graph kept when the Eq. 3.4 score is at least this. With
  /// equal weights, 0.5 accepts e.g. an area ratio 0.7 with a centre at 0.5 δ and an orientation
  /// 15° off.
  double match_threshold = 0.5;
  double delta_orientation_rad = 30 * CV_PI / 180;  ///< Eq. 3.3 δ of the orientation (thesis: preset)
  /// Accepted area of the detected ellipse relative to the projected one: the range is known to
  /// ±1 m of 3–4 m, area ∝ 1/range².
  double min_area_fraction = 0.35, max_area_fraction = 2.8;
  /// The ellipse's axis ratio within this factor of the projection's (a vent, not a round plate).
  double max_axis_ratio_factor = 1.5;
  double window_frac = 0.12;  ///< §3.6.1.7 window side, × the ellipse's minor axis (2b)
  /// §3.6.1.7 mean |inner − outer| (normalized equalized grey), as for the oxygen bay door.
  double closed_open_threshold = 0.35;
  /// Ours (as oxygen_bay.cc): dark band just inside the ellipse, widest 15 % run / median width.
  /// The door's 1.7 missed vents open 2° on renders (1.21–1.43); closed vents read 1.04–1.20
  /// (dev seed 1731, 10 closed): 1.35.
  double band_ratio_threshold = 1.35;
  double band_depth_frac = 0.25;  ///< band measured up to this × the minor semi-axis inward
  /// Ours, the "angle" cue: the fraction of the vent's interior (ellipse shrunk by 10 %) darker
  /// than 0.6 × the skin just outside it. A closed flap is the skin's paint; an open one shows
  /// the duct through the crescent of its aft part.
  double dark_interior_threshold = 0.06;
  double interior_scale = 0.9;
  double interior_dark_rel = 0.6;
  /// Ours: aft-end over forward-end band width beyond which the flap is open (hinge asymmetry).
  double aft_fwd_threshold = 1.5;
  /// A shifted model ellipse supports an offset when an image ellipse of its size is within this ×
  /// its equivalent radius (a 20° heading error rotates and scales the pattern: 0.6 found no
  /// support on a render where the plates were 300 px from the vent).
  double support_radius_frac = 1.5;
  double pnp_max_rms_frac = 0.05;  ///< pose accepted when rms ≤ this × the minor axis (≥ 2 px)
  double max_pose_correction_m = 3.0, max_pose_correction_rad = 45 * CV_PI / 180;  ///< as the oxygen bay
};

double AxisRatio(const image::EllipseFeature& e) { return e.a / std::max(1e-9, e.b); }

// Ellipse → contour (integer pixels, n samples).
std::vector<cv::Point> EllipseContour(const image::EllipseFeature& e, int n = 180) {
  std::vector<cv::Point> out;
  for (const auto& p : e.Sample(n)) out.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
  return out;
}

image::EllipseFeature FitEllipse(const std::vector<cv::Point>& pts) {
  const cv::RotatedRect rr = cv::fitEllipse(pts);
  image::EllipseFeature e;
  e.centre = rr.center;
  double ang = rr.angle * CV_PI / 180.0;
  e.a = 0.5 * rr.size.width;
  e.b = 0.5 * rr.size.height;
  if (e.a < e.b) {
    std::swap(e.a, e.b);
    ang += 0.5 * CV_PI;
  }
  ang = std::fmod(ang, CV_PI);
  if (ang < 0) ang += CV_PI;
  e.angle_rad = ang;
  return e;
}

class AirInletVentInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kAirInletVent; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;

 private:
  AirInletVentParams p_;
};

ViewAnalysis AirInletVentInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const PtzCameraConfig& cam = *ctx.prior->camera;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  image::OpenedView opened;
  if (!image::OpenView(ctx, view, /*need_rgb=*/false, &a, &opened)) return a;
  const cv::Mat& gray = opened.gray;

  // §2.6: the flap projected from the prior pose, as an ellipse (the model primitive of §3.5).
  auto t = Clock::now();
  const ProjectedItem proj = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded);
  a.projected_outline_px = proj.outline_px;
  a.timings_s["project"] = Seconds(t);
  if (!proj.in_view || proj.outline_px.size() < 5 || proj.area_px < 30) {
    det.reason = "the CAD projection is not in the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const std::vector<cv::Point> query = ToCvPoints(proj.outline_px);
  // The model ellipse from the projected key points (centre, fwd/aft ends of the major axis,
  // top/bottom of the minor): unlike the silhouette, not clipped by the image border when the
  // believed pose puts the vent near or beyond it.
  image::EllipseFeature model = FitEllipse(query);
  {
    std::map<std::string, Eigen::Vector2d> kp;
    for (const auto& k : proj.key_points)
      if (k.in_front) kp[k.name] = k.px;
    if (kp.count("centre") && kp.count("fwd") && kp.count("aft") && kp.count("top") && kp.count("bottom")) {
      const Eigen::Vector2d ax = kp["aft"] - kp["fwd"];
      model.centre = cv::Point2d(kp["centre"].x(), kp["centre"].y());
      model.a = 0.5 * ax.norm();
      model.b = 0.5 * (kp["top"] - kp["bottom"]).norm();
      double ang = std::atan2(ax.y(), ax.x());
      if (model.b > model.a) {
        std::swap(model.a, model.b);
        ang += 0.5 * CV_PI;
      }
      ang = std::fmod(ang, CV_PI);
      model.angle_rad = ang < 0 ? ang + CV_PI : ang;
    }
  }
  const double delta = std::max(10.0, view.position_uncertainty_px);

  // Search window: the projection grown by δ (Eq. 3.8) and half the vent.
  std::vector<cv::Point> model_pts = EllipseContour(model, 32);
  const cv::Rect qb = cv::boundingRect(model_pts);
  const int grow = static_cast<int>(std::ceil(delta + 0.5 * std::max(qb.width, qb.height)));
  const cv::Rect win =
      cv::Rect(qb.x - grow, qb.y - grow, qb.width + 2 * grow, qb.height + 2 * grow) & cv::Rect(0, 0, gray.cols, gray.rows);
  if (win.area() < 100) {
    det.reason = "search window outside the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }

  // §3.4.2: EDCircles in the window, merged (§3.4.2.1); the plausible ones become the image
  // primitives; §3.5.1: matched to the model ellipse.
  t = Clock::now();
  std::vector<image::EllipseFeature> found = image::MergeEllipses(image::DetectEllipsesEd(gray(win)));
  for (auto& e : found) e.centre += cv::Point2d(win.tl());
  std::vector<image::EllipseFeature> plausible;
  double nearest_d = std::numeric_limits<double>::infinity(), nearest_f = 0, nearest_r = 0;
  for (const auto& e : found) {
    const double f = e.Area() / std::max(1.0, model.Area());
    const double r = AxisRatio(e) / AxisRatio(model);
    if (cv::norm(e.centre - model.centre) < nearest_d) nearest_d = cv::norm(e.centre - model.centre), nearest_f = f, nearest_r = r;
    if (f < p_.min_area_fraction || f > p_.max_area_fraction) continue;
    if (r > p_.max_axis_ratio_factor || r < 1 / p_.max_axis_ratio_factor) continue;
    plausible.push_back(e);
  }
  a.timings_s["ellipses"] = Seconds(t);
  t = Clock::now();
  image::SimilarityParams sp;
  sp.delta_centre_px = delta;
  sp.delta_orientation_rad = p_.delta_orientation_rad;
  // §3.5: the model primitives are every elliptical item expected in the view — this vent, the
  // other vent, the static port plates (an ellipse of the vent's size 0.5 m forward of it) — so
  // that the mutual best match gives a plate to its own model, not to the vent's.
  std::vector<image::Primitive> mprims{image::Primitive::FromEllipse(model)}, iprims;
  for (const CatalogItem& o : ctx.prior->catalog->items) {
    if (o.id == item.id || (o.type != ItemType::kStaticPort && o.type != ItemType::kAirInletVent)) continue;
    const std::vector<std::string> parts =
        o.type == ItemType::kStaticPort ? std::vector<std::string>{o.id + "/plate"} : o.cad_parts;
    const ProjectedItem po = ProjectItem(cam, *ctx.prior->cad, o, view.X_AR_prior, view.commanded, parts);
    if (!po.in_view || po.touches_border || po.outline_px.size() < 5) continue;
    mprims.push_back(image::Primitive::FromEllipse(FitEllipse(ToCvPoints(po.outline_px))));
  }
  for (const auto& e : plausible) iprims.push_back(image::Primitive::FromEllipse(e));
  // The thesis as published: the mutual best match in the bipartite graph (§3.5.1.2).
  const std::vector<image::PrimitiveMatch> thesis = image::MatchPrimitives(mprims, iprims, p_.match_threshold, sp);
  const int thesis_pick = !thesis.empty() && thesis.front().model == 0 ? thesis.front().image : -1;
  // Ours: one image offset explains the whole pattern. A 1 m / 20° pose error shifts every
  // projection by ~350 px at the wide zoom, the vent's onto the aft static port's plate, while the
  // plate's own projection lands on the skin: the mutual best match then gives the plate to the
  // vent (a false detection on a render). Every vent candidate (Eq. 3.4 score >= threshold) is
  // scored by the number of other model ellipses that, shifted by its offset, land on an image
  // ellipse of their size; most support first, then the Eq. 3.4 score.
  std::vector<image::PrimitiveMatch> m;
  int best_support = -1;
  for (int i = 0; i < static_cast<int>(iprims.size()); ++i) {
    const double sc = image::PrimitiveSimilarity(mprims[0], iprims[i], sp);
    if (sc < p_.match_threshold || sc > 1) continue;
    const cv::Point2d shift = iprims[i].centre - mprims[0].centre;
    int support = 0;
    for (size_t k = 1; k < mprims.size(); ++k) {
      const double r = std::sqrt(mprims[k].size / CV_PI);  // equivalent radius
      for (const auto& e : found) {
        const double f = e.Area() / std::max(1.0, mprims[k].size);
        if (f > 0.5 && f < 2.0 && cv::norm(e.centre - (mprims[k].centre + shift)) < std::max(10.0, p_.support_radius_frac * r)) {
          ++support;
          break;
        }
      }
    }
    if (support > best_support || (support == best_support && sc > m.front().score)) {
      best_support = support;
      m = {image::PrimitiveMatch{0, i, sc}};
    }
  }
  const bool differs = !m.empty() && m.front().image != thesis_pick;
  a.timings_s["match"] = Seconds(t);
  char buf[600];
  if (m.empty() || m.front().image < 0) {
    std::snprintf(buf, sizeof buf,
                  "no ellipse like the projection (EDCircles: %zu ellipses after merging, %zu of plausible size and "
                  "shape, none matched with score >= %.2f, Eq. 3.4; nearest: %.0f px, area %.2f x, axis ratio %.2f x)",
                  found.size(), plausible.size(), p_.match_threshold, nearest_d, nearest_f, nearest_r);
    det.reason = buf;
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const image::EllipseFeature& vent = plausible[m.front().image];
  const std::vector<cv::Point> contour = EllipseContour(vent);
  det.found = true;
  det.contour_px = ToEigen(contour);
  det.centre_px = Eigen::Vector2d(vent.centre.x, vent.centre.y);
  det.score = 1.0 - m.front().score;
  std::snprintf(buf, sizeof buf,
                "EDCircles ellipse matched (Eq. 3.4 score %.3f; %d of %zu other model ellipses where its offset puts "
                "them; thesis mutual best match: %s; %zu ellipses, %zu plausible): area %.2f x projection, %.0f px "
                "from it, axes %.0f x %.0f px",
                m.front().score, best_support, mprims.size() - 1,
                thesis_pick < 0 ? "vent unmatched" : differs ? "another ellipse" : "the same",
                found.size(), plausible.size(), vent.Area() / std::max(1.0, model.Area()),
                cv::norm(vent.centre - model.centre), 2 * vent.a, 2 * vent.b);
  det.reason = buf;

  // §3.6.1.6 as for the oxygen bay: the robot pose from the centre and the four ends of the
  // axes (where the rays toward the projected key points leave the detected ellipse), our 4-DOF
  // fit (image_internal.h SolveRobotPose). The loop projects the zoomed image from it.
  t = Clock::now();
  {
    PoseEstimate& pe = a.pose;
    pe.image_index = view.image_index;
    const ProjectedKeyPoint* kc = nullptr;
    for (const auto& kp : proj.key_points)
      if (kp.name == "centre" && kp.in_front) kc = &kp;
    std::vector<Eigen::Vector3d> p3;
    std::vector<cv::Point2d> dirs;
    if (kc) {
      p3.push_back(kc->p_A);
      for (const auto& kp : proj.key_points) {
        if (&kp == kc || !kp.in_front || (kp.px - kc->px).norm() < 1) continue;
        dirs.emplace_back(kp.px.x() - kc->px.x(), kp.px.y() - kc->px.y());
        p3.push_back(kp.p_A);
      }
    }
    std::vector<cv::Point2d> pts;
    if (dirs.size() >= 3 && image::ContourRayPoints(contour, vent.centre, dirs, &pts)) {
      std::vector<Eigen::Vector2d> px{Eigen::Vector2d(vent.centre.x, vent.centre.y)};
      for (const auto& q : pts) px.emplace_back(q.x, q.y);
      const image::RobotPoseResult rp = image::SolveRobotPose(p3, px, cam, view.commanded, view.X_AR_prior,
                                                              std::max(2.0, p_.pnp_max_rms_frac * vent.b * 2));
      pe.points = static_cast<int>(p3.size());
      pe.reprojection_rms_px = rp.rms_px;
      const double dt = (rp.X_AR.translation() - view.X_AR_prior.translation()).norm();
      const double dr = Eigen::AngleAxisd(rp.X_AR.linear() * view.X_AR_prior.linear().transpose()).angle();
      if (!rp.ok) {
        pe.reason = rp.reason;
      } else if (dt > p_.max_pose_correction_m || dr > p_.max_pose_correction_rad) {
        std::snprintf(buf, sizeof buf, "pose implausible: robot moved %.2f m / %.1f deg from the prior", dt, dr / kDegToRad);
        pe.reason = buf;
      } else {
        pe.ok = true;
        pe.X_AR = rp.X_AR;
        pe.X_AC = rp.X_AC;
        std::snprintf(buf, sizeof buf, "%d-point 4-DOF robot pose fit, rms %.2f px; robot corrected by %.2f m / %.1f deg",
                      pe.points, rp.rms_px, dt, dr / kDegToRad);
        pe.reason = buf;
        a.reprojected_outline_px = ProjectItem(cam, *ctx.prior->cad, item, pe.X_AR, view.commanded).outline_px;
      }
    } else {
      pe.reason = "key-point rays do not cross the detected ellipse";
    }
  }
  a.timings_s["pnp"] = Seconds(t);

  // §3.6.3.2 CLOSED/OPEN: the thesis's sliding window along the ellipse (on the equalized grey),
  // and ours: the dark band inside the ellipse (a hinge opening widens it on one side) and the
  // dark fraction of the interior (the duct seen through an open flap).
  t = Clock::now();
  {
    const cv::Rect vb = cv::boundingRect(contour);
    const int m2 = static_cast<int>(std::ceil(std::max(vb.width, vb.height) * 0.3));
    const cv::Rect roi = cv::Rect(vb.x - m2, vb.y - m2, vb.width + 2 * m2, vb.height + 2 * m2) &
                         cv::Rect(0, 0, gray.cols, gray.rows);
    std::vector<cv::Point> local;
    for (const auto& q : contour) local.push_back(q - roi.tl());
    cv::Mat eq;
    cv::equalizeHist(gray(roi), eq);
    const double minor = 2 * vent.b;
    const int window = std::max(7, static_cast<int>(std::lround(p_.window_frac * minor)) | 1);
    const image::SlidingWindowResult sw = image::SlidingWindowContrast(eq, local, window, 0.5 * window);
    const cv::Mat g = gray(roi);
    const image::DarkBandResult band =
        image::DarkBandAlongContour(g, local, std::max(2.0, 0.02 * minor), p_.band_depth_frac * vent.b);
    // Ours, the hinge asymmetry: the mean band width at the aft end of the ellipse (beyond 0.6 of
    // the semi-major axis toward the projected aft key point) over that at the forward (hinge)
    // end. A closed flap's seam is the same at both ends; an opened one sinks at its aft end.
    double aft_fwd = 0;
    {
      const ProjectedKeyPoint *kf = nullptr, *ka = nullptr;
      for (const auto& kp : proj.key_points) {
        if (kp.name == "fwd" && kp.in_front) kf = &kp;
        if (kp.name == "aft" && kp.in_front) ka = &kp;
      }
      if (kf && ka && (ka->px - kf->px).norm() > 1) {
        const Eigen::Vector2d d = (ka->px - kf->px).normalized();
        double sa = 0, sf = 0;
        int na = 0, nf = 0;
        for (size_t i = 0; i < band.widths_px.size(); ++i) {
          const cv::Point2d q = cv::Point2d(band.positions[i] + roi.tl()) - vent.centre;
          const double tt = (q.x * d.x() + q.y * d.y()) / std::max(1.0, vent.a);
          if (tt > 0.6) sa += band.widths_px[i], ++na;
          if (tt < -0.6) sf += band.widths_px[i], ++nf;
        }
        if (na > 0 && nf > 0) aft_fwd = (sa / na) / std::max(1.0, sf / nf);
      }
    }
    // Interior dark fraction against the skin just outside (ring 1.1–1.3 × the ellipse).
    image::EllipseFeature in = vent, o1 = vent, o2 = vent;
    in.centre -= cv::Point2d(roi.tl());
    o1.centre = o2.centre = in.centre;
    in.a *= p_.interior_scale, in.b *= p_.interior_scale;
    o1.a *= 1.1, o1.b *= 1.1, o2.a *= 1.3, o2.b *= 1.3;
    cv::Mat mi = cv::Mat::zeros(g.size(), CV_8U), mo = mi.clone(), mo2 = mi.clone();
    cv::fillPoly(mi, std::vector<std::vector<cv::Point>>{EllipseContour(in)}, cv::Scalar(255));
    cv::fillPoly(mo2, std::vector<std::vector<cv::Point>>{EllipseContour(o2)}, cv::Scalar(255));
    cv::fillPoly(mo, std::vector<std::vector<cv::Point>>{EllipseContour(o1)}, cv::Scalar(255));
    mo = mo2 & ~mo;
    const double skin = cv::mean(g, mo)[0];
    const cv::Mat dark = (g < p_.interior_dark_rel * skin) & mi;
    const double dark_frac = cv::countNonZero(dark) / std::max(1.0, static_cast<double>(cv::countNonZero(mi)));

    Verdict v;
    v.item_id = item.id;
    v.type = Verification::kClosedOpen;
    v.image_index = view.image_index;
    v.roi = det.contour_px;
    v.threshold = 1.0;
    const double s_mean = sw.mean_difference / p_.closed_open_threshold;
    const double s_band = band.widths_px.empty() ? 0.0 : band.ratio / p_.band_ratio_threshold;
    const double s_dark = dark_frac / p_.dark_interior_threshold;
    const double s_asym = aft_fwd / p_.aft_fwd_threshold;
    v.score = std::max({s_mean, s_band, s_dark, s_asym});
    if (sw.differences.empty()) {
      v.outcome = Outcome::kNotFound;
      v.reason = "no sliding-window position along the ellipse";
    } else {
      v.outcome = v.score > v.threshold ? Outcome::kIrregular : Outcome::kRegular;
      std::snprintf(buf, sizeof buf,
                    "%s: window mean |inner-outer| %.3f (thesis, threshold %.3f; %zu windows of %d px); dark band "
                    "widest run %.1f px vs median %.1f px = %.2f (threshold %.2f); dark interior %.3f (threshold "
                    "%.3f, skin %.0f); aft/fwd band %.2f (threshold %.2f)",
                    v.outcome == Outcome::kIrregular ? "OPEN" : "CLOSED", sw.mean_difference, p_.closed_open_threshold,
                    sw.differences.size(), window, band.max_run_px, band.median_px, band.ratio, p_.band_ratio_threshold,
                    dark_frac, p_.dark_interior_threshold, skin, aft_fwd, p_.aft_fwd_threshold);
      v.reason = buf;
    }
    a.evidence.push_back(v);
  }
  a.timings_s["closed_open"] = Seconds(t);
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

}  // namespace

std::unique_ptr<ItemInspector> MakeAirInletVentInspector() { return std::make_unique<AirInletVentInspector>(); }

}  // namespace preflight
