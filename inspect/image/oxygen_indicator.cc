// The oxygen discharge indicator inspector (beyond the thesis's ten items; issue 17): the green
// disc of the crew oxygen overboard discharge indicator (Ø 50 mm in a Ø 85 mm metal frame, on the
// left side under the oxygen bay). INTACT = the green disc in place; DISCHARGED = the disc blown
// out, the dark port visible. Image only, with the search bounded by the CAD projection from the
// believed pose and the position uncertainty δ (Eq. 3.8), as the static port inspector.
//
// Detection: the green disc (CIELAB a* below −min_chroma, a compact region of the projected disc's
// size and shape, Eq. 3.9 against the projection), else the dark port (a dark compact region of
// the projected port's size ringed by the brighter frame). Verdict: the green fraction of the
// located port (presence and colour of the disc).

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

struct OxygenIndicatorParams {
  /// Green: a* − 128 below −min_chroma. The disc (linear albedo 0.05/0.45/0.10) reads a* −30…−60
  /// lit; white skin and bare metal |a*| ≤ 3.
  double min_chroma = 8;
  /// Area of a candidate relative to the projected disc / port: range ±1 m of 3–4 m.
  double min_area_fraction = 0.3, max_area_fraction = 3.0;
  /// Compactness: area over the minimum enclosing circle's area (a disc seen obliquely ≥ 0.5).
  double min_fill = 0.45;
  double max_elongation_ratio = 1.6;  ///< elongation within this factor of the projection's
  double max_shape_score = 2.0;       ///< Eq. 3.9 above which a candidate is rejected
  /// Dark port: below this fraction of the median grey of the search window.
  double dark_rel = 0.5;
  /// The frame ring (1.15–1.5 × the port's radius) must be brighter than the port by this factor.
  double min_ring_contrast = 1.8;
  /// INTACT when the green fraction of the port (its region shrunk to 0.8) is at least this.
  double min_green_fraction = 0.3;
  /// Ellipticity of a candidate: at least this fraction of its outline within ±ellipse_tolerance
  /// (relative radius) of the ellipse fitted to it.
  double min_on_ellipse = 0.85, ellipse_tolerance = 0.1;
};

struct Blob {
  std::vector<cv::Point> contour;  ///< image coordinates
  cv::Point2d centroid;
  double area = 0, score = std::numeric_limits<double>::infinity();
};

// Compact components of `mask` (window coordinates; `off` added) of plausible size and shape
// against `query`, scored by Eq. 3.9, best first.
std::vector<Blob> Candidates(const cv::Mat& mask, cv::Point off, const std::vector<cv::Point>& query, double delta,
                             const OxygenIndicatorParams& p) {
  const double q_area = std::max(1.0, cv::contourArea(query));
  const double q_el = Elongation(query);
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(mask.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, off);
  std::vector<Blob> out;
  for (auto& c : cs) {
    const double area = cv::contourArea(c);
    if (area < p.min_area_fraction * q_area || area > p.max_area_fraction * q_area) continue;
    cv::Point2f cc;
    float r = 0;
    cv::minEnclosingCircle(c, cc, r);
    if (area / std::max(1.0, CV_PI * r * r) < p.min_fill) continue;
    // Elliptical (a disc seen obliquely): most outline points within 10 % of the fitted ellipse.
    // Without it a Pitot mast's dark trapezoid on its base passed as the port on a render.
    if (c.size() < 5) continue;
    const cv::RotatedRect fe = cv::fitEllipse(c);
    image::EllipseFeature e;
    e.centre = fe.center;
    e.a = std::max(1.0f, 0.5f * fe.size.width), e.b = std::max(1.0f, 0.5f * fe.size.height);
    e.angle_rad = fe.angle * CV_PI / 180.0;
    int on = 0;
    for (const auto& q : c) on += std::abs(std::sqrt(e.Implicit(q)) - 1.0) < p.ellipse_tolerance;
    if (on < p.min_on_ellipse * static_cast<double>(c.size())) continue;
    const double el = Elongation(c);
    if (el / q_el > p.max_elongation_ratio || q_el / el > p.max_elongation_ratio) continue;
    Blob b;
    b.contour = std::move(c);
    b.area = area;
    b.centroid = image::ContourCentroid(b.contour);
    b.score = image::ShapeScore(query, b.contour, delta);
    if (std::isfinite(b.score) && b.score <= p.max_shape_score) out.push_back(std::move(b));
  }
  std::stable_sort(out.begin(), out.end(), [](const Blob& x, const Blob& y) { return x.score < y.score; });
  return out;
}

class OxygenIndicatorInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kOxygenIndicator; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;

 private:
  OxygenIndicatorParams p_;
};

ViewAnalysis OxygenIndicatorInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const PtzCameraConfig& cam = *ctx.prior->camera;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  image::OpenedView opened;
  if (!image::OpenView(ctx, view, /*need_rgb=*/true, &a, &opened)) return a;
  const cv::Mat& rgb = opened.rgb;
  const cv::Mat& gray = opened.gray;

  // §2.6: the disc and the port (the disc's seat) projected from the prior pose.
  auto t = Clock::now();
  const ProjectedItem proj = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded);
  const ProjectedItem pdisc = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded, {item.id + "/disc"});
  const ProjectedItem pport = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded, {item.id + "/port"});
  a.projected_outline_px = proj.outline_px;
  a.timings_s["project"] = Seconds(t);
  if (!proj.in_view || pdisc.outline_px.size() < 3 || pport.outline_px.size() < 3 || pdisc.area_px < 12) {
    det.reason = "the CAD projection of the disc is not in the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const std::vector<cv::Point> q_disc = ToCvPoints(pdisc.outline_px), q_port = ToCvPoints(pport.outline_px);
  const double delta = std::max(10.0, view.position_uncertainty_px);
  const cv::Rect qb = cv::boundingRect(ToCvPoints(proj.outline_px));
  const int grow = static_cast<int>(std::ceil(delta + 0.5 * std::max(qb.width, qb.height)));
  const cv::Rect win =
      cv::Rect(qb.x - grow, qb.y - grow, qb.width + 2 * grow, qb.height + 2 * grow) & cv::Rect(0, 0, rgb.cols, rgb.rows);
  if (win.area() < 100) {
    det.reason = "search window outside the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }

  // Green regions: a* below −min_chroma, closed 3×3.
  t = Clock::now();
  cv::Mat lab;
  cv::cvtColor(rgb(win), lab, cv::COLOR_RGB2Lab);
  cv::Mat ach;
  cv::extractChannel(lab, ach, 1);
  const cv::Mat green = ach < 128 - p_.min_chroma;
  cv::Mat green_c;
  cv::morphologyEx(green, green_c, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
  const std::vector<Blob> greens = Candidates(green_c, win.tl(), q_disc, delta, p_);
  a.timings_s["green"] = Seconds(t);

  // Dark port regions ringed by the brighter frame.
  t = Clock::now();
  std::vector<Blob> ports;
  const cv::Mat g = gray(win);
  if (greens.empty()) {
    std::vector<uint8_t> v(g.begin<uint8_t>(), g.end<uint8_t>());
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    const double med = v[v.size() / 2];
    cv::Mat dark = g < p_.dark_rel * med;
    cv::morphologyEx(dark, dark, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, {3, 3}));
    for (Blob& b : Candidates(dark, win.tl(), q_port, delta, p_)) {
      cv::Mat in = cv::Mat::zeros(g.size(), CV_8U), r1 = in.clone(), r2 = in.clone();
      std::vector<cv::Point> local;
      for (const auto& q : b.contour) local.push_back(q - win.tl());
      const cv::Point2d c = b.centroid - cv::Point2d(win.tl());
      cv::fillPoly(in, std::vector<std::vector<cv::Point>>{local}, cv::Scalar(255));
      cv::fillPoly(r2, std::vector<std::vector<cv::Point>>{ScaledContour(local, c, 1.5)}, cv::Scalar(255));
      cv::fillPoly(r1, std::vector<std::vector<cv::Point>>{ScaledContour(local, c, 1.15)}, cv::Scalar(255));
      const double m_in = cv::mean(g, in)[0], m_ring = cv::mean(g, r2 & ~r1)[0];
      if (m_ring >= p_.min_ring_contrast * std::max(1.0, m_in)) ports.push_back(std::move(b));
    }
  }
  a.timings_s["port"] = Seconds(t);

  char buf[600];
  const bool by_green = !greens.empty();
  if (!by_green && ports.empty()) {
    std::snprintf(buf, sizeof buf,
                  "neither a green disc nor a dark port ringed by the frame like the projection (within %.0f px)", delta);
    det.reason = buf;
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const Blob& best = by_green ? greens.front() : ports.front();
  det.found = true;
  // The detection is the whole indicator (frame included, as the item's parts): the located disc
  // or port scaled about its centroid by the projected frame-to-disc (or port) size ratio.
  const double to_item =
      std::sqrt(proj.area_px / std::max(1.0, cv::contourArea(by_green ? q_disc : q_port)));
  det.contour_px = ToEigen(ScaledContour(best.contour, best.centroid, to_item));
  det.centre_px = Eigen::Vector2d(best.centroid.x, best.centroid.y);
  det.score = best.score;
  std::snprintf(buf, sizeof buf, "%s: Eq. 3.9 score %.3f, area %.2f x projection, %.0f px from it",
                by_green ? "green disc" : "dark port ringed by the frame", best.score,
                best.area / std::max(1.0, cv::contourArea(by_green ? q_disc : q_port)),
                cv::norm(best.centroid - image::ContourCentroid(by_green ? q_disc : q_port)));
  det.reason = buf;

  // Presence and colour: the green fraction of the located region (shrunk to 0.8).
  t = Clock::now();
  {
    std::vector<cv::Point> local;
    for (const auto& q : best.contour) local.push_back(q - win.tl());
    cv::Mat in = cv::Mat::zeros(g.size(), CV_8U);
    cv::fillPoly(in, std::vector<std::vector<cv::Point>>{ScaledContour(local, best.centroid - cv::Point2d(win.tl()), 0.8)},
                 cv::Scalar(255));
    const double n_in = std::max(1.0, static_cast<double>(cv::countNonZero(in)));
    const double green_frac = cv::countNonZero(green & in) / n_in;
    const double mean_a = cv::mean(ach, in)[0] - 128.0;
    Verdict v;
    v.item_id = item.id;
    v.type = Verification::kIntactBroken;
    v.image_index = view.image_index;
    v.roi = ToEigen(best.contour);
    // Score: 1 − green fraction against 1 − the minimum (higher = more discharged).
    v.score = 1.0 - green_frac;
    v.threshold = 1.0 - p_.min_green_fraction;
    v.outcome = v.score > v.threshold ? Outcome::kIrregular : Outcome::kRegular;
    std::snprintf(buf, sizeof buf, "%s: green fraction %.3f of the %s (INTACT at >= %.2f), mean a* %+.1f",
                  v.outcome == Outcome::kIrregular ? "DISCHARGED" : "INTACT", green_frac,
                  by_green ? "disc" : "port", p_.min_green_fraction, mean_a);
    v.reason = buf;
    a.evidence.push_back(v);
  }
  a.timings_s["verdict"] = Seconds(t);
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

}  // namespace

std::unique_ptr<ItemInspector> MakeOxygenIndicatorInspector() { return std::make_unique<OxygenIndicatorInspector>(); }

}  // namespace preflight
