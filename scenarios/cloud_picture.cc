#include "scenarios/cloud_picture.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim/error.h"

namespace preflight {
namespace {

constexpr size_t kMinPoints = 10;
constexpr int kMinWidthPx = 64;
constexpr int kMaxWidthPx = 8192;
constexpr int kMaxAspect = 4;               // map height ≤ 4 × width (a cloud along a line)
constexpr int kMinMapHeightPx = 16;
constexpr double kMaxRangeM = 1.0;
constexpr int kMinDegree = 1, kMaxDegree = 6;
constexpr int kMaxThicknessPx = 20;
constexpr size_t kFitSubsetPoints = 20000;  // fit and σ use every k-th point: plenty for ≤ 28 terms
constexpr int kMaxFitPasses = 8;            // refit after rejecting > 3σ until the inliers settle:
constexpr double kSettledFraction = 1e-3;   // fewer than this fraction of the points changed side
constexpr double kRejectSigmas = 3.0;
constexpr double kMadToSigma = 1.4826;      // σ of a normal distribution from its MAD
constexpr double kMinSigmaM = 1e-6;         // noise-free synthetic clouds: do not reject everything
constexpr double kAutoRangeSigmas = 4.0;
constexpr double kMinAutoRangeM = 0.2e-3;
constexpr double kDenseSpacingPx = 1.25;    // below: a pixel's own points are enough
constexpr int kMaxFillRadiusPx = 24;
constexpr double kPinholePoints = 4.0;      // empty components up to 4 points' area are filled
constexpr double kMinPinholeAreaPx = 12.0;
constexpr double kGapQuantile = 0.95;

// Colours (RGB).
constexpr uint8_t kNoDataGrey = 72;
constexpr uint8_t kStripGrey = 32;

// ColorBrewer RdBu (11 classes), from −1 (inward, dark blue) to +1 (outward, dark red) through
// near-white: the usual diverging map for signed deviations; light at 0 so sound skin recedes.
constexpr uint8_t kRdBu[11][3] = {
    {5, 48, 97},    {33, 102, 172}, {67, 147, 195}, {146, 197, 222}, {209, 229, 240}, {247, 247, 247},
    {253, 219, 199}, {244, 165, 130}, {214, 96, 77},  {178, 24, 43},   {103, 0, 31}};

std::array<cv::Vec3b, 256> MakeLut() {  // RGB entries (the picture's Mat holds RGB)
  std::array<cv::Vec3b, 256> lut;
  for (int i = 0; i < 256; ++i) {
    const double t = i / 255.0 * 10.0;
    const int k = std::min(9, static_cast<int>(t));
    const double f = t - k;
    uint8_t c[3];
    for (int ch = 0; ch < 3; ++ch)
      c[ch] = static_cast<uint8_t>(std::lround(kRdBu[k][ch] * (1.0 - f) + kRdBu[k + 1][ch] * f));
    lut[i] = cv::Vec3b(c[0], c[1], c[2]);
  }
  return lut;
}

const std::array<cv::Vec3b, 256>& Lut() {
  static const std::array<cv::Vec3b, 256> k = MakeLut();
  return k;
}

cv::Vec3b ResidualColour(double residual, double range) {
  const double t = std::clamp(residual / range, -1.0, 1.0);
  return Lut()[static_cast<int>((t + 1.0) * 127.5 + 0.5)];
}

void CheckText(const std::string& text, const std::string& what) {
  for (size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 32 || c > 126) {
      char buf[96];
      std::snprintf(buf, sizeof buf, ": only printable ASCII can be drawn (byte 0x%02X at %zu)", c, i);
      throw InputError("CloudPicture: " + what + buf);
    }
  }
}

void Validate(const std::vector<CloudPictureMark>& marks, const CloudPictureOptions& o) {
  if (o.width_px < kMinWidthPx || o.width_px > kMaxWidthPx)
    throw InputError("CloudPictureOptions.width_px = " + std::to_string(o.width_px) + ": valid " +
                     std::to_string(kMinWidthPx) + ".." + std::to_string(kMaxWidthPx));
  if (!std::isfinite(o.residual_range_m) || o.residual_range_m < 0 || o.residual_range_m > kMaxRangeM) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", o.residual_range_m);
    throw InputError(std::string("CloudPictureOptions.residual_range_m = ") + buf +
                     ": valid 0 (automatic) or (0, 1] metres");
  }
  if (o.fit_degree < kMinDegree || o.fit_degree > kMaxDegree)
    throw InputError("CloudPictureOptions.fit_degree = " + std::to_string(o.fit_degree) + ": valid " +
                     std::to_string(kMinDegree) + ".." + std::to_string(kMaxDegree));
  CheckText(o.title, "CloudPictureOptions.title");
  for (size_t m = 0; m < marks.size(); ++m) {
    const std::string name = "marks[" + std::to_string(m) + "]";
    const CloudPictureMark& mark = marks[m];
    if (mark.outline_S.size() < 2)
      throw InputError("CloudPicture: " + name + ".outline_S has " + std::to_string(mark.outline_S.size()) +
                       " points: valid ≥ 2");
    for (size_t i = 0; i < mark.outline_S.size(); ++i)
      if (!mark.outline_S[i].allFinite())
        throw InputError("CloudPicture: " + name + ".outline_S[" + std::to_string(i) + "] is not finite");
    if (mark.thickness_px < 1 || mark.thickness_px > kMaxThicknessPx)
      throw InputError("CloudPicture: " + name + ".thickness_px = " + std::to_string(mark.thickness_px) +
                       ": valid 1.." + std::to_string(kMaxThicknessPx));
    CheckText(mark.label, name + ".label");
  }
}

