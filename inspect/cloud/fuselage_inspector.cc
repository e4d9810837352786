// The fuselage 3D inspector: options, orchestration, D4 labelling and E4 (thesis §4.5).
#include "inspect/cloud/fuselage_inspector.h"

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <numeric>
#include <sstream>

#include "inspect/cloud/cloud_internal.h"
#include "sim/error.h"
#include "sim/frames.h"
#include "sim/scanner_rig.h"

namespace preflight {
namespace cloud_internal {

void Grid2::Build(const std::vector<Eigen::Vector3d>& p, double cell_size) {
  cell = cell_size;
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (const auto& q : p) {
    xmin = std::min(xmin, q.x());
    xmax = std::max(xmax, q.x());
    ymin = std::min(ymin, q.y());
    ymax = std::max(ymax, q.y());
  }
  if (p.empty()) xmin = xmax = ymin = ymax = 0;
  // Keep the grid bounded (≤ 16 M cells) whatever the cloud: enlarge the cell if needed.
  while ((xmax - xmin) / cell * (ymax - ymin) / cell > 16.0e6) cell *= 1.5;
  x0 = xmin;
  y0 = ymin;
  w = static_cast<int>(std::floor((xmax - xmin) / cell)) + 1;
  h = static_cast<int>(std::floor((ymax - ymin) / cell)) + 1;
  std::vector<int> cell_of(p.size());
  start.assign(static_cast<size_t>(w) * h + 1, 0);
  for (size_t i = 0; i < p.size(); ++i) {
    cell_of[i] = CellY(p[i].y()) * w + CellX(p[i].x());
    ++start[cell_of[i] + 1];
  }
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  index.assign(p.size(), 0);
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (size_t i = 0; i < p.size(); ++i) index[fill[cell_of[i]]++] = static_cast<int>(i);
}

void Poly2::Monomials(double x, double y, double* m) const {
  const double u = (x - cx) / scale, v = (y - cy) / scale;
  double pu[5] = {1, u, u * u, u * u * u, u * u * u * u};
  double pv[5] = {1, v, v * v, v * v * v, v * v * v * v};
  int k = 0;
  for (int deg = 0; deg <= order; ++deg)
    for (int j = 0; j <= deg; ++j) m[k++] = pu[deg - j] * pv[j];
}

double Poly2::Eval(double x, double y) const {
  double m[15];
  Monomials(x, y, m);
  double z = 0;
  for (int k = 0; k < c.size(); ++k) z += c[k] * m[k];
  return z;
}

bool Poly2::Fit(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                const std::vector<double>& w) {
  const int n = NumTerms(order);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  double m[15];
  int used = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (w[i] <= 0) continue;
    Monomials(x[i], y[i], m);
    for (int r = 0; r < n; ++r) {
      b[r] += w[i] * m[r] * z[i];
      for (int s = r; s < n; ++s) A(r, s) += w[i] * m[r] * m[s];
    }
    ++used;
  }
  if (used < 2 * n) return false;
  A.triangularView<Eigen::StrictlyLower>() = A.transpose().triangularView<Eigen::StrictlyLower>();
  Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
  if (ldlt.info() != Eigen::Success) return false;
  c = ldlt.solve(b);
  if (!c.allFinite()) return false;
  // Reject near-singular systems (points on a line): relative residual of the solve.
  if ((A * c - b).norm() > 1e-6 * (b.norm() + 1e-300)) return false;
  return true;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

}  // namespace cloud_internal

namespace {
using cloud_internal::DetectionData;
using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

bool Fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  return false;
}

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

/// Spacing estimate: occupied area of a coarse occupancy grid / N, refined once at 3 × spacing.
double EstimateSpacing(const std::vector<Eigen::Vector3d>& p) {
  double cell = 5e-3;
  double spacing = cell;
  for (int pass = 0; pass < 2; ++pass) {
    cloud_internal::Grid2 g;
    g.Build(p, cell);
    int64_t occupied = 0;
    for (int c = 0; c + 1 < static_cast<int>(g.start.size()); ++c) occupied += g.start[c + 1] > g.start[c];
    spacing = std::sqrt(static_cast<double>(occupied) * g.cell * g.cell / std::max<size_t>(p.size(), 1));
    cell = std::max(3.0 * spacing, 1e-5);
  }
  return spacing;
}
}  // namespace

