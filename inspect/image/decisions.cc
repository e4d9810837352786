// §3.6.1.7 sliding window along a contour; §3.6.1.8 handle ROI and black-area ratio.

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "inspect/image/image_internal.h"

namespace preflight::image {

// The contour's bounding box grown by `pad` px on every side and clipped to the image, and the
// contour filled (255) in a mask of that box. @return false when the box is empty.
static bool PaddedContourMask(const std::vector<cv::Point>& contour, int pad, cv::Size image, cv::Rect* box,
                              cv::Mat* mask) {
  cv::Rect bb = cv::boundingRect(contour);
  bb.x -= pad;
  bb.y -= pad;
  bb.width += 2 * pad;
  bb.height += 2 * pad;
  bb &= cv::Rect(0, 0, image.width, image.height);
  if (bb.area() == 0) return false;
  *mask = cv::Mat::zeros(bb.size(), CV_8UC1);
  std::vector<std::vector<cv::Point>> cs{contour};
  cv::drawContours(*mask, cs, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0, -bb.tl());
  *box = bb;
  return true;
}

SlidingWindowResult SlidingWindowContrast(const cv::Mat& eq, const std::vector<cv::Point>& contour, int window_px,
                                          double step_px) {
  SlidingWindowResult r;
  if (contour.size() < 3 || window_px < 3) return r;
  const int half = window_px / 2;
  // The contour's region in the local frame.
  cv::Rect bb;
  cv::Mat inside;
  if (!PaddedContourMask(contour, half + 1, eq.size(), &bb, &inside)) return r;
  const cv::Mat img = eq(bb);
  // Positions every step_px of arc length.
  double carry = 0;
  const size_t n = contour.size();
  for (size_t i = 0; i < n; ++i) {
    const cv::Point2d a(contour[i]), b(contour[(i + 1) % n]);
    const double len = cv::norm(b - a);
    double t = carry;
    while (t < len) {
      const cv::Point2d p = a + (b - a) * (t / std::max(len, 1e-12));
      r.positions.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
      t += step_px;
    }
    carry = t - len;
  }
  std::vector<cv::Point> kept;
  for (const cv::Point& p : r.positions) {
    const cv::Rect win = cv::Rect(p.x - half - bb.x, p.y - half - bb.y, window_px, window_px) &
                         cv::Rect(0, 0, bb.width, bb.height);
    if (win.area() == 0) continue;
    double si = 0, so = 0;
    int ni = 0, no = 0;
    for (int y = win.y; y < win.y + win.height; ++y) {
      const uint8_t* m = inside.ptr<uint8_t>(y);
      const uint8_t* g = img.ptr<uint8_t>(y);
      for (int x = win.x; x < win.x + win.width; ++x) {
        if (m[x]) {
          si += g[x];
          ++ni;
        } else {
          so += g[x];
          ++no;
        }
      }
    }
    const int tot = ni + no;
    if (ni < 0.1 * tot || no < 0.1 * tot) continue;
    r.differences.push_back(std::abs(si / ni - so / no) / 255.0);
    kept.push_back(p);
  }
  r.positions = kept;
  if (r.differences.empty()) return r;
  double s = 0;
  for (double d : r.differences) s += d;
  r.mean_difference = s / r.differences.size();
  std::vector<double> sorted = r.differences;
  const size_t q = std::min(sorted.size() - 1, static_cast<size_t>(0.9 * sorted.size()));
  std::nth_element(sorted.begin(), sorted.begin() + q, sorted.end());
  r.high_quantile = sorted[q];
  const size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + mid, sorted.end());
  r.median = sorted[mid];
  const size_t n_w = r.differences.size();
  const size_t run = std::max<size_t>(1, static_cast<size_t>(std::lround(0.15 * n_w)));
  double acc = 0;
  for (size_t k = 0; k < run; ++k) acc += r.differences[k % n_w];
  r.max_run_mean = acc / run;
  for (size_t k = 1; k < n_w; ++k) {
    acc += r.differences[(k + run - 1) % n_w] - r.differences[k - 1];
    r.max_run_mean = std::max(r.max_run_mean, acc / run);
  }
  return r;
}

namespace {
double Bilinear(const cv::Mat& g, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= g.cols || y0 + 1 >= g.rows) return -1;
  const double fx = x - x0, fy = y - y0;
  const uint8_t* r0 = g.ptr<uint8_t>(y0);
  const uint8_t* r1 = g.ptr<uint8_t>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) + fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}
}  // namespace

