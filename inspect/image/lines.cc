// §3.4.1 straight lines: Hough transform with the thesis's quantization and clustering, LSD and
// EDLines segment extractors, merging of aligned segments.

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/edge_drawing.hpp>

#include "inspect/image/image_internal.h"

namespace preflight::image {

double Segment::Angle() const {
  double t = std::atan2(b.y - a.y, b.x - a.x);
  if (t < 0) t += CV_PI;
  if (t >= CV_PI) t -= CV_PI;
  return t;
}

namespace {

// Angle difference modulo π, in [0, π/2].
double AxialDiff(double a, double b) {
  double d = std::fmod(std::abs(a - b), CV_PI);
  return std::min(d, CV_PI - d);
}

bool SameHoughCluster(const HoughLine& a, HoughLine b, const HoughOptions& o) {
  // θ near 0 and near π with opposite ρ are the same line.
  if (std::abs(a.theta - b.theta) > CV_PI / 2) {
    b.theta += (b.theta < a.theta) ? CV_PI : -CV_PI;
    b.rho = -b.rho;
  }
  return std::abs(a.theta - b.theta) < o.cluster_theta_rad && std::abs(a.rho - b.rho) < o.cluster_rho_px;
}

std::vector<Segment> FromVec4f(const std::vector<cv::Vec4f>& v, double min_len) {
  std::vector<Segment> out;
  for (const auto& l : v) {
    Segment s{cv::Point2d(l[0], l[1]), cv::Point2d(l[2], l[3])};
    if (s.Length() >= min_len) out.push_back(s);
  }
  return out;
}

}  // namespace

std::vector<HoughLine> HoughLinesClustered(const cv::Mat& edges, const HoughOptions& o) {
  std::vector<cv::Vec3f> raw;  // (ρ, θ, votes), sorted by votes (OpenCV)
  // No vote threshold in the thesis: the `keep` strongest. A floor of 2 votes avoids the
  // degenerate all-cells output.
  cv::HoughLines(edges, raw, o.rho_step_px, o.theta_step_rad, 2);
  std::stable_sort(raw.begin(), raw.end(), [](const cv::Vec3f& a, const cv::Vec3f& b) { return a[2] > b[2]; });
  if (static_cast<int>(raw.size()) > o.keep) raw.resize(o.keep);
  std::vector<HoughLine> out;
  for (const auto& r : raw) {
    HoughLine h{r[0], r[1], static_cast<int>(r[2])};
    bool dup = false;
    for (const auto& k : out)
      if (SameHoughCluster(k, h, o)) dup = true;
    if (!dup) out.push_back(h);
  }
  return out;
}

std::vector<Segment> DetectSegmentsLsd(const cv::Mat& gray, double min_length_px) {
  cv::Ptr<cv::LineSegmentDetector> lsd = cv::createLineSegmentDetector(cv::LSD_REFINE_STD);
  std::vector<cv::Vec4f> lines;
  lsd->detect(gray, lines);
  return FromVec4f(lines, min_length_px);
}

std::vector<Segment> DetectSegmentsEdLines(const cv::Mat& gray, double min_length_px) {
  cv::Ptr<cv::ximgproc::EdgeDrawing> ed = cv::ximgproc::createEdgeDrawing();
  ed->detectEdges(gray);
  std::vector<cv::Vec4f> lines;
  ed->detectLines(lines);
  return FromVec4f(lines, min_length_px);
}

std::vector<Segment> MergeAlignedSegments(const std::vector<Segment>& segments, const SegmentMergeOptions& o) {
  std::vector<size_t> order(segments.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t i, size_t j) { return segments[i].Length() > segments[j].Length(); });
  std::vector<uint8_t> used(segments.size(), 0);
  std::vector<Segment> out;
  for (size_t oi = 0; oi < order.size(); ++oi) {
    const size_t s = order[oi];
    if (used[s]) continue;
    const Segment& seed = segments[s];
    const double th = seed.Angle();
    const cv::Point2d nrm(-std::sin(th), std::cos(th));
    const double off = nrm.dot(seed.Mid());
    // Segments on approximately the seed's ray.
    std::vector<size_t> group;
    for (size_t oj = oi; oj < order.size(); ++oj) {
      const size_t t = order[oj];
      if (used[t]) continue;
      const Segment& g = segments[t];
      if (AxialDiff(g.Angle(), th) > o.angle_tol_rad) continue;
      if (std::abs(nrm.dot(g.a) - off) > o.offset_tol_px || std::abs(nrm.dot(g.b) - off) > o.offset_tol_px) continue;
      group.push_back(t);
      used[t] = 1;
    }
    // Average ray: length-weighted direction (doubled angles, axial) through the weighted mid-point.
    double c2 = 0, s2 = 0, wsum = 0;
    cv::Point2d mid(0, 0);
    for (size_t t : group) {
      const double w = segments[t].Length(), a = segments[t].Angle();
      c2 += w * std::cos(2 * a);
      s2 += w * std::sin(2 * a);
      mid += w * segments[t].Mid();
      wsum += w;
    }
    const double avg = 0.5 * std::atan2(s2, c2);
    const cv::Point2d d(std::cos(avg), std::sin(avg));
    mid *= 1.0 / std::max(wsum, 1e-12);
    // Project onto the ray and cluster overlapping / nearby intervals.
    std::vector<std::pair<double, double>> iv;
    for (size_t t : group) {
      double t0 = d.dot(segments[t].a - mid), t1 = d.dot(segments[t].b - mid);
      if (t0 > t1) std::swap(t0, t1);
      iv.emplace_back(t0, t1);
    }
    std::sort(iv.begin(), iv.end());
    double lo = iv[0].first, hi = iv[0].second;
    auto emit = [&](double a, double b) { out.push_back(Segment{mid + a * d, mid + b * d}); };
    for (size_t k = 1; k < iv.size(); ++k) {
      if (iv[k].first <= hi + o.gap_tol_px) {
        hi = std::max(hi, iv[k].second);
      } else {
        emit(lo, hi);
        lo = iv[k].first;
        hi = iv[k].second;
      }
    }
    emit(lo, hi);
  }
  return out;
}

}  // namespace preflight::image