// Robust σ of values (destroys their order).
double MadSigma(std::vector<float>* v) {
  if (v->empty()) return 0.0;
  const size_t mid = v->size() / 2;
  std::nth_element(v->begin(), v->begin() + mid, v->end());
  const float median = (*v)[mid];
  for (float& x : *v) x = std::fabs(x - median);
  std::nth_element(v->begin(), v->begin() + mid, v->end());
  return kMadToSigma * (*v)[mid];
}

// h(x, y) = Σ c_ij u^i v^j, i + j ≤ degree, u, v = x, y scaled to about [−1, 1].
class SurfacePoly {
 public:
  SurfacePoly(int degree, double cx, double cy, double sx, double sy)
      : degree_(degree), cx_(cx), cy_(cy), sx_(sx), sy_(sy) {}

  // Horner in v for each power of u, then in u.
  double Eval(double x, double y) const {
    const double u = (x - cx_) * sx_, v = (y - cy_) * sy_;
    double h = 0;
    for (int i = degree_; i >= 0; --i) {
      double p = 0;
      for (int j = degree_ - i; j >= 0; --j) p = p * v + c_[i][j];
      h = h * u + p;
    }
    return h;
  }

  // Least squares over the points with keep[i]; false when too few or singular. The normal
  // matrix entries are moments Σ u^i v^j (i + j ≤ 2·degree): 45 sums a point for degree 4
  // instead of the 120 products of the monomials.
  bool Fit(const std::vector<Eigen::Vector3d>& q, const std::vector<char>& keep) {
    const int d = degree_, d2 = 2 * degree_;
    double mom[2 * kMaxDegree + 1][2 * kMaxDegree + 1] = {}, zmom[kMaxDegree + 1][kMaxDegree + 1] = {};
    double up[2 * kMaxDegree + 1], vp[2 * kMaxDegree + 1];
    size_t used = 0;
    for (size_t k = 0; k < q.size(); ++k) {
      if (!keep[k]) continue;
      const double u = (q[k].x() - cx_) * sx_, v = (q[k].y() - cy_) * sy_, z = q[k].z();
      up[0] = vp[0] = 1.0;
      for (int e = 1; e <= d2; ++e) {
        up[e] = up[e - 1] * u;
        vp[e] = vp[e - 1] * v;
      }
      for (int i = 0; i <= d2; ++i)
        for (int j = 0; j <= d2 - i; ++j) mom[i][j] += up[i] * vp[j];
      for (int i = 0; i <= d; ++i)
        for (int j = 0; j <= d - i; ++j) zmom[i][j] += z * up[i] * vp[j];
      ++used;
    }
    const int terms = (d + 1) * (d + 2) / 2;
    if (used < static_cast<size_t>(terms)) return false;
    int ei[(kMaxDegree + 1) * (kMaxDegree + 2) / 2], ej[(kMaxDegree + 1) * (kMaxDegree + 2) / 2];
    int t = 0;
    for (int i = 0; i <= d; ++i)
      for (int j = 0; j <= d - i; ++j, ++t) {
        ei[t] = i;
        ej[t] = j;
      }
    Eigen::MatrixXd ata(terms, terms);
    Eigen::VectorXd atb(terms);
    for (int a = 0; a < terms; ++a) {
      atb[a] = zmom[ei[a]][ej[a]];
      for (int b = 0; b < terms; ++b) ata(a, b) = mom[ei[a] + ei[b]][ej[a] + ej[b]];
    }
    // A tiny ridge keeps a cloud along a line (rank-deficient in v) solvable.
    ata.diagonal().array() += 1e-12 * ata.trace() / terms;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(ata);
    if (ldlt.info() != Eigen::Success) return false;
    const Eigen::VectorXd c = ldlt.solve(atb);
    if (!c.allFinite()) return false;
    for (int k = 0; k < terms; ++k) c_[ei[k]][ej[k]] = c[k];
    return true;
  }