DarkBandResult DarkBandAlongContour(const cv::Mat& gray, const std::vector<cv::Point>& contour, double step_px,
                                    double depth_px, double relative_dark) {
  DarkBandResult r;
  const size_t n = contour.size();
  if (n < 3 || step_px <= 0 || depth_px < 2) return r;
  const cv::Point2d c = ContourCentroid(contour);
  // Arc-length parametrization of the closed contour.
  std::vector<double> s(n + 1, 0);
  for (size_t i = 0; i < n; ++i) s[i + 1] = s[i] + cv::norm(cv::Point2d(contour[(i + 1) % n] - contour[i]));
  const double L = s[n];
  auto at = [&](double t) {
    t = std::fmod(t, L);
    if (t < 0) t += L;
    const size_t i = static_cast<size_t>(std::upper_bound(s.begin(), s.end(), t) - s.begin()) - 1;
    const cv::Point2d a(contour[i % n]), b(contour[(i + 1) % n]);
    const double seg = std::max(s[i + 1] - s[i], 1e-12);
    return a + (b - a) * ((t - s[i]) / seg);
  };
  const double tan_half = std::max(3.0, 0.5 * depth_px);  // tangent from ± this arc length
  const double outer_from = 0.5 * depth_px, outer_to = depth_px;
  std::vector<double> skin_level, missing, contrast;
  std::vector<cv::Point2d> normals;
  for (double t = 0; t < L; t += step_px) {
    const cv::Point2d p = at(t);
    cv::Point2d tg = at(t + tan_half) - at(t - tan_half);
    const double tl = cv::norm(tg);
    if (tl < 1e-9) continue;
    tg *= 1.0 / tl;
    cv::Point2d nin(-tg.y, tg.x);
    if (nin.dot(c - p) < 0) nin = -nin;
    // Skin level just outside the contour.
    std::vector<double> out;
    for (double u = outer_from; u <= outer_to; u += 1.0) {
      const double v = Bilinear(gray, p.x - u * nin.x, p.y - u * nin.y);
      if (v >= 0) out.push_back(v);
    }
    if (out.size() < 3) continue;
    std::nth_element(out.begin(), out.begin() + out.size() / 2, out.end());
    const double thr = relative_dark * out[out.size() / 2];
    // Dark samples from just outside the contour (the seam's outer edge) inward.
    // Soft (sub-pixel) width: samples every 0.5 px, each counting 0.5 px × how dark it is between
    // 90 % and (2·relative_dark − 0.9) of the skin (a linear ramp centred on relative_dark).
    double dark = 0;
    bool inside_ok = true;
    double vmin = 1e9;
    const double hi = 0.9 * out[out.size() / 2], lo = std::max(0.0, 2 * thr - hi);
    for (double u = -2.0; u <= depth_px; u += 0.5) {
      const double v = Bilinear(gray, p.x + u * nin.x, p.y + u * nin.y);
      if (v < 0) {
        inside_ok = false;
        break;
      }
      dark += 0.5 * std::clamp((hi - v) / std::max(hi - lo, 1e-9), 0.0, 1.0);
      if (u <= 0.5 * depth_px) vmin = std::min(vmin, v);
    }
    if (!inside_ok) continue;
    const double skin = out[out.size() / 2];
    missing.push_back(skin - vmin < std::max(10.0, 0.08 * skin) ? 1.0 : 0.0);
    contrast.push_back(skin > 0 ? (skin - vmin) / skin : 0.0);
    r.widths_px.push_back(dark);
    skin_level.push_back(out[out.size() / 2]);
    r.positions.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    normals.push_back(nin);
  }
  const size_t m = r.widths_px.size();
  if (m == 0) return r;
  std::vector<double> sorted = r.widths_px;
  std::nth_element(sorted.begin(), sorted.begin() + m / 2, sorted.end());
  r.median_px = sorted[m / 2];
  const size_t run = std::max<size_t>(1, static_cast<size_t>(std::lround(0.15 * m)));
  double acc = 0;
  for (size_t k = 0; k < run; ++k) acc += r.widths_px[k % m];
  r.max_run_px = acc / run;
  for (size_t k = 1; k < m; ++k) {
    acc += r.widths_px[(k + run - 1) % m] - r.widths_px[k - 1];
    r.max_run_px = std::max(r.max_run_px, acc / run);
  }
  r.ratio = r.max_run_px / std::max(r.median_px, 1.0);
  {
    std::vector<double> cs = contrast;
    std::nth_element(cs.begin(), cs.begin() + cs.size() / 2, cs.end());
    r.seam_contrast = cs[cs.size() / 2];
  }
  {
    double macc = 0;
    for (size_t k = 0; k < run; ++k) macc += missing[k % m];
    r.missing_run = macc / run;
    for (size_t k = 1; k < m; ++k) {
      macc += missing[(k + run - 1) % m] - missing[k - 1];
      r.missing_run = std::max(r.missing_run, macc / run);
    }
  }
  // Panel vs skin, beyond the seam (the median band + 2 px) on both sides.
  double acc_step = 0;
  int n_step = 0;
  const double from = r.median_px + 2.0, to = r.median_px + 2.0 + 0.5 * depth_px;
  for (size_t k = 0; k < m; ++k) {
    const cv::Point2d p(r.positions[k]);
    double si = 0;
    int ni = 0;
    for (double u = from; u <= to; u += 1.0) {
      const double v = Bilinear(gray, p.x + u * normals[k].x, p.y + u * normals[k].y);
      if (v >= 0) {
        si += v;
        ++ni;
      }
    }
    if (ni == 0 || skin_level[k] <= 0) continue;
    acc_step += (si / ni - skin_level[k]) / skin_level[k];
    ++n_step;
  }
  r.panel_step = n_step ? acc_step / n_step : 0;
  return r;
}