const char* ToString(CloudDefectType type) {
  switch (type) {
    case CloudDefectType::kDent: return "dent";
    case CloudDefectType::kProtrusion: return "protrusion";
    case CloudDefectType::kScratch: return "scratch";
    case CloudDefectType::kFeature: return "feature";
  }
  return "?";
}

int CloudInspectionResult::NumDefects() const {
  int n = 0;
  for (const auto& d : defects) n += d.type != CloudDefectType::kFeature;
  return n;
}

bool CloudInspectorOptions::IsValid(std::string* error) const {
  struct Positive { const char* name; double v; };
  for (const Positive& p : {Positive{"mls_radius", mls_radius}, Positive{"normal_radius", normal_radius},
                            Positive{"merge_distance", merge_distance}, Positive{"fit_margin_min", fit_margin_min},
                            Positive{"point_depth_threshold", point_depth_threshold},
                            Positive{"min_defect_depth", min_defect_depth}, Positive{"noise_sigma", noise_sigma},
                            Positive{"scratch_min_aspect", scratch_min_aspect},
                            Positive{"feature_max_size", feature_max_size},
                            Positive{"feature_max_depth", feature_max_depth},
                            Positive{"feature_line_tolerance", feature_line_tolerance},
                            Positive{"feature_spacing_tolerance", feature_spacing_tolerance},
                            Positive{"plateau_min_size", plateau_min_size}, Positive{"plateau_fraction", plateau_fraction},
                            Positive{"residual_threshold", residual_threshold},
                            Positive{"scratch_line_length", scratch_line_length},
                            Positive{"scratch_line_z", scratch_line_z},
                            Positive{"scratch_merge_angle", scratch_merge_angle},
                            Positive{"scratch_merge_gap", scratch_merge_gap}}) {
    if (!std::isfinite(p.v) || p.v <= 0)
      return Fail(error, std::string(p.name) + " = " + Num(p.v) + ": must be finite and > 0");
  }
  for (const Positive& p : {Positive{"region_radius", region_radius}, Positive{"grid_cell", grid_cell},
                            Positive{"min_radius_spacings", min_radius_spacings},
                            Positive{"radius_noise_margin", radius_noise_margin},
                            Positive{"fit_exclusion_fraction", fit_exclusion_fraction}}) {
    if (!std::isfinite(p.v) || p.v < 0)
      return Fail(error, std::string(p.name) + " = " + Num(p.v) + ": must be finite and >= 0 (0 = automatic)");
  }
  if (!std::isfinite(angle_threshold) || angle_threshold <= 0 || angle_threshold >= M_PI / 2)
    return Fail(error, "angle_threshold = " + Num(angle_threshold) +
                           " rad: must be in (0, pi/2) (thesis: 0.25 deg = 0.00436 rad)");
  if (!std::isfinite(curvature_threshold) || curvature_threshold <= 0 || curvature_threshold > 1)
    return Fail(error, "curvature_threshold = " + Num(curvature_threshold) + ": must be in (0, 1] (thesis: 0.3)");
  if (!std::isfinite(sound_min_fraction) || sound_min_fraction <= 0 || sound_min_fraction > 1)
    return Fail(error, "sound_min_fraction = " + Num(sound_min_fraction) + ": must be in (0, 1]");
  if (surface_fit_order < 2 || surface_fit_order > 4)
    return Fail(error, "surface_fit_order = " + std::to_string(surface_fit_order) +
                           ": must be 2 (thesis), 3 or 4");
  if (min_neighbors < 6)
    return Fail(error, "min_neighbors = " + std::to_string(min_neighbors) + ": must be >= 6 (a quadric has 6 terms)");
  if (region_neighbors < 3)
    return Fail(error, "region_neighbors = " + std::to_string(region_neighbors) + ": must be >= 3");
  if (min_defect_points < 1)
    return Fail(error, "min_defect_points = " + std::to_string(min_defect_points) + ": must be >= 1");
  if (feature_min_count < 2)
    return Fail(error, "feature_min_count = " + std::to_string(feature_min_count) + ": must be >= 2");
  if (num_threads < 1)
    return Fail(error, "num_threads = " + std::to_string(num_threads) + ": must be >= 1");
  if (min_points < 50)
    return Fail(error, "min_points = " + std::to_string(min_points) + ": must be >= 50");
  if (point_depth_threshold > min_defect_depth)
    return Fail(error, "point_depth_threshold = " + Num(point_depth_threshold) +
                           " must not exceed min_defect_depth = " + Num(min_defect_depth));
  return true;
}

