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

std::vector<RegionCandidate> SegmentCandidates(const cv::Mat& gray_full, const std::vector<cv::Point>& query,
                                               double query_area, const WatershedOptions& o, cv::Mat* labels_out) {
  std::vector<RegionCandidate> out;
  const double size_px = std::sqrt(std::max(query_area, 1.0));
  // Binarization with a low threshold: only very dark pixels (seams, cavities, shadows) remain.
  cv::Mat dark;
  cv::threshold(gray_full, dark, o.binarize_threshold - 1, 255, cv::THRESH_BINARY_INV);
  if (o.relative_dark > 0) {
    int k = o.local_window_px > 0 ? o.local_window_px : static_cast<int>(std::lround(0.04 * size_px));
    k = std::max(5, k | 1);
    cv::Mat bg, rel;
    cv::morphologyEx(gray_full, bg, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(k, k)));
    cv::Mat scaled;
    bg.convertTo(scaled, CV_8U, o.relative_dark);
    cv::compare(gray_full, scaled, rel, cv::CMP_LT);
    dark |= rel;
  }
  // Contours found and filled: a closed dark seam becomes the whole door.
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(dark, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled_full = cv::Mat::zeros(gray_full.size(), CV_8UC1);
  cv::drawContours(filled_full, contours, -1, cv::Scalar(255), cv::FILLED);
  // Region of interest: around the markers big enough to be (most of) the door.
  cv::Rect roi;
  for (const auto& c : contours) {
    const cv::Rect b = cv::boundingRect(c);
    if (b.area() < o.seed_area_ratio * query_area) continue;
    const double a = cv::contourArea(c);
    if (a < o.seed_area_ratio * query_area || a > o.max_area_ratio * query_area) continue;
    roi = roi.area() ? (roi | b) : b;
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
    // Our addition: the border ring of the processed region (where unknown) is one more marker.
    border_label = n++;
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
  cv::Mat gx, gy, grad;
  cv::Sobel(gray, gx, CV_16S, 1, 0, 3);
  cv::Sobel(gray, gy, CV_16S, 0, 1, 3);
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
