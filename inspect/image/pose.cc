// §3.6.1.6 pose re-estimation: PnP by Levenberg–Marquardt and the image points of a contour.

#include <Eigen/Core>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "inspect/image/image_internal.h"
#include "sim/frames.h"
#include "sim/pointing.h"

namespace preflight::image {

PnpResult SolvePnp(const std::vector<Eigen::Vector3d>& p_A, const std::vector<Eigen::Vector2d>& px,
                   const CameraIntrinsics& k, const Eigen::Isometry3d& X_AC_guess, double max_rms_px) {
  PnpResult r;
  if (p_A.size() != px.size() || p_A.size() < 4) {
    r.reason = "PnP needs >= 4 correspondences, got " + std::to_string(std::min(p_A.size(), px.size()));
    return r;
  }
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < p_A.size(); ++i) {
    obj.emplace_back(p_A[i].x(), p_A[i].y(), p_A[i].z());
    img.emplace_back(px[i].x(), px[i].y());
  }
  // OpenCV's (rvec, tvec) map A into C: X_CA.
  const Eigen::Isometry3d X_CA_guess = X_AC_guess.inverse();
  cv::Mat R_cv, rvec, tvec;
  cv::eigen2cv(Eigen::Matrix3d(X_CA_guess.linear()), R_cv);
  cv::Rodrigues(R_cv, rvec);
  cv::eigen2cv(Eigen::Vector3d(X_CA_guess.translation()), tvec);
  const cv::Mat K = CameraMatrix(k), D = DistortionCoeffs(k);
  bool ok = false;
  try {
    ok = cv::solvePnP(obj, img, K, D, rvec, tvec, /*useExtrinsicGuess=*/true, cv::SOLVEPNP_ITERATIVE);
  } catch (const cv::Exception& e) {
    r.reason = std::string("solvePnP failed: ") + e.what();
    return r;
  }
  if (!ok || !cv::checkRange(rvec) || !cv::checkRange(tvec)) {
    r.reason = "solvePnP did not converge";
    return r;
  }
  cv::Rodrigues(rvec, R_cv);
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  cv::cv2eigen(R_cv, R);
  cv::cv2eigen(tvec, t);
  Eigen::Isometry3d X_CA = Eigen::Isometry3d::Identity();
  X_CA.linear() = R;
  X_CA.translation() = t;
  for (const auto& p : p_A)
    if ((X_CA * p).z() <= 0) {
      r.reason = "PnP put the item behind the camera";
      return r;
    }
  std::vector<cv::Point2d> proj;
  cv::projectPoints(obj, rvec, tvec, K, D, proj);
  double ss = 0;
  for (size_t i = 0; i < proj.size(); ++i) ss += std::pow(cv::norm(proj[i] - img[i]), 2);
  r.rms_px = std::sqrt(ss / proj.size());
  r.X_AC = X_CA.inverse();
  if (r.rms_px > max_rms_px) {
    r.reason = "PnP reprojection rms " + std::to_string(r.rms_px) + " px above " + std::to_string(max_rms_px);
    return r;
  }
  r.ok = true;
  return r;
}

namespace {

// Robot pose from the 4 parameters (x, y, z, heading) around a reference pose: translation
// added in A, heading added about +Z_A (roll and pitch of the reference kept).
Eigen::Isometry3d RobotPose(const Eigen::Isometry3d& ref, const Eigen::Vector4d& q) {
  Eigen::Isometry3d X = ref;
  X.translation() += q.head<3>();
  X.linear() = RotZ(q[3]) * ref.linear();
  return X;
}

bool Residuals(const std::vector<Eigen::Vector3d>& p_A, const std::vector<Eigen::Vector2d>& px,
               const PtzCameraConfig& cam, const PtzState& s, const Eigen::Isometry3d& X_AR, Eigen::VectorXd* r) {
  r->resize(2 * p_A.size());
  for (size_t i = 0; i < p_A.size(); ++i) {
    Eigen::Vector2d q;
    if (!ProjectPoint(cam, X_AR, s, p_A[i], &q)) return false;
    r->segment<2>(2 * i) = q - px[i];
  }
  return true;
}

}  // namespace

