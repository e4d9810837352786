// The Pitot probe inspector: both verifications of kPitotProbe, in the thesis's order — first the
// cover (§3.6.6, REMOVED/IN PLACE), whose absence is the precondition for the probe inspection
// (§3.6.5, INTACT/BROKEN).
//
// Location (§3.6.5.1): the thesis re-projected the probes after re-estimating the pose on the
// neighbouring oxygen bay. The robot here projects every Pitot probe of the CAD prior that is in
// view from the pose it has (the believed one, or the one the loop corrected on the wide image)
// and registers that pattern on the image: a "not skin" map (|grey − its local median|, the probe
// and its cover differ from the uniform fuselage around them), matched against the projected
// silhouettes at several scales within δ of the projection (ViewInput::position_uncertainty_px,
// Eq. 3.8, as static_port.cc bounds its search). Matching both probes of a side together tells
// them apart (0.45 m apart, both in the wide view), as the static ports' common offset does.
//
// §3.6.6 cover: bilateral filter, the two HSV red ranges of the thesis, 7×7 elliptic closing then
// opening, flood fill of the holes, the mask of a circle around the re-projected probe, and the
// remaining red object compared with a rectangle (its minimum-area rectangle) by Eq. 3.6.
//
// §3.6.5.2 probe: region growing of the "not skin" pixels from seeds inside the re-projected probe
// (hysteresis: the connected components of the binarized map that the projection's core touches),
// the contour, Eq. 3.6 against the re-projected CAD contour (the thesis's statistic, reported),
// and ours: the reach of the segmented tube along the re-projected tube axis from the strut top to
// the tip (a tube cut or bent away from its axis stops short).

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
struct PitotParams {
  /// §3.6.5.1 locate through the oxygen bay's pose re-estimation when the door is in the view.
  bool oxygen_bay_pose = true;
  /// Ours: the AoA probes and static-port frames in view join the registration pattern.
  bool landmarks = true;
  /// δ after that re-estimation: half the probe's projected size + this (the loop's margin for a
  /// re-estimated pose, walkaround.cc DeltaPx).
  double reestimated_delta_px = 60;
  /// Work scale: the image is reduced so that the projected probe is at most this long (speed;
  /// the 18 mm tube is then ≈ 12 px wide).
  double work_probe_px = 160;
  /// Local skin level: median of the grey over this × the probe length (the probe covers a small
  /// part of such a window; the fuselage is uniform at that scale).
  double background_frac = 0.6;
  /// "Not skin": |grey − local median| above max(Otsu in the probe's ROI, this floor) DN.
  double min_contrast = 10;
  /// Scales tried when registering the projected pattern. The range is known to ±1 m of 3–4 m
  /// (0.75–1.4), but on the development sweep (seed 1901) the ring contrast preferred the
  /// smallest template (0.70 of 0.70–1.45) on 28 of 33 wrong locations and on 11 of 33 right
  /// ones: 0.85–1.25.
  double min_scale = 0.85, max_scale = 1.25;
  int scales = 7;
  /// Coarse to fine (speed): the pyramid level of the coarse match keeps the thinnest tube of
  /// the scales tried at least this wide (px), at most this many levels; the best this many
  /// offsets of each scale, this many over all scales, are refined at the work scale.
  double coarse_min_tube_px = 0.7;
  int max_pyramid_levels = 3;
  int coarse_per_scale = 3;
  int refine_candidates = 8;
  /// The local median is taken at a quarter of the resolution when its aperture is at least 4 × this.
  int bg_reduce_min_aperture = 5;
  /// Registration accepted when the silhouettes' mean contrast over their ring (DN of F) reaches this.
  double min_match = 6;
  /// F is capped at this (DN) for the registration.
  double register_cap = 30;
  /// Ring round the silhouettes in the signed template, × the tube diameter.
  double ring_tubes = 2.5;
  /// Scales tried after a pose re-estimation: within this factor.
  double reestimated_scale = 1.1;
  /// §3.6.6 bilateral filter (the thesis gives no parameters): diameter, sigmas at the work scale.
  int bilateral_d = 5;
  double bilateral_sigma_colour = 40, bilateral_sigma_space = 5;
  /// §3.6.6 the two HSV red ranges (OpenCV H 0..180, S, V 0..255).
  cv::Scalar red1_lo{0, 20, 30}, red1_hi{10, 255, 255}, red2_lo{160, 70, 100}, red2_hi{180, 255, 255};
  int morph_px = 7;  ///< §3.6.6 closing then opening, 7×7 ellipse
  /// §3.6.6 circle around the re-projected probe (radius × probe length, centred on the tube head).
  double circle_frac = 0.75;
  /// A red object in the circle is the cover when its area is at least this × the re-projected
  /// probe's silhouette (the catalog's sleeve alone is ≈ 0.7 × the probe's side area).
  double min_cover_area_frac = 0.15;
  /// §3.6.6 Eq. 3.6 against a rectangle: reported; a red object scoring above this is "not
  /// rectangular" in the thesis's sense (the catalog's cover is a sleeve with a hanging streamer,
  /// not the thesis's cube: the decision is ours, the red area).
  double rect_score_threshold = 1.0;
  /// §3.6.5.2 segmentation: pixels within this × the tube diameter of the re-projected probe
  /// (a shadow or the skin beyond does not join the region).
  double seg_margin_tubes = 2.0;
  /// §3.6.5.3 Eq. 3.6 threshold of the published method (intact 0.15–0.19, broken ≥ 0.45).
  double thesis_hu_threshold = 0.45;
  /// Ours: the tube reaches along the re-projected axis (strut top → tip) to at least this
  /// fraction, else BROKEN. A sample is reached when segmented pixels lie within the tube
  /// radius × `reach_radius_tubes` of it. Chosen on the development sweep (README).
  double reach_threshold = 0.9;
  double reach_radius_tubes = 0.8;
};

