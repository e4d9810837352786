// The static port inspector (thesis §3.7.1): the red warning frame as the landmark — the CIELAB
// a* method of §3.7.1.1 (a* channel, contrast enhancement, Otsu, the red regions, rectangle
// search) — then UNCOVERED/COVERED by region growing from the frame's centre and the solidity
// of the grown region (§3.7.1.2: convex = uncovered, concave = covered).
//
// The robot also knows its believed pose and its CAD prior (the frame is a part of it here, unlike
// in the thesis where it was measured by hand and projected as such, §3.7.1.3): the search is
// bounded by the projection of the frame (size, elongation, distance term δ of Eq. 3.8), and the
// two ports of a side (0.47 m apart, both in the wide view) are told apart by the projection of
// all the static ports together (a common image offset), not by the nearest frame alone.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/inspector_internal.h"
#include "inspect/image/item_inspector.h"

namespace preflight {
namespace {

using image::Clock;
using image::Seconds;

using image::ToCvPoints;
using image::ToEigen;
using image::Elongation;
using image::ScaledContour;

/// Parameters: the thesis's where it gives them, else ours with the reason.
struct StaticPortParams {
  /// §3.7.1.1 contrast enhancement of a*: a* − 128 below `min_chroma` becomes 0 (every non-red
  /// region one uniform value, the thesis's Fig. 3.68c), the rest is stretched to 0..255. White
  /// skin reads |a*| ≤ 3 on renders; the frame 25–60 lit, ≥ 12 at night.
  double min_chroma = 8;
  /// Accepted area of the frame's filled outline relative to the projection's: range known to
  /// ±1 m of 3–4 m, area ∝ 1/range².
  double min_area_fraction = 0.35, max_area_fraction = 2.8;
  /// The candidate's elongation (minimum-area rectangle) within this factor of the projection's.
  double max_elongation_ratio = 1.45;
  /// The red component must enclose a non-red interior of at least this fraction of its filled
  /// area (a frame, not a red patch: a cover alone, a sign).
  double min_hole_fraction = 0.25;
  /// Opening of the filled red component, × the projected frame side: removes a cover's strap and
  /// flag (0.035–0.09 m of the 0.28 m frame) that touch the frame, keeps the frame's square.
  double open_frac = 0.4;
  /// Closing of each red component before its holes are filled, × the projected side: bridges a
  /// frame broken where a spot washes it out (on a night render a 10 px gap of a 115 px frame) or
  /// where a cover's strap of another colour crosses it (0.035 m of the 0.28 m frame).
  double close_frac = 0.2;
  /// §3.7.1.1 "square-like quadrilateral (≈ 90° angles)": RDP of the hull to 4 vertices (ε ×
  /// perimeter), each angle within this of the projected frame's angle at that corner (perspective
  /// makes the square a trapezoid: the thesis compared with 90°, ours with the projection).
  double rdp_frac = 0.04;
  double max_angle_dev_deg = 20;
  /// The frame's interior for the thesis's region growing: the filled outline scaled about its
  /// centroid (band 0.02 of 0.28 m ⇒ 0.857; margin for blur).
  double interior_scale = 0.80;
  /// floodFill floating range of the thesis's growth (per RGB channel, on the 3×3-smoothed image).
  int grow_diff = 5;
  /// Ours: the growth on (L*/4, a*, b*) in a fixed range of the seed's colour (floating ranges
  /// leaked over the blurred edge of a pad at the inspection zoom: a* 40 → 0 over 8 px).
  int grow_lightness_diff = 10, grow_chroma_diff = 12;
  /// §3.7.1.2 solidity (area / convex hull area) below which the region is concave = COVERED.
  /// Uncovered plates read 0.95–1.0 (an ellipse), a type-1 pad with its strap ≈ 0.8, a type-2 cup
  /// with its strap and flag ≈ 0.75 (geometry of the catalog's covers).
  double solidity_threshold = 0.9;
  /// Ours: a grown region whose mean a* − 128 exceeds this is a red cover whatever its shape
  /// (a REMOVE BEFORE FLIGHT cover is red; the polished plate and the skin are neutral).
  double cover_chroma_threshold = 15;
  /// Ours: the band barrier — pixels of the frame's band within this Lab distance of the band's
  /// median colour stop the growth; a cover's strap crossing the band (another red) does not.
  double band_colour_tolerance = 12;
  /// A port is where the offset puts it when the red pixels within half a side reach this
  /// fraction of a frame band's (4 sides × 0.07 of the side).
  double min_band_evidence = 0.15;
  /// Eq. 3.9 score above which the best frame is "not found".
  double max_shape_score = 2.0;
};

// Interior angles (degrees) of a closed polygon, in order.
std::vector<double> Angles(const std::vector<cv::Point>& q) {
  std::vector<double> out;
  const int n = static_cast<int>(q.size());
  for (int i = 0; i < n; ++i) {
    const cv::Point2d a = q[(i + n - 1) % n] - q[i], b = q[(i + 1) % n] - q[i];
    const double c = a.dot(b) / std::max(1e-9, cv::norm(a) * cv::norm(b));
    out.push_back(std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / CV_PI);
  }
  return out;
}

// The 4-vertex RDP approximation of a contour's convex hull (empty when not 4 vertices).
std::vector<cv::Point> Quad(const std::vector<cv::Point>& contour, double eps_frac) {
  std::vector<cv::Point> hull, q;
  cv::convexHull(contour, hull);
  cv::approxPolyDP(hull, q, eps_frac * cv::arcLength(hull, true), true);
  if (q.size() != 4 || !cv::isContourConvex(q)) return {};
  return q;
}

// Largest angle deviation between two quadrilaterals, matching corners by proximity to the
// centroid-relative direction (the projection's corners against the candidate's).
double MaxAngleDeviation(const std::vector<cv::Point>& cand, const std::vector<cv::Point>& proj) {
  const std::vector<double> ac = Angles(cand), ap = Angles(proj);
  const cv::Point2d cc = image::ContourCentroid(cand), cp = image::ContourCentroid(proj);
  double worst = 0;
  for (size_t i = 0; i < cand.size(); ++i) {
    const cv::Point2d d = cv::Point2d(cand[i]) - cc;
    size_t best = 0;
    double best_cos = -2;
    for (size_t j = 0; j < proj.size(); ++j) {
      const cv::Point2d e = cv::Point2d(proj[j]) - cp;
      const double c = d.dot(e) / std::max(1e-9, cv::norm(d) * cv::norm(e));
      if (c > best_cos) best_cos = c, best = j;
    }
    worst = std::max(worst, std::abs(ac[i] - ap[best]));
  }
  return worst;
}

// Solidity of a region mask (CV_8U, 255 = region): the area of its largest external contour
// (holes filled) over the area of that contour's convex hull. `outline` receives the contour.
double Solidity(const cv::Mat& region, std::vector<cv::Point>* outline) {
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(region.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  double best = 0;
  int k = -1;
  for (int i = 0; i < static_cast<int>(cs.size()); ++i) {
    const double a = cv::contourArea(cs[i]);
    if (a > best) best = a, k = i;
  }
  if (k < 0 || best < 4) return 0;
  std::vector<cv::Point> hull;
  cv::convexHull(cs[k], hull);
  if (outline) *outline = cs[k];
  return best / std::max(1.0, cv::contourArea(hull));
}

// The frame variant (thesis §3.7.1.3: less or more rounded, here also a single or a double line):
// the median, over `rays` rays from the centroid, of the number of runs of `mask` (255) between
// `from` and `to` × the distance to the outline along the ray. The interior (a cover, the plate)
// lies within 0.6 of the outline on the catalog's ports, the inner line of the double frame at
// 0.76–0.79 and the outer band from 0.86.
int RingCount(const cv::Mat& mask, const std::vector<cv::Point>& outline, const cv::Point2d& c, cv::Point origin,
              double from = 0.64, double to = 1.06, int rays = 16) {
  std::vector<int> counts;
  const cv::Rect r(0, 0, mask.cols, mask.rows);
  for (int k = 0; k < rays; ++k) {
    const double th = 2 * CV_PI * (k + 0.5) / rays;
    const cv::Point2d d(std::cos(th), std::sin(th));
    // Distance to the outline along the ray: the farthest outline point within 3° of it.
    double reach = 0;
    for (const auto& q : outline) {
      const cv::Point2d v = cv::Point2d(q) - c;
      const double n = cv::norm(v);
      if (n > 1 && v.dot(d) / n > std::cos(3 * CV_PI / 180)) reach = std::max(reach, n);
    }
    if (reach < 4) continue;
    int runs = 0;
    bool in = false, valid = true;
    for (double t = from * reach; t <= to * reach; t += 0.5) {
      const cv::Point p(static_cast<int>(std::lround(c.x + t * d.x)) - origin.x, static_cast<int>(std::lround(c.y + t * d.y)) - origin.y);
      if (!r.contains(p)) { valid = false; break; }
      const bool on = mask.at<uint8_t>(p) != 0;
      if (on && !in) ++runs;
      in = on;
    }
    if (valid) counts.push_back(runs);
  }
  if (counts.empty()) return 0;
  std::nth_element(counts.begin(), counts.begin() + counts.size() / 2, counts.end());
  return counts[counts.size() / 2];
}

// Opening (open = true) or closing of a binary mask (255 = set) by a disc of radius r, by two
// Euclidean distance transforms: O(pixels) whatever r (cv::morphologyEx with a 190 px ellipse
// took 300 ms per image at the inspection zoom).
cv::Mat DiscMorphology(const cv::Mat& mask, double r, bool open) {
  cv::Mat d, first, out;
  if (open) {
    cv::distanceTransform(mask, d, cv::DIST_L2, cv::DIST_MASK_5);
    first = d > r;  // erosion
    cv::distanceTransform(~first, d, cv::DIST_L2, cv::DIST_MASK_5);
    out = d <= r;  // dilation of the erosion
  } else {
    cv::distanceTransform(~mask, d, cv::DIST_L2, cv::DIST_MASK_5);
    first = d <= r;  // dilation
    cv::distanceTransform(first, d, cv::DIST_L2, cv::DIST_MASK_5);
    out = d > r;  // erosion of the dilation
  }
  return out;
}

/// A frame candidate in the search window's coordinates.
struct FrameCandidate {
  std::vector<cv::Point> outline;  ///< filled frame, opened (cover tails removed)
  cv::Point2d centroid;
  double area = 0;
  double score = std::numeric_limits<double>::infinity();  ///< Eq. 3.9 against the projection
  int support = 0;       ///< other static ports of the catalog found where the common offset puts them
  int contradicted = 0;  ///< other ports the offset puts where there is no red
  int component = -1;  ///< label of the red component
};

class StaticPortInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kStaticPort; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;

 private:
  StaticPortParams p_;
};

ViewAnalysis StaticPortInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const PtzCameraConfig& cam = *ctx.prior->camera;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  image::OpenedView opened;
  if (!image::OpenView(ctx, view, /*need_rgb=*/true, &a, &opened)) return a;
  const cv::Mat& rgb = opened.rgb;
  auto t = Clock::now();

