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

void RunD1D2Grid(const CloudInspectorOptions& o, DetectionData* d, CloudStageTimings* t) {
  const int n = static_cast<int>(d->raw_Q.size());
  const auto t1 = Clock::now();
  const double r = o.mls_radius, rn = o.normal_radius;
  // Grid cell ≈ a third of the radius: a query visits ≈ 7 rows whose column span is clipped to
  // the disk, so ≈ 75 % of the visited points are neighbours (5×5 cells of r/2: 35 %).
  d->grid.Build(d->raw_Q, std::max(d->spacing, std::min(r, rn) / 3.0));
  const Grid2& g = d->grid;
  // Speed (issue 6): the points are copied in grid (CSR) order into flat arrays, so a row of
  // cells is one contiguous run of memory; D1 and D2 loop over those runs (no std::function,
  // no index indirection). Each point's result depends only on its neighbour set and the fixed
  // CSR order of the sums: identical for any thread count.
  std::vector<double> px(n), py(n), pz(n), sz(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d& p = d->raw_Q[g.index[k]];
    px[k] = p.x();
    py[k] = p.y();
    pz[k] = p.z();
  }
  // Calls f(lo, hi) for the runs of sorted points whose cells intersect the disk (x, y, rad).
  auto for_runs = [&g](double x, double y, double rad, auto&& f) {
    const int cy0 = g.CellY(y - rad), cy1 = g.CellY(y + rad);
    for (int cy = cy0; cy <= cy1; ++cy) {
      const double ylo = g.y0 + cy * g.cell, yhi = ylo + g.cell;
      const double dy = y < ylo ? ylo - y : (y > yhi ? y - yhi : 0.0);
      const double span2 = rad * rad - dy * dy;
      if (span2 < 0) continue;
      const double span = std::sqrt(span2);
      const int cx0 = g.CellX(x - span), cx1 = g.CellX(x + span);
      f(g.start[cy * g.w + cx0], g.start[cy * g.w + cx1 + 1]);
    }
  };
  std::vector<uint8_t> valid_s(n, 1), border_s(n, 0);
  // D1 (§4.5.1.1): moving least squares with a 2nd-order polynomial. The cloud is a height field
  // over Q0 (slopes ≤ a few degrees on a scan patch), so the local reference plane of Levin's
  // MLS is taken as the Q0 plane and the polynomial z(x, y) is fitted around each point with the
  // weight θ(d) = (1 − d²/r²)² (compact, smooth, no exp; same role as e^(−d²/h²) in Eq. 4.1).
  // The point is projected to the polynomial: z ← f(0, 0). The normal equations are the
  // weighted moments Σ w u^a v^b (a + b ≤ 4) and Σ w u^a v^b dz (a + b ≤ 2).
  const double r2 = r * r, inv_r = 1.0 / r;
  ParallelFor(n, o.num_threads, [&](int i) {
    const double x = px[i], y = py[i], z = pz[i];
    double m00 = 0, m10 = 0, m01 = 0, m20 = 0, m11 = 0, m02 = 0, m30 = 0, m21 = 0, m12 = 0, m03 = 0;
    double m40 = 0, m31 = 0, m22 = 0, m13 = 0, m04 = 0;
    double b0 = 0, b1 = 0, b2 = 0, b3 = 0, b4 = 0, b5 = 0;
    double su = 0, sv = 0;
    int count = 0;
    for_runs(x, y, r, [&](int lo, int hi) {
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
        su += u;
        sv += v;
        ++count;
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
    });
    if (count < o.min_neighbors) {
      valid_s[i] = 0;
      border_s[i] = 1;
      sz[i] = z;
      return;
    }
    border_s[i] = su * su + sv * sv > 0.0625 * count * count;
    // Monomials m = [1, u, v, u², uv, v²]; A = Σ w m mᵀ.
    Eigen::Matrix<double, 6, 6> A;
    A << m00, m10, m01, m20, m11, m02,  //
        m10, m20, m11, m30, m21, m12,   //
        m01, m11, m02, m21, m12, m03,   //
        m20, m30, m21, m40, m31, m22,   //
        m11, m21, m12, m31, m22, m13,   //
        m02, m12, m03, m22, m13, m04;
    const Eigen::Matrix<double, 6, 1> b = (Eigen::Matrix<double, 6, 1>() << b0, b1, b2, b3, b4, b5).finished();
    Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
    const Eigen::Matrix<double, 6, 1> c = ldlt.solve(b);
    if (ldlt.info() != Eigen::Success || !c.allFinite() || (A * c - b).norm() > 1e-6 * (b.norm() + 1e-12)) {
      valid_s[i] = 0;
      sz[i] = z;
      return;
    }
    sz[i] = z + c[0];
  });
  const auto t2 = Clock::now();
  t->d1_smoothing = Seconds(t1, t2);

  // D2 (§4.5.1.2): PCA normals and curvature on the smoothed cloud (same sorted layout; the
  // neighbourhood is taken in (x, y) like D1: the cloud is a height field over Q0).
  std::vector<Eigen::Vector3d> nrm_s(n, Eigen::Vector3d::UnitZ());
  std::vector<float> curv_s(n, 1.0f);
  const double rn2 = rn * rn;
  ParallelFor(n, o.num_threads, [&](int i) {
    const double x = px[i], y = py[i], z = sz[i];
    double sx = 0, sy = 0, szz = 0, sxx = 0, sxy = 0, sxz = 0, syy = 0, syz = 0, s_zz = 0;
    int count = 0;
    for_runs(x, y, rn, [&](int lo, int hi) {
      for (int j = lo; j < hi; ++j) {
        const double dx = px[j] - x, dy = py[j] - y;
        if (dx * dx + dy * dy > rn2) continue;
        const double dz = sz[j] - z;  // centred for conditioning
        sx += dx;
        sy += dy;
        szz += dz;
        sxx += dx * dx;
        sxy += dx * dy;
        sxz += dx * dz;
        syy += dy * dy;
        syz += dy * dz;
        s_zz += dz * dz;
        ++count;
      }
    });
    Eigen::Matrix3d sum_xx;
    sum_xx << sxx, sxy, sxz, sxy, syy, syz, sxz, syz, s_zz;
    Eigen::Vector3d nv;
    float cv;
    if (count >= o.min_neighbors && PcaNormal(sum_xx, Eigen::Vector3d(sx, sy, szz), count, &nv, &cv)) {
      nrm_s[i] = nv;
      curv_s[i] = cv;
    } else {
      valid_s[i] = 0;
    }
  });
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
  const int n = static_cast<int>(d->raw_Q.size());
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return d->curvature[a] < d->curvature[b]; });
  const double cos_th = std::cos(o.angle_threshold);
  const float cth = static_cast<float>(o.curvature_threshold);
  d->region.assign(n, -1);
  d->region_size.clear();
  std::vector<int> seeds;
  seeds.reserve(n);
  for (int k = 0; k < n; ++k) {
    const int pmin = order[k];
    if (d->region[pmin] >= 0) continue;
    const int rid = static_cast<int>(d->region_size.size());
    d->region[pmin] = rid;
    int size = 1;
    seeds.clear();
    seeds.push_back(pmin);
    for (size_t s = 0; s < seeds.size(); ++s) {
      const int si = seeds[s];
      if (!d->valid[si]) continue;
      const Eigen::Vector3d& ns = d->normal_Q[si];
      const Eigen::Vector3d& ps = d->smooth_Q[si];
      d->grid.ForEachInRadius(d->raw_Q, ps.x(), ps.y(), d->region_radius, [&](int j, double, double) {
        if (d->region[j] >= 0 || !d->valid[j]) return;
        if (std::abs(ns.dot(d->normal_Q[j])) < cos_th) return;
        d->region[j] = rid;
        ++size;
        if (d->curvature[j] < cth) seeds.push_back(j);
      });
    }
    d->region_size.push_back(size);
  }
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
