#include "sim/camera.h"

#include <cmath>

namespace preflight {

double CameraIntrinsics::HfovRad() const { return 2.0 * std::atan(0.5 * width / fx); }

Eigen::Vector2d CameraIntrinsics::Distort(const Eigen::Vector2d& xn) const {
  const double x = xn.x(), y = xn.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

Eigen::Vector2d CameraIntrinsics::Undistort(const Eigen::Vector2d& xd) const {
  Eigen::Vector2d x = xd;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d err = Distort(x) - xd;
    x -= err;
  }
  return x;
}

bool CameraIntrinsics::Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* px) const {
  if (p_C.z() <= 0) return false;
  const Eigen::Vector2d xd = Distort(Eigen::Vector2d(p_C.x() / p_C.z(), p_C.y() / p_C.z()));
  *px = Eigen::Vector2d(fx * xd.x() + skew * xd.y() + cx, fy * xd.y() + cy);
  return true;
}

Eigen::Vector3d CameraIntrinsics::Ray(const Eigen::Vector2d& px) const {
  const double yd = (px.y() - cy) / fy;
  const double xd = (px.x() - cx - skew * yd) / fx;
  const Eigen::Vector2d xn = Undistort(Eigen::Vector2d(xd, yd));
  return Eigen::Vector3d(xn.x(), xn.y(), 1.0).normalized();
}

}  // namespace preflight