 private:
  int degree_;
  double cx_, cy_, sx_, sy_;
  double c_[kMaxDegree + 1][kMaxDegree + 1] = {};
};

// Closed polyline, dashed: on/off segments along the arc length.
void DrawPolyline(cv::Mat& img, const std::vector<cv::Point2d>& pts, const cv::Scalar& colour, int thickness,
                  bool dashed, double dash_px) {
  constexpr int kShift = 4;  // sub-pixel precision of cv::line
  auto fix = [](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))),
                     static_cast<int>(std::lround(p.y * (1 << kShift))));
  };
  const size_t n = pts.size();
  const size_t segments = n == 2 ? 1 : n;  // two points: one segment, not there and back
  double phase = 0;                         // arc length into the current dash period
  const double on = dash_px, period = dash_px * 1.75;
  for (size_t s = 0; s < segments; ++s) {
    const cv::Point2d a = pts[s], b = pts[(s + 1) % n];
    if (!dashed) {
      cv::line(img, fix(a), fix(b), colour, thickness, cv::LINE_AA, kShift);
      continue;
    }
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    double t = 0;
    while (t < len) {
      const double in_period = std::fmod(phase + t, period);
      const bool drawing = in_period < on;
      const double step = std::min(len - t, drawing ? on - in_period : period - in_period);
      if (drawing && step > 0) {
        const cv::Point2d p0 = a + (b - a) * (t / len), p1 = a + (b - a) * ((t + step) / len);
        cv::line(img, fix(p0), fix(p1), colour, thickness, cv::LINE_AA, kShift);
      }
      t += std::max(step, 1e-9);
    }
    phase = std::fmod(phase + len, period);
  }
}

// Text with a dark outline so it reads on any colour.
void DrawText(cv::Mat& img, const std::string& text, cv::Point org, double scale, const cv::Scalar& colour,
              int thickness) {
  cv::putText(img, text, org, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), thickness + 2, cv::LINE_AA);
  cv::putText(img, text, org, cv::FONT_HERSHEY_SIMPLEX, scale, colour, thickness, cv::LINE_AA);
}

std::string Fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

Eigen::Vector2d CloudPicture::PixelOf(const Eigen::Vector3d& p_S) const {
  const Eigen::Vector3d p_Q = X_SQ.inverse() * p_S;
  return Eigen::Vector2d((p_Q.x() - x_min_m) / pixel_m, map_top_px + (y_max_m - p_Q.y()) / pixel_m);
}