  // §2.6: the frame projected from the prior pose (the query shape), and every static port of the
  // catalog (the pattern the common offset must explain).
  t = Clock::now();
  const std::string frame_part = item.id + "/frame";
  const ProjectedItem proj = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded, {frame_part});
  a.projected_outline_px = proj.outline_px;
  if (!proj.in_view || proj.outline_px.size() < 3) {
    det.reason = "the CAD projection of the frame is not in the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const std::vector<cv::Point> query = ToCvPoints(proj.outline_px);
  const double q_area = std::max(1.0, cv::contourArea(query));
  const double side = std::sqrt(q_area);
  const cv::Point2d q_centre = image::ContourCentroid(query);
  std::vector<cv::Point2d> others;  // projected centroids of the other static ports
  for (const CatalogItem& o : ctx.prior->catalog->items) {
    if (o.type != ItemType::kStaticPort || o.id == item.id) continue;
    const ProjectedItem po = ProjectItem(cam, *ctx.prior->cad, o, view.X_AR_prior, view.commanded, {o.id + "/frame"});
    if (po.in_view && po.outline_px.size() >= 3 && !po.touches_border)
      others.push_back(image::ContourCentroid(ToCvPoints(po.outline_px)));
  }
  a.timings_s["project"] = Seconds(t);

  // Search window: the projection grown by δ (Eq. 3.8) — the frame cannot be farther.
  const double delta = view.position_uncertainty_px;
  const cv::Rect qb = cv::boundingRect(query);
  const int grow = static_cast<int>(std::ceil(delta + 0.5 * side));
  const cv::Rect img_rect(0, 0, rgb.cols, rgb.rows);
  const cv::Rect win = cv::Rect(qb.x - grow, qb.y - grow, qb.width + 2 * grow, qb.height + 2 * grow) & img_rect;
  if (win.area() < 100) {
    det.reason = "search window outside the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const cv::Point off = win.tl();

  // §3.7.1.1: CIELAB a*, contrast enhancement (non-red → 0, red stretched), Otsu.
  t = Clock::now();
  cv::Mat lab;
  cv::cvtColor(rgb(win), lab, cv::COLOR_RGB2Lab);
  cv::Mat ach;
  cv::extractChannel(lab, ach, 1);
  cv::Mat enh;
  ach.convertTo(enh, CV_32F);
  enh -= 128.0 + p_.min_chroma;
  cv::threshold(enh, enh, 0, 0, cv::THRESH_TOZERO);
  double amax = 0;
  cv::minMaxLoc(enh, nullptr, &amax);
  if (amax <= 0) {
    det.reason = "no red in the search window (a* contrast enhancement empty)";
    a.timings_s["red"] = Seconds(t);
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  cv::Mat enh8;
  enh.convertTo(enh8, CV_8U, 255.0 / amax);
  cv::Mat red;
  const double otsu = cv::threshold(enh8, red, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  cv::morphologyEx(red, red, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  a.timings_s["red"] = Seconds(t);

  // Rectangle search on the red regions: filled, opened (cover tails off), 4-vertex convex hull
  // with the projection's angles, area and elongation; a non-red interior.
  t = Clock::now();
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(red, labels, stats, cents, 8, CV_32S);
  std::vector<FrameCandidate> cands;
  int rejected = 0, rejected_variant = 0;
  const std::vector<cv::Point> q_quad = Quad(query, p_.rdp_frac);
  const int q_rings = RingCount(image::WrapImage(proj.mask), query, q_centre, {0, 0});
  const double q_elong = Elongation(query);
  const int ksize = std::max(3, static_cast<int>(std::lround(p_.open_frac * side)) | 1);

  const int csize = std::max(3, static_cast<int>(std::lround(p_.close_frac * side)) | 1);

  for (int l = 1; l < n; ++l) {
    const int bw = stats.at<int>(l, cv::CC_STAT_WIDTH), bh = stats.at<int>(l, cv::CC_STAT_HEIGHT);
    const double bbox_area = static_cast<double>(bw) * bh;
    if (bbox_area < p_.min_area_fraction * q_area || bbox_area > 4.0 * p_.max_area_fraction * q_area) continue;
    const cv::Rect bb(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP), bw, bh);
    const cv::Rect pad = cv::Rect(bb.x - ksize, bb.y - ksize, bb.width + 2 * ksize, bb.height + 2 * ksize) &
                         cv::Rect(0, 0, red.cols, red.rows);
    cv::Mat comp = labels(pad) == l;
    const double red_area = stats.at<int>(l, cv::CC_STAT_AREA);
    // A frame broken by a pixel (a glint, a rivet, the effects' noise) still encloses its interior.
    comp = DiscMorphology(comp, 0.5 * csize, false);
    std::vector<std::vector<cv::Point>> outer;
    cv::findContours(comp.clone(), outer, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::Mat filled = cv::Mat::zeros(comp.size(), CV_8U);
    cv::drawContours(filled, outer, -1, cv::Scalar(255), cv::FILLED);
    const double filled_area = cv::countNonZero(filled);
    if (filled_area <= 0 || (filled_area - red_area) / filled_area < p_.min_hole_fraction) {
      ++rejected;
      continue;
    }
    filled = DiscMorphology(filled, 0.5 * ksize, true);
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(filled, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, pad.tl());
    for (auto& c : cs) {
      const double area = cv::contourArea(c);
      const double f = area / q_area;
      if (f < p_.min_area_fraction || f > p_.max_area_fraction) continue;
      const double e = Elongation(c);
      if (std::max(e, q_elong) / std::min(e, q_elong) > p_.max_elongation_ratio) { ++rejected; continue; }
      const std::vector<cv::Point> quad = Quad(c, p_.rdp_frac);
      if (quad.empty() || (q_quad.size() == 4 && MaxAngleDeviation(quad, q_quad) > p_.max_angle_dev_deg)) {
        ++rejected;
        continue;
      }
      for (auto& pt : c) pt += off;
      // Ours: the frame variant must be the projection's (the two ports of a side differ: a single
      // line with small corners forward, a double line with large ones aft).
      const int rings = RingCount(red, c, image::ContourCentroid(c), off);
      if (q_rings > 0 && rings != q_rings) {
        ++rejected_variant;
        continue;
      }
      FrameCandidate fc;
      fc.outline = std::move(c);
      fc.centroid = image::ContourCentroid(fc.outline);
      fc.area = area;
      fc.score = image::ShapeScore(query, fc.outline, std::max(delta, side));
      fc.component = l;
      cands.push_back(std::move(fc));
    }
  }
  // Our addition: the common offset. A candidate taken as this port puts the other ports at
  // their projections + (candidate − projection): count those found there (a frame candidate
  // within half a side: support) and those contradicted (no red at all within half a side of
  // where a port must be, inside the window: the candidate is another port).
  for (FrameCandidate& fc : cands) {
    const cv::Point2d shift = fc.centroid - q_centre;
    for (const cv::Point2d& o : others) {
      const cv::Point2d at = o + shift - cv::Point2d(off);
      bool found = false;
      for (const FrameCandidate& g : cands)
        if (&g != &fc && cv::norm(g.centroid - (o + shift)) < 0.5 * side) found = true;
      if (found) {
        ++fc.support;
        continue;
      }
      const int r = static_cast<int>(std::lround(0.5 * side));
      const cv::Rect box(static_cast<int>(std::lround(at.x)) - r, static_cast<int>(std::lround(at.y)) - r, 2 * r, 2 * r);
      if ((box & cv::Rect(0, 0, red.cols, red.rows)) != box) continue;  // cannot tell
      if (cv::countNonZero(red(box)) < p_.min_band_evidence * 4 * side * side * 0.07) ++fc.contradicted;
    }
  }
  std::stable_sort(cands.begin(), cands.end(), [](const FrameCandidate& x, const FrameCandidate& y) {
    if (x.contradicted != y.contradicted) return x.contradicted < y.contradicted;
    if (x.support != y.support) return x.support > y.support;
    return x.score < y.score;
  });
  a.timings_s["frame"] = Seconds(t);
  char buf[600];
  if (cands.empty() || !std::isfinite(cands.front().score) || cands.front().score > p_.max_shape_score) {
    std::snprintf(buf, sizeof buf,
                  "no red frame like the projection (Otsu %.0f on a*, %d red regions, %zu frames, %d rejected, %d of "
                  "the other variant%s)",
                  otsu, n - 1, cands.size(), rejected, rejected_variant,
                  cands.empty() ? "" : ", best too far or unlike the projection (Eq. 3.9)");
    det.reason = buf;
    det.score = cands.empty() ? std::numeric_limits<double>::infinity() : cands.front().score;
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  if (cands.front().contradicted > 0) {
    std::snprintf(buf, sizeof buf,
                  "every red frame (%zu) puts another static port where there is no red: it is another port", cands.size());
    det.reason = buf;
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const FrameCandidate& best = cands.front();
  det.found = true;
  det.contour_px = ToEigen(best.outline);
  det.centre_px = Eigen::Vector2d(best.centroid.x, best.centroid.y);
  det.score = best.score;
  std::snprintf(buf, sizeof buf,
                "red frame: Eq. 3.9 score %.3f, area %.2f x projection, %.0f px from it, %d of %zu other ports where "
                "the offset puts them (%zu frames)",
                best.score, best.area / q_area, cv::norm(best.centroid - q_centre), best.support, others.size(),
                cands.size());
  det.reason = buf;

  // §3.7.1.2: region growing from the frame's centre, solidity.
  t = Clock::now();
  {
    const cv::Rect fb = cv::boundingRect(best.outline);
    const int s = std::max(fb.width, fb.height);
    // Our window: the frame and below it (a cover's strap and flag hang down; "down" is the
    // image's, the PTZ keeps the horizon level) — the thesis grew inside the frame only.
    const cv::Rect gwin = cv::Rect(fb.x - s / 4, fb.y - s / 4, fb.width + s / 2, fb.height + s / 4 + 2 * s) & img_rect;
    cv::Mat sm;
    // Light smoothing only: a median filter erased the 1–2 px sealant bead round the plate at the
    // wide zoom and the growth leaked from the plate into the skin.
    cv::GaussianBlur(rgb(gwin), sm, {3, 3}, 0);
    const cv::Point seed_pt(static_cast<int>(std::lround(best.centroid.x)) - gwin.x,
                            static_cast<int>(std::lround(best.centroid.y)) - gwin.y);
    const cv::Point2d c_local = best.centroid - cv::Point2d(gwin.tl());
    std::vector<cv::Point> outline_local;
    for (const auto& q : best.outline) outline_local.push_back(q - gwin.tl());
    const std::vector<cv::Point> interior = ScaledContour(outline_local, c_local, p_.interior_scale);
    const cv::Scalar diff(p_.grow_diff, p_.grow_diff, p_.grow_diff);
    const int flags = 8 | cv::FLOODFILL_MASK_ONLY | (255 << 8);

    // The thesis as published: growth inside the detected frame.
    cv::Mat m_thesis(sm.rows + 2, sm.cols + 2, CV_8U, cv::Scalar(1));
    {
      cv::Mat inner = cv::Mat::zeros(sm.size(), CV_8U);
      cv::fillPoly(inner, std::vector<std::vector<cv::Point>>{interior}, cv::Scalar(255));
      m_thesis(cv::Rect(1, 1, sm.cols, sm.rows)).setTo(0, inner);
    }
    cv::floodFill(sm, m_thesis, seed_pt, cv::Scalar(), nullptr, diff, diff, flags);
    const cv::Mat r_thesis = m_thesis(cv::Rect(1, 1, sm.cols, sm.rows)) == 255;
    const double sol_thesis = Solidity(r_thesis, nullptr);

    // Ours: the same growth, but through the frame where a cover crosses it. Barrier: the pixels of
    // the frame's band (between the outline and the interior) within band_colour_tolerance of the
    // band's median Lab colour.
    cv::Mat m_ours(sm.rows + 2, sm.cols + 2, CV_8U, cv::Scalar(0));
    cv::Mat band = cv::Mat::zeros(sm.size(), CV_8U);
    cv::fillPoly(band, std::vector<std::vector<cv::Point>>{ScaledContour(outline_local, c_local, 1.04)}, cv::Scalar(255));
    cv::fillPoly(band, std::vector<std::vector<cv::Point>>{ScaledContour(outline_local, c_local, p_.interior_scale)}, cv::Scalar(0));
    cv::Mat slab;
    cv::cvtColor(sm, slab, cv::COLOR_RGB2Lab);
    std::vector<cv::Vec3b> bandpx;
    for (int y = 0; y < band.rows; ++y)
      for (int x = 0; x < band.cols; ++x)
        if (band.at<uint8_t>(y, x) && slab.at<cv::Vec3b>(y, x)[1] > 128 + p_.min_chroma) bandpx.push_back(slab.at<cv::Vec3b>(y, x));
    cv::Vec3d med(0, 0, 0);
    for (int ch = 0; ch < 3; ++ch) {
      std::vector<int> v;
      v.reserve(bandpx.size());
      for (const auto& q : bandpx) v.push_back(q[ch]);
      if (!v.empty()) {
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        med[ch] = v[v.size() / 2];
      }
    }
    int barrier_px = 0;
    for (int y = 0; y < band.rows; ++y)
      for (int x = 0; x < band.cols; ++x) {
        if (!band.at<uint8_t>(y, x)) continue;
        const cv::Vec3b q = slab.at<cv::Vec3b>(y, x);
        const double d = std::sqrt((q[0] - med[0]) * (q[0] - med[0]) + (q[1] - med[1]) * (q[1] - med[1]) +
                                   (q[2] - med[2]) * (q[2] - med[2]));
        if (!bandpx.empty() && d < p_.band_colour_tolerance) {
          m_ours.at<uint8_t>(y + 1, x + 1) = 1;
          ++barrier_px;
        }
      }
    // Grown on (L*/4, a*, b*): a shading edge (the raised pad's rim over its strap, a dome's
    // highlight) is a step in L* only and does not stop it; a change of material (cover to skin,
    // plate to sealant) is a step in chroma or a large one in L*.
    cv::Mat g;
    {
      std::vector<cv::Mat> ch;
      cv::split(slab, ch);
      ch[0].convertTo(ch[0], CV_8U, 0.25);
      cv::merge(ch, g);
    }
    const cv::Scalar gdiff(p_.grow_lightness_diff, p_.grow_chroma_diff, p_.grow_chroma_diff);
    // 4-connected: a one-pixel diagonal bead stops it.
    cv::floodFill(g, m_ours, seed_pt, cv::Scalar(), nullptr, gdiff, gdiff,
                  4 | cv::FLOODFILL_MASK_ONLY | (255 << 8) | cv::FLOODFILL_FIXED_RANGE);
    const cv::Mat r_ours = m_ours(cv::Rect(1, 1, sm.cols, sm.rows)) == 255;
    std::vector<cv::Point> region;
    const double sol_ours = Solidity(r_ours, &region);
    const double chroma = cv::mean(slab, r_ours)[1] - 128.0;
    const double region_frac = cv::countNonZero(r_ours) / std::max(1.0, best.area);

    Verdict v;
    v.item_id = item.id;
    v.type = Verification::kUncoveredCovered;
    v.image_index = view.image_index;
    for (auto& q : region) q += gwin.tl();
    v.roi = region.size() >= 3 ? ToEigen(region) : det.contour_px;
    // Score: the largest of the two cues over its threshold (threshold 1): concavity and redness.
    const double s_shape = (1.0 - sol_ours) / (1.0 - p_.solidity_threshold);
    const double s_red = chroma / p_.cover_chroma_threshold;
    v.score = std::max(s_shape, s_red);
    v.threshold = 1.0;
    v.outcome = v.score > v.threshold ? Outcome::kIrregular : Outcome::kRegular;
    std::snprintf(buf, sizeof buf,
                  "%s: solidity of the region grown from the frame centre %.3f (threshold %.2f; thesis, grown inside "
                  "the frame: %.3f), mean a* %.1f (threshold %.1f), region %.2f of the frame, %d band barrier px",
                  v.outcome == Outcome::kIrregular ? "COVERED" : "UNCOVERED", sol_ours, p_.solidity_threshold,
                  sol_thesis, chroma, p_.cover_chroma_threshold, region_frac, barrier_px);
    v.reason = buf;
    a.evidence.push_back(v);
  }
  a.timings_s["cover"] = Seconds(t);
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

}  // namespace

std::unique_ptr<ItemInspector> MakeStaticPortInspector() { return std::make_unique<StaticPortInspector>(); }

}  // namespace preflight
