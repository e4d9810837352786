// The engine inspector (thesis §3.6.4), CLEAR/UNCLEAR: Gaussian blur and Hough circles chosen by
// the projected fan size (§3.6.4.2), the blades region masked, histogram equalization, the fan
// centre, concentric circular intensity signals, Gaussian smoothing, dominant DFT frequency in a
// sliding window (§3.6.4.3); a break of periodicity on many consecutive circles = UNCLEAR.
//
// Two statistics are computed on the same circles and both reported:
//  - thesis: the dominant DFT bin of a sliding window (4 blade periods) differs from the blade
//    frequency — the published method, kept as the baseline;
//  - ours (the default decision): each blade sector (10°) of a circle, normalized by its own mean
//    and contrast, against the median of its six neighbouring sectors (the local blade profile):
//    the residual of a missing blade or an object is large, the DFT bin often stays at 4 (three
//    of four blades in a window still dominate).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/inspector_internal.h"
#include "inspect/image/item_inspector.h"

namespace preflight {
namespace {

using image::Clock;
using image::Seconds;

/// Parameters: the thesis's where it gives them, else ours with the reason.
struct EngineParams {
  int blades = 36;                  ///< §3.6.4.3 A320 CFM56: 36 blades, 10° apart
  int samples_per_circle = 720;     ///< 20 samples per blade period
  double work_fan_radius_px = 220;  ///< images are scaled so that the fan is at most this (speed)
  double hough_fan_radius_px = 90;  ///< the Hough circles run on a copy where the fan is this big
  int max_candidates = 80;          ///< plausible Hough circles verified by their blade periodicity
  bool thesis_circle = false;       ///< choose the circle most similar to the projection (published)
  double blur_sigma_px = 1.5;       ///< §3.6.4.2 Gaussian filter before Hough (at the work scale)
  double min_radius_frac = 0.7, max_radius_frac = 1.4;  ///< Hough radius range × projected fan radius
  int hough_canny = 100, hough_votes = 30;               ///< cv::HoughCircles param1 / param2
  int circles = 24;                 ///< concentric circles, from the spinner to the blade tips
  double inner_frac = 0.45, outer_frac = 0.92;  ///< circle radii × detected fan radius (≥ 1.15 × spinner)
  double smooth_sigma = 1.5;        ///< §3.6.4.3 1D Gaussian low-pass, samples
  int dft_window_periods = 4;       ///< sliding DFT window, blade periods (dominant bin expected = 4)
  /// Ours: a sector breaks the periodicity when its residual (RMS of the z-scored sector minus
  /// its neighbours' median profile) exceeds this floor and `sector_ratio_threshold` × its
  /// neighbours' median residual. On the nominal render at P6 (day) the ratio stays < 2.5 on any
  /// 5 consecutive circles, a missing blade reads 3–12 on 21 of 24.
  double sector_residual_threshold = 0.6;
  double sector_ratio_threshold = 2.5;
  /// Ours, for objects wider than a blade gap (the neighbours' profile is the object's too): the
  /// fraction of the AC power at the blade frequency over three sectors below this breaks the
  /// sector. On renders a large object reads 0–0.12, lit blades 0.3–0.95, but shadowed or
  /// oblique blades of clear fans also 0–0.3 over long runs. On the development sweep
  /// (walkaround_engine_sweep.yaml, seed 1701, 15 cases): 0.12 → TP 19 FP 5 FN 3, 0.08 (run 8)
  /// → TP 14 FP 2 FN 8, 0.05 → TP 16 FP 2 FN 6 (chosen), 0 (off) → TP 4 FP 0 FN 18.
  double min_periodicity = 0.05;
  /// §3.6.4.3 "only defect present on many consecutive circles is reported": a sector broken on
  /// at least this many consecutive circles (of `circles`, a quarter of the blade span) = UNCLEAR.
  int min_consecutive_circles = 6;
  bool thesis_decision = false;     ///< decide by the thesis's DFT statistic (the published baseline)
  bool thesis_centre = false;       ///< blade centre from two Hough lines ≈ 10° apart (published) instead of the circle's
  bool thesis_circles = false;      ///< sample image circles (published) instead of the fitted rim ellipse's
};

/// Smallest enclosing circle of a projected outline (pixels).
bool OutlineCircle(const ProjectedItem& p, cv::Point2f* c, float* r) {
  if (!p.in_view || p.outline_px.size() < 3) return false;
  std::vector<cv::Point2f> pts;
  for (const auto& q : p.outline_px) pts.emplace_back(static_cast<float>(q.x()), static_cast<float>(q.y()));
  cv::minEnclosingCircle(pts, *c, *r);
  return *r > 2;
}

/// Gaussian smoothing of a circular signal (wrap-around).
std::vector<float> SmoothCircular(const std::vector<float>& s, double sigma) {
  const int n = static_cast<int>(s.size()), pad = std::min(n, static_cast<int>(std::ceil(4 * sigma)) + 1);
  cv::Mat ext(1, n + 2 * pad, CV_32F);
  for (int i = 0; i < n + 2 * pad; ++i) ext.at<float>(0, i) = s[static_cast<size_t>(((i - pad) % n + n) % n)];
  cv::Mat out;
  cv::GaussianBlur(ext, out, cv::Size(2 * pad + 1, 1), sigma, 0, cv::BORDER_REPLICATE);
  return std::vector<float>(out.ptr<float>(0) + pad, out.ptr<float>(0) + pad + n);
}

/// Per circle: which sectors (blade periods) break the periodicity, by both statistics.
struct CircleResult {
  std::vector<bool> thesis_break;  ///< per sector: a DFT window starting there has a dominant bin ≠ expected
  std::vector<bool> sector_break;  ///< per sector: residual above threshold (ours)
  std::vector<double> residual, ratio;
  std::vector<double> periodicity;  ///< per sector: blade-harmonic power fraction of the 3 sectors centred on it
  double peak_ratio = 0;           ///< median over windows of |X[expected]| / max other |X[k]|
};

/// `ok[k]`: sector k lies inside the image (a fan cut by the frame is analysed where it is seen).
CircleResult AnalyzeCircle(const std::vector<float>& sig, const std::vector<bool>& ok, const EngineParams& p) {
  const int n = static_cast<int>(sig.size()), per = n / p.blades, W = per * p.dft_window_periods;
  auto at = [&](int k) { return static_cast<size_t>(((k % p.blades) + p.blades) % p.blades); };
  CircleResult r;
  r.thesis_break.assign(p.blades, false);
  r.sector_break.assign(p.blades, false);
  r.residual.assign(p.blades, 0);
  r.ratio.assign(p.blades, 0);
  r.periodicity.assign(p.blades, 1);
  // Thesis: dominant DFT frequency in a window slid by one blade period.
  std::vector<double> ratios;
  cv::Mat win(1, W, CV_32F), spec;
  for (int k = 0; k < p.blades; ++k) {
    bool inside = true;
    for (int j = 0; j < p.dft_window_periods; ++j) inside = inside && ok[at(k + j)];
    if (!inside) continue;
    for (int i = 0; i < W; ++i) win.at<float>(0, i) = sig[static_cast<size_t>((k * per + i) % n)];
    win -= cv::mean(win)[0];
    cv::dft(win, spec, cv::DFT_COMPLEX_OUTPUT);
    int best = 1;
    double best_m = -1, at_expected = 0, other = 0;
    for (int f = 1; f <= W / 2; ++f) {
      const cv::Vec2f c = spec.at<cv::Vec2f>(0, f);
      const double m = std::hypot(c[0], c[1]);
      if (m > best_m) best_m = m, best = f;
      if (f == p.dft_window_periods) at_expected = m;
      else other = std::max(other, m);
    }
    ratios.push_back(other > 0 ? at_expected / other : 0);
    if (best != p.dft_window_periods)
      for (int j = 0; j < p.dft_window_periods; ++j) r.thesis_break[static_cast<size_t>((k + j) % p.blades)] = true;
  }
  if (!ratios.empty()) {
    std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
    r.peak_ratio = ratios[ratios.size() / 2];
  }
  // Ours (wide objects): the fraction of the AC power at the blade frequency over three sectors.
  {
    cv::Mat w3(1, 3 * per, CV_32F), sp;
    for (int k = 0; k < p.blades; ++k) {
      if (!ok[at(k - 1)] || !ok[at(k)] || !ok[at(k + 1)]) continue;
      for (int i = 0; i < 3 * per; ++i) w3.at<float>(0, i) = sig[static_cast<size_t>(((k - 1) * per + i + n) % n)];
      w3 -= cv::mean(w3)[0];
      cv::dft(w3, sp, cv::DFT_COMPLEX_OUTPUT);
      double total = 0, blade = 0;
      for (int f = 1; f <= 3 * per / 2; ++f) {
        const cv::Vec2f c = sp.at<cv::Vec2f>(0, f);
        const double pw = c[0] * c[0] + c[1] * c[1];
        total += pw;
        if (f == 3) blade = pw;
      }
      r.periodicity[k] = total > 1e-9 ? blade / total : 0;
    }
  }
  // Ours: z-scored sectors against the median sector.
  std::vector<std::vector<float>> z(p.blades, std::vector<float>(per));
  for (int k = 0; k < p.blades; ++k) {
    double m = 0, v = 0;
    for (int i = 0; i < per; ++i) m += sig[k * per + i];
    m /= per;
    for (int i = 0; i < per; ++i) v += (sig[k * per + i] - m) * (sig[k * per + i] - m);
    const double sd = std::max(2.0, std::sqrt(v / per));  // 2 grey levels: a flat sector is noise
    for (int i = 0; i < per; ++i) z[k][i] = static_cast<float>((sig[k * per + i] - m) / sd);
  }
  // The template of sector k: the per-sample median of its neighbours k±1..k±3 (the blades'
  // look changes around the fan with the light and the twist seen in perspective; the median of
  // six neighbours is unmoved by an object or a gap covering two of them).
  std::vector<float> col;
  std::vector<double> nb;
  for (int k = 0; k < p.blades; ++k) {
    if (!ok[at(k)]) continue;
    double e = 0;
    for (int i = 0; i < per; ++i) {
      col.clear();
      for (int j : {-3, -2, -1, 1, 2, 3})
        if (ok[at(k + j)]) col.push_back(z[at(k + j)][i]);
      if (col.size() < 3) break;
      std::nth_element(col.begin(), col.begin() + col.size() / 2, col.end());
      const double t = col[col.size() / 2];
      e += (z[k][i] - t) * (z[k][i] - t);
    }
    r.residual[k] = std::sqrt(e / per);
  }
  // A break stands out of its neighbourhood: residual above the floor and `sector_ratio_threshold`
  // × the median residual of its six neighbours (a region where the light makes every sector
  // differ from its neighbours is not a defect: measured on renders, see EngineParams).
  for (int k = 0; k < p.blades; ++k) {
    nb.clear();
    for (int j : {-3, -2, -1, 1, 2, 3})
      if (ok[at(k + j)]) nb.push_back(r.residual[at(k + j)]);
    if (!ok[at(k)] || nb.size() < 3) continue;
    std::nth_element(nb.begin(), nb.begin() + nb.size() / 2, nb.end());
    r.ratio[k] = r.residual[k] / std::max(0.1, nb[nb.size() / 2]);
    r.sector_break[k] = r.residual[k] > p.sector_residual_threshold && r.ratio[k] > p.sector_ratio_threshold;
  }
  for (int k = 0; k < p.blades; ++k)
    if (ok[at(k - 1)] && ok[at(k)] && ok[at(k + 1)] && r.periodicity[k] < p.min_periodicity) r.sector_break[k] = true;
  return r;
}

/// Longest run of consecutive circles on which a sector is broken; the sector and its circles.
struct Run {
  int length = 0, sector = -1, first = -1;
};
Run LongestRun(const std::vector<CircleResult>& circles, bool thesis, int blades) {
  Run best;
  for (int k = 0; k < blades; ++k) {
    int len = 0;
    for (size_t c = 0; c < circles.size(); ++c) {
      const bool b = thesis ? circles[c].thesis_break[k] : circles[c].sector_break[k];
      len = b ? len + 1 : 0;
      if (len > best.length) best = {len, k, static_cast<int>(c) - len + 1};
    }
  }
  return best;
}

/// The fan as seen: the image of its circles, p(f, φ) = c + A·(f cos φ, f sin φ) (an affine view
/// of the fan plane; f = 1 on the rim the Hough circle found, φ the fan-plane angle up to the
/// affine map). A = R·I for a circle.
struct FanShape {
  cv::Point2d c;
  cv::Matx22d A = cv::Matx22d::eye();
  cv::Point2d At(double f, double phi) const {
    const cv::Vec2d q = A * cv::Vec2d(f * std::cos(phi), f * std::sin(phi));
    return {c.x + q[0], c.y + q[1]};
  }
};

/// Bilinear sample of a grey image; false outside it.
bool Sample(const cv::Mat& img, const cv::Point2d& p, float* v) {
  if (p.x < 0 || p.y < 0 || p.x >= img.cols - 1 || p.y >= img.rows - 1) return false;
  const int x0 = static_cast<int>(p.x), y0 = static_cast<int>(p.y);
  const double fx = p.x - x0, fy = p.y - y0;
  *v = static_cast<float>((1 - fy) * ((1 - fx) * img.at<uchar>(y0, x0) + fx * img.at<uchar>(y0, x0 + 1)) +
                          fy * ((1 - fx) * img.at<uchar>(y0 + 1, x0) + fx * img.at<uchar>(y0 + 1, x0 + 1)));
  return true;
}

/// Blade-frequency energy fraction of the fan's circles at the fractions `radii`: the power at
/// the blade harmonic over the total AC power, averaged. Maximal at the true fan centre.
double BladePower(const cv::Mat& img, const FanShape& fan, const std::vector<double>& radii, int blades, int n) {
  double acc = 0;
  cv::Mat sig(1, n, CV_32F), spec;
  for (double r : radii) {
    for (int i = 0; i < n; ++i) {
      float v = 0;
      Sample(img, fan.At(r, 2 * M_PI * i / n), &v);
      sig.at<float>(0, i) = v;
    }
    sig -= cv::mean(sig)[0];
    cv::dft(sig, spec, cv::DFT_COMPLEX_OUTPUT);
    double total = 0, at = 0;
    for (int f = 1; f <= n / 2; ++f) {
      const cv::Vec2f z = spec.at<cv::Vec2f>(0, f);
      const double pw = z[0] * z[0] + z[1] * z[1];
      total += pw;
      if (f == blades) at = pw;
    }
    acc += total > 0 ? at / total : 0;
  }
  return acc / static_cast<double>(radii.size());
}

/// Ours: the fan centre refined by maximizing BladePower (coarse grid, then fine): a centre a
/// few pixels off shifts the blades' phase along the circles and breaks the periodicity
/// everywhere (the circle of the duct or the lip is not exactly the fan's).
FanShape RefineCentre(const cv::Mat& img, FanShape fan, double R, int blades, double* power) {
  const std::vector<double> radii{0.5, 0.57, 0.64, 0.71, 0.78, 0.85};
  const int n = 8 * blades;
  double best = BladePower(img, fan, radii, blades, n);
  for (double step : {0.03 * R, 0.01 * R, 0.003 * R}) {
    const cv::Point2d c0 = fan.c;
    for (int dy = -3; dy <= 3; ++dy)
      for (int dx = -3; dx <= 3; ++dx) {
        FanShape q = fan;
        q.c = c0 + cv::Point2d(dx * step, dy * step);
        const double pw = BladePower(img, q, radii, blades, n);
        if (pw > best) best = pw, fan.c = q.c;
      }
  }
  *power = best;
  return fan;
}

/// Ours: the rim as an ellipse — the strongest grey-level edge along 90 rays within ±15 % of the
/// Hough circle, cv::fitEllipse. Seen 20° off the axis the fan is an ellipse of axis ratio 0.94
/// and its blades are not evenly spaced in image angle: circles then cross the blades obliquely
/// and read a broken periodicity on a clear fan (renders, 1 m / 20° belief error). False when the
/// fit is not plausible (axes within 0.7–1.3 R, centre within 0.2 R).
bool FitRimEllipse(const cv::Mat& img, const cv::Point2d& c, double R, FanShape* fan) {
  std::vector<cv::Point2f> pts;
  for (int k = 0; k < 90; ++k) {
    const double a = 2 * M_PI * k / 90, ca = std::cos(a), sa = std::sin(a);
    double best = 0, best_r = -1;
    float prev = 0;
    bool have_prev = false;
    for (double r = 0.85 * R; r <= 1.15 * R; r += 1.0) {
      float v = 0;
      if (!Sample(img, {c.x + r * ca, c.y + r * sa}, &v)) {
        have_prev = false;
        continue;
      }
      if (have_prev && std::abs(v - prev) > best) best = std::abs(v - prev), best_r = r - 0.5;
      prev = v;
      have_prev = true;
    }
    if (best_r > 0 && best > 8) pts.emplace_back(static_cast<float>(c.x + best_r * ca), static_cast<float>(c.y + best_r * sa));
  }
  if (pts.size() < 30) return false;
  const cv::RotatedRect e = cv::fitEllipse(pts);
  const double a = 0.5 * e.size.width, b = 0.5 * e.size.height;
  if (std::min(a, b) < 0.7 * R || std::max(a, b) > 1.3 * R || cv::norm(cv::Point2d(e.center) - c) > 0.2 * R) return false;
  const double th = e.angle * M_PI / 180, ct = std::cos(th), st = std::sin(th);
  fan->c = e.center;
  fan->A = cv::Matx22d(ct, -st, st, ct) * cv::Matx22d(a, 0, 0, b);
  return true;
}

/// §3.6.4.3 the published centre: Canny, Hough lines in the blades annulus, the two strongest
/// lines ≈ 10° apart, their intersection. False when no such pair.
bool CentreFromTwoLines(const cv::Mat& eq, const cv::Mat& annulus, int blades, cv::Point2d* centre) {
  cv::Mat edges;
  cv::Canny(eq, edges, 60, 150);
  edges &= annulus;
  image::HoughOptions ho;
  ho.keep = 40;
  ho.cluster_theta_rad = 2.0 * CV_PI / 180.0;
  ho.cluster_rho_px = 10;
  const std::vector<image::HoughLine> lines = image::HoughLinesClustered(edges, ho);
  const double spacing = 2 * CV_PI / blades;
  int best_votes = -1;
  for (size_t i = 0; i < lines.size(); ++i)
    for (size_t j = i + 1; j < lines.size(); ++j) {
      double d = std::abs(lines[i].theta - lines[j].theta);
      d = std::min(d, CV_PI - d);
      if (std::abs(d - spacing) > 0.3 * spacing || lines[i].votes + lines[j].votes <= best_votes) continue;
      const double a1 = std::cos(lines[i].theta), b1 = std::sin(lines[i].theta), a2 = std::cos(lines[j].theta),
                   b2 = std::sin(lines[j].theta), det = a1 * b2 - a2 * b1;
      if (std::abs(det) < 1e-6) continue;
      *centre = {(lines[i].rho * b2 - lines[j].rho * b1) / det, (a1 * lines[j].rho - a2 * lines[i].rho) / det};
      best_votes = lines[i].votes + lines[j].votes;
    }
  return best_votes >= 0;
}

class EngineInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kEngine; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;