std::vector<cv::Point> HandleRoiFromEdges(const cv::Mat& gray, const std::vector<cv::Point>& door, int margin,
                                          const std::vector<cv::Point>& within) {
  std::vector<cv::Point> hull;
  if (door.size() < 3) return hull;
  // Padded so that the erosion also works from the bounding box's sides.
  cv::Rect bb;
  cv::Mat region;
  if (!PaddedContourMask(door, margin + 2, gray.size(), &bb, &region)) return hull;
  if (margin > 0)
    cv::erode(region, region, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * margin + 1, 2 * margin + 1)));
  // Upper half (image y) of the big ROI.
  const cv::Point2d c = ContourCentroid(door);
  const int y_half = static_cast<int>(std::lround(c.y)) - bb.y;
  if (y_half < region.rows) region.rowRange(std::max(0, y_half), region.rows).setTo(0);
  if (within.size() >= 3) {
    cv::Mat w = cv::Mat::zeros(region.size(), CV_8UC1);
    std::vector<std::vector<cv::Point>> ws{within};
    cv::drawContours(w, ws, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0, -bb.tl());
    region &= w;
  }
  cv::Mat edges;
  cv::Mat g = gray(bb);
  cv::Mat blurred;
  cv::GaussianBlur(g, blurred, cv::Size(3, 3), 0);
  // Canny with thresholds from the ROI's Otsu level (automatic, as the method is parameter-light).
  cv::Mat tmp;
  const double otsu = cv::threshold(blurred, tmp, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  cv::Canny(blurred, edges, 0.25 * otsu, 0.5 * otsu);
  std::vector<cv::Point> pts;
  for (int y = 0; y < edges.rows; ++y) {
    const uint8_t* e = edges.ptr<uint8_t>(y);
    const uint8_t* m = region.ptr<uint8_t>(y);
    for (int x = 0; x < edges.cols; ++x)
      if (e[x] && m[x]) pts.emplace_back(x + bb.x, y + bb.y);
  }
  if (pts.size() < 5) return hull;
  cv::convexHull(pts, hull);
  return hull;
}

double BlackAreaRatio(const cv::Mat& gray, const std::vector<cv::Point>& roi, double* otsu_threshold) {
  if (roi.size() < 3) return 0;
  const cv::Rect bb = cv::boundingRect(roi) & cv::Rect(0, 0, gray.cols, gray.rows);
  if (bb.area() == 0) return 0;
  cv::Mat m = cv::Mat::zeros(bb.size(), CV_8UC1);
  std::vector<std::vector<cv::Point>> cs{roi};
  cv::drawContours(m, cs, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0, -bb.tl());
  std::vector<uint8_t> px;
  const cv::Mat g = gray(bb);
  for (int y = 0; y < bb.height; ++y)
    for (int x = 0; x < bb.width; ++x)
      if (m.at<uint8_t>(y, x)) px.push_back(g.at<uint8_t>(y, x));
  if (px.empty()) return 0;
  cv::Mat v(1, static_cast<int>(px.size()), CV_8UC1, px.data()), bin;
  const double t = cv::threshold(v, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  if (otsu_threshold) *otsu_threshold = t;
  const int white = cv::countNonZero(bin);
  return 1.0 - static_cast<double>(white) / px.size();
}

double BrightBlobLengthRatio(const cv::Mat& gray, const std::vector<cv::Point>& roi, double threshold) {
  if (roi.size() < 3) return 0;
  const cv::Rect bb = cv::boundingRect(roi) & cv::Rect(0, 0, gray.cols, gray.rows);
  if (bb.area() == 0) return 0;
  cv::Mat m = cv::Mat::zeros(bb.size(), CV_8UC1);
  std::vector<std::vector<cv::Point>> cs{roi};
  cv::drawContours(m, cs, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0, -bb.tl());
  // One pixel in from the ROI's outline (its rim may be skin), and a blob of at least 5 % of it.
  cv::erode(m, m, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  cv::Mat white = (gray(bb) > threshold) & m;
  cv::Mat lab, st, ce;
  const int n = cv::connectedComponentsWithStats(white, lab, st, ce, 8, CV_32S);
  int best = 0;
  for (int l = 1; l < n; ++l)
    if (best == 0 || st.at<int>(l, cv::CC_STAT_AREA) > st.at<int>(best, cv::CC_STAT_AREA)) best = l;
  if (best == 0 || st.at<int>(best, cv::CC_STAT_AREA) < 0.05 * cv::countNonZero(m)) return 0;
  std::vector<cv::Point> wp;
  cv::findNonZero(lab == best, wp);
  if (wp.size() < 3) return 0;
  const cv::RotatedRect rw = cv::minAreaRect(wp), rr = cv::minAreaRect(roi);
  const double lr = std::max(rr.size.width, rr.size.height);
  return lr > 0 ? std::max(rw.size.width, rw.size.height) / lr : 0;
}

}  // namespace preflight::image
