// E2b (issue 22, beyond the thesis): the believed scanner pose registered to the CAD reference
// when it is too far off for the reference to be used as it is (cloud_internal.h).
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "inspect/cloud/cloud_internal.h"

namespace preflight {
namespace cloud_internal {

namespace {
// Huber weight of a residual (m).
double Huber(double r, double k) { return std::abs(r) <= k ? 1.0 : k / std::abs(r); }

constexpr double kStep = 2e-3;  // finite-difference step of the gradient (m)

// Gradient of the reference's signed distance at a (central differences); false where undefined.
bool Gradient(const ReferenceSurface& reference, const Eigen::Vector3d& a, Eigen::Vector3d* g) {
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[k] = kStep;
    const std::optional<double> rp = reference(a + e), rm = reference(a - e);
    if (!rp || !rm || !std::isfinite(*rp) || !std::isfinite(*rm)) return false;
    (*g)[k] = (*rp - *rm) / (2 * kStep);
  }
  return true;
}
}  // namespace

ReferenceRegistration RegisterToReference(const std::vector<Eigen::Vector3d>& points_S, const Eigen::Isometry3d& X_AS,
                                          const ReferenceSurface& reference, double band) {
  ReferenceRegistration out;
  out.X_AS = X_AS;
  // ≤ 1500 points by a deterministic stride: 6 unknowns, a smooth skin.
  std::vector<Eigen::Vector3d> p;
  const size_t stride = std::max<size_t>(1, points_S.size() / 1500);
  for (size_t i = 0; i < points_S.size(); i += stride)
    if (points_S[i].allFinite()) p.push_back(points_S[i]);
  if (p.size() < 50) {
    out.note = "too few points to register";
    return out;
  }
  constexpr double kHuber = 5e-3;   // defects and rivets are outliers of a few mm
  Eigen::Isometry3d X = X_AS;
  double median = 0;
  for (int it = 0; it < 30; ++it) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& q : p) c += X * q;
    c /= static_cast<double>(p.size());
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    std::vector<double> abs_r;
    abs_r.reserve(p.size());
    for (const auto& q : p) {
      const Eigen::Vector3d a = X * q;
      const std::optional<double> r = reference(a);
      if (!r || !std::isfinite(*r) || std::abs(*r) > band) continue;
      Eigen::Vector3d g;
      if (!Gradient(reference, a, &g)) continue;
      // A twist (ω, v) about the centroid moves a to a + ω × (a − c) + v.
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = (a - c).cross(g);
      J.tail<3>() = g;
      const double w = Huber(*r, kHuber);
      H += w * J * J.transpose();
      b += w * J * *r;
      abs_r.push_back(std::abs(*r));
    }
    if (abs_r.size() < p.size() / 4) {
      out.note = "the reference is defined for too few points (" + std::to_string(abs_r.size()) + " of " +
                 std::to_string(p.size()) + ")";
      return out;
    }
    auto mid = abs_r.begin() + static_cast<std::ptrdiff_t>(abs_r.size() / 2);
    std::nth_element(abs_r.begin(), mid, abs_r.end());
    median = *mid;
    // Levenberg–Marquardt damping: the directions the skin does not constrain (a rotation
    // about the axis of a surface of revolution, a slide along a cylinder) stay where they are.
    const double lambda = 1e-6 * H.trace() + 1e-12;
    const Eigen::Matrix<double, 6, 1> delta = (H + lambda * Eigen::Matrix<double, 6, 6>::Identity()).ldlt().solve(-b);
    if (!delta.allFinite()) break;
    const Eigen::Vector3d w = delta.head<3>(), v = delta.tail<3>();
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    if (w.norm() > 0) step.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    step.translation() = c - step.linear() * c + v;
    X = step * X;
    if (v.norm() < 1e-5 && w.norm() < 1e-6) break;
  }
  out.X_AS = X;
  out.median_residual = median;
  out.ok = median < 0.01;
  // The skin must face the scanner: a fit onto the far side of the reference (a sphere's inside,
  // the other side of the fuselage) has its outward normals pointing away from it.
  if (out.ok) {
    const Eigen::Vector3d eye = X.translation();
    int facing = 0, n = 0;
    for (size_t i = 0; i < p.size(); i += 10) {
      const Eigen::Vector3d a = X * p[i];
      Eigen::Vector3d g;
      if (!Gradient(reference, a, &g)) continue;
      ++n;
      facing += g.dot(eye - a) > 0;
    }
    if (n == 0 || facing < 0.9 * n) {
      out.ok = false;
      out.note = "the registered skin faces away from the scanner (" + std::to_string(facing) + " of " +
                 std::to_string(n) + " points facing)";
      return out;
    }
  }
  const Eigen::Isometry3d D = X * X_AS.inverse();
  out.translation = D.translation().norm();
  out.rotation = Eigen::AngleAxisd(D.linear()).angle();
  if (!out.ok) out.note = "registration left a median distance of " + std::to_string(median * 1e3) + " mm";
  return out;
}

}  // namespace cloud_internal
}  // namespace preflight