CloudInspectorOptions OptionsForScanner(const ScannerRigConfig& scanner) {
  CloudInspectorOptions o;
  o.noise_sigma = scanner.accuracy;
  o.mls_radius = std::max(3.0e-3, 6.0 * scanner.resolution);
  o.normal_radius = o.mls_radius;
  return o;
}

double SuggestAngleThreshold(double d_min, double D_max, double sigma, double spacing, double normal_radius) {
  for (double v : {d_min, D_max, sigma, spacing, normal_radius}) {
    if (!std::isfinite(v) || v <= 0)
      throw InputError("SuggestAngleThreshold: arguments must be finite and > 0 (got d_min=" + Num(d_min) +
                       ", D_max=" + Num(D_max) + ", sigma=" + Num(sigma) + ", spacing=" + Num(spacing) +
                       ", normal_radius=" + Num(normal_radius) + ")");
  }
  if (d_min >= D_max / 2)
    throw InputError("SuggestAngleThreshold: d_min = " + Num(d_min) + " must be < D_max/2 = " + Num(D_max / 2) +
                     " (a spherical cap is at most a hemisphere)");
  const double theta = std::atan2(4 * d_min * D_max, D_max * D_max - 4 * d_min * d_min);  // rim tilt
  const double rho = 1.6 * spacing;                                                        // growth step
  const double r = normal_radius;
  const double signal = theta * rho / (2 * r);
  const double k = std::max(6.0, M_PI * r * r / (spacing * spacing));
  const double sigma_s = sigma * std::sqrt(6.0 / k);
  const double sigma_n = 2 * sigma_s / (r * std::sqrt(k));
  const double sigma_diff = sigma_n * std::sqrt(std::min(2.0, 8 * rho / (M_PI * r)));
  return std::max(0.5 * signal, 3 * sigma_diff);
}

namespace {

// Largest neighbourhood radius the automatic rules may choose (m): beyond it the MLS would
// flatten the smallest dents of interest (15 mm).
constexpr double kMaxAutoRadius = 12.0e-3;

// E3 applied to the radius (see SuggestAngleThreshold for the model): the neighbour-normal
// difference noise is σ_Δ(r) = A / r^3.5 with A = (2√6 σ s² / π) · sqrt(8 · 1.6 s / π); the
// smallest r with 3 σ_Δ(r) ≤ margin · αth.
double NoiseFloorRadius(double sigma, double spacing, double alpha, double margin) {
  const double A = 2.0 * std::sqrt(6.0) * sigma * spacing * spacing / M_PI * std::sqrt(8.0 * 1.6 * spacing / M_PI);
  return std::pow(3.0 * A / (margin * alpha), 1.0 / 3.5);
}

}  // namespace

// The reference gives heights within this of it (m); the registration (E2b) reads it out to
// kRegistrationBand: the SPEC's navigation error is up to 1 m, but the survey re-plan
// (inspect/cloud/survey.h) already put the skin at the standoff along the axis.
constexpr double kReferenceBand = 0.1;
constexpr double kRegistrationBand = 0.6;

