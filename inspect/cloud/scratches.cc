// E8 of the fuselage inspector: scratches. A line detector on the raw residual (finds grooves
// narrower than the MLS can keep), the merging of collinear fragments into one scratch, and a
// robust depth from per-section groove fits (thesis §4.5.2.4 measures a scratch like a dent; its
// max-of-noise depth is biased on a thin groove, see FindScratches).
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "inspect/cloud/cloud_internal.h"

namespace preflight {
namespace cloud_internal {
namespace {

/// A collinear piece of a scratch: a C4 blob (`defect` ≥ 0) or a line-detector component.
struct Fragment {
  int defect = -1;
  std::vector<int> points;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  Eigen::Vector2d axis = Eigen::Vector2d::UnitX();
  double t0 = 0, t1 = 0;  // extent along the axis, relative to the centre (m)
  double width = 0;       // extent across (m)
};

void Describe(const std::vector<Eigen::Vector3d>& s1, Fragment* f) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (int i : f->points) m += s1[i].head<2>();
  m /= static_cast<double>(std::max<size_t>(f->points.size(), 1));
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (int i : f->points) cov += (s1[i].head<2>() - m) * (s1[i].head<2>() - m).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  Eigen::Vector2d a = es.eigenvectors().col(1);
  if (a.x() < 0 || (a.x() == 0 && a.y() < 0)) a = -a;
  const Eigen::Vector2d nrm(-a.y(), a.x());
  double t0 = 1e300, t1 = -1e300, s0 = 1e300, s1m = -1e300;
  for (int i : f->points) {
    const Eigen::Vector2d r = s1[i].head<2>() - m;
    t0 = std::min(t0, r.dot(a));
    t1 = std::max(t1, r.dot(a));
    s0 = std::min(s0, r.dot(nrm));
    s1m = std::max(s1m, r.dot(nrm));
  }
  f->centre = m;
  f->axis = a;
  f->t0 = t0;
  f->t1 = t1;
  f->width = s1m - s0;
}

/// Groove cross-section g(x) = 1 − x² for |x| < 1 (the parabolic profile of a tool groove).
inline double Groove(double x) { return std::abs(x) < 1 ? 1 - x * x : 0.0; }

/// One cross-section of a candidate scratch: the raw points within the section window, in
/// section coordinates (t along the axis from the section centre, s across from the axis).
struct Section {
  double tc = 0;  // section centre along the scratch axis (m, from the scratch centre)
  double sc = 0;  // window centre across the axis (m): 0, or the predicted centreline (extension)
  std::vector<double> t, s, z;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();  // plane normal equations Σ m mᵀ, m = (1, s, t)
  Eigen::Vector3d b = Eigen::Vector3d::Zero();  // Σ m z
  double zz = 0;                                // Σ z²
};

/// Least squares of z = a + b s + c t + D·g with the groove column's sums (Σg, Σgs, Σgt, Σg²,
/// Σgz) beside the section's plane sums: the right-hand side `b`, the solution `c` = (a, b, c, D)
/// and the inverse normal matrix (its (3,3) entry is D's variance per unit noise). False when
/// singular.
bool SolvePlaneGroove(const Section& sec, double g1, double gs, double gt, double gg, double gz, Eigen::Vector4d* b,
                      Eigen::Vector4d* c, Eigen::Matrix4d* inv) {
  Eigen::Matrix4d A;
  A.topLeftCorner<3, 3>() = sec.A;
  A(0, 3) = A(3, 0) = g1;
  A(1, 3) = A(3, 1) = gs;
  A(2, 3) = A(3, 2) = gt;
  A(3, 3) = gg;
  b->head<3>() = sec.b;
  (*b)[3] = gz;
  Eigen::FullPivLU<Eigen::Matrix4d> lu(A);
  if (lu.rank() < 4) return false;
  *inv = lu.inverse();
  *c = *inv * *b;
  return true;
}

/// Least squares of z = a + b s + c t − D·g((s − s0)/hw): returns the SSR, D and its standard
/// error (per unit noise). False when singular. The section is sorted by s and carries its
/// plane sums, so only the points inside the groove are visited (speed).
bool FitSection(const Section& sec, double s0, double hw, double* ssr, double* depth, double* depth_se,
                int* inside) {
  if (sec.z.size() < 8) return false;
  const auto lo = std::lower_bound(sec.s.begin(), sec.s.end(), s0 - hw) - sec.s.begin();
  const auto hi = std::upper_bound(sec.s.begin(), sec.s.end(), s0 + hw) - sec.s.begin();
  double g1 = 0, gs = 0, gt = 0, gg = 0, gz = 0;
  int in = 0;
  const double inv = 1.0 / hw;
  for (auto k = lo; k < hi; ++k) {
    const double g = -Groove((sec.s[k] - s0) * inv);
    if (g == 0) continue;
    ++in;
    g1 += g;
    gs += g * sec.s[k];
    gt += g * sec.t[k];
    gg += g * g;
    gz += g * sec.z[k];
  }
  if (in < 2) return false;
  Eigen::Vector4d b, c;
  Eigen::Matrix4d Ai;
  if (!SolvePlaneGroove(sec, g1, gs, gt, gg, gz, &b, &c, &Ai)) return false;
  *ssr = std::max(0.0, sec.zz - c.dot(b));
  *depth = c[3];
  *depth_se = std::sqrt(std::max(Ai(3, 3), 0.0));
  *inside = in;
  return true;
}

/// Sorts a section by s and computes its plane sums.
void PrepareSection(Section* sec) {
  std::vector<int> ord(sec->s.size());
  std::iota(ord.begin(), ord.end(), 0);
  std::sort(ord.begin(), ord.end(), [&](int a, int b) { return sec->s[a] < sec->s[b] || (sec->s[a] == sec->s[b] && a < b); });
  std::vector<double> t(ord.size()), s(ord.size()), z(ord.size());
  for (size_t k = 0; k < ord.size(); ++k) t[k] = sec->t[ord[k]], s[k] = sec->s[ord[k]], z[k] = sec->z[ord[k]];
  sec->t = std::move(t);
  sec->s = std::move(s);
  sec->z = std::move(z);
  sec->A.setZero();
  sec->b.setZero();
  sec->zz = 0;
  for (size_t k = 0; k < sec->z.size(); ++k) {
    const Eigen::Vector3d m(1.0, sec->s[k], sec->t[k]);
    sec->A.noalias() += m * m.transpose();
    sec->b += m * sec->z[k];
    sec->zz += sec->z[k] * sec->z[k];
  }
}

/// SSR of the plane z = a + b s + c t alone (no groove); 0 when singular.
double PlaneSsr(const Section& sec) {
  Eigen::FullPivLU<Eigen::Matrix3d> lu(sec.A);
  if (lu.rank() < 3) return 0;
  return std::max(0.0, sec.zz - lu.solve(sec.b).dot(sec.b));
}

/// Interquartile mean: the mean of the middle half of the sorted values (robust like the median
/// against a few sections spoiled by a crossing feature, less noisy than it for normal data).
double InterquartileMean(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  const size_t lo = n / 4, hi = n - n / 4;
  double s = 0;
  for (size_t k = lo; k < hi; ++k) s += v[k];
  return s / static_cast<double>(hi - lo);
}

}  // namespace

void FindScratches(const CloudInspectorOptions& o, const ScratchContext& in, std::vector<CloudDefect>* defects,
                   std::vector<std::vector<int>>* defect_points, std::vector<Eigen::Vector2d>* centres) {
  const std::vector<Eigen::Vector3d>& s1 = *in.s1;
  const std::vector<double>& h = *in.h;
  const std::vector<double>& rh = *in.rh;
  const DetectionData& d = *in.d;
  const Grid2& img = *in.img;
  const int n = static_cast<int>(s1.size());
  const double spacing = d.spacing;

  // --- 1. Raw residual against the smoothed surface (> 0 below it) and its noise. ---
  std::vector<float> e(n, 0.0f);
  std::vector<uint8_t> use(n, 0);
  std::vector<double> sample;
  for (int i = 0; i < n; ++i) {
    use[i] = d.valid[i] && !d.border[i];
    if (!use[i]) continue;
    e[i] = static_cast<float>(h[i] - rh[i]);
  }
  for (int i = 0; i < n; i += std::max(1, n / 20000))
    if (use[i]) sample.push_back(std::abs(e[i]));
  const double sigma_r = std::max(1.4826 * Median(sample), 1e-7);

  // --- 2. Line detector (oriented matched filter on the raw residual). ---
  // For K directions θ the points are binned in (t, s) = (along, across) coordinates. A window
  // of length L and centre band width w (one point spacing, at least 1 mm) answers "are the
  // points in the band lower than those in BOTH side bands [w, 2w] away?":
  //   z = min over sides of (mean_c − mean_side) / (σ_r sqrt(1/n_c + 1/n_side)).
  // The min (not the mean of the sides) keeps the foot of a step (a repair-patch edge, a frame
  // registration seam) and the rim of a dent from responding; a dent's bottom responds in all
  // directions and gives a round blob, rejected below by its aspect. Signal of the one-shot
  // scratch (1.5 mm wide parabolic groove, 0.3 mm deep, spacing 1.9 mm, σ 0.1 mm): the band
  // mean is ≈ 0.16 mm over ≈ 10 points per 20 mm, z ≈ 4 per 20 mm, ≈ 6 per 40 mm — a single
  // point is at 2σ and no per-point test (MLS, PCA, E4) can see it, the line integral can.
  const int K = 60;  // 3° steps: the window's end moves 1 mm at L = 40 mm for a 1.5° error
  const double w = std::clamp(spacing, 1.0e-3, 3.0e-3);
  const double bs = 0.5 * w;                          // s-bin
  const double L = o.scratch_line_length;
  const double bt = 0.25 * L;                         // t-bin: a window is 4 t-bins
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (int i = 0; i < n; ++i) {
    xmin = std::min(xmin, s1[i].x());
    xmax = std::max(xmax, s1[i].x());
    ymin = std::min(ymin, s1[i].y());
    ymax = std::max(ymax, s1[i].y());
  }
  const double cx = 0.5 * (xmin + xmax), cy = 0.5 * (ymin + ymax);
  const double half_diag = 0.5 * std::hypot(xmax - xmin, ymax - ymin) + 1e-6;
  const int ntb = static_cast<int>(std::ceil(2 * half_diag / bt)) + 1;
  const int nsb = static_cast<int>(std::ceil(2 * half_diag / bs)) + 1;
  // Speed (issue 6): the used points are compacted once (ascending index, so each bin sums its
  // points in the same order as before); t/bt and s/bs are computed with a multiplication and
  // the exact division only where the product is within 1e-9 of a bin edge (same bins); the
  // window hits are dilated once into a per-bin "marked" map (one lookup per point).
  std::vector<int> ids;
  ids.reserve(n);
  for (int i = 0; i < n; ++i)
    if (use[i]) ids.push_back(i);
  const int nu = static_cast<int>(ids.size());
  std::vector<double> ux(nu), uy(nu);
  std::vector<float> ue(nu);
  for (int k = 0; k < nu; ++k) {
    ux[k] = s1[ids[k]].x() - cx;
    uy[k] = s1[ids[k]].y() - cy;
    ue[k] = e[ids[k]];
  }
  const double inv_bt = 1.0 / bt, inv_bs = 1.0 / bs;
  // static_cast<int>(v / den), clamped to [0, nb − 1]; `inv` = 1 / den.
  auto bin = [](double v, double den, double inv, int nb) {
    const double q = v * inv;
    int b;
    if (q >= 0 && q < 2.0e9) {
      b = static_cast<int>(q);
      const double frac = q - b;
      if (frac < 1e-9 || frac > 1.0 - 1e-9) b = static_cast<int>(v / den);
    } else {
      b = static_cast<int>(v / den);
    }
    return std::clamp(b, 0, nb - 1);
  };
  // 1 / count for the window statistics (the same values as the divisions).
  std::vector<double> inv_count(static_cast<size_t>(nu) + 2, 0.0);
  for (size_t c = 1; c < inv_count.size(); ++c) inv_count[c] = 1.0 / static_cast<double>(c);
  std::vector<std::vector<int>> marked_by_angle(K);  // compact indices marked at each angle
  ParallelFor(K, o.num_threads, [&](int k) {
    const double th = M_PI * k / K;
    const double ct = std::cos(th), st = std::sin(th);
    const size_t cells = static_cast<size_t>(ntb + 1) * nsb;
    std::vector<float> sum(cells, 0.0f);
    std::vector<int> cnt(cells, 0);
    std::vector<int> cell(nu);
    for (int q = 0; q < nu; ++q) {
      const double x = ux[q], y = uy[q];
      const int tb = bin(x * ct + y * st + half_diag, bt, inv_bt, ntb);
      const int sb = bin(-x * st + y * ct + half_diag, bs, inv_bs, nsb);
      cell[q] = tb * nsb + sb;
      // prefix along t: row tb+1 accumulates rows ≤ tb (done below)
      const size_t c = static_cast<size_t>(tb + 1) * nsb + sb;
      sum[c] += ue[q];
      ++cnt[c];
    }
    for (int tb = 1; tb <= ntb; ++tb) {
      float* srow = &sum[static_cast<size_t>(tb) * nsb];
      const float* sprev = srow - nsb;
      int* crow = &cnt[static_cast<size_t>(tb) * nsb];
      const int* cprev = crow - nsb;
      for (int sb = 0; sb < nsb; ++sb) {
        srow[sb] += sprev[sb];
        crow[sb] += cprev[sb];
      }
    }
    // mark[tb·nsb + sb]: a window (t2, s2) with t2 ∈ [tb − 3, tb], s2 ∈ [sb − 1, sb] hit.
    std::vector<uint8_t> mark;
    const int min_n = 4;
    const double z2 = o.scratch_line_z * o.scratch_line_z * sigma_r * sigma_r;
    for (int tb = 0; tb + 4 <= ntb; ++tb) {
      const float* s0 = &sum[static_cast<size_t>(tb) * nsb];
      const float* s1r = &sum[static_cast<size_t>(tb + 4) * nsb];
      const int* c0 = &cnt[static_cast<size_t>(tb) * nsb];
      const int* c1 = &cnt[static_cast<size_t>(tb + 4) * nsb];
      auto S = [&](int sb) { return static_cast<double>(s1r[sb] - s0[sb]); };
      auto N = [&](int sb) { return c1[sb] - c0[sb]; };
      for (int sb = 3; sb + 4 < nsb; ++sb) {
        const int nc = N(sb) + N(sb + 1);
        if (nc < min_n) continue;
        const int nl = N(sb - 3) + N(sb - 2), nr = N(sb + 3) + N(sb + 4);
        if (nl < min_n || nr < min_n) continue;
        const double mc = (S(sb) + S(sb + 1)) / nc;
        const double dl = mc - (S(sb - 3) + S(sb - 2)) / nl;
        if (dl <= 0) continue;
        const double dr = mc - (S(sb + 3) + S(sb + 4)) / nr;
        if (dr <= 0) continue;
        // z_side = d_side / (σ_r sqrt(1/n_c + 1/n_side)) ≥ z_th, squared (no sqrt per window).
        if (dl * dl >= z2 * (inv_count[nc] + inv_count[nl]) && dr * dr >= z2 * (inv_count[nc] + inv_count[nr])) {
          if (mark.empty()) mark.assign(static_cast<size_t>(ntb) * nsb, 0);
          for (int t2 = tb; t2 <= std::min(ntb - 1, tb + 3); ++t2) {
            mark[static_cast<size_t>(t2) * nsb + sb] = 1;
            if (sb + 1 < nsb) mark[static_cast<size_t>(t2) * nsb + sb + 1] = 1;
          }
        }
      }
    }
    if (mark.empty()) return;
    std::vector<int>& mk = marked_by_angle[k];
    for (int q = 0; q < nu; ++q)
      if (mark[cell[q]]) mk.push_back(q);
  }, 1);
  std::vector<uint8_t> marked(n, 0);
  for (int k = 0; k < K; ++k)
    for (int q : marked_by_angle[k]) marked[ids[q]] = 1;
  marked_by_angle.clear();

  // Line components: marked points connected on the characterization grid (8-connectivity,
  // one cell of slack for the ragged band at 1.9 mm spacing).
  std::vector<Fragment> frags;
  {
    const int W = img.w, H = img.h;
    std::vector<int> lab(static_cast<size_t>(W) * H, -1);
    std::vector<uint8_t> m(static_cast<size_t>(W) * H, 0);
    for (int i = 0; i < n; ++i)
      if (marked[i]) m[static_cast<size_t>(img.CellY(s1[i].y())) * W + img.CellX(s1[i].x())] = 1;
    int nl = 0;
    std::vector<int> stack;
    for (int c0 = 0; c0 < W * H; ++c0) {
      if (!m[c0] || lab[c0] >= 0) continue;
      lab[c0] = nl;
      stack.assign(1, c0);
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        const int x = c % W, y = c / W;
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
            const int cc = yy * W + xx;
            if (m[cc] && lab[cc] < 0) {
              lab[cc] = nl;
              stack.push_back(cc);
            }
          }
      }
      ++nl;
    }
    std::vector<Fragment> comps(nl);
    for (int i = 0; i < n; ++i)
      if (marked[i]) comps[lab[static_cast<size_t>(img.CellY(s1[i].y())) * W + img.CellX(s1[i].x())]].points.push_back(i);
    for (Fragment& f : comps) {
      if (static_cast<int>(f.points.size()) < o.min_defect_points) continue;
      Describe(s1, &f);
      frags.push_back(std::move(f));
    }
  }
  // C4 blobs that are elongated grooves (depth > 0, length ≥ 2 widths) are fragments too.
  const int nd = static_cast<int>(defects->size());
  constexpr double kFragmentAspect = 2.0;
  std::vector<int> owner(n, -1);  // C4 defect owning a point
  for (int k = 0; k < nd; ++k)
    for (int i : (*defect_points)[k]) owner[i] = k;
  std::vector<uint8_t> elongated(nd, 0);
  for (int k = 0; k < nd; ++k) {
    const CloudDefect& df = (*defects)[k];
    if (df.depth <= 0 || df.type == CloudDefectType::kFeature) continue;
    elongated[k] = df.length >= kFragmentAspect * df.width;
    if (!elongated[k]) continue;
    Fragment f;
    f.defect = k;
    f.points = (*defect_points)[k];
    Describe(s1, &f);
    frags.push_back(std::move(f));
  }
  // Line components lying mostly on a round C4 defect are its bottom (a dent responds to the
  // line filter in every direction): dropped.
  {
    std::vector<Fragment> kept;
    for (Fragment& f : frags) {
      if (f.defect < 0) {
        int on_round = 0;
        for (int i : f.points) on_round += owner[i] >= 0 && !elongated[owner[i]];
        if (on_round > 0.3 * static_cast<double>(f.points.size())) continue;
      }
      kept.push_back(std::move(f));
    }
    frags = std::move(kept);
  }
  if (frags.empty()) return;

  // --- 3. Merge rule. Two fragments are one scratch when (a) their long axes are within
  // scratch_merge_angle, (b) each centre lies within max(3 mm, w_i + w_j) of the other's axis
  // line (a polyline scratch bending by a few degrees stays within that over ~60 mm), and
  // (c) the gap between their extents along the axis is at most scratch_merge_gap. A fragment
  // must itself be elongated (length ≥ 2 widths) to take part, so round dents never chain.
  // Transitive closure (union-find, fragments in a fixed order: deterministic).
  const int nf = static_cast<int>(frags.size());
  std::vector<int> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  const double cos_merge = std::cos(o.scratch_merge_angle);
  for (int a = 0; a < nf; ++a) {
    for (int b = a + 1; b < nf; ++b) {
      const Fragment& fa = frags[a];
      const Fragment& fb = frags[b];
      if (fa.t1 - fa.t0 < kFragmentAspect * fa.width || fb.t1 - fb.t0 < kFragmentAspect * fb.width) continue;
      if (std::abs(fa.axis.dot(fb.axis)) < cos_merge) continue;
      const Eigen::Vector2d r = fb.centre - fa.centre;
      const double tol = std::max(3.0e-3, fa.width + fb.width);
      const Eigen::Vector2d na(-fa.axis.y(), fa.axis.x()), nb(-fb.axis.y(), fb.axis.x());
      if (std::abs(r.dot(na)) > tol || std::abs(r.dot(nb)) > tol) continue;
      const double along = r.dot(fa.axis);
      const double sgn = fa.axis.dot(fb.axis) >= 0 ? 1.0 : -1.0;
      const double b0 = along + (sgn > 0 ? fb.t0 : -fb.t1), b1 = along + (sgn > 0 ? fb.t1 : -fb.t0);
      const double gap = std::max(b0 - fa.t1, fa.t0 - b1);
      if (gap > o.scratch_merge_gap) continue;
      parent[find(b)] = find(a);
    }
  }

  // --- 4. Characterize each group by cross-sections. ---
  std::vector<uint8_t> remove(nd, 0);
  std::vector<CloudDefect> scratches;
  std::vector<std::vector<int>> scratch_points;
  std::vector<Eigen::Vector2d> scratch_centres;
  const double min_depth = std::max(o.min_defect_depth, 5.0 * std::max(d.sigma_s, 1e-7));
  // One group of fragments → one scratch (false when it is none), its C4 pieces in `removed`.
  struct Characterized {
    CloudDefect df;
    std::vector<int> points;
    Eigen::Vector2d centre = Eigen::Vector2d::Zero(), axis = Eigen::Vector2d::UnitX();
    std::vector<int> removed;
  };
  auto characterize = [&](const std::vector<int>& members, Characterized* res) -> bool {
    Fragment g;
    std::vector<uint8_t> seen(n, 0);
    for (int f : members) {
      for (int i : frags[f].points)
        if (!seen[i]) seen[i] = 1, g.points.push_back(i);
    }
    std::sort(g.points.begin(), g.points.end());
    Describe(s1, &g);
    if (g.t1 - g.t0 < std::max(o.scratch_min_aspect * 3.0e-3, 0.5 * L)) return false;  // too short for a scratch
    const Eigen::Vector2d a = g.axis, nrm(-a.y(), a.x());
    // Sections of length Ls along the axis over the group's extent plus L (the line window:
    // the detector may see only the stronger part of a long groove) each side.
    const double Ls = std::max(8.0e-3, 6.0 * spacing);
    const double Sw = std::max(6.0e-3, 3.0 * spacing);  // half-width of the section window
    const double s_search = 2.5e-3;                      // centreline search, ± across the axis
    // A section centred at tc along the axis and sc across it (s stays measured from the axis).
    auto make_section = [&](double tc, double sc) {
      Section sec;
      sec.tc = tc;
      sec.sc = sc;
      const Eigen::Vector2d c = g.centre + tc * a + sc * nrm;
      img.ForEachInRadius(s1, c.x(), c.y(), std::hypot(0.5 * Ls, Sw), [&](int j, double dx, double dy) {
        if (!d.valid[j]) return;
        const double t = dx * a.x() + dy * a.y();
        double s = dx * nrm.x() + dy * nrm.y();
        if (std::abs(t) > 0.5 * Ls || std::abs(s) > Sw) return;
        if (sc != 0) s += sc;
        sec.t.push_back(t);
        sec.s.push_back(s);
        sec.z.push_back(rh[j]);
      });
      if (!sec.z.empty()) {  // centred for conditioning (the plane absorbs the offset)
        const double zm = std::accumulate(sec.z.begin(), sec.z.end(), 0.0) / static_cast<double>(sec.z.size());
        for (double& v : sec.z) v -= zm;
      }
      PrepareSection(&sec);
      return sec;
    };
    std::vector<Section> secs;
    for (double tc = g.t0 - L; tc <= g.t1 + L + 1e-12; tc += Ls) secs.push_back(make_section(tc, 0.0));
    int ns = static_cast<int>(secs.size());
    // (i) Width: one half-width hw for the whole scratch (sum over sections of the best SSR
    // over the centreline offset s0), searched on a 0.1 mm grid.
    std::vector<double> hws;
    for (double hw = std::max(0.4e-3, 0.25 * spacing); hw <= 3.0e-3 + 1e-12; hw += 0.1e-3) hws.push_back(hw);
    std::vector<double> s0s;
    for (double s0 = -s_search; s0 <= s_search + 1e-12; s0 += std::max(0.2e-3, 0.1 * spacing)) s0s.push_back(s0);
    std::vector<double> bg_ssr(ns, 0.0);
    for (int k = 0; k < ns; ++k) bg_ssr[k] = PlaneSsr(secs[k]);
    double best_total = 1e300, hw_best = hws.front();
    std::vector<double> s0_free(ns, 0.0), z_free(ns, 0.0);
    for (double hw : hws) {
      double total = 0;
      std::vector<double> s0_k(ns, 0.0), z_k(ns, 0.0);
      for (int k = 0; k < ns; ++k) {
        double best = 1e300;
        for (double s0 : s0s) {
          double ssr, D, se;
          int inside;
          if (!FitSection(secs[k], s0, hw, &ssr, &D, &se, &inside)) continue;
          if (ssr < best) best = ssr, s0_k[k] = s0, z_k[k] = D / (se * sigma_r);
        }
        total += best < 1e300 ? best : bg_ssr[k];  // no groove fits: the plane's SSR
      }
      if (total < best_total) best_total = total, hw_best = hw, s0_free = s0_k, z_free = z_k;
    }
    // (ii) Centreline: a straight line s = p + q t through the significant free offsets (z ≥
    // 3.5), weighted by z²; its slope refines the axis (orientation).
    // The scratch's sections: the significant ones (z ≥ 3.5) of the run grown from the
    // group's own extent outwards, tolerating one non-significant section (noise) in between.
    constexpr double kSectionZ = 3.5;
    int core0 = ns, core1 = -1;
    for (int k = 0; k < ns; ++k)
      if (secs[k].tc >= g.t0 - 0.5 * Ls && secs[k].tc <= g.t1 + 0.5 * Ls) core0 = std::min(core0, k), core1 = k;
    if (core1 < core0) return false;
    int lo = core0, hi = core1;
    // The run may reach the end of the sections laid over the group's extent ± L: a long (bent)
    // scratch whose detected fragments cover only part of it. Sections are then added beyond,
    // one Ls at a time, their window centred on the centreline extrapolated from the
    // significant sections of the last 40 mm (a polyline scratch drifts off the straight axis),
    // their offset searched ± s_search around it with the scratch's width, until the same run
    // rule stops or the cloud ends (a section with too few points).
    auto predict_s = [&](double tc, int k0, int k1) {
      double w0 = 0, w1 = 0, w2 = 0, ws = 0, wts = 0;
      int cnt = 0;
      for (int k = k0; k <= k1; ++k) {
        const double dt = secs[k].tc - tc;
        if (z_free[k] < kSectionZ || std::abs(dt) > 40.0e-3 + 1e-9) continue;
        const double wk = z_free[k] * z_free[k];
        w0 += wk, w1 += wk * dt, w2 += wk * dt * dt, ws += wk * s0_free[k], wts += wk * dt * s0_free[k];
        ++cnt;
      }
      if (cnt == 0) return tc < secs[k0].tc ? secs[k0].sc : secs[k1].sc;
      const double dd = w0 * w2 - w1 * w1;
      if (cnt < 2 || !(dd > 1e-12 * w0 * w2)) return ws / w0;
      return (ws * w2 - w1 * wts) / dd;  // intercept at dt = 0
    };
    auto free_fit = [&](Section* sec, double* s0_out, double* z_out) {
      double best = 1e300;
      *s0_out = sec->sc;
      *z_out = 0;
      for (double s0 : s0s) {
        double ssr, D, se;
        int inside;
        if (!FitSection(*sec, sec->sc + s0, hw_best, &ssr, &D, &se, &inside)) continue;
        if (ssr < best) best = ssr, *s0_out = sec->sc + s0, *z_out = D / (se * sigma_r);
      }
    };
    const double max_extent = 2.0 * half_diag + Ls;  // never beyond the cloud's diagonal
    bool grow_lo = true, grow_hi = true;
    const int ns_laid = ns;  // sections laid over the group's extent ± L
    int prepended = 0;       // sections added before them
    auto extend = [&](bool at_hi) {
      const double tc = at_hi ? secs.back().tc + Ls : secs.front().tc - Ls;
      if (std::abs(tc) > max_extent) return false;
      Section sec = make_section(tc, predict_s(tc, lo, hi));
      if (sec.z.size() < 8) return false;  // off the cloud
      double s0, z;
      free_fit(&sec, &s0, &z);
      if (at_hi) {
        secs.push_back(std::move(sec));
        s0_free.push_back(s0);
        z_free.push_back(z);
      } else {
        secs.insert(secs.begin(), std::move(sec));
        s0_free.insert(s0_free.begin(), s0);
        z_free.insert(z_free.begin(), z);
        ++lo, ++hi, ++core0, ++core1, ++prepended;
      }
      ++ns;
      return true;
    };
    while (true) {
      while (grow_lo && lo - 2 < 0) grow_lo = extend(false);
      if (lo - 1 >= 0 && (z_free[lo - 1] >= kSectionZ || (lo - 2 >= 0 && z_free[lo - 2] >= kSectionZ))) --lo;
      else break;
    }
    while (true) {
      while (grow_hi && hi + 2 >= ns) grow_hi = extend(true);
      if (hi + 1 < ns && (z_free[hi + 1] >= kSectionZ || (hi + 2 < ns && z_free[hi + 2] >= kSectionZ))) ++hi;
      else break;
    }
    std::vector<int> sig;
    for (int k = lo; k <= hi; ++k)
      if (z_free[k] >= kSectionZ) sig.push_back(k);
    if (static_cast<int>(sig.size()) < 3) return false;
    double sw = 0, st = 0, ss = 0, stt = 0, sts = 0;
    for (int k : sig) {
      const double wk = z_free[k] * z_free[k];
      sw += wk, st += wk * secs[k].tc, ss += wk * s0_free[k], stt += wk * secs[k].tc * secs[k].tc,
          sts += wk * secs[k].tc * s0_free[k];
    }
    const double det = sw * stt - st * st;
    const double q = det > 0 ? (sw * sts - st * ss) / det : 0.0;
    const double p = det > 0 ? (ss - q * st) / sw : ss / sw;
    // Local centreline for the depth fits: a scratch is a polyline (the scenario's bends by
    // ~3°, 1.4 mm off its chord over 130 mm, about the groove's half-width), so each section
    // takes the weighted line through the significant offsets within ±30 mm of it (the global
    // line when fewer than 3 are there).
    auto centre_s = [&](double tc) {
      // The window: ±30 mm, widened to the 3rd-nearest significant section (near an end of
      // the scratch the line continues the last sections, not the global line).
      double d1 = 1e300, d2 = 1e300, d3 = 1e300;
      for (int k : sig) {
        const double ad = std::abs(secs[k].tc - tc);
        if (ad < d1) d3 = d2, d2 = d1, d1 = ad;
        else if (ad < d2) d3 = d2, d2 = ad;
        else if (ad < d3) d3 = ad;
      }
      const double win = std::max(30.0e-3, d3 < 1e299 ? d3 : 0.0) + 1e-9;
      double w0 = 0, w1 = 0, w2 = 0, ws = 0, wts = 0;
      int cnt = 0;
      for (int k : sig) {
        const double dt = secs[k].tc - tc;
        if (std::abs(dt) > win) continue;
        const double wk = z_free[k] * z_free[k];
        w0 += wk, w1 += wk * dt, w2 += wk * dt * dt, ws += wk * s0_free[k], wts += wk * dt * s0_free[k];
        ++cnt;
      }
      const double dd = w0 * w2 - w1 * w1;
      if (cnt < 3 || !(dd > 1e-12 * w0 * w2)) return p + q * tc;
      return (ws * w2 - w1 * wts) / dd;  // intercept at dt = 0
    };
    // (iii) Depth per section on the fixed centreline and width (no search: no max-of-noise
    // bias), over the sections from the first to the last significant one.
    int k_first = sig.front(), k_last = sig.back();
    std::vector<double> depths;
    double deepest = -1;
    int k_deep = k_first;
    int inside_total = 0;
    // The depth is taken over the laid sections only (the detected part of the groove, as
    // before the growth); the added sections only extend the length.
    for (int k = std::max(k_first, prepended); k <= std::min(k_last, prepended + ns_laid - 1); ++k) {
      double ssr, D, se;
      int inside;
      if (!FitSection(secs[k], centre_s(secs[k].tc), hw_best, &ssr, &D, &se, &inside)) continue;
      depths.push_back(D);
      inside_total += inside;
      if (D > deepest) deepest = D, k_deep = k;
    }
    if (depths.size() < 3) return false;
    const double depth = InterquartileMean(depths);

    // (iv) Extent (issue 25: the run rule above breaks where two consecutive sections of a
    // sparse groove fall under z = 3.5 by noise, and its ends are quantized to a section,
    // 11.4 mm at 1.9 mm spacing). With the centreline, width and depth now known, each section
    // k gives an unbiased depth D_k ± s_k on that fixed centreline (no offset search, so no
    // max-of-noise), and the groove's extent is the likelihood-ratio segment: section k adds
    // LLR_k = (2 D_k D − D²) / (2 s_k²) (groove of depth D vs. none, Gaussian D_k); the segment
    // [k_a, k_b] ⊇ the significant run maximizes Σ LLR. A weak section inside a groove costs
    // ~z²/2 and is bridged when the sections after it carry the groove on; beyond the true end
    // each section costs ~z²/2 on average, so noise does not extend it. Sections are added
    // beyond the segment (kLook of them) until it stops growing or the cloud ends.
    constexpr int kLook = 4;
    constexpr double kTrack = 1.0e-3;
    constexpr double kTrackZ = 2.5;  // sections of the segment that steer the centreline  // centreline tracking: ± this around the prediction
    std::vector<double> llr, s_loc(ns, 0.0), z_loc(ns, 0.0);
    // Section k's depth on the centreline predicted at its centre, re-searched within ±kTrack
    // (a polyline scratch bends off the extrapolated line by ~1 mm over 20 mm; a tracking range
    // this small keeps the max-of-noise bias of the search at about one standard error).
    auto section_llr = [&](int k) {
      const double sp = centre_s(secs[k].tc);
      // Beyond the centreline's sections the search widens with the distance (a bend of up
      // to ~3°: 0.05 mm per mm).
      double dist = 0;
      if (!sig.empty()) dist = std::max({0.0, secs[sig.front()].tc - secs[k].tc, secs[k].tc - secs[sig.back()].tc});
      const double range = kTrack + 0.05 * dist;
      double best = 1e300, Dk = 0, sek = 1;
      bool any = false;
      for (double ds = -range; ds <= range + 1e-12; ds += 0.2e-3) {
        double ssr, D, se;
        int inside;
        if (!FitSection(secs[k], sp + ds, hw_best, &ssr, &D, &se, &inside)) continue;
        if (ssr < best) best = ssr, Dk = D, sek = se, s_loc[k] = sp + ds, any = true;
      }
      if (!any) return -1e300;
      const double sk = sek * sigma_r, zD = depth / sk;
      z_loc[k] = Dk / sk;
      // Beyond the centreline's sections the wider search takes the best of ~(1 + 2·range/hw)
      // independent fits instead of (1 + 2·kTrack/hw): the growth of its expected maximum
      // under noise, sqrt(2 ln ratio), is taken off before the likelihood ratio, or a wide
      // search would creep into the noise beyond the ends.
      const double n_ratio = (1 + 2 * range / hw_best) / (1 + 2 * kTrack / hw_best);
      const double z_eff = z_loc[k] - std::sqrt(2 * std::log(n_ratio));
      return (2 * z_eff * zD - zD * zD) / 2;
    };
    int k_a = k_first, k_b = k_last;
    std::vector<int> sig_prev;
    for (int iter = 0; iter < 64; ++iter) {
      llr.assign(ns, -1e300);
      s_loc.resize(ns, 0.0);
      z_loc.resize(ns, 0.0);
      for (int k = 0; k < ns; ++k) llr[k] = section_llr(k);
      // The maximum-sum segment that overlaps the significant run (Kadane, leftmost on ties).
      double best = -1e300, run = 0;
      int start = 0;
      bool found = false;
      for (int k = 0; k < ns; ++k) {
        if (llr[k] <= -1e299) { run = 0, start = k + 1; continue; }
        if (run <= 0) run = 0, start = k;
        run += llr[k];
        if (run > best && k >= k_first && start <= k_last) best = run, k_a = start, k_b = k, found = true;
      }
      if (!found) break;
      bool grew = false;
      while (grow_lo && k_a - kLook < 0) {
        grow_lo = extend(false);
        if (!grow_lo) break;
        for (int& k : sig) ++k;
        ++k_first, ++k_last, ++k_deep, ++k_a, ++k_b;
        s_loc.insert(s_loc.begin(), 0.0);
        z_loc.insert(z_loc.begin(), 0.0);
        grew = true;
      }
      while (grow_hi && k_b + kLook >= ns) {
        grow_hi = extend(true);
        if (!grow_hi) break;
        grew = true;
      }
      // The centreline follows the segment's significant sections (tracked offsets).
      std::vector<int> sig_new;
      for (int k = k_a; k <= k_b; ++k)
        if (z_loc[k] >= kTrackZ) sig_new.push_back(k);
      if (sig_new.size() >= 3) {
        for (int k : sig_new) s0_free[k] = s_loc[k], z_free[k] = z_loc[k];
        sig = sig_new;
      }
      if (!grew && sig == sig_prev) break;
      sig_prev = sig;
    }
    // Ends to a fraction of a section: the change point of a groove that stops inside a window
    // of two sections around each end (least squares of plane + D·g over the points before the
    // end only, the end on a grid of spacing/4; ties take the middle of the flat run).
    auto refine_end = [&](int k, bool at_hi) {
      const double Tc = secs[k].tc, Lw = 1.5 * Ls;  // section k and its two neighbours
      Section w;
      const Eigen::Vector2d c = g.centre + Tc * a;
      img.ForEachInRadius(s1, c.x(), c.y(), std::hypot(Lw, Sw + 0.05 * Lw + std::abs(centre_s(Tc))), [&](int j, double dx, double dy) {
        if (!d.valid[j]) return;
        const double t = dx * a.x() + dy * a.y(), s = dx * nrm.x() + dy * nrm.y();
        if (std::abs(t) > Lw || std::abs(s - centre_s(Tc + t)) > Sw) return;
        w.t.push_back(t);
        w.s.push_back(s);
        w.z.push_back(rh[j]);
      });
      const double fallback = secs[k].tc + (at_hi ? 0.5 : -0.5) * Ls;
      if (w.z.size() < 16) return fallback;
      const double zm = std::accumulate(w.z.begin(), w.z.end(), 0.0) / static_cast<double>(w.z.size());
      for (double& v : w.z) v -= zm;
      PrepareSection(&w);
      std::vector<double> gv(w.z.size());
      for (size_t i = 0; i < w.z.size(); ++i) gv[i] = -Groove((w.s[i] - centre_s(Tc + w.t[i])) / hw_best);
      const double plane_ssr = PlaneSsr(w);
      const double step = 0.25 * spacing;
      const int nstep = static_cast<int>(std::floor(2 * Lw / step));
      double best = 1e300;
      int best0 = -1, best1 = -1;
      for (int m = 0; m <= nstep; ++m) {
        const double te = -Lw + m * step;
        double g1 = 0, gs = 0, gt = 0, gg = 0, gz = 0;
        int in = 0;
        for (size_t i = 0; i < gv.size(); ++i) {
          if (gv[i] == 0 || (at_hi ? w.t[i] >= te : w.t[i] <= te)) continue;
          ++in;
          g1 += gv[i], gs += gv[i] * w.s[i], gt += gv[i] * w.t[i], gg += gv[i] * gv[i], gz += gv[i] * w.z[i];
        }
        double ssr = plane_ssr;  // no groove before te (or a bump, not a groove)
        Eigen::Vector4d b, cf;
        Eigen::Matrix4d inv;
        if (in >= 2 && SolvePlaneGroove(w, g1, gs, gt, gg, gz, &b, &cf, &inv) && cf[3] > 0)
          ssr = std::max(0.0, w.zz - cf.dot(b));
        if (ssr < best) best = ssr, best0 = best1 = m;
        else if (ssr == best && best1 == m - 1) best1 = m;
      }
      if (best0 < 0) return fallback;
      return Tc - Lw + 0.5 * (best0 + best1) * step;
    };
    k_first = k_a, k_last = k_b;
    const double T_lo = refine_end(k_first, false), T_hi = refine_end(k_last, true);
    // Length along the groove: the polyline through the centreline points (t, s(t)) from one
    // end to the other via the sections' centres — the arc length of a bent scratch, not the
    // chord of its oriented box.
    double length = 0, t_prev = T_lo;
    for (int k = k_first; k <= k_last + 1; ++k) {
      const double t_next = k <= k_last ? std::clamp(secs[k].tc, T_lo, T_hi) : T_hi;
      length += std::hypot(t_next - t_prev, centre_s(t_next) - centre_s(t_prev));
      t_prev = t_next;
    }
    const double width = 2 * hw_best;
    if (depth < min_depth || length < o.scratch_min_aspect * width) return false;

    // Axis refined by the centreline slope; the centre on the centreline at mid extent.
    const Eigen::Vector2d axis = (a + q * nrm).normalized();
    const double t_mid = 0.5 * (T_lo + T_hi);
    const Eigen::Vector2d centre = g.centre + t_mid * a + centre_s(t_mid) * nrm;
    const Eigen::Vector2d deep2 = g.centre + secs[k_deep].tc * a + centre_s(secs[k_deep].tc) * nrm;
    auto surface_z = [&](const Eigen::Vector2d& xy) {  // smoothed surface height of the nearest point
      double best = 1e300, z = 0;
      img.ForEachInRadius(s1, xy.x(), xy.y(), std::max(3.0 * spacing, 3.0e-3), [&](int j, double dx, double dy) {
        if (dx * dx + dy * dy < best) best = dx * dx + dy * dy, z = s1[j].z();
      });
      return z;
    };
    CloudDefect df;
    df.type = CloudDefectType::kScratch;
    df.depth = depth;
    df.length = length;
    df.width = width;
    double ang = std::atan2(axis.y(), axis.x());
    if (ang < 0) ang += M_PI;
    if (ang >= M_PI) ang -= M_PI;
    df.orientation = ang;
    df.direction_S = (in.R_SQ1 * Eigen::Vector3d(axis.x(), axis.y(), 0)).normalized();
    if (df.direction_S.dot(d.R_SQ.col(0)) < 0) df.direction_S = -df.direction_S;
    df.direction_A = in.X_AS.linear() * df.direction_S;
    df.centre_S = in.R_SQ1 * Eigen::Vector3d(centre.x(), centre.y(), surface_z(centre)) + d.t_SQ;
    df.centre_A = in.X_AS * df.centre_S;
    df.deepest_S = in.R_SQ1 * Eigen::Vector3d(deep2.x(), deep2.y(), surface_z(deep2)) + d.t_SQ;
    df.deepest_A = in.X_AS * df.deepest_S;
    const Eigen::Vector2d an(-axis.y(), axis.x());
    for (double su : {-1.0, 1.0})
      for (double sv : {-1.0, 1.0})
        df.hull_Q.push_back(centre + su * 0.5 * length * axis + (su * sv) * 0.5 * width * an);
    std::swap(df.hull_Q[2], df.hull_Q[3]);  // counter-clockwise corner order
    df.point_count = inside_total;
    df.score = depth / std::max(d.sigma_s, 1e-7);
    df.found_by_line_detector = false;
    std::vector<uint8_t> rem_local(nd, 0);
    for (int f : members) {
      if (frags[f].defect >= 0) {
        const CloudDefect& m = (*defects)[frags[f].defect];
        df.found_by_region_growing = df.found_by_region_growing || m.found_by_region_growing;
        df.found_by_residual = df.found_by_residual || m.found_by_residual;
        rem_local[frags[f].defect] = 1;
        res->removed.push_back(frags[f].defect);
      } else {
        df.found_by_line_detector = true;
      }
    }
    // Round C4 blobs lying on the groove (≥ 60 % of their points within the band): pieces of
    // the scratch that noise made roundish.
    const double band = std::max(hw_best + 2 * spacing, 3.0e-3);
    for (int k = 0; k < nd; ++k) {
      if (remove[k] || rem_local[k] || (*defects)[k].depth <= 0 || (*defects)[k].type == CloudDefectType::kFeature) continue;
      int on = 0;
      for (int i : (*defect_points)[k]) {
        const Eigen::Vector2d r = s1[i].head<2>() - g.centre;
        const double t = r.dot(a), s = r.dot(nrm);
        on += t >= secs[k_first].tc - Ls && t <= secs[k_last].tc + Ls &&
              (std::abs(s - (p + q * t)) <= band || std::abs(s - centre_s(t)) <= band);
      }
      if (on >= 0.6 * static_cast<double>((*defect_points)[k].size())) {
        rem_local[k] = 1;
        res->removed.push_back(k);
        df.found_by_region_growing = df.found_by_region_growing || (*defects)[k].found_by_region_growing;
        df.found_by_residual = df.found_by_residual || (*defects)[k].found_by_residual;
      }
    }
    res->df = std::move(df);
    res->points = g.points;
    res->centre = centre;
    res->axis = axis;
    return true;
  };
  std::vector<std::vector<int>> groups;  // fragment groups of the merge rule, by root order
  for (int root = 0; root < nf; ++root) {
    if (find(root) != root) continue;
    std::vector<int> m;
    for (int f = 0; f < nf; ++f)
      if (find(f) == root) m.push_back(f);
    groups.push_back(std::move(m));
  }
  std::vector<Characterized> res(groups.size());
  std::vector<uint8_t> ok(groups.size(), 0);
  for (size_t i = 0; i < groups.size(); ++i) ok[i] = characterize(groups[i], &res[i]);
  // --- 5. Scratches that are one groove: two groups the merge rule kept apart (their
  // fragments' axes differed, or a gap was too long) whose characterized grooves are collinear
  // (axes within twice scratch_merge_angle, each centre within max(3 mm, w_i + w_j) of the other's
  // axis) and overlap or leave at most scratch_merge_gap between their ends are characterized
  // again as one (issue 25: 4 of 50 seeds of the bent hangar scratch were reported as two).
  const int ng = static_cast<int>(groups.size());
  std::vector<int> gparent(ng);
  std::iota(gparent.begin(), gparent.end(), 0);
  auto gfind = [&](int x) {
    while (gparent[x] != x) x = gparent[x] = gparent[gparent[x]];
    return x;
  };
  const double cos_merge2 = std::cos(2 * o.scratch_merge_angle);
  bool merged = false;
  for (int i = 0; i < ng; ++i) {
    for (int j = i + 1; j < ng; ++j) {
      if (!ok[i] || !ok[j]) continue;
      const Characterized& A = res[i];
      const Characterized& B = res[j];
      if (std::abs(A.axis.dot(B.axis)) < cos_merge2) continue;
      const Eigen::Vector2d r = B.centre - A.centre;
      const double tol = std::max(3.0e-3, A.df.width + B.df.width);
      const Eigen::Vector2d na(-A.axis.y(), A.axis.x()), nb(-B.axis.y(), B.axis.x());
      if (std::abs(r.dot(na)) > tol || std::abs(r.dot(nb)) > tol) continue;
      const double along = std::abs(r.dot(A.axis));
      if (along - 0.5 * (A.df.length + B.df.length) > o.scratch_merge_gap) continue;
      gparent[gfind(j)] = gfind(i);
      merged = true;
    }
  }
  if (merged) {
    std::vector<std::vector<int>> groups2;
    std::vector<Characterized> res2;
    std::vector<uint8_t> ok2;
    for (int i = 0; i < ng; ++i) {
      if (gfind(i) != i) continue;
      std::vector<int> idx;
      for (int j = 0; j < ng; ++j)
        if (gfind(j) == i) idx.push_back(j);
      if (idx.size() == 1) {
        groups2.push_back(groups[i]);
        res2.push_back(std::move(res[i]));
        ok2.push_back(ok[i]);
        continue;
      }
      std::vector<int> m;
      for (int j : idx) m.insert(m.end(), groups[j].begin(), groups[j].end());
      std::sort(m.begin(), m.end());
      Characterized one;
      if (characterize(m, &one)) {
        groups2.push_back(std::move(m));
        res2.push_back(std::move(one));
        ok2.push_back(1);
      } else {  // the union is not one groove after all: keep the parts
        for (int j : idx) {
          groups2.push_back(groups[j]);
          res2.push_back(std::move(res[j]));
          ok2.push_back(ok[j]);
        }
      }
    }
    groups = std::move(groups2);
    res = std::move(res2);
    ok = std::move(ok2);
  }
  for (size_t i = 0; i < res.size(); ++i) {
    if (!ok[i]) continue;
    for (int k : res[i].removed) remove[k] = 1;
    scratches.push_back(std::move(res[i].df));
    scratch_points.push_back(std::move(res[i].points));
    scratch_centres.push_back(res[i].centre);
  }
  if (scratches.empty()) return;
  std::vector<CloudDefect> out;
  std::vector<std::vector<int>> out_pts;
  std::vector<Eigen::Vector2d> out_c;
  for (int k = 0; k < nd; ++k) {
    if (remove[k]) continue;
    out.push_back(std::move((*defects)[k]));
    out_pts.push_back(std::move((*defect_points)[k]));
    out_c.push_back((*centres)[k]);
  }
  for (size_t k = 0; k < scratches.size(); ++k) {
    out.push_back(std::move(scratches[k]));
    out_pts.push_back(std::move(scratch_points[k]));
    out_c.push_back(scratch_centres[k]);
  }
  *defects = std::move(out);
  *defect_points = std::move(out_pts);
  *centres = std::move(out_c);
}

}  // namespace cloud_internal
}  // namespace preflight
