// Characterization steps C1–C4 of the fuselage inspector (thesis §4.5.2) and the E1 screw-row
// recognition, with OpenCV for the 2D image operations.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>

#include "inspect/cloud/cloud_internal.h"
#include "inspect/cloud/profile_fit.h"

namespace preflight {
namespace cloud_internal {
namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

/// E1: screws/rivets are small blobs of similar size and sign, regularly spaced on a line
/// (thesis §4.4.3 and SPEC §6 list "false 3D defects on screws"). Marks every member of such a
/// row as kFeature.
void MarkFeatureRows(const CloudInspectorOptions& o, const std::vector<Eigen::Vector2d>& centre,
                     std::vector<CloudDefect>* defects) {
  const int n = static_cast<int>(defects->size());
  std::vector<int> small;
  for (int i = 0; i < n; ++i) {
    const CloudDefect& d = (*defects)[i];
    if (d.length <= o.feature_max_size && std::abs(d.depth) <= o.feature_max_depth) small.push_back(i);
  }
  if (static_cast<int>(small.size()) < o.feature_min_count || small.size() > 200) return;
  auto similar = [&](int a, int b) {
    const CloudDefect& da = (*defects)[a];
    const CloudDefect& db = (*defects)[b];
    if ((da.depth > 0) != (db.depth > 0)) return false;
    const double la = std::max(da.length, 1e-6), lb = std::max(db.length, 1e-6);
    return std::max(la, lb) / std::min(la, lb) <= 1.6;
  };
  std::vector<uint8_t> is_feature(n, 0);
  for (size_t ia = 0; ia < small.size(); ++ia) {
    for (size_t ib = ia + 1; ib < small.size(); ++ib) {
      const int a = small[ia], b = small[ib];
      if (!similar(a, b)) continue;
      const Eigen::Vector2d dir = (centre[b] - centre[a]).normalized();
      if (!dir.allFinite()) continue;
      std::vector<std::pair<double, int>> members;
      for (int c : small) {
        if (!similar(a, c)) continue;
        const Eigen::Vector2d rel = centre[c] - centre[a];
        const double off = std::abs(rel.x() * dir.y() - rel.y() * dir.x());
        if (off <= o.feature_line_tolerance) members.push_back({rel.dot(dir), c});
      }
      if (static_cast<int>(members.size()) < o.feature_min_count) continue;
      std::sort(members.begin(), members.end());
      std::vector<double> gaps;
      for (size_t k = 1; k < members.size(); ++k) gaps.push_back(members[k].first - members[k - 1].first);
      // The row's pitch: heads too low to be reported leave gaps of 2 or 3 pitches (a sparse
      // one-shot sees only some heads), so the pitch is the largest p ≥ 3 mm (the head size
      // bound) of the form gap / k, k = 1..3, that makes every gap a whole multiple k ≤ 3 of p
      // within the spacing tolerance.
      auto explains = [&](double p) {
        for (double g : gaps) {
          const double k = std::round(g / p);
          if (!(k >= 1 && k <= 3 && std::abs(g - k * p) <= o.feature_spacing_tolerance * p)) return false;
        }
        return true;
      };
      double pitch = 0;
      for (double g : gaps)
        for (int k = 1; k <= 3; ++k)
          if (g / k >= 3e-3 && g / k > pitch && explains(g / k)) pitch = g / k;
      const bool regular = pitch > 0;
      if (!regular) continue;
      for (const auto& m : members) is_feature[m.second] = 1;
    }
  }
  for (int i = 0; i < n; ++i)
    if (is_feature[i]) (*defects)[i].type = CloudDefectType::kFeature;
}
}  // namespace

void Characterize(const CloudInspectorOptions& o, const DetectionData& d, const Eigen::Isometry3d& X_AS,
                  CloudInspectionResult* result) {
  const int n = static_cast<int>(d.raw_Q.size());
  auto tc = Clock::now();
  // C1.1 (§4.5.2.1): mean normal of the cloud (D2 normals, all oriented towards the scanner).
  Eigen::Vector3d nbar = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i)
    if (d.valid[i]) nbar += d.normal_Q[i];
  if (!(nbar.norm() > 0)) nbar = Eigen::Vector3d::UnitZ();
  nbar.normalize();
  // C1.2: the rotation taking z to the mean normal (a planar rotation by θ, cos θ = z·n̂, in the
  // plane spanned by z and n̂ — what the thesis's C⁻¹RC builds); points are expressed in the
  // rotated frame Q1, origin unchanged.
  const Eigen::Matrix3d R_Q0Q1 =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), nbar).toRotationMatrix();
  const Eigen::Matrix3d R_SQ1 = d.R_SQ * R_Q0Q1;
  result->mean_normal_S = R_SQ1.col(2);
  std::vector<Eigen::Vector3d> s1(n), r1(n);
  std::vector<double> h(n), rh(n);
  for (int i = 0; i < n; ++i) {
    s1[i] = R_Q0Q1.transpose() * d.smooth_Q[i];
    r1[i] = R_Q0Q1.transpose() * d.raw_Q[i];
    h[i] = d.has_reference ? d.height[i] : s1[i].z();
    rh[i] = d.has_reference ? d.raw_height[i] : r1[i].z();
  }
  // C1.3: orthographic projection u = x, v = y, translated to positive pixel coordinates, and
  // resampled on a regular grid (each pixel lists its points, §4.5.2.1 Fig. 4.21).
  Grid2 img;
  img.Build(s1, result->options.grid_cell);
  const double cell = img.cell;
  auto to_px = [&](const Eigen::Vector3d& p) {
    return cv::Point2f(static_cast<float>((p.x() - img.x0) / cell), static_cast<float>((p.y() - img.y0) / cell));
  };
  auto now = Clock::now();
  result->timings.c1_projection = Seconds(tc, now);
  tc = now;

  // C2 (§4.5.2.2): binary image of the candidate points, small blobs removed (noise), dilation
  // to merge close defects, connected components, contours, convex hull per defect.
  cv::Mat mask(img.h, img.w, CV_8U, cv::Scalar(0));
  for (int i = 0; i < n; ++i)
    if (d.cand_rg[i] || d.cand_res[i]) mask.at<uint8_t>(img.CellY(s1[i].y()), img.CellX(s1[i].x())) = 255;
  {
    cv::Mat lab, stats, cents;
    const int nl = cv::connectedComponentsWithStats(mask, lab, stats, cents, 8, CV_32S);
    std::vector<int> pts_per(nl, 0);
    for (int i = 0; i < n; ++i)
      if (d.cand_rg[i] || d.cand_res[i]) ++pts_per[lab.at<int>(img.CellY(s1[i].y()), img.CellX(s1[i].x()))];
    for (int y = 0; y < mask.rows; ++y)
      for (int x = 0; x < mask.cols; ++x) {
        const int l = lab.at<int>(y, x);
        if (l > 0 && pts_per[l] < o.min_defect_points) mask.at<uint8_t>(y, x) = 0;
      }
  }
  const int k = std::max(1, static_cast<int>(std::ceil(0.5 * o.merge_distance / cell)));
  cv::Mat dil;
  cv::dilate(mask, dil, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * k + 1, 2 * k + 1)));
  cv::Mat labels, stats, cents;
  const int num_labels = cv::connectedComponentsWithStats(dil, labels, stats, cents, 8, CV_32S);
  now = Clock::now();
  result->timings.c2_preparation = Seconds(tc, now);
  tc = now;

  std::vector<CloudDefect> defects;
  std::vector<std::vector<int>> defect_points;
  std::vector<Eigen::Vector2d> centres_Q;
  double t_c3 = 0, t_c4 = 0;
  const double sigma_s = std::max(d.sigma_s, 1e-7);
  const double min_depth = std::max(o.min_defect_depth, 5.0 * sigma_s);
  for (int l = 1; l < num_labels; ++l) {
    const auto t3 = Clock::now();
    const cv::Rect roi(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP),
                       stats.at<int>(l, cv::CC_STAT_WIDTH), stats.at<int>(l, cv::CC_STAT_HEIGHT));
    cv::Mat comp = labels(roi) == l;
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(comp, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, roi.tl());
    std::vector<cv::Point> all;
    for (const auto& c : contours) all.insert(all.end(), c.begin(), c.end());
    if (all.size() < 3) continue;
    std::vector<cv::Point> hull_i;
    cv::convexHull(all, hull_i);
    std::vector<cv::Point2f> hull;
    for (const auto& p : hull_i) hull.emplace_back(p.x + 0.5f, p.y + 0.5f);  // pixel centres
    const double area = std::abs(cv::contourArea(hull)) * cell * cell;
    const double R_h = std::max(std::sqrt(area / M_PI), cell);
    const cv::Moments mom = cv::moments(hull);
    const double cx_px = mom.m00 > 0 ? mom.m10 / mom.m00 : roi.x + 0.5 * roi.width;
    const double cy_px = mom.m00 > 0 ? mom.m01 / mom.m00 : roi.y + 0.5 * roi.height;
    const double cxq = img.x0 + cx_px * cell, cyq = img.y0 + cy_px * cell;
    const double excl = o.fit_exclusion_fraction * R_h;
    const double margin = o.fit_margin_min + R_h;
    const int pad = static_cast<int>(std::ceil((excl + margin) / cell));
    const int wx0 = std::max(0, roi.x - pad), wx1 = std::min(img.w - 1, roi.x + roi.width + pad);
    const int wy0 = std::max(0, roi.y - pad), wy1 = std::min(img.h - 1, roi.y + roi.height + pad);
    const double ex_px = excl / cell;

    // C3 (§4.5.2.3 Eq. 4.5): weighted least squares fit of the ideal surface to the points
    // outside the (grown) hull; Gaussian weights around the defect centre.
    std::vector<int> inside;
    std::vector<double> fx, fy, fz, fw;
    const double bw = R_h + 0.5 * margin;
    for (int py = wy0; py <= wy1; ++py) {
      for (int px = wx0; px <= wx1; ++px) {
        const int c = py * img.w + px;
        if (img.start[c] == img.start[c + 1]) continue;
        const int lab = labels.at<int>(py, px);
        const bool near_box = px >= roi.x - ex_px - 1 && px <= roi.x + roi.width + ex_px + 1 &&
                              py >= roi.y - ex_px - 1 && py <= roi.y + roi.height + ex_px + 1;
        for (int kk = img.start[c]; kk < img.start[c + 1]; ++kk) {
          const int i = img.index[kk];
          if (!d.valid[i]) continue;
          double sd = -1e9;
          if (near_box) sd = cv::pointPolygonTest(hull, to_px(s1[i]), true);
          if (sd >= 0) {
            inside.push_back(i);
            continue;
          }
          if (sd > -ex_px) continue;                  // grown hull: shallow fringe of the defect
          if (lab != 0 && lab != l) continue;         // another defect
          const double dx = s1[i].x() - cxq, dy = s1[i].y() - cyq;
          fx.push_back(s1[i].x());
          fy.push_back(s1[i].y());
          fz.push_back(h[i]);
          fw.push_back(std::exp(-(dx * dx + dy * dy) / (bw * bw)));
        }
      }
    }
    if (inside.empty()) continue;
    Poly2 ideal;
    ideal.order = o.surface_fit_order;
    ideal.cx = cxq;
    ideal.cy = cyq;
    ideal.scale = R_h + excl + margin;
    bool ok = ideal.Fit(fx, fy, fz, fw);
    for (int iter = 0; ok && iter < 2; ++iter) {  // robust: drop outliers (other blobs, noise)
      std::vector<double> ares(fx.size());
      for (size_t q = 0; q < fx.size(); ++q) ares[q] = std::abs(fz[q] - ideal.Eval(fx[q], fy[q]));
      const double thr = 3.0 * std::max(sigma_s, 1.4826 * Median(ares));
      std::vector<double> w2 = fw;
      for (size_t q = 0; q < fx.size(); ++q)
        if (ares[q] > thr) w2[q] = 0;
      ok = ideal.Fit(fx, fy, fz, w2);
    }
    const auto t4 = Clock::now();
    t_c3 += Seconds(t3, t4);
    if (!ok) continue;

    // C4 (§4.5.2.4): Δz = z_ideal − z; points with |Δz| ≥ threshold form the defect; depth =
    // Δz at max |Δz| (sign: dent > 0, protrusion < 0); PCA oriented bounding box.
    std::vector<int> pts;
    int extreme = -1;
    double best = 0;
    bool by_rg = false, by_res = false;
    for (int i : inside) {
      const double dz = ideal.Eval(s1[i].x(), s1[i].y()) - h[i];
      if (std::abs(dz) < o.point_depth_threshold) continue;
      pts.push_back(i);
      by_rg = by_rg || d.cand_rg[i];
      by_res = by_res || d.cand_res[i];
      if (std::abs(dz) > std::abs(best)) {
        best = dz;
        extreme = i;
      }
    }
    if (extreme < 0 || std::abs(best) < min_depth) {
      t_c4 += Seconds(t4, Clock::now());
      continue;
    }
    // Keep only the points of the extreme's sign that are connected to it on the grid (a dent's
    // raised rim, and isolated noise points above the threshold inside the hull, are not part
    // of it — they would inflate the oriented box).
    {
      cv::Mat m(roi.height + 2, roi.width + 2, CV_8U, cv::Scalar(0));
      auto pix = [&](int i) {
        return cv::Point(std::clamp(img.CellX(s1[i].x()) - roi.x + 1, 0, m.cols - 1),
                         std::clamp(img.CellY(s1[i].y()) - roi.y + 1, 0, m.rows - 1));
      };
      std::vector<int> same;
      for (int i : pts)
        if ((ideal.Eval(s1[i].x(), s1[i].y()) - h[i] > 0) == (best > 0)) {
          same.push_back(i);
          m.at<uint8_t>(pix(i)) = 255;
        }
      cv::morphologyEx(m, m, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
      cv::Mat cc;
      cv::connectedComponents(m, cc, 8, CV_32S);
      const int keep = cc.at<int>(pix(extreme));
      pts.clear();
      for (int i : same)
        if (cc.at<int>(pix(i)) == keep) pts.push_back(i);
    }
    // A defect is a surface, not a spike: fewer points beyond the depth threshold than a blob
    // may have is noise (typically at the cloud's ragged border, where MLS is one-sided).
    if (static_cast<int>(pts.size()) < o.min_defect_points) {
      t_c4 += Seconds(t4, Clock::now());
      continue;
    }
    Eigen::Vector2d mean2 = Eigen::Vector2d::Zero();
    Eigen::Vector3d mean3 = Eigen::Vector3d::Zero();
    for (int i : pts) {
      mean2 += s1[i].head<2>();
      mean3 += s1[i];
    }
    mean2 /= static_cast<double>(pts.size());
    mean3 /= static_cast<double>(pts.size());
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (int i : pts) cov += (s1[i].head<2>() - mean2) * (s1[i].head<2>() - mean2).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
    Eigen::Vector2d e1 = es.eigenvectors().col(1);
    const Eigen::Vector2d e2(-e1.y(), e1.x());
    double a0 = 1e300, a1 = -1e300, b0 = 1e300, b1 = -1e300;
    for (int i : pts) {
      const Eigen::Vector2d r = s1[i].head<2>() - mean2;
      a0 = std::min(a0, r.dot(e1));
      a1 = std::max(a1, r.dot(e1));
      b0 = std::min(b0, r.dot(e2));
      b1 = std::max(b1, r.dot(e2));
    }
    CloudDefect df;
    df.length = a1 - a0 + cell;  // + one sample: extents of sampled points under-read by ≈ a cell
    df.width = b1 - b0 + cell;
    double ang = std::atan2(e1.y(), e1.x());
    if (ang < 0) ang += M_PI;
    if (ang >= M_PI) ang -= M_PI;
    df.orientation = ang;

    // E6: the smoothed surface's extreme carries the residual smoothing noise and the max-of-N
    // bias; refit a quadric to the raw Δz around it and take its vertex.
    double depth = best;
    if (o.refine_peak) {
      const double r_peak = std::clamp(0.2 * df.width, std::max(2.5 * d.spacing, 1.0e-3), 10.0e-3);
      Poly2 q;
      q.order = 2;
      q.cx = s1[extreme].x();
      q.cy = s1[extreme].y();
      q.scale = r_peak;
      std::vector<double> qx, qy, qz, qw;
      img.ForEachInRadius(s1, q.cx, q.cy, r_peak, [&](int j, double dx, double dy) {
        const double t = 1.0 - (dx * dx + dy * dy) / (r_peak * r_peak);
        qx.push_back(s1[j].x());
        qy.push_back(s1[j].y());
        qz.push_back(ideal.Eval(s1[j].x(), s1[j].y()) - rh[j]);
        qw.push_back(t * t);
      });
      if (qx.size() >= 12 && q.Fit(qx, qy, qz, qw)) {
        const Eigen::VectorXd& c = q.c;  // [1, u, v, u², uv, v²]
        Eigen::Matrix2d H;
        H << 2 * c[3], c[4], c[4], 2 * c[5];
        double value = c[0];
        const Eigen::Vector2d uv = H.fullPivLu().solve(Eigen::Vector2d(-c[1], -c[2]));
        const bool extremum = best > 0 ? (H.determinant() > 0 && H(0, 0) < 0) : (H.determinant() > 0 && H(0, 0) > 0);
        if (extremum && uv.allFinite() && uv.norm() <= 0.5) value = q.Eval(q.cx + uv.x() * r_peak, q.cy + uv.y() * r_peak);
        if ((value > 0) == (best > 0) && std::abs(value) >= 0.5 * std::abs(best) &&
            std::abs(value) <= 2.0 * std::abs(best))
          depth = value;
      }
    }
    // E6, whole-defect profile (profile_fit.h): a bowl fitted to the raw Δz of every point
    // within 1.6 half-extents of the box. Accepted when it is a bowl of the same sign, centred
    // inside the box, of a size like the box's; it then replaces the peak-quadric value.
    if (o.fit_profile && df.length < o.scratch_min_aspect * df.width) {
      const double ha = 0.5 * df.length, hb = 0.5 * df.width;
      constexpr double kReach = 1.6;
      // The samples are binned (mean u, v, Δz per square bin, weight = its point count) to at
      // most ≈ kMaxBins bins: a bin much smaller than the bowl loses nothing of the fit, and a
      // 100 mm dent in a scanning cloud (≈ 80 000 points) then costs what a small one does.
      constexpr double kMaxBins = 600;
      const double reach = kReach * std::max(ha, hb);
      const double bin = std::max(cell, std::sqrt(M_PI * kReach * kReach * ha * hb / kMaxBins));
      const int nb = static_cast<int>(std::ceil(reach / bin));
      const int side = 2 * nb + 1;
      std::vector<double> su(side * side, 0.0), sv(side * side, 0.0), sz(side * side, 0.0), sw(side * side, 0.0);
      img.ForEachInRadius(s1, mean2.x(), mean2.y(), reach, [&](int j, double dx, double dy) {
        const double pu = dx * e1.x() + dy * e1.y(), pv = dx * e2.x() + dy * e2.y();
        if ((pu * pu) / (ha * ha) + (pv * pv) / (hb * hb) > kReach * kReach || !d.valid[j]) return;
        const int bx = std::clamp(static_cast<int>(std::floor(pu / bin + 0.5)) + nb, 0, side - 1);
        const int by = std::clamp(static_cast<int>(std::floor(pv / bin + 0.5)) + nb, 0, side - 1);
        const int k = by * side + bx;
        su[k] += pu;
        sv[k] += pv;
        sz[k] += ideal.Eval(s1[j].x(), s1[j].y()) - rh[j];
        sw[k] += 1;
      });
      std::vector<double> bu, bv, bz, bw;
      for (int k = 0; k < side * side; ++k) {
        if (sw[k] == 0) continue;
        bu.push_back(su[k] / sw[k]);
        bv.push_back(sv[k] / sw[k]);
        bz.push_back(sz[k] / sw[k]);
        bw.push_back(sw[k]);
      }
      const Eigen::Vector2d ex = s1[extreme].head<2>() - mean2;
      const BowlFit bf = FitBowl(bu, bv, bz, bw, depth, ex.dot(e1), ex.dot(e2), 1.1 * ha + cell, 1.1 * hb + cell);
      if (bf.ok && (bf.depth > 0) == (best > 0) && std::abs(bf.depth) >= 0.5 * std::abs(best) &&
          std::abs(bf.depth) <= 2.0 * std::abs(best) && std::abs(bf.u0) <= ha && std::abs(bf.v0) <= hb &&
          bf.half_u >= 0.15 * ha && bf.half_u <= 1.5 * ha + cell && bf.half_v >= 0.15 * hb &&
          bf.half_v <= 1.5 * hb + cell)
        depth = bf.depth;
    }
    df.depth = depth;
    df.point_count = static_cast<int>(pts.size());
    df.score = std::abs(depth) / sigma_s;
    df.found_by_region_growing = by_rg;
    df.found_by_residual = by_res;
    if (df.length >= o.scratch_min_aspect * df.width)
      df.type = CloudDefectType::kScratch;
    else
      df.type = depth > 0 ? CloudDefectType::kDent : CloudDefectType::kProtrusion;
    // E7: a doubler / repair patch is a plateau — most of its area stands at full height with
    // steep edges — while an impact's profile is rounded (a spherical cap has 30 % of its area
    // above 0.7 of its depth, a Gaussian or cosine profile less).
    if (o.detect_plateaus && df.type == CloudDefectType::kProtrusion && std::min(df.length, df.width) >= o.plateau_min_size) {
      int high = 0;
      for (int i : pts) high += std::abs(ideal.Eval(s1[i].x(), s1[i].y()) - h[i]) >= 0.7 * std::abs(best);
      if (high >= o.plateau_fraction * static_cast<double>(pts.size())) df.type = CloudDefectType::kFeature;
    }
    df.direction_S = (R_SQ1 * Eigen::Vector3d(e1.x(), e1.y(), 0)).normalized();
    if (df.direction_S.dot(d.R_SQ.col(0)) < 0) df.direction_S = -df.direction_S;  // sign convention
    df.direction_A = X_AS.linear() * df.direction_S;
    df.centre_S = R_SQ1 * mean3 + d.t_SQ;
    df.centre_A = X_AS * df.centre_S;
    df.deepest_S = R_SQ1 * s1[extreme] + d.t_SQ;
    df.deepest_A = X_AS * df.deepest_S;
    for (const auto& p : hull) df.hull_Q.emplace_back(img.x0 + p.x * cell, img.y0 + p.y * cell);
    defects.push_back(std::move(df));
    defect_points.push_back(std::move(pts));
    centres_Q.push_back(mean2);
    t_c4 += Seconds(t4, Clock::now());
  }
  const auto t5 = Clock::now();
  if (o.detect_scratches) {
    ScratchContext sc;
    sc.s1 = &s1;
    sc.h = &h;
    sc.rh = &rh;
    sc.d = &d;
    sc.img = &img;
    sc.R_SQ1 = R_SQ1;
    sc.X_AS = X_AS;
    FindScratches(o, sc, &defects, &defect_points, &centres_Q);
  }
  if (o.detect_features) MarkFeatureRows(o, centres_Q, &defects);
  std::stable_sort(defects.begin(), defects.end(), [](const CloudDefect& a, const CloudDefect& b) {
    const bool fa = a.type == CloudDefectType::kFeature, fb = b.type == CloudDefectType::kFeature;
    if (fa != fb) return fb;
    return std::abs(a.depth) > std::abs(b.depth);
  });
  result->defects = std::move(defects);
  result->timings.c3_reconstruction = t_c3;
  result->timings.c4_extraction = t_c4 + Seconds(t5, Clock::now());
}

}  // namespace cloud_internal
}  // namespace preflight