constexpr double kTubeDiameterM = 0.018;  // the catalog's probe (assets/a320_skin_items.cc)

struct Registered {
  bool ok = false;
  double scale = 1;     ///< template scale
  cv::Point2d shift;    ///< p' = shift + scale (p − origin), work pixels
  cv::Point2d origin;
  double match = -1e9;
  cv::Point2d Map(const cv::Point2d& p) const { return shift + scale * (p - origin); }
};

cv::Mat ToWork(const Image8& mask, double s) {
  cv::Mat m = image::WrapImage(mask), out;
  if (s >= 1) return m.clone();
  cv::resize(m, out, {}, s, s, cv::INTER_AREA);
  return out > 127;
}

class PitotProbeInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kPitotProbe; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;
  std::vector<Verdict> Decide(const ItemContext& ctx, const std::vector<ViewAnalysis>& analyses) const override;

 private:
  PitotParams p_;
};

ViewAnalysis PitotProbeInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const PtzCameraConfig& cam = *ctx.prior->camera;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  image::OpenedView opened;
  if (!image::OpenView(ctx, view, /*need_rgb=*/true, &a, &opened)) return a;
  const cv::Mat& rgb = opened.rgb;
  const cv::Mat& gray = opened.gray;
  char buf[700];
  auto done = [&](const std::string& why) {
    det.reason = why;
    a.timings_s["total"] = Seconds(t_all);
    return a;
  };

  // §3.6.5.1: the pose re-estimated on the neighbouring oxygen bay (its detection and 9-point
  // pose fit, oxygen_bay.cc) when the door is in this view and the prior was not re-estimated
  // yet; the probes are then re-projected from it and searched within a small δ.
  auto t = Clock::now();
  Eigen::Isometry3d X_prior = view.X_AR_prior;
  double delta_px = view.position_uncertainty_px;
  std::string pose_note = "projected from the loop's pose";
  if (!view.prior_reestimated && p_.oxygen_bay_pose) {
    for (const CatalogItem& o : ctx.prior->catalog->items) {
      if (o.type != ItemType::kOxygenBay) continue;
      // No occlusion test in the CAD projection: a door on the other side projects through the fuselage.
      if (o.n_A.dot(X_AC(cam, view.X_AR_prior, view.commanded).translation() - o.p_AI) <= 0) break;
      const ProjectedItem pd = ProjectItem(cam, *ctx.prior->cad, o, view.X_AR_prior, view.commanded);
      if (!pd.in_view || pd.touches_border) break;
      ViewInput ov = view;
      ov.zoomed = false;
      const ViewAnalysis oa = MakeOxygenBayInspector()->Analyze(ItemContext{ctx.prior, &o}, ov);
      if (oa.pose.ok) {
        X_prior = oa.pose.X_AR;
        a.pose = oa.pose;
        const CameraIntrinsics& K = *opened.K;
        const double range = std::max(0.5, (X_AC(cam, X_prior, view.commanded).inverse() * item.p_AI).norm());
        delta_px = std::min(std::hypot(K.width, K.height), 0.5 * K.fx * item.size_m / range + p_.reestimated_delta_px);
        pose_note = "re-projected from the pose re-estimated on the oxygen bay (" + oa.pose.reason + ")";
      } else {
        pose_note = "oxygen bay pose not re-estimated (" + (oa.pose.reason.empty() ? oa.detection.reason : oa.pose.reason) + ")";
      }
      break;
    }
  }
  a.timings_s["oxygen_bay_pose"] = Seconds(t);

  // §2.6: this probe and the other Pitot probes of the prior in view (the pattern).
  t = Clock::now();
  const ProjectedItem proj = ProjectItem(cam, *ctx.prior->cad, item, X_prior, view.commanded);
  a.projected_outline_px = proj.outline_px;
  if (!proj.in_view || proj.outline_px.size() < 3 || proj.area_px < 20) {
    a.timings_s["project"] = Seconds(t);
    return done("the CAD projection of the probe is not in the image");
  }
  // The pattern: the other Pitot probes, and (ours) the AoA probes and the static ports' red
  // frames near them — small fixed parts on the same skin, so that the offset that aligns them
  // all is the probe's and not a window corner's (the probe alone is a few pixels wide at zoom 1).
  std::vector<ProjectedItem> others;
  for (const CatalogItem& o : ctx.prior->catalog->items) {
    if (o.id == item.id) continue;
    const bool landmark = o.type == ItemType::kPitotProbe || (p_.landmarks && (o.type == ItemType::kAoaProbe || o.type == ItemType::kStaticPort));
    if (!landmark) continue;
    // The CAD projection has no occlusion test: the other side's probes project through the fuselage.
    const Eigen::Vector3d cam_A = X_AC(cam, X_prior, view.commanded).translation();
    if (o.n_A.dot(cam_A - o.p_AI) <= 0) continue;
    ProjectedItem po = o.type == ItemType::kStaticPort
                           ? ProjectItem(cam, *ctx.prior->cad, o, X_prior, view.commanded, {o.id + "/frame"})
                           : ProjectItem(cam, *ctx.prior->cad, o, X_prior, view.commanded);
    if (po.in_view && po.area_px >= 20 && !po.touches_border) others.push_back(std::move(po));
  }
  const std::vector<cv::Point> query = ToCvPoints(proj.outline_px);
  const cv::RotatedRect qr = cv::minAreaRect(query);
  const double len_px = std::max(qr.size.width, qr.size.height);
  const double s = std::min(1.0, p_.work_probe_px / std::max(1.0, len_px));
  a.timings_s["project"] = Seconds(t);

  // Work images: grey and the "not skin" map F = |grey − local median|.
  t = Clock::now();
  cv::Mat g;
  if (s < 1)
    cv::resize(gray, g, {}, s, s, cv::INTER_AREA);
  else
    g = gray;
  const double len_w = len_px * s;
  const cv::Rect img_w(0, 0, g.cols, g.rows);
  std::vector<cv::Mat> parts{ToWork(proj.mask, s)};
  for (const auto& o : others) parts.push_back(ToWork(o.mask, s));
  cv::Mat tmpl = parts[0].clone();
  for (const auto& m : parts) tmpl |= m;
  const cv::Rect tb = cv::boundingRect(tmpl);
  if (tb.area() < 4) return done("the projected probes vanish at the work scale");
  const double delta_w = delta_px * s;
  const int grow = static_cast<int>(std::ceil(delta_w + 0.5 * p_.max_scale * std::max(tb.width, tb.height)));
  const cv::Rect win = cv::Rect(tb.x - grow, tb.y - grow, tb.width + 2 * grow, tb.height + 2 * grow) & img_w;
  if (win.width < 8 || win.height < 8) return done("search window outside the image");
  cv::Mat F;
  {
    // The local skin level is smooth at the median's scale: it is taken on a quarter-resolution
    // copy of the window (medianBlur's cost grows with the aperture) and brought back bilinearly.
    const int k = std::max(5, static_cast<int>(std::lround(p_.background_frac * len_w)) | 1);
    const cv::Mat gw = g(win);
    cv::Mat bg;
    const int f_bg = k >= 4 * p_.bg_reduce_min_aperture ? 4 : 1;
    if (f_bg > 1 && gw.cols >= 4 * f_bg && gw.rows >= 4 * f_bg) {
      cv::Mat gs, bgs;
      cv::resize(gw, gs, {}, 1.0 / f_bg, 1.0 / f_bg, cv::INTER_AREA);
      cv::medianBlur(gs, bgs, std::min(std::max(3, (k / f_bg) | 1), 255));
      cv::resize(bgs, bg, gw.size(), 0, 0, cv::INTER_LINEAR);
    } else {
      cv::medianBlur(gw, bg, std::min(k, 255));
    }
    cv::absdiff(gw, bg, F);
  }
  a.timings_s["contrast"] = Seconds(t);

  // Registration: the projected silhouettes against F, multi-scale. The template is signed: the
  // mean of F over the silhouettes minus its mean over a ring round them (a tube-wide band), so
  // that a template shrunk inside a large blob (a cover's streamer) does not score.
  // Coarse to fine: every scale is matched on a pyramid level of F (cv::pyrDown, 1/2^levels, as
  // coarse as keeps the tube ≥ 1 px), the best few offsets over all scales are refined at the
  // work scale within ± 2^levels + 1 px; the score and its threshold are the work scale's.
  t = Clock::now();
  Registered reg;
  {
    // F capped: every part that is not skin counts alike (a red cover's contrast must not pull
    // another probe's template onto it).
    cv::Mat Ff;
    cv::min(F, p_.register_cap, Ff);
    Ff.convertTo(Ff, CV_32F);
    const bool tight = X_prior.matrix() != view.X_AR_prior.matrix() || view.prior_reestimated;
    const double lo = tight ? 1.0 / p_.reestimated_scale : p_.min_scale, hi = tight ? p_.reestimated_scale : p_.max_scale;
    const int n_scales = tight ? 5 : p_.scales;
    const double tube_work = kTubeDiameterM / item.size_m * len_w;
    int levels = 0;
    while (levels < p_.max_pyramid_levels && tube_work * lo / (2 << levels) >= p_.coarse_min_tube_px) ++levels;
    const int f = 1 << levels;
    std::vector<cv::Mat> pyr{Ff};
    for (int l = 0; l < levels; ++l) {
      cv::Mat d;
      cv::pyrDown(pyr.back(), d);
      pyr.push_back(d);
    }
    const cv::Mat& Fc = pyr.back();
    struct Part {
      cv::Point at;  ///< top-left in K
      cv::Mat K;
    };
    std::vector<cv::Rect> part_boxes;
    for (const cv::Mat& m : parts) part_boxes.push_back(cv::boundingRect(m) & tb);
    struct Scale {
      int tw, th, ring;
      cv::Mat K;
      std::vector<Part> parts;
      cv::Rect allowed;  ///< offsets (template top-left in the window) within δ, work scale
    };
    struct Candidate {
      double score;
      size_t scale;
      cv::Point loc;  ///< coarse level
    };
    std::vector<Scale> scales;
    std::vector<Candidate> cands;
    double t_tmpl = 0;
    for (int i = 0; i < n_scales; ++i) {
      const auto t_k = Clock::now();
      const double k = lo * std::pow(hi / lo, i / std::max(1.0, n_scales - 1.0));
      const int tw = std::max(3, static_cast<int>(std::lround(k * tb.width)));
      const int th = std::max(3, static_cast<int>(std::lround(k * tb.height)));
      const int ring = std::max(2, static_cast<int>(std::lround(k * p_.ring_tubes * tube_work)));
      if (tw + 2 * ring >= Ff.cols || th + 2 * ring >= Ff.rows) continue;
      // Every item of the pattern weighs the same (this probe twice): a large frame must not
      // outweigh the thin probes.
      // Each part's kernel over its own bounding box (the pattern is sparse: a few thin parts
      // spread over the template), placed in K at its scaled place.
      cv::Mat K(th + 2 * ring, tw + 2 * ring, CV_32F, cv::Scalar(0));
      std::vector<Part> kparts;
      double weight = 0;
      for (size_t j = 0; j < parts.size(); ++j) {
        const cv::Rect& b = part_boxes[j];
        if (b.area() <= 0) continue;
        const int px = static_cast<int>(std::lround(k * (b.x - tb.x))), py = static_cast<int>(std::lround(k * (b.y - tb.y)));
        const int pw = std::max(1, std::min(tw - px, static_cast<int>(std::lround(k * b.width))));
        const int ph = std::max(1, std::min(th - py, static_cast<int>(std::lround(k * b.height))));
        if (px >= tw || py >= th) continue;
        cv::Mat Tk, Tpad, dil;
        cv::resize(parts[j](b), Tk, {pw, ph}, 0, 0, cv::INTER_NEAREST);
        cv::copyMakeBorder(Tk, Tpad, ring, ring, ring, ring, cv::BORDER_CONSTANT, 0);
        cv::dilate(Tpad, dil, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * ring + 1, 2 * ring + 1}));
        const double n_in = cv::countNonZero(Tpad), n_ring = cv::countNonZero(dil) - n_in;
        if (n_in < 4 || n_ring < 4) continue;
        const double w = j == 0 ? 2.0 : 1.0;
        cv::Mat Kj(Tpad.size(), CV_32F, cv::Scalar(0));
        Kj.setTo(static_cast<float>(-w / n_ring), dil);
        Kj.setTo(static_cast<float>(w / n_in), Tpad);
        kparts.push_back({cv::Point(px, py), Kj});
        weight += w;
      }
      if (weight <= 0) continue;
      for (Part& q : kparts) {
        q.K /= weight;
        K(cv::Rect(q.at, q.K.size())) += q.K;
      }
      t_tmpl += Seconds(t_k);
      // Eq. 3.8: the offset stays within δ of the projection (the scaled template's centre).
      const double reach = delta_w + 2;
      const cv::Point2d c0(tb.x + 0.5 * tb.width - 0.5 * tw - ring - win.x, tb.y + 0.5 * tb.height - 0.5 * th - ring - win.y);
      const cv::Rect allowed =
          cv::Rect(static_cast<int>(std::floor(c0.x - reach)), static_cast<int>(std::floor(c0.y - reach)),
                   static_cast<int>(std::ceil(2 * reach)) + 1, static_cast<int>(std::ceil(2 * reach)) + 1) &
          cv::Rect(0, 0, Ff.cols - K.cols + 1, Ff.rows - K.rows + 1);
      if (allowed.area() <= 0) continue;
      // The coarse match: the template area-reduced (its sum kept), the allowed offsets / 2^levels.
      cv::Mat Kc = K;
      if (f > 1) {
        cv::resize(K, Kc, {std::max(1, K.cols / f), std::max(1, K.rows / f)}, 0, 0, cv::INTER_AREA);
        Kc *= static_cast<double>(K.total()) / Kc.total();
      }
      if (Kc.cols > Fc.cols || Kc.rows > Fc.rows) continue;
      cv::Mat r;
      cv::matchTemplate(Fc, Kc, r, cv::TM_CCORR);
      const cv::Rect allowed_c = cv::Rect(allowed.x / f - 1, allowed.y / f - 1, allowed.width / f + 3, allowed.height / f + 3) &
                                 cv::Rect(0, 0, r.cols, r.rows);
      if (allowed_c.area() <= 0) continue;
      cv::Mat rc = r(allowed_c);
      // The best few local maxima of this scale (each suppressed over a ring's width around it).
      const int sup = std::max(1, ring / f);
      for (int c = 0; c < p_.coarse_per_scale; ++c) {
        double mx = 0;
        cv::Point loc;
        cv::minMaxLoc(rc, nullptr, &mx, nullptr, &loc);
        if (!std::isfinite(mx) || mx <= -1e30) break;
        cands.push_back({mx, scales.size(), loc + allowed_c.tl()});
        rc(cv::Rect(loc.x - sup, loc.y - sup, 2 * sup + 1, 2 * sup + 1) & cv::Rect(0, 0, rc.cols, rc.rows)).setTo(-1e31f);
      }
      scales.push_back({tw, th, ring, K, std::move(kparts), allowed});
    }
    a.timings_s["register_templates"] = t_tmpl;
    a.timings_s["register_coarse"] = Seconds(t) - t_tmpl;
    const auto t_refine = Clock::now();
    std::sort(cands.begin(), cands.end(), [](const Candidate& x, const Candidate& y) { return x.score > y.score; });
    if (cands.size() > static_cast<size_t>(p_.refine_candidates)) cands.resize(p_.refine_candidates);
    for (const Candidate& cd : cands) {
      const Scale& sc = scales[cd.scale];
      const int m = f + 1;
      const cv::Rect offs = cv::Rect(cd.loc.x * f - m, cd.loc.y * f - m, 2 * m + 1, 2 * m + 1) & sc.allowed;
      if (offs.area() <= 0) continue;
      // The work-scale score, part by part (the sum of the parts' correlations is K's).
      cv::Mat r(offs.height, offs.width, CV_32F, cv::Scalar(0)), rj;
      for (const Part& q : sc.parts) {
        cv::matchTemplate(Ff(cv::Rect(offs.x + q.at.x, offs.y + q.at.y, offs.width + q.K.cols - 1, offs.height + q.K.rows - 1)),
                          q.K, rj, cv::TM_CCORR);
        r += rj;
      }
      double mx = 0;
      cv::Point loc;
      cv::minMaxLoc(r, nullptr, &mx, nullptr, &loc);
      if (!std::isfinite(mx)) continue;
      loc += offs.tl();
      // p' = shift + k (p − tb.tl): the scaled template's top-left at the match.
      if (mx > reg.match) {
        reg.match = mx;
        reg.scale = static_cast<double>(sc.tw) / tb.width;
        reg.shift = cv::Point2d(win.x + loc.x + sc.ring, win.y + loc.y + sc.ring);
        reg.origin = cv::Point2d(tb.tl());
      }
    }
    reg.ok = reg.match >= p_.min_match;
    a.timings_s["register_refine"] = Seconds(t_refine);
  }
  a.timings_s["register"] = Seconds(t);
  if (!reg.ok) {
    std::snprintf(buf, sizeof buf,
                  "no probe pattern like the projection within %.0f px (best contrast %.1f < %.1f, %zu other "
                  "probes in view)",
                  delta_px, reg.match, p_.min_match, others.size());
    det.score = reg.match;
    return done(buf);
  }

  // The re-projected probe (this item) at the work scale.
  t = Clock::now();
  cv::Mat m_item = ToWork(proj.mask, s);
  cv::Mat M = cv::Mat::zeros(g.size(), CV_8U);
  {
    const cv::Mat A = (cv::Mat_<double>(2, 3) << reg.scale, 0, reg.shift.x - reg.scale * reg.origin.x, 0, reg.scale,
                       reg.shift.y - reg.scale * reg.origin.y);
    cv::warpAffine(m_item, M, A, g.size(), cv::INTER_NEAREST);
  }
  const double m_area = cv::countNonZero(M);
  if (m_area < 10) return done("the re-projected probe is outside the image");
  const cv::Rect mb = cv::boundingRect(M);
  const double L = std::max(mb.width, mb.height);
  const double tube_w = std::max(2.0, kTubeDiameterM / item.size_m * L);
  auto key = [&](const std::string& name, cv::Point2d* out) {
    for (const auto& kp : proj.key_points)
      if (kp.name == name && kp.in_front) {
        *out = reg.Map(cv::Point2d(kp.px.x() * s, kp.px.y() * s));
        return true;
      }
    return false;
  };
  cv::Point2d strut_top, tip;
  const bool have_axis = key("strut_top", &strut_top) && key("tube_tip", &tip);
  // ROI: the re-projected probe grown by a third of its length (the cover's streamer hangs below).
  const int pad = static_cast<int>(std::ceil(0.35 * L));
  const int hang = static_cast<int>(std::ceil(1.5 * L));  // the streamer hangs 0.30 m (image down: the PTZ keeps the horizon level)
  const cv::Rect roi = cv::Rect(mb.x - pad, mb.y - pad, mb.width + 2 * pad, mb.height + pad + hang) & img_w;
  // F over the ROI (recomputed where the window did not cover it: the ROI may pass its edge).
  cv::Mat Froi;
  {
    const int k = std::max(5, static_cast<int>(std::lround(p_.background_frac * len_w)) | 1);
    const int ext = k;
    const cv::Rect big = cv::Rect(roi.x - ext, roi.y - ext, roi.width + 2 * ext, roi.height + 2 * ext) & img_w;
    cv::Mat bg, f;
    cv::medianBlur(g(big), bg, std::min(k, 255));
    cv::absdiff(g(big), bg, f);
    Froi = f(cv::Rect(roi.x - big.x, roi.y - big.y, roi.width, roi.height)).clone();
  }
  const cv::Mat Mroi = M(roi);
  cv::Mat unused;
  double otsu = cv::threshold(Froi, unused, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  otsu = std::max(otsu, p_.min_contrast);
  cv::Mat B = Froi > otsu;
  a.timings_s["binarize"] = Seconds(t);

  // §3.6.6 the cover: bilateral, HSV red ranges, close + open 7×7, fill, circle mask, rectangle.
  t = Clock::now();
  double red_area = 0, rect_score = std::numeric_limits<double>::infinity();
  std::vector<cv::Point> red_contour;
  cv::Mat red_full;
  {
    cv::Mat sm, hsv, r1, r2;
    // The colour image at the work scale, over the ROI only.
    cv::Mat col = s < 1 ? cv::Mat() : rgb(roi);
    if (s < 1) {
      const cv::Rect rf = cv::Rect(cv::Point(static_cast<int>(std::floor(roi.x / s)), static_cast<int>(std::floor(roi.y / s))),
                                   cv::Point(static_cast<int>(std::ceil(roi.br().x / s)), static_cast<int>(std::ceil(roi.br().y / s)))) &
                          cv::Rect(0, 0, rgb.cols, rgb.rows);
      cv::resize(rgb(rf), col, roi.size(), 0, 0, cv::INTER_AREA);
    }
    cv::bilateralFilter(col, sm, p_.bilateral_d, p_.bilateral_sigma_colour, p_.bilateral_sigma_space);
    cv::cvtColor(sm, hsv, cv::COLOR_RGB2HSV);
    cv::inRange(hsv, p_.red1_lo, p_.red1_hi, r1);
    cv::inRange(hsv, p_.red2_lo, p_.red2_hi, r2);
    cv::Mat red = r1 | r2;
    const cv::Mat k = cv::getStructuringElement(cv::MORPH_ELLIPSE, {p_.morph_px, p_.morph_px});
    cv::morphologyEx(red, red, cv::MORPH_CLOSE, k);
    cv::morphologyEx(red, red, cv::MORPH_OPEN, k);
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(red.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::Mat filled = cv::Mat::zeros(red.size(), CV_8U);
    cv::drawContours(filled, cs, -1, cv::Scalar(255), cv::FILLED);
    // The circle around the re-projected probe's tube head (the cover's place).
    cv::Point2d head = have_axis ? 0.5 * (strut_top + tip) : cv::Point2d(mb.x + 0.5 * mb.width, mb.y + 0.5 * mb.height);
    cv::Mat circ = cv::Mat::zeros(red.size(), CV_8U);
    cv::circle(circ, cv::Point(static_cast<int>(std::lround(head.x - roi.x)), static_cast<int>(std::lround(head.y - roi.y))),
               static_cast<int>(std::lround(p_.circle_frac * L)), cv::Scalar(255), cv::FILLED);
    // The red objects that reach into the circle, whole (the detection's outline: the cover
    // with its streamer is the item).
    {
      cv::Mat lab;
      const int n = cv::connectedComponents(filled, lab, 8, CV_32S);
      std::vector<char> in(n, 0);
      for (int y = 0; y < lab.rows; ++y)
        for (int x = 0; x < lab.cols; ++x)
          if (circ.at<uint8_t>(y, x) && lab.at<int>(y, x) > 0) in[lab.at<int>(y, x)] = 1;
      red_full = cv::Mat::zeros(filled.size(), CV_8U);
      for (int y = 0; y < lab.rows; ++y)
        for (int x = 0; x < lab.cols; ++x)
          if (in[lab.at<int>(y, x)]) red_full.at<uint8_t>(y, x) = 255;
    }
    filled &= circ;
    cs.clear();
    cv::findContours(filled, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    for (const auto& c : cs) {
      const double ar = cv::contourArea(c);
      if (ar <= red_area) continue;
      red_area = ar;
      red_contour = c;
    }
    if (red_contour.size() >= 3) {
      cv::Point2f v[4];
      cv::minAreaRect(red_contour).points(v);
      std::vector<cv::Point> rect;
      for (const auto& q : v) rect.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
      rect_score = image::HuShapeDistance(rect, red_contour);
    }
  }
  const bool covered = red_area >= p_.min_cover_area_frac * m_area;
  a.timings_s["cover"] = Seconds(t);

  // §3.6.5.2 region growing: the components of B that the projection's core touches, within the
  // margin of the re-projected probe; the red cover joins the region when present.
  t = Clock::now();
  cv::Mat region;
  {
    cv::Mat near;
    const int mr = std::max(1, static_cast<int>(std::lround(p_.seg_margin_tubes * tube_w)));
    cv::dilate(Mroi, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * mr + 1, 2 * mr + 1}));
    B &= near;
    cv::morphologyEx(B, B, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
    cv::Mat labels;
    const int n = cv::connectedComponents(B, labels, 8, CV_32S);
    std::vector<char> keep(n, 0);
    for (int y = 0; y < labels.rows; ++y)
      for (int x = 0; x < labels.cols; ++x)
        if (Mroi.at<uint8_t>(y, x)) keep[labels.at<int>(y, x)] = 1;
    keep[0] = 0;
    region = cv::Mat::zeros(B.size(), CV_8U);
    for (int y = 0; y < labels.rows; ++y)
      for (int x = 0; x < labels.cols; ++x)
        if (keep[labels.at<int>(y, x)]) region.at<uint8_t>(y, x) = 255;
  }
  std::vector<cv::Point> seg;
  {
    std::vector<std::vector<cv::Point>> cs;
    cv::Mat filled = region.clone();
    cv::findContours(region.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    cv::drawContours(filled, cs, -1, cv::Scalar(255), cv::FILLED);
    region = filled;
    // One region: the union closed over a tube's width, its largest external contour.
    cv::Mat u;
    const int k = std::max(3, static_cast<int>(std::lround(tube_w)) | 1);
    cv::morphologyEx(region, u, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    cs.clear();
    cv::findContours(u, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    double best = 0;
    for (const auto& c : cs) {
      const double ar = cv::contourArea(c);
      if (ar > best) best = ar, seg = c;
    }
  }
  a.timings_s["segment"] = Seconds(t);
  const double seg_area = seg.size() >= 3 ? cv::contourArea(seg) : 0.0;
  if (seg_area < 0.1 * m_area && !covered) {
    std::snprintf(buf, sizeof buf,
                  "pattern registered (contrast %.1f, scale %.2f) but no probe region there (%.0f of %.0f px)",
                  reg.match, reg.scale, seg_area, m_area);
    det.score = reg.match;
    return done(buf);
  }

  // The detection: the segmented probe (with the red cover's region when present), full pixels.
  auto to_full = [&](const std::vector<cv::Point>& c, cv::Point off) {
    std::vector<Eigen::Vector2d> out;
    out.reserve(c.size());
    for (const auto& q : c) out.emplace_back((q.x + off.x + 0.5) / s - 0.5, (q.y + off.y + 0.5) / s - 0.5);
    return out;
  };
  // The detection's outline (ours): the registered CAD silhouette, the segmented region and,
  // when the cover is in place, the red objects reaching the circle, closed over a tube's width.
  std::vector<cv::Point> det_c = seg;
  {
    cv::Mat u = Mroi.clone();
    if (seg.size() >= 3) cv::fillPoly(u, std::vector<std::vector<cv::Point>>{seg}, cv::Scalar(255));
    if (covered) u |= red_full;
    const int k = std::max(3, static_cast<int>(std::lround(tube_w)) | 1);
    cv::morphologyEx(u, u, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}));
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(u, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    double best = 0;
    for (const auto& c : cs)
      if (cv::contourArea(c) > best) best = cv::contourArea(c), det_c = c;
  }
  det.found = true;
  det.contour_px = to_full(det_c, roi.tl());
  {
    const cv::Point2d c = image::ContourCentroid(det_c);
    det.centre_px = Eigen::Vector2d((c.x + roi.x + 0.5) / s - 0.5, (c.y + roi.y + 0.5) / s - 0.5);
  }
  det.score = reg.match;
  std::snprintf(buf, sizeof buf,
                "probe pattern registered: contrast %.1f, scale %.2f, %.0f px from the projection (%zu other probes "
                "in view); region %.2f x the re-projected probe; %s",
                reg.match, reg.scale, cv::norm(reg.shift - reg.origin) / s, others.size(), seg_area / m_area,
                pose_note.c_str());
  det.reason = buf;
  {
    std::vector<std::vector<cv::Point>> cs;
    cv::Mat m = M.clone();
    cv::findContours(m, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    double best = 0;
    for (const auto& c : cs)
      if (cv::contourArea(c) > best) best = cv::contourArea(c), a.reprojected_outline_px = to_full(c, {0, 0});
  }

  // REMOVED/IN PLACE evidence on every image where the probe was located.
  {
    Verdict v;
    v.item_id = item.id;
    v.type = Verification::kRemovedInPlace;
    v.image_index = view.image_index;
    v.roi = red_contour.size() >= 3 ? to_full(red_contour, roi.tl()) : det.contour_px;
    v.score = red_area / std::max(1.0, m_area);
    v.threshold = p_.min_cover_area_frac;
    v.outcome = covered ? Outcome::kIrregular : Outcome::kRegular;
    std::snprintf(buf, sizeof buf,
                  "%s: red (HSV, §3.6.6) object in the circle round the re-projected probe %.2f x its area "
                  "(threshold %.2f); Eq. 3.6 against its rectangle %.2f (thesis shape check, %s %.2f)",
                  covered ? "IN PLACE" : "REMOVED", v.score, v.threshold,
                  std::isfinite(rect_score) ? rect_score : -1.0, rect_score <= p_.rect_score_threshold ? "<=" : ">",
                  p_.rect_score_threshold);
    v.reason = buf;
    a.evidence.push_back(v);
  }

  // INTACT/BROKEN, on the zoomed image of an uncovered probe only (§3.6.6: the precondition).
  if (view.zoomed && !covered) {
    t = Clock::now();
    std::vector<cv::Point> qc;
    {
      std::vector<std::vector<cv::Point>> cs;
      cv::findContours(Mroi.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
      double best = 0;
      for (const auto& c : cs)
        if (cv::contourArea(c) > best) best = cv::contourArea(c), qc = c;
    }
    const double hu = qc.size() >= 3 && seg.size() >= 3 ? image::HuShapeDistance(qc, seg) : 1e9;
    // Ours: the reach along the tube axis, from the strut top toward the tip.
    double reach = 0;
    if (have_axis) {
      cv::Mat dist;
      cv::distanceTransform(~region, dist, cv::DIST_L2, cv::DIST_MASK_5);
      const cv::Point2d a0 = strut_top - cv::Point2d(roi.tl()), a1 = tip - cv::Point2d(roi.tl());
      const double axis_len = cv::norm(a1 - a0);
      const int n = std::max(2, static_cast<int>(std::ceil(axis_len)));
      const double r = std::max(1.5, p_.reach_radius_tubes * 0.5 * tube_w);
      int run = 0;
      for (int i = 0; i <= n; ++i) {
        const cv::Point2d q = a0 + (a1 - a0) * (static_cast<double>(i) / n);
        const cv::Point qi(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
        if (!cv::Rect(0, 0, dist.cols, dist.rows).contains(qi) || dist.at<float>(qi) > r) break;
        run = i;
      }
      reach = static_cast<double>(run) / n;
    }
    Verdict v;
    v.item_id = item.id;
    v.type = Verification::kIntactBroken;
    v.image_index = view.image_index;
    v.roi = det.contour_px;
    v.threshold = 1.0;
    const bool thesis_broken = hu >= p_.thesis_hu_threshold;
    if (!have_axis) {
      v.outcome = Outcome::kNotFound;
      v.reason = "the tube axis (strut_top, tube_tip key points) does not project";
    } else {
      // Score: the shortfall of the reach over the threshold's (> 1 = BROKEN).
      v.score = (1.0 - reach) / (1.0 - p_.reach_threshold);
      v.outcome = reach < p_.reach_threshold ? Outcome::kIrregular : Outcome::kRegular;
      std::snprintf(buf, sizeof buf,
                    "%s: tube reaches %.3f of the re-projected axis strut top -> tip (threshold %.2f); Eq. 3.6 "
                    "against the re-projected CAD contour %.3f (thesis: %s at %.2f)",
                    v.outcome == Outcome::kIrregular ? "BROKEN" : "INTACT", reach, p_.reach_threshold, hu,
                    thesis_broken ? "BROKEN" : "INTACT", p_.thesis_hu_threshold);
      v.reason = buf;
    }
    a.evidence.push_back(v);
    a.timings_s["probe"] = Seconds(t);
  }
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

std::vector<Verdict> PitotProbeInspector::Decide(const ItemContext& ctx, const std::vector<ViewAnalysis>& analyses) const {
  std::vector<Verdict> v = ItemInspector::Decide(ctx, analyses);
  // §3.6.6: the cover's absence is the precondition of the probe inspection. A probe whose cover
  // is IN PLACE is not inspected: INTACT/BROKEN is "not found" (not inspected), never a guess.
  const Verdict* cover = nullptr;
  for (const Verdict& x : v)
    if (x.type == Verification::kRemovedInPlace) cover = &x;
  if (cover && cover->outcome == Outcome::kIrregular) {
    const Verdict c = *cover;
    for (Verdict& x : v)
      if (x.type == Verification::kIntactBroken) {
        x.outcome = Outcome::kNotFound;
        x.image_index = c.image_index;  // the image that showed the cover (keeps this reason)
        x.roi.clear();
        x.score = 0;
        x.threshold = 0;
        x.reason = "not inspected: the probe's cover is IN PLACE (§3.6.6 precondition; " + c.reason + ")";
      }
  }
  return v;
}

}  // namespace

std::unique_ptr<ItemInspector> MakePitotProbeInspector() { return std::make_unique<PitotProbeInspector>(); }

}  // namespace preflight