CloudPicture RenderCloudPicture(const std::vector<Eigen::Vector3f>& points_S, const std::vector<CloudPictureMark>& marks,
                                const CloudPictureOptions& options) {
  Validate(marks, options);

  // --- picture plane: centroid and least-squares plane (PCA) of the finite points ----------
  // The points are streamed (never copied): fresh pages cost more than the arithmetic here.
  size_t n = 0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points_S)
    if (p.allFinite()) {
      c += p.cast<double>();
      ++n;
    }
  if (n < kMinPoints)
    throw InputError("CloudPicture: points_S has " + std::to_string(n) + " finite points: need at least " +
                     std::to_string(kMinPoints));
  c /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points_S)
    if (p.allFinite()) {
      const Eigen::Vector3d d = p.cast<double>() - c;
      cov.noalias() += d * d.transpose();
    }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending eigenvalues
  Eigen::Vector3d z_Q = eig.eigenvectors().col(0).normalized();
  // Towards the scanner (the origin of S); a cloud around the origin falls back to −z_S.
  const Eigen::Vector3d to_scanner = c.norm() > 1e-9 ? Eigen::Vector3d(-c) : Eigen::Vector3d(0, 0, -1);
  if (z_Q.dot(to_scanner) < 0) z_Q = -z_Q;
  Eigen::Vector3d x_Q = Eigen::Vector3d::UnitX() - z_Q.x() * z_Q;
  if (x_Q.norm() < 1e-6) x_Q = Eigen::Vector3d::UnitY().cross(z_Q);  // looking along ±x_S
  x_Q.normalize();
  const Eigen::Vector3d y_Q = z_Q.cross(x_Q);
  Eigen::Isometry3d X_SQ = Eigen::Isometry3d::Identity();
  X_SQ.linear() << x_Q, y_Q, z_Q;
  X_SQ.translation() = c;
  const Eigen::Matrix3d R_QS = X_SQ.linear().transpose();
  auto to_Q = [&](const Eigen::Vector3f& p) -> Eigen::Vector3d { return R_QS * (p.cast<double>() - c); };

  // Extent on the plane, and the fit subset (every stride-th finite point).
  const size_t stride = (n + kFitSubsetPoints - 1) / kFitSubsetPoints;
  std::vector<Eigen::Vector3d> fit_pts;
  fit_pts.reserve(n / stride + 1);
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  size_t f = 0;
  for (const auto& p : points_S) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d q = to_Q(p);
    lo = lo.cwiseMin(q.head<2>());
    hi = hi.cwiseMax(q.head<2>());
    if (f++ % stride == 0) fit_pts.push_back(q);
  }
  const double ext_x = hi.x() - lo.x(), ext_y = hi.y() - lo.y();
  if (std::max(ext_x, ext_y) < 1e-9)
    throw InputError("CloudPicture: points_S has no extent on the picture plane (all points coincide)");

  // --- robust surface fit h(x_Q, y_Q) --------------------------------------------------------
  // Least squares, then refit without the points beyond 3σ (σ = MAD-σ of the inliers) until
  // the inlier set settles: dents, doublers and rivet heads drop out, the skin's shape stays.
  int degree = options.fit_degree;
  while (degree > kMinDegree && static_cast<size_t>((degree + 1) * (degree + 2) / 2) * 3 > fit_pts.size()) --degree;
  SurfacePoly poly(degree, 0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), 2.0 / std::max(ext_x, 1e-9),
                   2.0 / std::max(ext_y, 1e-9));
  std::vector<char> keep(fit_pts.size(), 1);
  std::vector<float> r(fit_pts.size()), work;
  work.reserve(fit_pts.size());
  bool fitted = false;
  for (int pass = 0; pass < kMaxFitPasses; ++pass) {
    if (!poly.Fit(fit_pts, keep)) break;
    fitted = true;
    work.clear();
    for (size_t i = 0; i < fit_pts.size(); ++i) {
      r[i] = static_cast<float>(fit_pts[i].z() - poly.Eval(fit_pts[i].x(), fit_pts[i].y()));
      if (keep[i]) work.push_back(r[i]);
    }
    const double limit = kRejectSigmas * std::max(kMinSigmaM, MadSigma(&work));
    size_t changed = 0;
    for (size_t i = 0; i < fit_pts.size(); ++i) {
      const char k = std::fabs(r[i]) <= limit;
      changed += k != keep[i];
      keep[i] = k;
    }
    if (changed <= kSettledFraction * fit_pts.size()) break;
  }
  if (!fitted) {  // only for degenerate subsets (the ridge makes this rare): the plane z_Q = 0
    poly = SurfacePoly(kMinDegree, 0, 0, 1, 1);  // zero coefficients
    degree = 0;
  }
  for (size_t i = 0; i < fit_pts.size(); ++i)
    r[i] = static_cast<float>(fit_pts[i].z() - poly.Eval(fit_pts[i].x(), fit_pts[i].y()));
  // Noise σ: MAD-σ of the subset's residuals, then again over those within 3 of those σ
  // (large defects covering a tenth of the patch would otherwise inflate it by ~20 %).
  work.assign(r.begin(), r.end());
  const double sigma0 = MadSigma(&work);
  work.clear();
  for (float x : r)
    if (std::fabs(x) <= kRejectSigmas * sigma0) work.push_back(x);
  const double sigma = work.size() >= kMinPoints ? MadSigma(&work) : sigma0;
  const double range =
      options.residual_range_m > 0 ? options.residual_range_m : std::max(kMinAutoRangeM, kAutoRangeSigmas * sigma);

  // --- layout ------------------------------------------------------------------------------
  const int W = options.width_px;
  double pix = ext_x / W;
  int H = pix > 0 ? static_cast<int>(std::ceil(ext_y / pix - 1e-9)) : kMaxAspect * W;
  if (H > kMaxAspect * W) {
    H = kMaxAspect * W;
    pix = ext_y / H;
  }
  H = std::max(H, kMinMapHeightPx);
  const double ui = std::clamp(W / 640.0, 0.6, 3.0);  // text and legend scale
  const int title_h = options.title.empty() ? 0 : static_cast<int>(std::lround(30 * ui));
  const int legend_h = options.legend ? static_cast<int>(std::lround(46 * ui)) : 0;

  CloudPicture pic;
  pic.width_px = W;
  pic.map_top_px = title_h;
  pic.map_height_px = H;
  pic.height_px = title_h + H + legend_h;
  pic.X_SQ = X_SQ;
  pic.pixel_m = pix;
  pic.x_min_m = lo.x();
  pic.y_max_m = hi.y();
  pic.residual_range_m = range;
  pic.residual_sigma_m = sigma;
  pic.points = n;

  // --- bin the residuals: (sum, count) per pixel, interleaved ------------------------------
  const size_t npix = static_cast<size_t>(W) * H;
  std::vector<float> acc(2 * npix, 0.0f);
  for (const auto& p : points_S) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3d q = to_Q(p);
    const int u = std::clamp(static_cast<int>(std::floor((q.x() - lo.x()) / pix)), 0, W - 1);
    const int v = std::clamp(static_cast<int>(std::floor((hi.y() - q.y()) / pix)), 0, H - 1);
    float* a = &acc[2 * (static_cast<size_t>(v) * W + u)];
    a[0] += static_cast<float>(q.z() - poly.Eval(q.x(), q.y()));
    a[1] += 1.0f;
  }
  cv::Mat1b occupied(H, W);
  for (int v = 0; v < H; ++v) {
    const float* a = &acc[2 * static_cast<size_t>(v) * W];
    uchar* o = occupied[v];
    for (int u = 0; u < W; ++u) o[u] = a[2 * u + 1] > 0 ? 255 : 0;
  }

  // Mean point spacing in pixels: footprint area (occupied coarse cells, at a cell size where
  // cells hold several points on average) over the point count.
  double area_px = 0;
  std::vector<char> hit;
  int hit_shift = 1, hit_cw = 1;
  for (int shift = 1;; ++shift) {
    const int cell = 1 << shift;
    const int cw = (W + cell - 1) / cell, ch = (H + cell - 1) / cell;
    hit.assign(static_cast<size_t>(cw) * ch, 0);
    size_t n_hit = 0;
    for (int v = 0; v < H; ++v) {
      const uchar* row = occupied[v];
      char* hrow = &hit[static_cast<size_t>(v >> shift) * cw];
      for (int u = 0; u < W; ++u)
        if (row[u] && !hrow[u >> shift]) {
          hrow[u >> shift] = 1;
          ++n_hit;
        }
    }
    area_px = static_cast<double>(n_hit) * cell * cell;
    hit_shift = shift;
    hit_cw = cw;
    if (static_cast<double>(n) >= 4.0 * n_hit || cell >= 64) break;
  }
  const double spacing = std::sqrt(area_px / static_cast<double>(n));
  pic.point_spacing_px = spacing;
  // Widest lattice gaps: the 95th percentile of the distance to the nearest point over the
  // footprint cells. It exceeds spacing/√2 when the sampling is uneven (frames of a sweep
  // stacked into lines); the few hole-border cells stay beyond the 95th percentile.
  double gap_px = 0;
  {
    cv::Mat1f dist;
    cv::distanceTransform(occupied == 0, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    constexpr int kBinsPerPx = 4, kBins = 64 * kBinsPerPx;
    std::vector<size_t> histo(kBins + 1, 0);
    size_t total = 0;
    for (int v = 0; v < H; ++v) {
      const char* hrow = &hit[static_cast<size_t>(v >> hit_shift) * hit_cw];
      const float* drow = dist[v];
      for (int u = 0; u < W; ++u)
        if (hrow[u >> hit_shift]) {
          ++histo[std::min(kBins, static_cast<int>(drow[u] * kBinsPerPx))];
          ++total;
        }
    }
    size_t acc_count = 0;
    for (int b = 0; b <= kBins; ++b) {
      acc_count += histo[b];
      if (acc_count >= kGapQuantile * total) {
        gap_px = (b + 1.0) / kBinsPerPx;
        break;
      }
    }
  }

  // Display mask: the occupied pixels closed with a disk that bridges the gaps of the point
  // lattice but not real holes (triangulation shadows, the cloud's border). A disk of radius
  // r covers a square lattice of pitch s when r ≥ s/√2.
  const int fill_r =
      std::clamp(static_cast<int>(std::ceil(std::max(spacing / std::sqrt(2.0), gap_px))), 2, kMaxFillRadiusPx);
  cv::Mat1b disk(2 * fill_r + 1, 2 * fill_r + 1, uchar(0));
  for (int dy = -fill_r; dy <= fill_r; ++dy)
    for (int dx = -fill_r; dx <= fill_r; ++dx)
      if (dx * dx + dy * dy <= (fill_r + 0.5) * (fill_r + 0.5)) disk(dy + fill_r, dx + fill_r) = 1;
  cv::Mat1b mask;  // binary morphology is exact, so thread splits cannot change it
  cv::morphologyEx(occupied, mask, cv::MORPH_CLOSE, disk, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
                   cv::morphologyDefaultBorderValue());
  // Overlapping frames make an irregular lattice whose widest gaps the closing may miss: fill
  // the empty components smaller than a few points' area too (pinholes); real holes are larger.
  {
    cv::Mat1b empty = mask == 0;
    cv::Mat1i labels;
    cv::Mat stats, centroids;
    const int n_labels = cv::connectedComponentsWithStats(empty, labels, stats, centroids, 4, CV_32S);
    const double s_eff = std::max(spacing, std::sqrt(2.0) * gap_px);
    const double max_area = std::max(kMinPinholeAreaPx, kPinholePoints * s_eff * s_eff);
    std::vector<char> small(n_labels, 0);
    bool any = false;
    for (int l = 1; l < n_labels; ++l) any |= small[l] = stats.at<int>(l, cv::CC_STAT_AREA) <= max_area;
    if (any)
      for (int v = 0; v < H; ++v) {
        const int* lrow = labels[v];
        uchar* mrow = mask[v];
        for (int u = 0; u < W; ++u)
          if (lrow[u] > 0 && small[lrow[u]]) mrow[u] = 255;
      }
  }

  // Normalized convolution: Gaussian-weighted residual sums over weighted counts, separable,
  // single-threaded, zero outside the map. Sparse clouds use it everywhere (σ = half a point
  // spacing, so the lattice does not show); dense ones only to fill their gaps.
  const bool dense = spacing <= kDenseSpacingPx;
  const double ksigma = dense ? 0.5 * fill_r + 0.5 : std::max(0.7 * spacing, 0.6);
  const int krad = std::max(fill_r + 1, static_cast<int>(std::ceil(2.5 * ksigma)));
  std::vector<float> w(2 * krad + 1);
  for (int k = -krad; k <= krad; ++k) w[k + krad] = static_cast<float>(std::exp(-0.5 * k * k / (ksigma * ksigma)));
  pic.rgb.assign(static_cast<size_t>(W) * pic.height_px * 3, kStripGrey);
  cv::Mat3b img(pic.height_px, W, reinterpret_cast<cv::Vec3b*>(pic.rgb.data()));  // RGB, shares pic.rgb
  cv::Mat3b map = img(cv::Rect(0, title_h, W, H));
  const cv::Vec3b no_data(kNoDataGrey, kNoDataGrey, kNoDataGrey);
  // Horizontal pass in place, row by row (a dense cloud's occupied pixels get their own mean
  // first; they are final).
  std::vector<float> row_in(2 * static_cast<size_t>(W));
  for (int v = 0; v < H; ++v) {
    float* a = &acc[2 * static_cast<size_t>(v) * W];
    std::copy(a, a + 2 * W, row_in.begin());
    std::fill(a, a + 2 * W, 0.0f);
    cv::Vec3b* out = map[v];
    for (int u = 0; u < W; ++u) {
      const float s_u = row_in[2 * u], c_u = row_in[2 * u + 1];
      if (c_u == 0) continue;  // scatter each occupied pixel into its row neighbours
      if (dense) out[u] = ResidualColour(s_u / c_u, range);
      const int k0 = std::max(-krad, -u), k1 = std::min(krad, W - 1 - u);
      for (int k = k0; k <= k1; ++k) {
        a[2 * (u + k)] += w[k + krad] * s_u;
        a[2 * (u + k) + 1] += w[k + krad] * c_u;
      }
    }
  }
  const std::vector<float>& hpass = acc;
  std::vector<float> vrow(2 * static_cast<size_t>(W));  // vertical pass, one output row at a time
  for (int v = 0; v < H; ++v) {
    std::fill(vrow.begin(), vrow.end(), 0.0f);
    const int k0 = std::max(-krad, -v), k1 = std::min(krad, H - 1 - v);
    for (int k = k0; k <= k1; ++k) {
      const float wk = w[k + krad];
      const float* h = &hpass[2 * static_cast<size_t>(v + k) * W];
      for (int i = 0; i < 2 * W; ++i) vrow[i] += wk * h[i];
    }
    const uchar* mrow = mask[v];
    const uchar* orow = occupied[v];
    cv::Vec3b* out = map[v];
    for (int u = 0; u < W; ++u) {
      if (dense && orow[u])
        continue;  // coloured above
      if (mrow[u] && vrow[2 * u + 1] > 1e-6f)
        out[u] = ResidualColour(vrow[2 * u] / vrow[2 * u + 1], range);
      else
        out[u] = no_data;
    }
  }

  // --- marks ---------------------------------------------------------------------------
  const double text_scale = 0.45 * ui;
  const int text_thick = std::max(1, static_cast<int>(std::lround(ui)));
  for (const CloudPictureMark& mark : marks) {
    std::vector<cv::Point2d> pts;
    for (const auto& o : mark.outline_S) {
      const Eigen::Vector2d px = pic.PixelOf(o);
      pts.emplace_back(px.x() - 0.5, px.y() - title_h - 0.5);  // cv::line works on pixel centres
    }
    const cv::Scalar colour(mark.rgb[0], mark.rgb[1], mark.rgb[2]);
    const double dash = std::max(6.0, 4.0 * mark.thickness_px) * ui;
    DrawPolyline(map, pts, cv::Scalar(0, 0, 0), mark.thickness_px + 2, mark.dashed, dash);
    DrawPolyline(map, pts, colour, mark.thickness_px, mark.dashed, dash);
    if (!mark.label.empty()) {
      int base = 0;
      const cv::Size ts = cv::getTextSize(mark.label, cv::FONT_HERSHEY_SIMPLEX, text_scale, text_thick, &base);
      const int margin = 2 + text_thick;
      int x = static_cast<int>(std::lround(pts[0].x + 5 * ui));
      int y = static_cast<int>(std::lround(pts[0].y - 5 * ui));
      x = std::clamp(x, margin, std::max(margin, W - ts.width - margin));
      y = std::clamp(y, ts.height + margin, std::max(ts.height + margin, H - base - margin));
      DrawText(map, mark.label, cv::Point(x, y), text_scale, colour, text_thick);
    }
  }

  // --- title and legend --------------------------------------------------------------------
  const cv::Scalar white(235, 235, 235);
  const double s = 0.4 * ui;  // legend text
  int base = 0;
  auto width_of = [&](const std::string& t) {
    return cv::getTextSize(t, cv::FONT_HERSHEY_SIMPLEX, s, text_thick, &base).width;
  };
  if (title_h > 0) {
    const double ts = 0.55 * ui;
    const cv::Size sz = cv::getTextSize(options.title, cv::FONT_HERSHEY_SIMPLEX, ts, text_thick, &base);
    DrawText(img, options.title, cv::Point(static_cast<int>(8 * ui), (title_h + sz.height) / 2), ts, white,
             text_thick);
  }
  if (legend_h > 0) {
    const int top = title_h + H;
    const int gap = static_cast<int>(std::lround(6 * ui));
    const int bar_h = static_cast<int>(std::lround(10 * ui));
    const int bar_y = top + static_cast<int>(std::lround(8 * ui));
    const int text_y = bar_y + bar_h + static_cast<int>(std::lround(15 * ui));
    // "in [colour bar] out", the bar's ends and centre labelled in mm below it.
    int x = static_cast<int>(std::lround(10 * ui));
    DrawText(img, "in", cv::Point(x, bar_y + bar_h), s, white, text_thick);
    x += width_of("in") + gap;
    const int bar_x = x, bar_w = std::max(64, W / 4);
    for (int u = 0; u < bar_w; ++u) {
      const cv::Vec3b col = ResidualColour((2.0 * (u + 0.5) / bar_w - 1.0) * range, range);
      cv::line(img, cv::Point(bar_x + u, bar_y), cv::Point(bar_x + u, bar_y + bar_h - 1),
               cv::Scalar(col[0], col[1], col[2]));
    }
    cv::rectangle(img, cv::Rect(bar_x - 1, bar_y - 1, bar_w + 2, bar_h + 2), cv::Scalar(0, 0, 0), 1);
    x = bar_x + bar_w + gap;
    DrawText(img, "out", cv::Point(x, bar_y + bar_h), s, white, text_thick);
    const int legend_right = x + width_of("out");
    const double r_mm = range * 1e3;
    const char* fmt = r_mm < 0.095 ? "%+.3f" : "%+.2f";
    const std::string lo_txt = Fmt(fmt, -r_mm), hi_txt = Fmt(fmt, r_mm) + " mm";
    DrawText(img, lo_txt, cv::Point(bar_x - width_of(lo_txt) / 2, text_y), s, white, text_thick);
    DrawText(img, "0", cv::Point(bar_x + bar_w / 2 - width_of("0") / 2, text_y), s, white, text_thick);
    DrawText(img, hi_txt, cv::Point(bar_x + bar_w - width_of(Fmt(fmt, r_mm)) / 2, text_y), s, white, text_thick);

    // Scale bar: 50 mm unless that is not within [20 px, a quarter of the width].
    const double kLengthsMm[] = {50, 100, 20, 200, 10, 500, 5, 1000, 2, 1};
    double len_mm = 0;
    for (double l : kLengthsMm) {
      const double px = l * 1e-3 / pix;
      if (px <= 0.25 * W && px >= 20) {
        len_mm = l;
        break;
      }
    }
    const int sx = std::max(legend_right, bar_x + bar_w + width_of(" mm") + width_of(Fmt(fmt, r_mm)) / 2) +
                   static_cast<int>(std::lround(24 * ui));
    int scale_right = sx;
    if (len_mm > 0) {
      const int len_px = static_cast<int>(std::lround(len_mm * 1e-3 / pix));
      const int sy = bar_y + bar_h / 2;
      const int tick = static_cast<int>(std::lround(4 * ui));
      const int t = std::max(1, static_cast<int>(std::lround(2 * ui)));
      for (const auto& [colour, th] : {std::pair<cv::Scalar, int>{cv::Scalar(0, 0, 0), t + 2}, {white, t}}) {
        cv::line(img, cv::Point(sx, sy), cv::Point(sx + len_px, sy), colour, th);
        cv::line(img, cv::Point(sx, sy - tick), cv::Point(sx, sy + tick), colour, th);
        cv::line(img, cv::Point(sx + len_px, sy - tick), cv::Point(sx + len_px, sy + tick), colour, th);
      }
      const std::string txt = Fmt("%.0f mm", len_mm);
      DrawText(img, txt, cv::Point(sx + len_px / 2 - width_of(txt) / 2, text_y), s, white, text_thick);
      scale_right = sx + len_px;
    }
    // Right: what the reader needs to judge the map (noise, sampling), when it fits.
    const std::string info1 = Fmt("sigma %.3f mm", sigma * 1e3) + Fmt("  fit deg %.0f", degree);
    const std::string info2 = std::to_string(n) + Fmt(" pts  %.2f mm/px", pix * 1e3);
    const int rx = W - static_cast<int>(std::lround(10 * ui)) - std::max(width_of(info1), width_of(info2));
    if (rx > scale_right + static_cast<int>(std::lround(16 * ui))) {
      DrawText(img, info1, cv::Point(rx, bar_y + bar_h), s, white, text_thick);
      DrawText(img, info2, cv::Point(rx, text_y), s, white, text_thick);
    }
  }
  return pic;
}

