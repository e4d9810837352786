// OpenCV glue for inspect/image (image_internal.h).

#include <opencv2/imgproc.hpp>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "inspect/image/image_internal.h"

namespace preflight::image {

cv::Mat WrapImage(const Image8& img) {
  if (!img.IsWellFormed()) throw std::invalid_argument("image is not well formed");
  return cv::Mat(img.height, img.width, img.channels == 1 ? CV_8UC1 : CV_8UC3,
                 const_cast<uint8_t*>(img.data.data()));
}

cv::Mat ToGray(const Image8& img) {
  cv::Mat m = WrapImage(img);
  if (img.channels == 1) return m.clone();
  cv::Mat g;
  cv::cvtColor(m, g, cv::COLOR_RGB2GRAY);
  return g;
}

Image8 FromMat(const cv::Mat& m) {
  if (m.type() != CV_8UC1 && m.type() != CV_8UC3) throw std::invalid_argument("FromMat: CV_8UC1 or CV_8UC3 only");
  Image8 img;
  img.width = m.cols;
  img.height = m.rows;
  img.channels = m.channels();
  img.data.resize(static_cast<size_t>(m.cols) * m.rows * m.channels());
  const size_t row = static_cast<size_t>(m.cols) * m.channels();
  for (int y = 0; y < m.rows; ++y) std::memcpy(img.data.data() + y * row, m.ptr<uint8_t>(y), row);
  return img;
}

std::vector<cv::Point> ToCvPoints(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<cv::Point> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  return out;
}

std::vector<Eigen::Vector2d> ToEigen(const std::vector<cv::Point>& pts) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.emplace_back(p.x, p.y);
  return out;
}

cv::Mat CameraMatrix(const CameraIntrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, k.skew, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat DistortionCoeffs(const CameraIntrinsics& k) { return (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3); }

double Sharpness(const cv::Mat& gray) {
  cv::Mat small, lap;
  cv::resize(gray, small, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  cv::Laplacian(small, lap, CV_32F, 3);
  cv::Scalar mean, stddev;
  cv::meanStdDev(lap, mean, stddev);
  return stddev[0] * stddev[0];
}

}  // namespace preflight::image
