// §3.6.1.2 Hu-moment shape similarity with the distance term (Eq. 3.6–3.9) and §3.6.1.5
// convexity-defect contour refinement.

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "inspect/image/image_internal.h"

namespace preflight::image {

namespace {
constexpr double kDegenerate = 1e9;
constexpr double kHuEps = 1e-5;

// z_k = sign(h_k) · log|h_k| of the filled shape (cv::moments of a contour are region moments).
bool HuLog(const std::vector<cv::Point>& c, double z[7]) {
  if (c.size() < 3) return false;
  const cv::Moments m = cv::moments(c);
  if (m.m00 <= 0) return false;
  double h[7];
  cv::HuMoments(m, h);
  for (int k = 0; k < 7; ++k) {
    const double a = std::abs(h[k]);
    // Invariants below 1e-5 are numerical noise for the shape (h3…h7 of a centrally symmetric
    // door are 0 in theory): their log and sign are random, and one sign flip alone makes
    // Eq. 3.6 read ≈ 2. Skipped, as OpenCV's matchShapes does (its eps = 1e-5). Measured on the
    // renders: the true door scored 2–4 with them, 0.02–0.1 without.
    z[k] = a > kHuEps ? (h[k] > 0 ? 1.0 : -1.0) * std::log10(a) : 0.0;
  }
  return true;
}
}  // namespace

double HuShapeDistance(const std::vector<cv::Point>& query, const std::vector<cv::Point>& cand) {
  double z1[7], z2[7];
  if (!HuLog(query, z1) || !HuLog(cand, z2)) return kDegenerate;
  // Eq. 3.6: max over the 7 invariants of |1/z1 − 1/z2| / |1/z1| (= |z1 − z2| / |z2|).
  double s = 0;
  for (int k = 0; k < 7; ++k) {
    if (z1[k] == 0 || z2[k] == 0) continue;  // invariant vanishes (symmetric shape): no information
    const double d = std::abs(1.0 / z1[k] - 1.0 / z2[k]) / std::abs(1.0 / z1[k]);
    s = std::max(s, d);
  }
  return s;
}

double DistanceTerm(const cv::Point2d& c1, const cv::Point2d& c2, double delta_px) {
  return (delta_px - cv::norm(c1 - c2)) / delta_px;  // Eq. 3.8
}

cv::Point2d ContourCentroid(const std::vector<cv::Point>& c) {
  if (c.empty()) return {0, 0};
  const cv::Moments m = cv::moments(c);
  if (m.m00 > 0) return {m.m10 / m.m00, m.m01 / m.m00};
  cv::Point2d s(0, 0);
  for (const auto& p : c) s += cv::Point2d(p);
  return s * (1.0 / c.size());
}

double Elongation(const std::vector<cv::Point>& c) {
  const cv::RotatedRect r = cv::minAreaRect(c);
  const double a = std::max(r.size.width, r.size.height), b = std::max(1.0f, std::min(r.size.width, r.size.height));
  return a / b;
}

std::vector<cv::Point> ScaledContour(const std::vector<cv::Point>& c, const cv::Point2d& o, double s) {
  std::vector<cv::Point> out;
  out.reserve(c.size());
  for (const auto& p : c)
    out.emplace_back(static_cast<int>(std::lround(o.x + s * (p.x - o.x))), static_cast<int>(std::lround(o.y + s * (p.y - o.y))));
  return out;
}

double ShapeScore(const std::vector<cv::Point>& query, const std::vector<cv::Point>& cand, double delta_px) {
  const double s = DistanceTerm(ContourCentroid(query), ContourCentroid(cand), delta_px);
  if (s <= 0) return std::numeric_limits<double>::infinity();  // too far from the projection
  return HuShapeDistance(query, cand) / s;                       // Eq. 3.9
}

std::vector<cv::Point> RefineConvexContour(const std::vector<cv::Point>& contour, double min_depth_px,
                                           int max_iterations) {
  std::vector<cv::Point> c = contour;
  for (int it = 0; it < max_iterations && c.size() > 8; ++it) {
    std::vector<int> hull;
    cv::convexHull(c, hull, false, false);
    if (hull.size() < 3) break;
    // convexityDefects needs a monotonic hull index order.
    std::sort(hull.begin(), hull.end());
    std::vector<cv::Vec4i> defects;
    try {
      cv::convexityDefects(c, hull, defects);
    } catch (const cv::Exception&) {
      break;  // self-intersecting contour: leave it as it is
    }
    std::vector<int> far;  // farthest points of the significant defects
    for (const auto& d : defects)
      if (d[3] / 256.0 > min_depth_px) far.push_back(d[2]);
    if (far.size() < 2) break;
    // The two defects whose farthest points are closest.
    double best = std::numeric_limits<double>::infinity();
    int bi = -1, bj = -1;
    for (size_t i = 0; i < far.size(); ++i)
      for (size_t j = i + 1; j < far.size(); ++j) {
        const double d = cv::norm(c[far[i]] - c[far[j]]);
        if (d < best) {
          best = d;
          bi = far[i];
          bj = far[j];
        }
      }
    if (bi > bj) std::swap(bi, bj);
    // Remove the contour points between them, the shorter way round, and re-connect.
    const int n = static_cast<int>(c.size());
    const int inside = bj - bi - 1, outside = n - (bj - bi) - 1;
    std::vector<cv::Point> next;
    if (inside <= outside) {
      for (int k = 0; k <= bi; ++k) next.push_back(c[k]);
      for (int k = bj; k < n; ++k) next.push_back(c[k]);
    } else {
      for (int k = bi; k <= bj; ++k) next.push_back(c[k]);
    }
    if (next.size() == c.size()) break;
    c.swap(next);
  }
  return c;
}

}  // namespace preflight::image
