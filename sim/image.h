#pragma once
/// @file The 8-bit image that the harness renders and the robot inspects. It lives in sim/ (the
/// lowest layer) so that render/ (which produces it) and inspect/ (which may not include
/// render/) share one type. No OpenCV here: inspect/ wraps it in a cv::Mat header in its .cc files.

#include <cstdint>
#include <vector>

namespace preflight {

/// 8-bit image, row-major, channels interleaved (RGB order for 3 channels), no row padding:
/// pixel (u, v) channel c is data[(v * width + u) * channels + c]. Pixel (0, 0) is top-left.
/// Values are sRGB-encoded (the camera's output).
struct Image8 {
  int width = 0;
  int height = 0;
  int channels = 0;  ///< 1 (grey) or 3 (RGB)
  std::vector<uint8_t> data;

  /// True when width, height > 0, channels is 1 or 3 and data.size() == width*height*channels.
  bool IsWellFormed() const {
    return width > 0 && height > 0 && (channels == 1 || channels == 3) &&
           data.size() == static_cast<size_t>(width) * height * channels;
  }
};

}  // namespace preflight
