#pragma once
/// @file Internals of the fuselage inspector shared by its .cc files (no PCL/OpenCV here).
/// Not part of the public API.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "inspect/cloud/fuselage_inspector.h"
#include "sim/parallel.h"

namespace preflight {
namespace cloud_internal {

/// The project's static-range parallel loop (sim/parallel.h).
template <typename F>
void ParallelFor(int n, int threads, F&& f, int grain = 2000) {
  ParallelForStatic(n, threads, std::forward<F>(f), grain);
}

/// Regular grid over (x, y) of points in a projection frame, points bucketed per cell (CSR,
/// ascending index inside a cell: deterministic).
struct Grid2 {
  double cell = 1e-3;
  double x0 = 0, y0 = 0;
  int w = 0, h = 0;
  std::vector<int> start;  // size w*h+1
  std::vector<int> index;  // point indices

  void Build(const std::vector<Eigen::Vector3d>& p, double cell_size);
  int CellX(double x) const { return std::clamp(static_cast<int>(std::floor((x - x0) / cell)), 0, w - 1); }
  int CellY(double y) const { return std::clamp(static_cast<int>(std::floor((y - y0) / cell)), 0, h - 1); }
  /// Calls f(j) for every point j with (x, y) within `radius` (2D) of (x, y).
  template <typename F>
  void ForEachInRadius(const std::vector<Eigen::Vector3d>& p, double x, double y, double radius, F&& f) const {
    const double r2 = radius * radius;
    const int cx0 = CellX(x - radius), cx1 = CellX(x + radius);
    const int cy0 = CellY(y - radius), cy1 = CellY(y + radius);
    for (int cy = cy0; cy <= cy1; ++cy) {
      for (int cx = cx0; cx <= cx1; ++cx) {
        const int c = cy * w + cx;
        for (int k = start[c]; k < start[c + 1]; ++k) {
          const int j = index[k];
          const double dx = p[j].x() - x, dy = p[j].y() - y;
          if (dx * dx + dy * dy <= r2) f(j, dx, dy);
        }
      }
    }
  }
};

/// Bivariate polynomial z = Σ c_ij ((x−cx)/s)^i ((y−cy)/s)^j, i + j ≤ order.
struct Poly2 {
  int order = 2;
  double cx = 0, cy = 0, scale = 1;
  Eigen::VectorXd c;
  static int NumTerms(int order) { return (order + 1) * (order + 2) / 2; }
  void Monomials(double x, double y, double* m) const;
  double Eval(double x, double y) const;
  /// Weighted least squares; false when singular or too few points.
  bool Fit(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
           const std::vector<double>& w);
};

/// Median of a copy (nth_element); 0 for empty.
double Median(std::vector<double> v);

/// Everything the detection stages produce, in the projection frame Q0 (origin at the cloud
/// centroid, z towards the scanner, from a PCA plane fit of the raw cloud).
struct DetectionData {
  Eigen::Matrix3d R_SQ = Eigen::Matrix3d::Identity();  // p_S = R_SQ p_Q + t_SQ
  Eigen::Vector3d t_SQ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> raw_Q;
  std::vector<Eigen::Vector3d> smooth_Q;
  std::vector<Eigen::Vector3d> normal_Q;
  std::vector<float> curvature;
  std::vector<uint8_t> valid;       // D1/D2 had enough neighbours
  /// Cloud border: the MLS neighbourhood is one-sided (its centroid is off the point by more
  /// than a quarter of the radius), so the fit extrapolates and its noise is larger. Border points
  /// smooth and fit like the others but are never defect candidates.
  std::vector<uint8_t> border;
  std::vector<int> region;          // D3 region id per point
  std::vector<int> region_size;
  std::vector<uint8_t> cand_rg;     // D4: not sound
  std::vector<uint8_t> cand_res;    // E4
  std::vector<double> height;       // smoothed height used by E4/C3 (z or reference distance)
  std::vector<double> raw_height;   // raw height (E6)
  bool has_reference = false;
  double spacing = 0;
  double region_radius = 0;
  double sigma_s = 0;
  Grid2 grid;                       // over smooth_Q... built on raw_Q in Q0
};

// detection.cc
void RunD1D2Grid(const CloudInspectorOptions& o, DetectionData* d, CloudStageTimings* t);
void RunD3Grid(const CloudInspectorOptions& o, DetectionData* d);
/// false + reason when PCL fails (converted exception).
bool RunD1D3Pcl(const CloudInspectorOptions& o, DetectionData* d, CloudStageTimings* t, std::string* why);

/// What the scratch stage (E8) needs from the characterization: the cloud in the projection
/// frame Q1 (§4.5.2.1) and its grid.
struct ScratchContext {
  const std::vector<Eigen::Vector3d>* s1 = nullptr;  // smoothed points in Q1
  const std::vector<double>* h = nullptr;             // smoothed heights (Q1 z or reference distance)
  const std::vector<double>* rh = nullptr;            // raw heights
  const DetectionData* d = nullptr;
  const Grid2* img = nullptr;                         // grid over s1 (x, y)
  Eigen::Matrix3d R_SQ1 = Eigen::Matrix3d::Identity();
  Eigen::Isometry3d X_AS = Eigen::Isometry3d::Identity();
};

// scratches.cc
/// E8: line detector on the raw residual, merging of collinear groove fragments (C4 blobs and
/// line components) into scratches, per-section groove depth. `defects`, `defect_points` (their
/// point indices) and `centres` (x, y in Q1) are parallel; merged fragments are replaced.
/// A scratch's CloudDefect::length is its length along the groove: the polyline through the
/// per-section centreline points plus one section (the arc length of a bent scratch, not the
/// chord of an oriented box); the sections follow the groove beyond the detected fragments
/// (and its bends) while they stay significant, up to the cloud's end.
void FindScratches(const CloudInspectorOptions& o, const ScratchContext& in, std::vector<CloudDefect>* defects,
                   std::vector<std::vector<int>>* defect_points, std::vector<Eigen::Vector2d>* centres);

// characterization.cc
/// C1–C4 and E1. Appends defects to `result`.
void Characterize(const CloudInspectorOptions& o, const DetectionData& d, const Eigen::Isometry3d& X_AS,
                  CloudInspectionResult* result);

/// E2b (issue 22): the believed pose registered to the reference surface. The robot's
/// navigation error (up to 1 m, SPEC §2) puts the believed skin farther from the CAD than the
/// polynomial correction of C3 can absorb: `points_S` (the cloud, S) mapped by `X_AS` are moved
/// by the 6-DoF rigid motion that brings them onto the reference (Gauss–Newton on the signed
/// distance, Huber-weighted, gradients by central differences, Levenberg–Marquardt damping for
/// the directions the skin does not constrain), using the reference where |distance| ≤ `band`.
struct ReferenceRegistration {
  bool ok = false;                 ///< median |distance| after < 1 cm
  Eigen::Isometry3d X_AS = Eigen::Isometry3d::Identity();
  double median_residual = 0;      ///< m
  double translation = 0, rotation = 0;  ///< of the correction X_AS_registered · X_AS⁻¹ (m, rad)
  std::string note;                ///< why not, when !ok
};
ReferenceRegistration RegisterToReference(const std::vector<Eigen::Vector3d>& points_S, const Eigen::Isometry3d& X_AS,
                                          const ReferenceSurface& reference, double band);

}  // namespace cloud_internal
}  // namespace preflight
