// §3.4.2 ellipses: EDCircles (OpenCV ximgproc EdgeDrawing) and the merging post-processing of
// §3.4.2.1.

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_drawing.hpp>

#include "inspect/image/image_internal.h"

namespace preflight::image {

std::vector<cv::Point2d> EllipseFeature::Sample(int n) const {
  std::vector<cv::Point2d> p;
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  for (int i = 0; i < n; ++i) {
    const double t = 2 * CV_PI * i / n;
    const double u = a * std::cos(t), v = b * std::sin(t);
    p.emplace_back(centre.x + c * u - s * v, centre.y + s * u + c * v);
  }
  return p;
}

double EllipseFeature::Implicit(const cv::Point2d& p) const {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  const double dx = p.x - centre.x, dy = p.y - centre.y;
  const double u = c * dx + s * dy, v = -s * dx + c * dy;
  return (u * u) / std::max(a * a, 1e-12) + (v * v) / std::max(b * b, 1e-12);
}

namespace {

EllipseFeature FromRotatedRect(const cv::RotatedRect& rr) {
  EllipseFeature e;
  e.centre = rr.center;
  double ang = rr.angle * CV_PI / 180.0;
  if (rr.size.width >= rr.size.height) {
    e.a = 0.5 * rr.size.width;
    e.b = 0.5 * rr.size.height;
  } else {
    e.a = 0.5 * rr.size.height;
    e.b = 0.5 * rr.size.width;
    ang += 0.5 * CV_PI;
  }
  ang = std::fmod(ang, CV_PI);
  if (ang < 0) ang += CV_PI;
  e.angle_rad = ang;
  return e;
}

int Find(std::vector<int>& p, int i) {
  while (p[i] != i) i = p[i] = p[p[i]];
  return i;
}

}  // namespace

std::vector<EllipseFeature> DetectEllipsesEd(const cv::Mat& gray) {
  cv::Ptr<cv::ximgproc::EdgeDrawing> ed = cv::ximgproc::createEdgeDrawing();
  ed->params.PFmode = true;  // EDPF: parameter-free edge drawing, as EDCircles is published
  ed->detectEdges(gray);
  std::vector<cv::Vec6d> raw;  // (cx, cy, r, a, b, angle°): circles r > 0; ellipses r = 0, semi-axes a, b
  ed->detectEllipses(raw);
  std::vector<EllipseFeature> out;
  for (const auto& v : raw) {
    EllipseFeature e;
    e.centre = cv::Point2d(v[0], v[1]);
    double a = v[2] + v[3], b = v[2] + v[4];
    double ang = v[5] * CV_PI / 180.0;
    if (b > a) {
      std::swap(a, b);
      ang += 0.5 * CV_PI;
    }
    ang = std::fmod(ang, CV_PI);
    if (ang < 0) ang += CV_PI;
    e.a = a;
    e.b = b;
    e.angle_rad = ang;
    if (e.a > 0 && e.b > 0) out.push_back(e);
  }
  return out;
}

std::vector<EllipseFeature> MergeEllipses(const std::vector<EllipseFeature>& in, double nested_centre_frac) {
  const int n = static_cast<int>(in.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<std::vector<cv::Point2d>> samples(n);
  for (int i = 0; i < n; ++i) samples[i] = in[i].Sample(72);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      // Points of i inside / outside j and vice versa.
      int in_ij = 0, in_ji = 0;
      for (const auto& p : samples[i]) in_ij += in[j].Implicit(p) < 1.0;
      for (const auto& p : samples[j]) in_ji += in[i].Implicit(p) < 1.0;
      const int m = static_cast<int>(samples[i].size());
      const bool intersect = (in_ij > 0 && in_ij < m) || (in_ji > 0 && in_ji < m);
      bool nested = false;
      if (!intersect && (in_ij == m || in_ji == m)) {
        const EllipseFeature& inner = in_ij == m ? in[i] : in[j];
        nested = cv::norm(in[i].centre - in[j].centre) < nested_centre_frac * inner.b;
      }
      if (intersect || nested) parent[Find(parent, i)] = Find(parent, j);
    }
  std::vector<std::vector<int>> groups(n);
  for (int i = 0; i < n; ++i) groups[Find(parent, i)].push_back(i);
  std::vector<EllipseFeature> out;
  for (int r = 0; r < n; ++r) {
    const auto& g = groups[r];
    if (g.empty()) continue;
    if (g.size() == 1) {
      out.push_back(in[g[0]]);
      continue;
    }
    std::vector<cv::Point2f> pts;
    for (int i : g)
      for (const auto& p : samples[i]) pts.emplace_back(p);
    out.push_back(FromRotatedRect(cv::fitEllipse(pts)));
  }
  // Deterministic order: by centre x, then y.
  std::stable_sort(out.begin(), out.end(), [](const EllipseFeature& a, const EllipseFeature& b) {
    return a.centre.x < b.centre.x || (a.centre.x == b.centre.x && a.centre.y < b.centre.y);
  });
  return out;
}

}  // namespace preflight::image
