// §3.3 background removal: Laws texture energy, averaging, dilation, contrast, region growing
// from the lower border, RANSAC border line.

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "inspect/image/image_internal.h"
#include "sim/rng.h"

namespace preflight::image {

cv::Mat LawsKernel() {
  // §3.3: [1 −4 6 −4 1]ᵀ × [−1 0 2 0 −1] (ripple R5 vertically, spot S5 horizontally).
  const cv::Mat r5 = (cv::Mat_<float>(5, 1) << 1, -4, 6, -4, 1);
  const cv::Mat s5 = (cv::Mat_<float>(1, 5) << -1, 0, 2, 0, -1);
  return r5 * s5;
}

BackgroundResult RemoveBackground(const cv::Mat& gray, const BackgroundOptions& o) {
  BackgroundResult r;
  cv::Mat smooth, resp;
  cv::GaussianBlur(gray, smooth, cv::Size(o.smooth_kernel, o.smooth_kernel), 0);
  cv::filter2D(smooth, resp, CV_32F, LawsKernel(), cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  resp = cv::abs(resp);
  // Windowing: neighbourhood averaging, then dilation, then contrast stretching to 0..255.
  cv::blur(resp, resp, cv::Size(o.average_window, o.average_window));
  cv::dilate(resp, resp, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(o.dilation, o.dilation)));
  cv::normalize(resp, resp, 0, 255, cv::NORM_MINMAX);
  resp.convertTo(r.texture, CV_8U);

  // Region growing on the texture image: textured (Otsu) pixels connected to the lower border.
  cv::Mat tex;
  cv::threshold(r.texture, tex, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  cv::Mat labels;
  const int n = cv::connectedComponents(tex, labels, 4, CV_32S);
  std::vector<uint8_t> from_below(n, 0);
  const int* last = labels.ptr<int>(labels.rows - 1);
  for (int x = 0; x < labels.cols; ++x)
    if (last[x] > 0) from_below[last[x]] = 1;
  r.textured = cv::Mat::zeros(gray.size(), CV_8UC1);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    uint8_t* t = r.textured.ptr<uint8_t>(y);
    for (int x = 0; x < labels.cols; ++x) t[x] = (l[x] > 0 && from_below[l[x]]) ? 255 : 0;
  }
  // Peaks of the regions emerging from the lower border: per column, the top of the run that
  // reaches the bottom row.
  for (int x = 0; x < gray.cols; ++x) {
    int y = gray.rows - 1;
    if (!r.textured.at<uint8_t>(y, x)) continue;
    while (y > 0 && r.textured.at<uint8_t>(y - 1, x)) --y;
    r.border_points.emplace_back(x, y);
  }
  r.keep = cv::Mat(gray.size(), CV_8UC1, cv::Scalar(255));
  if (r.border_points.size() < 2) return r;

  // RANSAC straight line through the peaks (outliers: buildings, vehicles sticking up).
  Rng rng(o.seed);
  const size_t m = r.border_points.size();
  size_t best_inliers = 0;
  cv::Vec3d best;
  for (int it = 0; it < o.ransac_iterations; ++it) {
    const size_t i = static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(m) - 1));
    const size_t j = static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(m) - 1));
    if (i == j) continue;
    const cv::Point2d p = r.border_points[i], q = r.border_points[j];
    cv::Point2d nrm(-(q.y - p.y), q.x - p.x);
    const double len = cv::norm(nrm);
    if (len < 1e-9) continue;
    nrm *= 1.0 / len;
    const double c = -nrm.dot(p);
    size_t inl = 0;
    for (const auto& b : r.border_points)
      if (std::abs(nrm.dot(b) + c) < o.ransac_inlier_px) ++inl;
    if (inl > best_inliers) {
      best_inliers = inl;
      best = cv::Vec3d(nrm.x, nrm.y, c);
    }
  }
  if (best_inliers < 2) return r;
  // Least-squares refit on the inliers (cv::fitLine, L2).
  std::vector<cv::Point2f> inl;
  for (const auto& b : r.border_points)
    if (std::abs(best[0] * b.x + best[1] * b.y + best[2]) < o.ransac_inlier_px) inl.emplace_back(b);
  cv::Vec4f fl;
  cv::fitLine(inl, fl, cv::DIST_L2, 0, 0.01, 0.01);
  cv::Vec3d line(-fl[1], fl[0], 0);
  if (line[1] < 0) line = -line;  // b > 0: a x + b y + c grows downward
  line[2] = -(line[0] * fl[2] + line[1] * fl[3]);
  r.line = line;
  r.line_found = true;
  // Keep the side above the line (the aircraft): a x + b y + c < 0.
  for (int y = 0; y < gray.rows; ++y) {
    uint8_t* k = r.keep.ptr<uint8_t>(y);
    for (int x = 0; x < gray.cols; ++x) k[x] = (line[0] * x + line[1] * y + line[2] < 0) ? 255 : 0;
  }
  return r;
}

}  // namespace preflight::image
