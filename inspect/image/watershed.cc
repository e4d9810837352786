// §3.6.1.4 CAD-guided segmentation: binarize at 40, fill, markers, Sobel gradient, marker
// watershed, drop too-large regions, merge touching regions, score by Eq. 3.9.

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "inspect/image/image_internal.h"

namespace preflight::image {
namespace {

int Find(std::vector<int>& p, int i) {
  while (p[i] != i) i = p[i] = p[p[i]];
  return i;
}

// Marker-controlled watershed (Meyer's flooding) of an 8-bit topographic surface: every
// unlabelled pixel gets the label of the marker whose flood reaches it first, flooding in
// order of altitude (bucket queue, FIFO within a level, 4-connectivity). No watershed lines:
// neighbouring basins touch. `labels` CV_32S, 0 = unknown, > 0 markers; filled in place.
void FloodWatershed(const cv::Mat& altitude, cv::Mat& labels) {
  const int w = altitude.cols, h = altitude.rows;
  std::vector<std::vector<int>> bucket(256);
  int* L = labels.ptr<int>(0);
  const uint8_t* A = altitude.ptr<uint8_t>(0);
  std::vector<uint8_t> queued(static_cast<size_t>(w) * h, 0);
  auto push = [&](int idx, int level, int label) {
    if (queued[idx] || L[idx] != 0) return;
    queued[idx] = 1;
    L[idx] = label;
    bucket[std::max<int>(A[idx], level)].push_back(idx);
  };
  // Seeds: unknown neighbours of the markers.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (L[i] == 0 || queued[i]) continue;  // only the original markers seed (pushes label at once)
      if (x > 0) push(i - 1, 0, L[i]);
      if (x + 1 < w) push(i + 1, 0, L[i]);
      if (y > 0) push(i - w, 0, L[i]);
      if (y + 1 < h) push(i + w, 0, L[i]);
    }
  for (int level = 0; level < 256; ++level) {
    auto& b = bucket[level];
    for (size_t k = 0; k < b.size(); ++k) {  // b may grow while we iterate (same level)
      const int i = b[k];
      const int x = i % w, y = i / w, lab = L[i];
      if (x > 0) push(i - 1, level, lab);
      if (x + 1 < w) push(i + 1, level, lab);
      if (y > 0) push(i - w, level, lab);
      if (y + 1 < h) push(i + w, level, lab);
    }
    std::vector<int>().swap(b);
  }
}

}  // namespace

cv::Mat DarkMask(const cv::Mat& gray_full, double query_area, const WatershedOptions& o) {
  const double size_px = std::sqrt(std::max(query_area, 1.0));
  // Binarization with a low threshold: only very dark pixels (seams, cavities, shadows) remain.
  cv::Mat dark;
  cv::threshold(gray_full, dark, o.binarize_threshold - 1, 255, cv::THRESH_BINARY_INV);
  int k = o.local_window_px > 0 ? o.local_window_px : static_cast<int>(std::lround(0.04 * size_px));
  k = std::max(5, k | 1);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k));
  cv::Mat smooth;
  cv::GaussianBlur(gray_full, smooth, cv::Size(3, 3), 0);
  if (o.relative_dark > 0) {
    // Darker than a fraction of the local background (the skin around a seam or a cavity).
    cv::Mat bg, rel, scaled;
    cv::morphologyEx(smooth, bg, cv::MORPH_CLOSE, kernel);
    bg.convertTo(scaled, CV_8U, o.relative_dark);
    cv::compare(smooth, scaled, rel, cv::CMP_LT);
    dark |= rel;
  }
  if (o.min_line_contrast > 0) {
    // Thin dark lines (black-hat) with a contrast above the noise: a seam on an over-exposed
    // skin reads 200 against 250 — neither below 40 nor below a fraction of the skin.
    cv::Mat bh, lines;
    cv::morphologyEx(smooth, bh, cv::MORPH_BLACKHAT, kernel);
    // Noise: the median absolute deviation of the image from its smoothed copy (robust).
    cv::Mat diff;
    cv::absdiff(gray_full, smooth, diff);
    std::vector<uint8_t> sample;
    for (int y = 0; y < diff.rows; y += 7)
      for (int x = 0; x < diff.cols; x += 7) sample.push_back(diff.at<uint8_t>(y, x));
    std::nth_element(sample.begin(), sample.begin() + sample.size() / 2, sample.end());
    const double sigma = 1.4826 * sample[sample.size() / 2] * 2.0;  // ×2: a 3×3 blur keeps ~half the noise
    const double thr = std::max(o.min_line_contrast, o.line_noise_factor * sigma);
    cv::threshold(bh, lines, thr, 255, cv::THRESH_BINARY);
    dark |= lines;
  }
  // Bridge one-pixel breaks of a thin seam (8-connectivity does not cross them).
  cv::morphologyEx(dark, dark, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  return dark;
}