std::string CloudPicturePng(const CloudPicture& picture) {
  const size_t expected = static_cast<size_t>(std::max(0, picture.width_px)) * std::max(0, picture.height_px) * 3;
  if (picture.width_px <= 0 || picture.height_px <= 0 || picture.rgb.size() != expected)
    throw InputError("CloudPicturePng: rgb holds " + std::to_string(picture.rgb.size()) + " bytes, expected " +
                     std::to_string(expected) + " (width_px · height_px · 3)");
  std::vector<uchar> buf;
  try {
    const cv::Mat rgb(picture.height_px, picture.width_px, CV_8UC3, const_cast<uint8_t*>(picture.rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    // OpenCV's default PNG settings are its fast ones (SUB filter, zlib level 1, RLE): a noisy
    // height map hardly compresses better with more effort.
    if (!cv::imencode(".png", bgr, buf))
      throw RuntimeFailure("CloudPicturePng: OpenCV could not encode the PNG");
  } catch (const cv::Exception& e) {
    throw RuntimeFailure(std::string("CloudPicturePng: OpenCV: ") + e.what());
  }
  return std::string(buf.begin(), buf.end());
}

std::string CloudHeightMapPng(const std::vector<Eigen::Vector3f>& points_S, const std::vector<CloudPictureMark>& marks,
                              const CloudPictureOptions& options) {
  Validate(marks, options);
  size_t n = 0;
  for (const Eigen::Vector3f& p : points_S) n += p.allFinite() ? 1 : 0;
  if (n >= kMinPoints) return CloudPicturePng(RenderCloudPicture(points_S, marks, options));
  // A scan that saw (almost) nothing (a close-up whose rig aimed off the skin, a target out of
  // range) still gets its picture: a dark panel that says so, instead of failing the run.
  CloudPicture pic;
  pic.width_px = options.width_px;
  pic.height_px = std::max(64, options.width_px / 4);
  cv::Mat img(pic.height_px, pic.width_px, CV_8UC3, cv::Scalar(72, 72, 72));
  if (!options.title.empty()) DrawText(img, options.title, cv::Point(8, 24), 0.55, cv::Scalar(255, 255, 255), 1);
  DrawText(img, "no height map: the cloud has " + std::to_string(n) + " finite points (at least " +
                    std::to_string(kMinPoints) + " needed)",
           cv::Point(8, pic.height_px / 2 + 8), 0.55, cv::Scalar(230, 230, 230), 1);
  pic.rgb.assign(img.data, img.data + img.total() * 3);
  return CloudPicturePng(pic);
}

}  // namespace preflight