FuselageInspector::FuselageInspector(CloudInspectorOptions options) : options_(std::move(options)) {}

CloudInspectionResult FuselageInspector::Inspect(const std::vector<Eigen::Vector3d>& points_S,
                                                 const Eigen::Isometry3d& X_AS,
                                                 const ReferenceSurface& reference) const {
  const auto t_start = Clock::now();
  CloudInspectionResult result;
  result.options = options_;
  std::string why;
  if (!options_.IsValid(&why)) {
    result.status = CloudInspectionStatus::kInvalidOptions;
    result.reason = "invalid options: " + why;
    return result;
  }
  CloudInspectorOptions o = options_;  // automatic values are resolved below
  auto finish = [&](CloudInspectionStatus status, const std::string& reason) {
    result.status = status;
    result.reason = reason;
    result.timings.total = Seconds(t_start, Clock::now());
    return result;
  };
  if (!X_AS.matrix().allFinite()) return finish(CloudInspectionStatus::kInconclusive, "believed pose X_AS is not finite");

  DetectionData d;
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(points_S.size());
  for (const auto& p : points_S)
    if (p.allFinite()) pts.push_back(p);
  result.num_points = static_cast<int>(pts.size());
  if (static_cast<int>(pts.size()) < o.min_points)
    return finish(CloudInspectionStatus::kInconclusive,
                  "cloud has " + std::to_string(pts.size()) + " valid points, fewer than min_points = " +
                      std::to_string(o.min_points) + ": no verdict");

  // Pre-projection frame Q0 for neighbour search (§4.5.2.1 assumption: the cloud is close to a
  // plane): centroid + PCA plane, z towards the scanner origin.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : pts) centroid += p;
  centroid /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - centroid) * (p - centroid).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  if (es.info() != Eigen::Success || es.eigenvalues()(1) <= 1e-12 * es.eigenvalues()(2) ||
      !(es.eigenvalues()(2) > 0))
    return finish(CloudInspectionStatus::kInconclusive, "degenerate cloud (points on a line or a single point)");
  Eigen::Vector3d z = es.eigenvectors().col(0);
  if (z.dot(-centroid) < 0) z = -z;  // towards the scanner at the origin of S
  Eigen::Vector3d x = es.eigenvectors().col(2);
  x = (x - x.dot(z) * z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  d.R_SQ.col(0) = x;
  d.R_SQ.col(1) = y;
  d.R_SQ.col(2) = z;
  d.t_SQ = centroid;
  d.raw_Q.resize(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) d.raw_Q[i] = d.R_SQ.transpose() * (pts[i] - centroid);
  d.spacing = EstimateSpacing(d.raw_Q);
  result.spacing = d.spacing;
  // Sparse (decimated) clouds: keep enough neighbours in the MLS / PCA neighbourhoods.
  {
    double r = o.min_radius_spacings * d.spacing;
    if (o.radius_noise_margin > 0) r = std::max(r, NoiseFloorRadius(o.noise_sigma, d.spacing, o.angle_threshold,
                                                                    o.radius_noise_margin));
    r = std::min(r, kMaxAutoRadius);
    o.mls_radius = std::max(o.mls_radius, r);
    o.normal_radius = std::max(o.normal_radius, r);
    result.options.mls_radius = o.mls_radius;
    result.options.normal_radius = o.normal_radius;
  }
  d.region_radius = o.region_radius > 0 ? o.region_radius : 1.6 * d.spacing;
  result.options.region_radius = d.region_radius;
  if (result.options.grid_cell <= 0) result.options.grid_cell = d.spacing;

  // D1–D3.
  if (o.backend == CloudBackend::kPcl) {
    if (!RunD1D3Pcl(o, &d, &result.timings, &why))
      return finish(CloudInspectionStatus::kInconclusive, "PCL detection failed: " + why);
  } else {
    RunD1D2Grid(o, &d, &result.timings);
    const auto t3 = Clock::now();
    RunD3Grid(o, &d);
    result.timings.d3_segmentation = Seconds(t3, Clock::now());
  }
  result.num_regions = static_cast<int>(d.region_size.size());

  // D4 (§4.5.1.4): the largest smooth region(s) are the sound skin, the rest are candidates.
  const auto t4 = Clock::now();
  const int n = static_cast<int>(d.raw_Q.size());
  int largest = 0;
  for (int r = 1; r < static_cast<int>(d.region_size.size()); ++r)
    if (d.region_size[r] > d.region_size[largest]) largest = r;
  std::vector<uint8_t> sound_region(d.region_size.size(), 0);
  for (size_t r = 0; r < d.region_size.size(); ++r)
    sound_region[r] = static_cast<int>(r) == largest || d.region_size[r] >= o.sound_min_fraction * n;
  d.cand_rg.assign(n, 0);
  for (int i = 0; i < n; ++i) d.cand_rg[i] = !sound_region[d.region[i]] && !d.border[i];

  // Heights: z in Q0, or the signed distance to the reference surface (E2) mapped through the
  // believed pose (registered locally in C3).
  d.height.resize(n);
  d.raw_height.resize(n);
  d.has_reference = static_cast<bool>(reference);
  if (d.has_reference) {
    // A height from the reference only within kReferenceBand of it: farther, the believed pose
    // (or the reference) is wrong, not the skin.
    auto defined = [](const std::optional<double>& h) { return h && std::isfinite(*h) && std::abs(*h) < kReferenceBand; };
    // Heights through X; returns how many points have none (d.valid cleared for them).
    const std::vector<uint8_t> valid_in = d.valid;
    auto fill = [&](const Eigen::Isometry3d& X) {
      int m = 0;
      d.valid = valid_in;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d s_S = d.R_SQ * d.smooth_Q[i] + d.t_SQ;
        const Eigen::Vector3d r_S = d.R_SQ * d.raw_Q[i] + d.t_SQ;
        const std::optional<double> hs = reference(X * s_S);
        const std::optional<double> hr = reference(X * r_S);
        if (!defined(hs) || !defined(hr)) {
          ++m;
          d.valid[i] = 0;
          d.height[i] = d.smooth_Q[i].z();
          d.raw_height[i] = d.raw_Q[i].z();
        } else {
          d.height[i] = *hs;
          d.raw_height[i] = *hr;
        }
      }
      return m;
    };
    int missing = fill(X_AS);
    std::string registration_note;
    if (missing > n / 2) {
      // E2b (issue 22): the believed pose is too far off for the reference: register it first.
      std::vector<Eigen::Vector3d> s_S(n);
      for (int i = 0; i < n; ++i) s_S[i] = d.R_SQ * d.smooth_Q[i] + d.t_SQ;
      const cloud_internal::ReferenceRegistration reg =
          cloud_internal::RegisterToReference(s_S, X_AS, reference, kRegistrationBand);
      if (reg.ok) {
        const int m = fill(reg.X_AS);
        if (m <= n / 2) {
          missing = m;
          result.reference_registered = true;
          result.registration_translation = reg.translation;
          result.registration_rotation = reg.rotation;
        } else {
          registration_note = "; registered to it, still undefined for " + std::to_string(m);
          missing = fill(X_AS);
        }
      } else {
        registration_note = "; not registered: " + reg.note;
      }
    }
    if (missing > n / 2)
      return finish(CloudInspectionStatus::kInconclusive,
                    "reference surface undefined for " + std::to_string(missing) + " of " + std::to_string(n) +
                        " points (believed pose too far off, or wrong reference)" + registration_note);
  } else {
    for (int i = 0; i < n; ++i) {
      d.height[i] = d.smooth_Q[i].z();
      d.raw_height[i] = d.raw_Q[i].z();
    }
  }

  // E4: robust global surface fitted to the sound skin; σ_s from its residuals. Subsampled to
  // ≤ 40 000 points (deterministic stride) — plenty for ≤ 15 coefficients.
  {
    cloud_internal::Poly2 poly;
    poly.order = d.has_reference ? 2 : std::max(2, o.surface_fit_order);
    double xmin = 1e300, xmax = -1e300;
    for (const auto& p : d.raw_Q) {
      xmin = std::min(xmin, std::min(p.x(), p.y()));
      xmax = std::max(xmax, std::max(p.x(), p.y()));
    }
    poly.scale = std::max(0.5 * (xmax - xmin), 1e-6);
    const int stride = std::max(1, n / 40000);
    std::vector<double> xs, ys, zs, ws;
    std::vector<int> ids;
    for (int i = 0; i < n; i += stride) {
      if (d.cand_rg[i] || !d.valid[i]) continue;
      xs.push_back(d.smooth_Q[i].x());
      ys.push_back(d.smooth_Q[i].y());
      zs.push_back(d.height[i]);
      ws.push_back(1.0);
      ids.push_back(i);
    }
    bool ok = poly.Fit(xs, ys, zs, ws);
    double sigma = o.noise_sigma;
    for (int iter = 0; ok && iter < 3; ++iter) {
      std::vector<double> ares(xs.size());
      for (size_t k = 0; k < xs.size(); ++k) ares[k] = std::abs(zs[k] - poly.Eval(xs[k], ys[k]));
      sigma = std::max(1.4826 * cloud_internal::Median(ares), 1e-7);
      for (size_t k = 0; k < xs.size(); ++k) ws[k] = ares[k] < 3.0 * sigma ? 1.0 : 0.0;  // trim dents
      ok = poly.Fit(xs, ys, zs, ws);
    }
    if (ok) {
      std::vector<double> ares(xs.size());
      for (size_t k = 0; k < xs.size(); ++k) ares[k] = std::abs(zs[k] - poly.Eval(xs[k], ys[k]));
      sigma = std::max(1.4826 * cloud_internal::Median(ares), 1e-7);
    }
    d.sigma_s = sigma;
    d.cand_res.assign(n, 0);
    if (ok && o.residual_detection) {
      const double thr = std::max(o.residual_threshold, 3.5 * sigma);
      for (int i = 0; i < n; ++i)
        d.cand_res[i] = d.valid[i] && !d.border[i] && std::abs(d.height[i] - poly.Eval(d.smooth_Q[i].x(), d.smooth_Q[i].y())) > thr;
    }
  }
  result.smoothed_noise = d.sigma_s;
  int cands = 0;
  for (int i = 0; i < n; ++i) cands += d.cand_rg[i] || d.cand_res[i];
  result.num_candidate_points = cands;
  result.timings.d4_labelling = Seconds(t4, Clock::now());

  // C1–C4, E1.
  cloud_internal::Characterize(o, d, X_AS, &result);

  std::ostringstream reason;
  int dents = 0, prot = 0, scratches = 0, features = 0;
  for (const auto& df : result.defects) {
    dents += df.type == CloudDefectType::kDent;
    prot += df.type == CloudDefectType::kProtrusion;
    scratches += df.type == CloudDefectType::kScratch;
    features += df.type == CloudDefectType::kFeature;
  }
  if (result.NumDefects() == 0) {
    reason << "no defect in " << n << " points";
  } else {
    reason << result.NumDefects() << " defect(s): " << dents << " dent(s), " << prot << " protrusion(s), "
           << scratches << " scratch(es)";
    for (const auto& df : result.defects) {
      if (df.type == CloudDefectType::kFeature) continue;
      reason << "; deepest " << ToString(df.type) << " " << std::abs(df.depth) * 1e3 << " mm at A("
             << df.centre_A.x() << ", " << df.centre_A.y() << ", " << df.centre_A.z() << ")";
      break;
    }
  }
  if (features) reason << "; " << features << " screw/rivet feature(s) ignored";
  reason << " (sigma_s " << d.sigma_s * 1e3 << " mm)";
  return finish(CloudInspectionStatus::kOk, reason.str());
}

}  // namespace preflight