std::vector<RegionCandidate> SegmentCandidates(const cv::Mat& gray_full, const std::vector<cv::Point>& query,
                                               double query_area, const WatershedOptions& o, cv::Mat* labels_out) {
  std::vector<RegionCandidate> out;
  const double size_px = std::sqrt(std::max(query_area, 1.0));
  cv::Mat dark = DarkMask(gray_full, query_area, o);
  // Contours found and filled: a closed dark seam becomes the whole door.
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(dark, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled_full = cv::Mat::zeros(gray_full.size(), CV_8UC1);
  cv::drawContours(filled_full, contours, -1, cv::Scalar(255), cv::FILLED);
  // Our addition: a seam broken somewhere (a gap of a few pixels where it is lit) is an open
  // curve whose filled contour is only the curve. When a door-sized open curve runs along most
  // of its convex hull's outline, the hull is filled instead (the door is convex, §3.6.1.5).
  if (o.hull_coverage > 0) {
    cv::Mat near;
    cv::dilate(dark, near, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
    for (const auto& c : contours) {
      const cv::Rect b = cv::boundingRect(c);
      if (b.area() < o.seed_area_ratio * query_area || b.area() > 4 * o.max_area_ratio * query_area) continue;
      std::vector<cv::Point> hull;
      cv::convexHull(c, hull);
      const double ha = cv::contourArea(hull);
      if (ha < o.seed_area_ratio * query_area || ha > o.max_area_ratio * query_area) continue;
      if (cv::contourArea(c) > 0.5 * ha) continue;  // closed: already filled
      int on = 0, total = 0;
      for (size_t i = 0; i < hull.size(); ++i) {
        const cv::Point2d a(hull[i]), e(hull[(i + 1) % hull.size()]);
        const int steps = std::max(1, static_cast<int>(cv::norm(e - a) / 2));
        for (int t = 0; t < steps; ++t) {
          const cv::Point2d q = a + (e - a) * (static_cast<double>(t) / steps);
          const int x = static_cast<int>(q.x), y = static_cast<int>(q.y);
          if (x < 0 || y < 0 || x >= near.cols || y >= near.rows) continue;
          ++total;
          on += near.at<uint8_t>(y, x) != 0;
        }
      }
      if (total > 0 && on >= o.hull_coverage * total) cv::fillConvexPoly(filled_full, hull, cv::Scalar(255));
    }
  }
  // Region of interest: around the markers big enough to be (most of) the door.
  cv::Rect roi;
  {
    cv::Mat cc, stats, cent;
    const int ncc = cv::connectedComponentsWithStats(filled_full, cc, stats, cent, 8, CV_32S);
    for (int l = 1; l < ncc; ++l) {
      const double a = stats.at<int>(l, cv::CC_STAT_AREA);
      if (a < o.seed_area_ratio * query_area || a > o.max_area_ratio * query_area) continue;
      const cv::Rect b(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP),
                       stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT));
      roi = roi.area() ? (roi | b) : b;
    }
  }
  if (roi.area() == 0) {
    if (labels_out) *labels_out = cv::Mat();
    return out;
  }
  const int margin = static_cast<int>(std::lround(0.15 * size_px)) + 5;
  roi.x -= margin;
  roi.y -= margin;
  roi.width += 2 * margin;
  roi.height += 2 * margin;
  roi &= cv::Rect(0, 0, gray_full.cols, gray_full.rows);
  const cv::Mat gray = gray_full(roi);
  const cv::Mat filled = filled_full(roi);
  const int w = gray.cols, h = gray.rows;
  // Each connected component a marker; the largest region (the bright background, label 0) unknown.
  cv::Mat markers;
  int n = cv::connectedComponents(filled, markers, 8, CV_32S);
  int border_label = -1;
  if (o.background_marker) {
    // Our addition: the border ring of the processed region, and every pixel farther than a
    // margin from all markers, is one more marker (the "sure background" of marker-controlled
    // watershed). Without it a door's basin leaks over the skin wherever noise raises the
    // gradient above the seam's (night images).
    border_label = n++;
    cv::Mat near;
    const int bm = static_cast<int>(std::lround(o.background_margin_frac * size_px)) + 3;
    cv::dilate(filled, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * bm + 1, 2 * bm + 1)));
    for (int y = 0; y < h; ++y) {
      const uint8_t* nr = near.ptr<uint8_t>(y);
      int* m = markers.ptr<int>(y);
      for (int x = 0; x < w; ++x)
        if (!nr[x] && !m[x]) m[x] = border_label;
    }
    for (int x = 0; x < w; ++x) {
      if (!markers.at<int>(0, x)) markers.at<int>(0, x) = border_label;
      if (!markers.at<int>(h - 1, x)) markers.at<int>(h - 1, x) = border_label;
    }
    for (int y = 0; y < h; ++y) {
      if (!markers.at<int>(y, 0)) markers.at<int>(y, 0) = border_label;
      if (!markers.at<int>(y, w - 1)) markers.at<int>(y, w - 1) = border_label;
    }
  }
  // Sobel gradient magnitude, the topographic surface of the flooding.
  cv::Mat gx, gy, grad, gsmooth;
  cv::GaussianBlur(gray, gsmooth, cv::Size(5, 5), 0);  // noise would otherwise be the hills
  cv::Sobel(gsmooth, gx, CV_16S, 1, 0, 3);
  cv::Sobel(gsmooth, gy, CV_16S, 0, 1, 3);
  cv::Mat ax = cv::abs(gx), ay = cv::abs(gy);
  cv::Mat sum;
  cv::add(ax, ay, sum, cv::noArray(), CV_32S);
  sum.convertTo(grad, CV_8U, 1.0 / 8.0);
  FloodWatershed(grad, markers);

  // Region areas; drop the too-large ones (and the background marker's).
  std::vector<int> area(n, 0);
  for (int y = 0; y < h; ++y) {
    const int* m = markers.ptr<int>(y);
    for (int x = 0; x < w; ++x) ++area[m[x]];
  }
  std::vector<uint8_t> kept(n, 0);
  for (int l = 1; l < n; ++l) kept[l] = l != border_label && area[l] > 0 && area[l] <= o.max_area_ratio * query_area;
  // Merge touching kept regions (the searched region touches no other).
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  for (int y = 0; y < h; ++y) {
    const int* m = markers.ptr<int>(y);
    const int* m1 = y + 1 < h ? markers.ptr<int>(y + 1) : nullptr;
    for (int x = 0; x < w; ++x) {
      const int a = m[x];
      if (!kept[a]) continue;
      if (x + 1 < w && m[x + 1] != a && kept[m[x + 1]]) parent[Find(parent, a)] = Find(parent, m[x + 1]);
      if (m1 && m1[x] != a && kept[m1[x]]) parent[Find(parent, a)] = Find(parent, m1[x]);
    }
  }
  std::vector<int> group_area(n, 0);
  std::vector<cv::Rect> bbox(n);
  std::vector<uint8_t> seen(n, 0);
  cv::Mat group(gray.size(), CV_32S, cv::Scalar(0));
  for (int y = 0; y < h; ++y) {
    const int* m = markers.ptr<int>(y);
    int* g = group.ptr<int>(y);
    for (int x = 0; x < w; ++x) {
      if (!kept[m[x]]) continue;
      const int r = Find(parent, m[x]);
      g[x] = r;
      ++group_area[r];
      if (!seen[r]) {
        bbox[r] = cv::Rect(x, y, 1, 1);
        seen[r] = 1;
      } else {
        bbox[r] |= cv::Rect(x, y, 1, 1);
      }
    }
  }
  const cv::RotatedRect rq = cv::minAreaRect(query);
  const double q_elong = std::max(rq.size.width, rq.size.height) / std::max(1.0f, std::min(rq.size.width, rq.size.height));
  for (int r = 1; r < n; ++r) {
    if (!seen[r] || group_area[r] < o.min_area_ratio * query_area) continue;
    if (group_area[r] > o.max_area_ratio * query_area) continue;  // merged group too large
    const cv::Rect bb = bbox[r];
    cv::Mat mask = (group(bb) == r);
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(mask, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE, bb.tl() + roi.tl());
    if (cs.empty()) continue;
    size_t best = 0;
    for (size_t k = 1; k < cs.size(); ++k)
      if (cv::contourArea(cs[k]) > cv::contourArea(cs[best])) best = k;
    RegionCandidate c;
    c.contour = std::move(cs[best]);
    if (o.max_elongation_ratio > 0) {
      // Our addition: the elongation (minimum-area rectangle) must match the projection's —
      // Eq. 3.6 on log Hu invariants barely tells a 1.5:1 door from a square frame (≈ 0.045).
      const cv::RotatedRect rc = cv::minAreaRect(c.contour);
      const double ec = std::max(rc.size.width, rc.size.height) / std::max(1.0f, std::min(rc.size.width, rc.size.height));
      if (std::abs(std::log(ec / q_elong)) > std::log(o.max_elongation_ratio)) continue;
    }
    c.area = cv::contourArea(c.contour);
    c.centroid = ContourCentroid(c.contour);
    c.hu = HuShapeDistance(query, c.contour);
    c.score = ShapeScore(query, c.contour, o.delta_px);
    out.push_back(std::move(c));
  }
  std::stable_sort(out.begin(), out.end(), [](const RegionCandidate& a, const RegionCandidate& b) {
    return a.score < b.score;
  });
  if (labels_out) {
    *labels_out = cv::Mat(gray_full.size(), CV_32S, cv::Scalar(0));
    markers.copyTo((*labels_out)(roi));
  }
  return out;
}

}  // namespace preflight::image