RobotPoseResult SolveRobotPose(const std::vector<Eigen::Vector3d>& p_A, const std::vector<Eigen::Vector2d>& px,
                               const PtzCameraConfig& cam, const PtzState& s, const Eigen::Isometry3d& X_AR_guess,
                               double max_rms_px) {
  RobotPoseResult res;
  if (p_A.size() != px.size() || p_A.size() < 3) {
    res.reason = "robot pose fit needs >= 3 correspondences";
    return res;
  }
  Eigen::Vector4d q = Eigen::Vector4d::Zero();
  Eigen::VectorXd r;
  if (!Residuals(p_A, px, cam, s, X_AR_guess, &r)) {
    res.reason = "a key point is behind the camera at the initial pose";
    return res;
  }
  double cost = r.squaredNorm(), lambda = 1e-3;
  const double h[4] = {1e-4, 1e-4, 1e-4, 1e-5};  // central-difference steps (m, rad)
  int it = 0;
  for (; it < 50; ++it) {
    Eigen::MatrixXd J(r.size(), 4);
    bool ok = true;
    for (int k = 0; k < 4 && ok; ++k) {
      Eigen::Vector4d qp = q, qm = q;
      qp[k] += h[k];
      qm[k] -= h[k];
      Eigen::VectorXd rp, rm;
      ok = Residuals(p_A, px, cam, s, RobotPose(X_AR_guess, qp), &rp) &&
           Residuals(p_A, px, cam, s, RobotPose(X_AR_guess, qm), &rm);
      if (ok) J.col(k) = (rp - rm) / (2 * h[k]);
    }
    if (!ok) break;
    const Eigen::Matrix4d JtJ = J.transpose() * J;
    const Eigen::Vector4d g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::Matrix4d A = JtJ;
      A.diagonal() *= (1 + lambda);
      const Eigen::Vector4d dq = A.ldlt().solve(-g);
      Eigen::VectorXd rn;
      if (dq.allFinite() && Residuals(p_A, px, cam, s, RobotPose(X_AR_guess, q + dq), &rn) && rn.squaredNorm() < cost) {
        const double rel = (cost - rn.squaredNorm()) / std::max(cost, 1e-12);
        q += dq;
        r = rn;
        cost = rn.squaredNorm();
        lambda = std::max(1e-9, lambda * 0.3);
        improved = true;
        if (rel < 1e-10 || dq.norm() < 1e-9) it = 1000;  // converged
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;  // at a minimum (no step decreases the cost)
  }
  res.iterations = std::min(it, 50);
  res.X_AR = RobotPose(X_AR_guess, q);
  res.X_AC = X_AC(cam, res.X_AR, s);
  res.rms_px = std::sqrt(cost / p_A.size());
  if (!std::isfinite(res.rms_px)) {
    res.reason = "robot pose fit diverged";
    return res;
  }
  if (res.rms_px > max_rms_px) {
    res.reason = "robot pose fit rms " + std::to_string(res.rms_px) + " px above " + std::to_string(max_rms_px);
    return res;
  }
  res.ok = true;
  return res;
}

bool ContourRayPoints(const std::vector<cv::Point>& contour, const cv::Point2d& centre,
                      const std::vector<cv::Point2d>& directions, std::vector<cv::Point2d>* points) {
  points->clear();
  const size_t n = contour.size();
  if (n < 3) return false;
  for (const cv::Point2d& d0 : directions) {
    const cv::Point2d d = d0 * (1.0 / std::max(cv::norm(d0), 1e-12));
    double best_t = -1;
    for (size_t i = 0; i < n; ++i) {
      const cv::Point2d a(contour[i]), b(contour[(i + 1) % n]);
      const cv::Point2d e = b - a;
      const double den = d.x * (-e.y) - d.y * (-e.x);  // solve centre + t d = a + u e
      if (std::abs(den) < 1e-12) continue;
      const cv::Point2d w = a - centre;
      const double t = (w.x * (-e.y) - w.y * (-e.x)) / den;
      const double u = (d.x * w.y - d.y * w.x) / den;
      if (t > 0 && u >= 0 && u <= 1 && t > best_t) best_t = t;
    }
    if (best_t < 0) return false;
    points->push_back(centre + best_t * d);
  }
  return true;
}

}  // namespace preflight::image
