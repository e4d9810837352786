// Detection steps D1–D3 of the fuselage inspector (thesis §4.5.1): a grid backend (E5) and the
// thesis's PCL pipeline.
#include <pcl/features/normal_3d_omp.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/region_growing.h>
#include <pcl/surface/mls.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cstring>
#include <deque>
#include <numeric>

#include "inspect/cloud/cloud_internal.h"

namespace preflight {
namespace cloud_internal {
namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

/// §4.5.1.2 Eq. 4.2–4.3: PCA of the neighbourhood; normal = eigenvector of λ0 (towards +z_Q),
/// curvature σ = λ0 / (λ0 + λ1 + λ2). False when too few points.
bool PcaNormal(const Eigen::Matrix3d& sum_xx, const Eigen::Vector3d& sum_x, int count, Eigen::Vector3d* normal,
               float* curvature) {
  if (count < 3) return false;
  const Eigen::Vector3d mean = sum_x / count;
  const Eigen::Matrix3d cov = sum_xx / count - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(cov);
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
  const double total = ev.sum();
  if (!(total > 0)) return false;
  Eigen::Vector3d nrm = es.eigenvectors().col(0);
  if (nrm.z() < 0) nrm = -nrm;
  *normal = nrm.normalized();
  *curvature = static_cast<float>(ev(0) / total);
  return true;
}
}  // namespace

namespace {
// --- E5 D1/D2 kernels (issue 6 speed) -------------------------------------------------------
// The cloud is copied in grid (CSR) order into flat arrays, so a row of cells is one contiguous
// run of memory. A query's neighbours are visited row by row (ascending cell row), each row as
// one run of ascending sorted index: the sums below are accumulated in that fixed order, so a
// point's result depends only on its neighbour set, never on the thread count.
//
// Speed: the AVX2 kernels process 4 consecutive sorted queries (same cell row, so nearly the
// same neighbour runs) as the 4 lanes of one vector: each lane visits the union of the 4 runs
// of a row and masks out what is not its own (run bounds and radius test), so every lane adds
// exactly the terms of the scalar kernel, in the same order, with the same IEEE operations (no
// FMA: the target is "avx2" only) — byte-identical to the scalar path, which remains the
// fallback (other CPUs, groups straddling a cell row, the tail).
struct FlatCloud {
  const Grid2* g = nullptr;
  std::vector<double> x, y, z;  // raw point, CSR order
  std::vector<int> row;         // cell row of each sorted point
};

/// Sorted-index run [lo, hi) of the cells of row `cy` intersecting the disk (x, y, rad); false
/// when the row misses the disk.
inline bool RowRun(const Grid2& g, double x, double y, double rad, int cy, int* lo, int* hi) {
  const double ylo = g.y0 + cy * g.cell, yhi = ylo + g.cell;
  const double dy = y < ylo ? ylo - y : (y > yhi ? y - yhi : 0.0);
  const double span2 = rad * rad - dy * dy;
  if (span2 < 0) return false;
  const double span = std::sqrt(span2);
  const int cx0 = g.CellX(x - span), cx1 = g.CellX(x + span);
  *lo = g.start[cy * g.w + cx0];
  *hi = g.start[cy * g.w + cx1 + 1];
  return true;
}

/// D1 weighted moments of one query: Σ w u^a v^b (a + b ≤ 4), Σ w u^a v^b dz (a + b ≤ 2), Σ u,
/// Σ v and the neighbour count.
struct D1Sums {
  double m00 = 0, m10 = 0, m01 = 0, m20 = 0, m11 = 0, m02 = 0, m30 = 0, m21 = 0, m12 = 0, m03 = 0;
  double m40 = 0, m31 = 0, m22 = 0, m13 = 0, m04 = 0;
  double b0 = 0, b1 = 0, b2 = 0, b3 = 0, b4 = 0, b5 = 0;
  double su = 0, sv = 0;
  int count = 0;
};

/// D2 sums of one query (offsets from the query, smoothed z).
struct D2Sums {
  double sx = 0, sy = 0, szz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, s_zz = 0;
  int count = 0;
};

void D1Scalar(const FlatCloud& f, int i, double r, D1Sums* out) {
  const Grid2& g = *f.g;
  const double* px = f.x.data();
  const double* py = f.y.data();
  const double* pz = f.z.data();
  const double x = px[i], y = py[i], z = pz[i];
  const double r2 = r * r, inv_r = 1.0 / r;
  D1Sums s;
  const int cy0 = g.CellY(y - r), cy1 = g.CellY(y + r);
  for (int cy = cy0; cy <= cy1; ++cy) {
    int lo, hi;
    if (!RowRun(g, x, y, r, cy, &lo, &hi)) continue;
    for (int j = lo; j < hi; ++j) {
      const double dx = px[j] - x, dy = py[j] - y;
      const double d2 = dx * dx + dy * dy;
      if (d2 > r2) continue;
      const double u = dx * inv_r, v = dy * inv_r;
      const double q = 1.0 - d2 / r2;
      const double w = q * q;
      const double dz = pz[j] - z;
      const double wu = w * u, wv = w * v;
      const double wuu = wu * u, wuv = wu * v, wvv = wv * v;
      s.su += u;
      s.sv += v;
      ++s.count;
      s.m00 += w;
      s.m10 += wu;
      s.m01 += wv;
      s.m20 += wuu;
      s.m11 += wuv;
      s.m02 += wvv;
      s.m30 += wuu * u;
      s.m21 += wuu * v;
      s.m12 += wuv * v;
      s.m03 += wvv * v;
      s.m40 += wuu * u * u;
      s.m31 += wuu * u * v;
      s.m22 += wuu * v * v;
      s.m13 += wuv * v * v;
      s.m04 += wvv * v * v;
      s.b0 += w * dz;
      s.b1 += wu * dz;
      s.b2 += wv * dz;
      s.b3 += wuu * dz;
      s.b4 += wuv * dz;
      s.b5 += wvv * dz;
    }
  }
  *out = s;
}

void D2Scalar(const FlatCloud& f, const double* sz, int i, double rn, D2Sums* out) {
  const Grid2& g = *f.g;
  const double* px = f.x.data();
  const double* py = f.y.data();
  const double x = px[i], y = py[i], z = sz[i];
  const double rn2 = rn * rn;
  D2Sums s;
  const int cy0 = g.CellY(y - rn), cy1 = g.CellY(y + rn);
  for (int cy = cy0; cy <= cy1; ++cy) {
    int lo, hi;
    if (!RowRun(g, x, y, rn, cy, &lo, &hi)) continue;
    for (int j = lo; j < hi; ++j) {
      const double dx = px[j] - x, dy = py[j] - y;
      if (dx * dx + dy * dy > rn2) continue;
      const double dz = sz[j] - z;  // centred for conditioning
      s.sx += dx;
      s.sy += dy;
      s.szz += dz;
      s.sxx += dx * dx;
      s.sxy += dx * dy;
      s.sxz += dx * dz;
      s.syy += dy * dy;
      s.syz += dy * dz;
      s.s_zz += dz * dz;
      ++s.count;
    }
  }
  *out = s;
}

#if defined(__GNUC__) && defined(__x86_64__)
#define PREFLIGHT_CLOUD_AVX2 1
typedef double V4d __attribute__((vector_size(32)));
typedef long long V4i __attribute__((vector_size(32)));

/// The union over the 4 lanes of their runs in row `cy`; per-lane bounds in lo/hi (empty: 0, 0).
/// False when no lane has a run in that row.
__attribute__((target("avx2"))) inline bool LaneRuns(const Grid2& g, const double* x, const double* y, double rad,
                                                     const int* cy0, const int* cy1, int cy, V4i* lo, V4i* hi,
                                                     int* ulo, int* uhi) {
  bool any = false;
  *ulo = 0;
  *uhi = 0;
  for (int l = 0; l < 4; ++l) {
    int a = 0, b = 0;
    if (cy >= cy0[l] && cy <= cy1[l] && RowRun(g, x[l], y[l], rad, cy, &a, &b) && a < b) {
      if (!any || a < *ulo) *ulo = a;
      if (!any || b > *uhi) *uhi = b;
      any = true;
    } else {
      a = b = 0;
    }
    (*lo)[l] = a;
    (*hi)[l] = b;
  }
  return any;
}

/// D1Scalar for the 4 queries i0..i0+3 (lanes), byte-identical per lane.
__attribute__((target("avx2"))) void D1Avx2(const FlatCloud& f, int i0, double r, D1Sums* out) {
  const Grid2& g = *f.g;
  const double* px = f.x.data();
  const double* py = f.y.data();
  const double* pz = f.z.data();
  const double r2 = r * r, inv_r = 1.0 / r;
  double xs[4], ys[4];
  int cy0[4], cy1[4];
  V4d X, Y, Z;
  int CY0 = 1 << 30, CY1 = -1;
  for (int l = 0; l < 4; ++l) {
    xs[l] = X[l] = px[i0 + l];
    ys[l] = Y[l] = py[i0 + l];
    Z[l] = pz[i0 + l];
    cy0[l] = g.CellY(ys[l] - r);
    cy1[l] = g.CellY(ys[l] + r);
    CY0 = std::min(CY0, cy0[l]);
    CY1 = std::max(CY1, cy1[l]);
  }
  const V4d zero = {0, 0, 0, 0};
  V4d m00 = zero, m10 = zero, m01 = zero, m20 = zero, m11 = zero, m02 = zero, m30 = zero, m21 = zero, m12 = zero,
      m03 = zero, m40 = zero, m31 = zero, m22 = zero, m13 = zero, m04 = zero;
  V4d b0 = zero, b1 = zero, b2 = zero, b3 = zero, b4 = zero, b5 = zero, su = zero, sv = zero;
  V4i cnt = {0, 0, 0, 0};
  for (int cy = CY0; cy <= CY1; ++cy) {
    V4i lo, hi;
    int ulo, uhi;
    if (!LaneRuns(g, xs, ys, r, cy0, cy1, cy, &lo, &hi, &ulo, &uhi)) continue;
    for (int j = ulo; j < uhi; ++j) {
      const V4d dx = px[j] - X, dy = py[j] - Y;
      const V4d d2 = dx * dx + dy * dy;
      const V4i jv = {j, j, j, j};
      const V4i m = (d2 <= r2) & (jv >= lo) & (jv < hi);
      const V4d u = dx * inv_r, v = dy * inv_r;
      const V4d q = 1.0 - d2 / r2;
      const V4d w = (V4d)((V4i)(q * q) & m);
      const V4d dz = pz[j] - Z;
      const V4d wu = w * u, wv = w * v;
      const V4d wuu = wu * u, wuv = wu * v, wvv = wv * v;
      su += (V4d)((V4i)u & m);
      sv += (V4d)((V4i)v & m);
      cnt -= m;
      m00 += w;
      m10 += wu;
      m01 += wv;
      m20 += wuu;
      m11 += wuv;
      m02 += wvv;
      m30 += wuu * u;
      m21 += wuu * v;
      m12 += wuv * v;
      m03 += wvv * v;
      m40 += wuu * u * u;
      m31 += wuu * u * v;
      m22 += wuu * v * v;
      m13 += wuv * v * v;
      m04 += wvv * v * v;
      b0 += w * dz;
      b1 += wu * dz;
      b2 += wv * dz;
      b3 += wuu * dz;
      b4 += wuv * dz;
      b5 += wvv * dz;
    }
  }
  for (int l = 0; l < 4; ++l) {
    D1Sums& s = out[l];
    s.m00 = m00[l], s.m10 = m10[l], s.m01 = m01[l], s.m20 = m20[l], s.m11 = m11[l], s.m02 = m02[l];
    s.m30 = m30[l], s.m21 = m21[l], s.m12 = m12[l], s.m03 = m03[l];
    s.m40 = m40[l], s.m31 = m31[l], s.m22 = m22[l], s.m13 = m13[l], s.m04 = m04[l];
    s.b0 = b0[l], s.b1 = b1[l], s.b2 = b2[l], s.b3 = b3[l], s.b4 = b4[l], s.b5 = b5[l];
    s.su = su[l], s.sv = sv[l];
    s.count = static_cast<int>(cnt[l]);
  }
}

/// D2Scalar for the 4 queries i0..i0+3 (lanes), byte-identical per lane.
__attribute__((target("avx2"))) void D2Avx2(const FlatCloud& f, const double* sz, int i0, double rn, D2Sums* out) {
  const Grid2& g = *f.g;
  const double* px = f.x.data();
  const double* py = f.y.data();
  const double rn2 = rn * rn;
  double xs[4], ys[4];
  int cy0[4], cy1[4];
  V4d X, Y, Z;
  int CY0 = 1 << 30, CY1 = -1;
  for (int l = 0; l < 4; ++l) {
    xs[l] = X[l] = px[i0 + l];
    ys[l] = Y[l] = py[i0 + l];
    Z[l] = sz[i0 + l];
    cy0[l] = g.CellY(ys[l] - rn);
    cy1[l] = g.CellY(ys[l] + rn);
    CY0 = std::min(CY0, cy0[l]);
    CY1 = std::max(CY1, cy1[l]);
  }
  const V4d zero = {0, 0, 0, 0};
  V4d sx = zero, sy = zero, szz = zero, sxx = zero, sxy = zero, sxz = zero, syy = zero, syz = zero, s_zz = zero;
  V4i cnt = {0, 0, 0, 0};
  for (int cy = CY0; cy <= CY1; ++cy) {
    V4i lo, hi;
    int ulo, uhi;
    if (!LaneRuns(g, xs, ys, rn, cy0, cy1, cy, &lo, &hi, &ulo, &uhi)) continue;
    for (int j = ulo; j < uhi; ++j) {
      V4d dx = px[j] - X, dy = py[j] - Y;
      const V4i jv = {j, j, j, j};
      const V4i m = (dx * dx + dy * dy <= rn2) & (jv >= lo) & (jv < hi);
      dx = (V4d)((V4i)dx & m);
      dy = (V4d)((V4i)dy & m);
      const V4d dz = (V4d)((V4i)(sz[j] - Z) & m);
      sx += dx;
      sy += dy;
      szz += dz;
      sxx += dx * dx;
      sxy += dx * dy;
      sxz += dx * dz;
      syy += dy * dy;
      syz += dy * dz;
      s_zz += dz * dz;
      cnt -= m;
    }
  }
  for (int l = 0; l < 4; ++l) {
    D2Sums& s = out[l];
    s.sx = sx[l], s.sy = sy[l], s.szz = szz[l], s.sxx = sxx[l], s.sxy = sxy[l], s.sxz = sxz[l];
    s.syy = syy[l], s.syz = syz[l], s.s_zz = s_zz[l];
    s.count = static_cast<int>(cnt[l]);
  }
}

bool HaveAvx2() {
  static const bool have = __builtin_cpu_supports("avx2");
  return have;
}
#else
bool HaveAvx2() { return false; }
#endif

/// Runs kernel(i, out) for every sorted point: in groups of 4 same-row points through the
/// vector kernel when available, else (and for the rest) through the scalar one. Identical
/// results either way.
template <typename Sums, typename Scalar, typename Vector>
void ForEachQuery(const FlatCloud& f, int threads, bool vec, std::vector<Sums>* out, Scalar&& scalar, Vector&& vector) {
  const int n = static_cast<int>(f.x.size());
  const int groups = (n + 3) / 4;
  out->resize(n);
  ParallelFor(groups, threads, [&](int gi) {
    const int i0 = 4 * gi;
    if (vec && i0 + 3 < n && f.row[i0] == f.row[i0 + 3]) {
      vector(i0, &(*out)[i0]);
      return;
    }
    for (int i = i0; i < std::min(n, i0 + 4); ++i) scalar(i, &(*out)[i]);
  }, 500);
}
}  // namespace

void RunD1D2Grid(const CloudInspectorOptions& o, DetectionData* d, CloudStageTimings* t) {
  const int n = static_cast<int>(d->raw_Q.size());
  const auto t1 = Clock::now();
  const double r = o.mls_radius, rn = o.normal_radius;
  // Grid cell ≈ a third of the radius: a query visits ≈ 7 rows whose column span is clipped to
  // the disk, so ≈ 75 % of the visited points are neighbours (5×5 cells of r/2: 35 %).
  d->grid.Build(d->raw_Q, std::max(d->spacing, std::min(r, rn) / 3.0));
  const Grid2& g = d->grid;
  FlatCloud f;
  f.g = &g;
  f.x.resize(n);
  f.y.resize(n);
  f.z.resize(n);
  f.row.resize(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d& p = d->raw_Q[g.index[k]];
    f.x[k] = p.x();
    f.y[k] = p.y();
    f.z[k] = p.z();
    f.row[k] = g.CellY(p.y());
  }
  const bool vec = HaveAvx2();
  std::vector<double> sz(n);
  std::vector<uint8_t> valid_s(n, 1), border_s(n, 0);
  // D1 (§4.5.1.1): moving least squares with a 2nd-order polynomial. The cloud is a height field
  // over Q0 (slopes ≤ a few degrees on a scan patch), so the local reference plane of Levin's
  // MLS is taken as the Q0 plane and the polynomial z(x, y) is fitted around each point with the
  // weight θ(d) = (1 − d²/r²)² (compact, smooth, no exp; same role as e^(−d²/h²) in Eq. 4.1).
  // The point is projected to the polynomial: z ← f(0, 0). The normal equations are the
  // weighted moments Σ w u^a v^b (a + b ≤ 4) and Σ w u^a v^b dz (a + b ≤ 2).
  {
    std::vector<D1Sums> sums;
    ForEachQuery(
        f, o.num_threads, vec, &sums, [&](int i, D1Sums* s) { D1Scalar(f, i, r, s); },
        [&](int i0, D1Sums* s) {
#ifdef PREFLIGHT_CLOUD_AVX2
          D1Avx2(f, i0, r, s);
#endif
        });
    ParallelFor(n, o.num_threads, [&](int i) {
      const D1Sums& s = sums[i];
      const double z = f.z[i];
      if (s.count < o.min_neighbors) {
        valid_s[i] = 0;
        border_s[i] = 1;
        sz[i] = z;
        return;
      }
      border_s[i] = s.su * s.su + s.sv * s.sv > 0.0625 * s.count * s.count;
      // Monomials m = [1, u, v, u², uv, v²]; A = Σ w m mᵀ.
      Eigen::Matrix<double, 6, 6> A;
      A << s.m00, s.m10, s.m01, s.m20, s.m11, s.m02,  //
          s.m10, s.m20, s.m11, s.m30, s.m21, s.m12,   //
          s.m01, s.m11, s.m02, s.m21, s.m12, s.m03,   //
          s.m20, s.m30, s.m21, s.m40, s.m31, s.m22,   //
          s.m11, s.m21, s.m12, s.m31, s.m22, s.m13,   //
          s.m02, s.m12, s.m03, s.m22, s.m13, s.m04;
      const Eigen::Matrix<double, 6, 1> b =
          (Eigen::Matrix<double, 6, 1>() << s.b0, s.b1, s.b2, s.b3, s.b4, s.b5).finished();
      Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
      const Eigen::Matrix<double, 6, 1> c = ldlt.solve(b);
      if (ldlt.info() != Eigen::Success || !c.allFinite() || (A * c - b).norm() > 1e-6 * (b.norm() + 1e-12)) {
        valid_s[i] = 0;
        sz[i] = z;
        return;
      }
      sz[i] = z + c[0];
    });
  }
  const auto t2 = Clock::now();
  t->d1_smoothing = Seconds(t1, t2);

  // D2 (§4.5.1.2): PCA normals and curvature on the smoothed cloud (same sorted layout; the
  // neighbourhood is taken in (x, y) like D1: the cloud is a height field over Q0).
  std::vector<Eigen::Vector3d> nrm_s(n, Eigen::Vector3d::UnitZ());
  std::vector<float> curv_s(n, 1.0f);
  {
    std::vector<D2Sums> sums;
    ForEachQuery(
        f, o.num_threads, vec, &sums, [&](int i, D2Sums* s) { D2Scalar(f, sz.data(), i, rn, s); },
        [&](int i0, D2Sums* s) {
#ifdef PREFLIGHT_CLOUD_AVX2
          D2Avx2(f, sz.data(), i0, rn, s);
#endif
        });
    ParallelFor(n, o.num_threads, [&](int i) {
      const D2Sums& s = sums[i];
      Eigen::Matrix3d sum_xx;
      sum_xx << s.sxx, s.sxy, s.sxz, s.sxy, s.syy, s.syz, s.sxz, s.syz, s.s_zz;
      Eigen::Vector3d nv;
      float cv;
      if (s.count >= o.min_neighbors && PcaNormal(sum_xx, Eigen::Vector3d(s.sx, s.sy, s.szz), s.count, &nv, &cv)) {
        nrm_s[i] = nv;
        curv_s[i] = cv;
      } else {
        valid_s[i] = 0;
      }
    });
  }
  // Back to the input order.
  d->smooth_Q = d->raw_Q;
  d->valid.assign(n, 1);
  d->border.assign(n, 0);
  d->normal_Q.assign(n, Eigen::Vector3d::UnitZ());
  d->curvature.assign(n, 1.0f);
  for (int k = 0; k < n; ++k) {
    const int i = g.index[k];
    d->smooth_Q[i].z() = sz[k];
    d->valid[i] = valid_s[k];
    d->border[i] = border_s[k];
    d->normal_Q[i] = nrm_s[k];
    d->curvature[i] = valid_s[k] ? curv_s[k] : 1.0f;
  }
  t->d2_normals = Seconds(t2, Clock::now());
}

void RunD3Grid(const CloudInspectorOptions& o, DetectionData* d) {
  // §4.5.1.3 Algorithm 1, verbatim: seeds by minimum curvature; a neighbour joins the region when
  // the angle between its normal and the current seed's is below αth; it becomes a seed itself
  // when its curvature is below cth.
  //
  // Speed (issue 6): the growth runs on flat copies in grid (CSR) order, so a neighbourhood is a
  // few contiguous runs. A region is the closure of its first seed under "neighbour of a seed
  // with a close normal, not in an earlier region", so the order in which neighbours are
  // visited changes neither the regions nor their ids (ids follow the minimum-curvature order).
  const int n = static_cast<int>(d->raw_Q.size());
  const Grid2& g = d->grid;
  // Minimum-curvature order = std::stable_sort by curvature: the key packs the curvature's
  // order-preserving bits (−0 folded onto +0) above the index, so a plain sort of unique keys
  // gives the same order.
  std::vector<uint64_t> keys(n);
  for (int i = 0; i < n; ++i) {
    const float c = d->curvature[i] + 0.0f;
    uint32_t b;
    std::memcpy(&b, &c, sizeof b);
    b = (b & 0x80000000u) ? ~b : (b | 0x80000000u);
    keys[i] = (static_cast<uint64_t>(b) << 32) | static_cast<uint32_t>(i);
  }
  std::sort(keys.begin(), keys.end());
  // Flat copies in CSR order (sorted index k ↔ input index g.index[k]).
  std::vector<int> rank(n);
  for (int k = 0; k < n; ++k) rank[g.index[k]] = k;
  std::vector<double> px(n), py(n);
  std::vector<Eigen::Vector3d> nrm(n);
  std::vector<uint8_t> ok(n), seedable(n);
  for (int k = 0; k < n; ++k) {
    const int i = g.index[k];
    px[k] = d->raw_Q[i].x();
    py[k] = d->raw_Q[i].y();
    nrm[k] = d->normal_Q[i];
    ok[k] = d->valid[i];
    seedable[k] = d->curvature[i] < static_cast<float>(o.curvature_threshold);
  }
  const double cos_th = std::cos(o.angle_threshold);
  const double rr = d->region_radius, rr2 = rr * rr;
  std::vector<int> region(n, -1);
  d->region_size.clear();
  std::vector<int> seeds;
  seeds.reserve(n);
  for (int q = 0; q < n; ++q) {
    const int pmin = rank[static_cast<uint32_t>(keys[q])];
    if (region[pmin] >= 0) continue;
    const int rid = static_cast<int>(d->region_size.size());
    region[pmin] = rid;
    int size = 1;
    seeds.clear();
    seeds.push_back(pmin);
    for (size_t s = 0; s < seeds.size(); ++s) {
      const int si = seeds[s];
      if (!ok[si]) continue;
      const Eigen::Vector3d& ns = nrm[si];
      const double x = px[si], y = py[si];
      // The cells of Grid2::ForEachInRadius, row by row.
      const int cx0 = g.CellX(x - rr), cx1 = g.CellX(x + rr);
      const int cy0 = g.CellY(y - rr), cy1 = g.CellY(y + rr);
      for (int cy = cy0; cy <= cy1; ++cy) {
        const int hi = g.start[cy * g.w + cx1 + 1];
        for (int j = g.start[cy * g.w + cx0]; j < hi; ++j) {
          if (region[j] >= 0 || !ok[j]) continue;
          const double dx = px[j] - x, dy = py[j] - y;
          if (dx * dx + dy * dy > rr2) continue;
          if (std::abs(ns.dot(nrm[j])) < cos_th) continue;
          region[j] = rid;
          ++size;
          if (seedable[j]) seeds.push_back(j);
        }
      }
    }
    d->region_size.push_back(size);
  }
  d->region.resize(n);
  for (int k = 0; k < n; ++k) d->region[g.index[k]] = region[k];
}

bool RunD1D3Pcl(const CloudInspectorOptions& o, DetectionData* d, CloudStageTimings* t, std::string* why) {
  try {
    const int n = static_cast<int>(d->raw_Q.size());
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    cloud->resize(n);
    for (int i = 0; i < n; ++i)
      (*cloud)[i] = pcl::PointXYZ(static_cast<float>(d->raw_Q[i].x()), static_cast<float>(d->raw_Q[i].y()),
                                  static_cast<float>(d->raw_Q[i].z()));
    // D1 (§4.5.1.1): pcl::MovingLeastSquares, 2nd-order polynomial, Gaussian weight h = r.
    const auto t1 = Clock::now();
    d->grid.Build(d->raw_Q, std::max(d->spacing, 0.5 * o.mls_radius));
    d->border.assign(n, 0);
    ParallelFor(n, o.num_threads, [&](int i) {
      double su = 0, sv = 0;
      int count = 0;
      d->grid.ForEachInRadius(d->raw_Q, d->raw_Q[i].x(), d->raw_Q[i].y(), o.mls_radius, [&](int, double dx, double dy) {
        su += dx / o.mls_radius;
        sv += dy / o.mls_radius;
        ++count;
      });
      d->border[i] = count < o.min_neighbors || su * su + sv * sv > 0.0625 * count * count;
    });
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    pcl::MovingLeastSquares<pcl::PointXYZ, pcl::PointXYZ> mls;
    mls.setInputCloud(cloud);
    mls.setSearchMethod(tree);
    mls.setSearchRadius(o.mls_radius);
    mls.setSqrGaussParam(o.mls_radius * o.mls_radius);
    mls.setPolynomialOrder(2);
    mls.setComputeNormals(false);
    mls.setNumberOfThreads(static_cast<unsigned>(o.num_threads));
    pcl::PointCloud<pcl::PointXYZ> smoothed;
    mls.process(smoothed);
    // With several threads PCL concatenates per-thread outputs: map back through the
    // corresponding input indices so the result does not depend on scheduling.
    d->smooth_Q = d->raw_Q;
    d->valid.assign(n, 0);
    const pcl::PointIndicesPtr corr = mls.getCorrespondingIndices();
    if (corr && corr->indices.size() == smoothed.size()) {
      for (size_t k = 0; k < smoothed.size(); ++k) {
        const int i = corr->indices[k];
        if (i < 0 || i >= n || !std::isfinite(smoothed[k].z)) continue;
        d->smooth_Q[i] = Eigen::Vector3d(smoothed[k].x, smoothed[k].y, smoothed[k].z);
        d->valid[i] = 1;
      }
    }
    const auto t2 = Clock::now();
    t->d1_smoothing = Seconds(t1, t2);

    // D2 (§4.5.1.2): pcl::NormalEstimationOMP (PCA, curvature λ0/Σλ) on the smoothed cloud.
    pcl::PointCloud<pcl::PointXYZ>::Ptr sm(new pcl::PointCloud<pcl::PointXYZ>);
    sm->resize(n);
    for (int i = 0; i < n; ++i)
      (*sm)[i] = pcl::PointXYZ(static_cast<float>(d->smooth_Q[i].x()), static_cast<float>(d->smooth_Q[i].y()),
                               static_cast<float>(d->smooth_Q[i].z()));
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree2(new pcl::search::KdTree<pcl::PointXYZ>);
    pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(static_cast<unsigned>(o.num_threads));
    ne.setInputCloud(sm);
    ne.setSearchMethod(tree2);
    ne.setRadiusSearch(o.normal_radius);
    ne.setViewPoint(0.0f, 0.0f, 1.0e3f);  // +z_Q is towards the scanner
    pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
    ne.compute(*normals);
    d->normal_Q.assign(n, Eigen::Vector3d::UnitZ());
    d->curvature.assign(n, 1.0f);
    for (int i = 0; i < n; ++i) {
      const pcl::Normal& nm = (*normals)[i];
      if (std::isfinite(nm.normal_x) && std::isfinite(nm.curvature)) {
        d->normal_Q[i] = Eigen::Vector3d(nm.normal_x, nm.normal_y, nm.normal_z).normalized();
        d->curvature[i] = nm.curvature;
      } else {
        d->valid[i] = 0;
        (*normals)[i].normal_x = 0;
        (*normals)[i].normal_y = 0;
        (*normals)[i].normal_z = 1;
        (*normals)[i].curvature = 1;
      }
    }
    const auto t3 = Clock::now();
    t->d2_normals = Seconds(t2, t3);

    // D3 (§4.5.1.3): pcl::RegionGrowing (Algorithm 1) with K nearest neighbours.
    pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> rg;
    rg.setMinClusterSize(1);
    rg.setMaxClusterSize(std::max(n, 2));
    rg.setSearchMethod(tree2);
    rg.setNumberOfNeighbours(static_cast<unsigned>(o.region_neighbors));
    rg.setInputCloud(sm);
    rg.setInputNormals(normals);
    rg.setSmoothnessThreshold(static_cast<float>(o.angle_threshold));
    rg.setCurvatureThreshold(static_cast<float>(o.curvature_threshold));
    std::vector<pcl::PointIndices> clusters;
    rg.extract(clusters);
    d->region.assign(n, -1);
    d->region_size.clear();
    for (const auto& c : clusters) {
      const int rid = static_cast<int>(d->region_size.size());
      for (int i : c.indices) d->region[i] = rid;
      d->region_size.push_back(static_cast<int>(c.indices.size()));
    }
    for (int i = 0; i < n; ++i) {
      if (d->region[i] < 0) {
        d->region[i] = static_cast<int>(d->region_size.size());
        d->region_size.push_back(1);
      }
    }
    t->d3_segmentation = Seconds(t3, Clock::now());
    return true;
  } catch (const std::exception& e) {
    *why = e.what();
    return false;
  }
}

}  // namespace cloud_internal
}  // namespace preflight