 private:
  EngineParams p_;
};

ViewAnalysis EngineInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const PtzCameraConfig& cam = *ctx.prior->camera;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  image::OpenedView opened;
  if (!image::OpenView(ctx, view, /*need_rgb=*/false, &a, &opened)) return a;
  const cv::Mat& gray = opened.gray;
  auto t = Clock::now();

  // §2.6: the cowling, the fan and the spinner projected from the believed pose.
  t = Clock::now();
  const ProjectedItem proj = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded);
  const ProjectedItem fan = ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded, {item.id + "/fan"});
  const ProjectedItem spin =
      ProjectItem(cam, *ctx.prior->cad, item, view.X_AR_prior, view.commanded, {item.id + "/spinner"});
  a.projected_outline_px = proj.outline_px;
  a.timings_s["project"] = Seconds(t);
  cv::Point2f c_fan, c_spin;
  float r_fan = 0, r_spin = 0;
  if (!OutlineCircle(fan, &c_fan, &r_fan)) {
    det.reason = "the CAD projection of the fan is not in the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  // The spinner's reach from the fan centre (it stands forward of the fan: seen from below or
  // aside, its silhouette is off-centre and covers more of the inner circles on one side).
  double spin_ratio = 0.37;
  if (OutlineCircle(spin, &c_spin, &r_spin)) {
    double reach_px = 0;
    for (const auto& q : spin.outline_px)
      reach_px = std::max(reach_px, std::hypot(q.x() - c_fan.x, q.y() - c_fan.y));
    spin_ratio = reach_px / r_fan;
  }

  // §3.6.4.2: Gaussian blur + Hough circles at a work scale, around the projection (± δ).
  t = Clock::now();
  const double s = std::min(1.0, p_.work_fan_radius_px / r_fan);
  const double reach = p_.max_radius_frac * r_fan + view.position_uncertainty_px;
  const cv::Rect roi = cv::Rect(cv::Point(static_cast<int>(c_fan.x - reach), static_cast<int>(c_fan.y - reach)),
                                cv::Point(static_cast<int>(c_fan.x + reach), static_cast<int>(c_fan.y + reach))) &
                       cv::Rect(0, 0, gray.cols, gray.rows);
  if (roi.width < 16 || roi.height < 16) {
    det.reason = "the fan's search region is outside the image";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  cv::Mat work, blurred;
  cv::resize(gray(roi), work, cv::Size(), s, s, cv::INTER_AREA);
  cv::GaussianBlur(work, blurred, cv::Size(0, 0), p_.blur_sigma_px);
  const double rw = r_fan * s;
  // Hough on a further reduced copy (the fan ≈ `hough_fan_radius_px`): speed; the centre is
  // refined at the work scale below.
  const double hs = std::min(1.0, p_.hough_fan_radius_px / rw);
  cv::Mat hough_img;
  cv::resize(blurred, hough_img, cv::Size(), hs, hs, cv::INTER_AREA);
  std::vector<cv::Vec3f> circles;
  cv::HoughCircles(hough_img, circles, cv::HOUGH_GRADIENT, 1, 0.05 * rw * hs, p_.hough_canny, p_.hough_votes,
                   static_cast<int>(p_.min_radius_frac * rw * hs), static_cast<int>(p_.max_radius_frac * rw * hs));
  for (auto& c : circles) c /= hs;
  a.timings_s["hough"] = Seconds(t);
  // §3.6.4.2 (thesis): the circle most similar to the projection (radius, then distance within
  // δ). Ours (used): among the plausible circles (size, within δ), the one whose centre shows the
  // strongest 36-blade periodicity — with the pose 1 m / 7° off, the circle nearest the
  // projection was the spinner's or the lip's on renders, not the fan's.
  t = Clock::now();
  const cv::Point2d c_proj((c_fan.x - roi.x) * s, (c_fan.y - roi.y) * s);
  const double delta = std::max(1.0, view.position_uncertainty_px * s);
  const cv::Vec3f* thesis_circle = nullptr;
  const cv::Vec3f* chosen = nullptr;
  double best = std::numeric_limits<double>::infinity(), best_power = -1;
  int plausible = 0;
  for (const auto& c : circles) {
    const double d = cv::norm(cv::Point2d(c[0], c[1]) - c_proj);
    if (d > delta + 0.3 * rw) continue;
    const double score = std::abs(c[2] - rw) / rw + 0.5 * d / (delta + rw);
    if (score < best) best = score, thesis_circle = &c;
    if (++plausible > p_.max_candidates) continue;
    FanShape cand;
    cand.c = cv::Point2d(c[0], c[1]);
    cand.A = cv::Matx22d(c[2], 0, 0, c[2]);
    const double pw = BladePower(blurred, cand, {0.55, 0.7, 0.85}, p_.blades, 8 * p_.blades);
    if (pw > best_power) best_power = pw, chosen = &c;
  }
  if (p_.thesis_circle) chosen = thesis_circle;
  a.timings_s["choose"] = Seconds(t);
  char buf[640];
  if (!chosen) {
    std::snprintf(buf, sizeof buf, "no Hough circle of the projected fan size (%.0f px) within %.0f px of its projection "
                  "(%zu circles)", r_fan, view.position_uncertainty_px, circles.size());
    det.reason = buf;
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const cv::Point2d centre_w((*chosen)[0], (*chosen)[1]);
  const double R = (*chosen)[2];
  det.found = true;
  det.centre_px = Eigen::Vector2d(roi.x + centre_w.x / s, roi.y + centre_w.y / s);
  det.score = 1 - best_power;
  for (int k = 0; k < 48; ++k) {
    const double ang = 2 * M_PI * k / 48;
    det.contour_px.emplace_back(det.centre_px.x() + R / s * std::cos(ang), det.centre_px.y() + R / s * std::sin(ang));
  }

  // §3.6.4.3: blades region masked, histogram equalization (on the region's pixels only).
  t = Clock::now();
  const double r_in = std::max(p_.inner_frac, 1.08 * spin_ratio) * R, r_out = p_.outer_frac * R;
  cv::Mat annulus = cv::Mat::zeros(work.size(), CV_8U);
  cv::circle(annulus, centre_w, static_cast<int>(std::lround(R)), 255, cv::FILLED);
  cv::circle(annulus, centre_w, static_cast<int>(std::lround(spin_ratio * R)), 0, cv::FILLED);
  cv::Mat eq = work.clone();
  {
    const cv::Rect bb = cv::boundingRect(annulus);
    std::vector<uchar> vals;
    for (int y = bb.y; y < bb.y + bb.height; ++y)
      for (int x = bb.x; x < bb.x + bb.width; ++x)
        if (annulus.at<uchar>(y, x)) vals.push_back(work.at<uchar>(y, x));
    cv::Mat v(vals, false), ve;
    if (!vals.empty()) {
      cv::equalizeHist(v.reshape(1, 1), ve);
      size_t i = 0;
      for (int y = bb.y; y < bb.y + bb.height; ++y)
        for (int x = bb.x; x < bb.x + bb.width; ++x)
          if (annulus.at<uchar>(y, x)) eq.at<uchar>(y, x) = ve.at<uchar>(0, static_cast<int>(i++));
    }
  }
  a.timings_s["equalize"] = Seconds(t);

  // Centre: the thesis's two Hough lines ≈ 10° apart (reported), the circle's (used, default).
  t = Clock::now();
  cv::Point2d c_lines;
  const bool lines_ok = CentreFromTwoLines(eq, annulus, p_.blades, &c_lines);
  a.timings_s["centre_lines"] = Seconds(t);  // the thesis's two-lines centre (reported only)
  t = Clock::now();
  FanShape shape;
  shape.c = centre_w;
  shape.A = cv::Matx22d(R, 0, 0, R);
  FanShape ellipse = shape;
  bool ellipse_ok = !p_.thesis_circles && FitRimEllipse(blurred, centre_w, R, &ellipse);
  // The ellipse only where it explains the blades better than the circle (a fit mixing the
  // lip's and the duct's edges is worse than the circle).
  const std::vector<double> probe{0.55, 0.7, 0.85};
  if (ellipse_ok && BladePower(eq, ellipse, probe, p_.blades, 8 * p_.blades) >
                        BladePower(eq, shape, probe, p_.blades, 8 * p_.blades))
    shape = ellipse;
  else
    ellipse_ok = false;
  double blade_power = 0;
  shape = RefineCentre(eq, shape, R, p_.blades, &blade_power);
  const cv::Point2d c_refined = shape.c;
  if (p_.thesis_centre && lines_ok) shape.c = c_lines;
  const cv::Point2d centre = shape.c;
  det.centre_px = Eigen::Vector2d(roi.x + centre.x / s, roi.y + centre.y / s);
  for (size_t k = 0; k < det.contour_px.size(); ++k) {
    const cv::Point2d q = shape.At(1.0, 2 * M_PI * static_cast<double>(k) / static_cast<double>(det.contour_px.size()));
    det.contour_px[k] = Eigen::Vector2d(roi.x + q.x / s, roi.y + q.y / s);
  }
  a.timings_s["centre"] = Seconds(t);

  // Concentric circles: the polar warp (rows = angle, columns = radius), one column per circle.
  t = Clock::now();
  const int n = p_.samples_per_circle, per = n / p_.blades;
  int cut_sectors = 0;
  std::vector<CircleResult> res;
  for (int c = 0; c < p_.circles; ++c) {
    const double f = (r_in + (r_out - r_in) * c / std::max(1, p_.circles - 1)) / R;
    std::vector<float> sig(static_cast<size_t>(n), 0.f);
    std::vector<bool> ok(static_cast<size_t>(p_.blades), true);
    for (int i = 0; i < n; ++i)
      if (!Sample(eq, shape.At(f, 2 * M_PI * i / n), &sig[static_cast<size_t>(i)]))
        ok[static_cast<size_t>(std::min(p_.blades - 1, i / per))] = false;
    cut_sectors += static_cast<int>(std::count(ok.begin(), ok.end(), false));
    res.push_back(AnalyzeCircle(SmoothCircular(sig, p_.smooth_sigma), ok, p_));
  }
  a.timings_s["signals"] = Seconds(t);

  const Run thesis = LongestRun(res, true, p_.blades), ours = LongestRun(res, false, p_.blades);
  std::vector<double> ratios, resid;
  for (const auto& r : res) {
    ratios.push_back(r.peak_ratio);
    resid.push_back(*std::max_element(r.ratio.begin(), r.ratio.end()));
  }
  std::sort(ratios.begin(), ratios.end());
  const bool thesis_unclear = thesis.length >= p_.min_consecutive_circles;
  const bool ours_unclear = ours.length >= p_.min_consecutive_circles;
  const Run& used = p_.thesis_decision ? thesis : ours;
  Verdict v;
  v.item_id = item.id;
  v.type = Verification::kClearUnclear;
  v.image_index = view.image_index;
  v.threshold = p_.min_consecutive_circles;
  v.score = used.length;
  v.outcome = (p_.thesis_decision ? thesis_unclear : ours_unclear) ? Outcome::kIrregular : Outcome::kRegular;
  // Evidence: the broken sector over its run of circles (image pixels); else the blades annulus.
  auto to_img = [&](double rad, double ang) {
    const cv::Point2d q = shape.At(rad / R, ang);
    return Eigen::Vector2d(roi.x + q.x / s, roi.y + q.y / s);
  };
  const double step = (r_out - r_in) / std::max(1, p_.circles - 1);
  if (used.length > 0 && v.outcome == Outcome::kIrregular) {
    const double a0 = 2 * M_PI * used.sector / p_.blades, a1 = 2 * M_PI * (used.sector + 1) / p_.blades;
    const double rad0 = r_in + step * used.first, rad1 = r_in + step * (used.first + used.length - 1);
    for (int k = 0; k <= 6; ++k) v.roi.push_back(to_img(rad0, a0 + (a1 - a0) * k / 6));
    for (int k = 6; k >= 0; --k) v.roi.push_back(to_img(rad1, a0 + (a1 - a0) * k / 6));
  } else {
    v.roi = det.contour_px;
  }
  const double max_resid = *std::max_element(resid.begin(), resid.end());
  std::snprintf(buf, sizeof buf,
                "%s: %s sector %d (%.0f-%.0f deg) broken on %d consecutive circles of %d (threshold %d, max sector "
                "residual ratio to its neighbours %.2f, threshold %.2f, floor %.2f); thesis DFT: dominant bin != %d on %d consecutive circles (%s), median "
                "peak ratio |X[%d]|/max other %.2f (min circle %.2f); %s; centre refined %.0f px from the Hough circle's (blade power %.2f), two-lines centre %s; %.0f %% of the sectors outside the image",
                v.outcome == Outcome::kIrregular ? "UNCLEAR" : "CLEAR", p_.thesis_decision ? "thesis" : "ours",
                used.sector, 10.0 * used.sector, 10.0 * (used.sector + 1), used.length, p_.circles,
                p_.min_consecutive_circles, max_resid, p_.sector_ratio_threshold, p_.sector_residual_threshold, p_.dft_window_periods,
                thesis.length, thesis_unclear ? "UNCLEAR" : "CLEAR", p_.dft_window_periods,
                ratios[ratios.size() / 2], ratios.front(), ellipse_ok ? "rim ellipse fitted" : "circles (no rim ellipse)",
                cv::norm(c_refined - centre_w) / s, blade_power,
                lines_ok ? (std::to_string(static_cast<int>(std::lround(cv::norm(c_lines - c_refined) / s))) + " px away").c_str()
                         : "not found",
                100.0 * cut_sectors / (p_.circles * p_.blades));
  v.reason = buf;
  std::snprintf(buf, sizeof buf,
                "Hough circle r %.0f px (projected fan %.0f px), %.0f px from the projection, blade periodicity %.2f "
                "(best of %d plausible circles); the thesis's circle (nearest the projection) %s",
                R / s, r_fan, cv::norm(centre_w - c_proj) / s, best_power, plausible,
                thesis_circle == chosen ? "is the same"
                                        : ("is " + std::to_string(static_cast<int>(std::lround(
                                                       cv::norm(cv::Point2d((*thesis_circle)[0], (*thesis_circle)[1]) - centre_w) / s))) +
                                           " px away").c_str());
  det.reason = buf;
  a.evidence.push_back(v);
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

}  // namespace

std::unique_ptr<ItemInspector> MakeEngineInspector() { return std::make_unique<EngineInspector>(); }

}  // namespace preflight
