#pragma once
/// @file INTERNAL to inspect/image: what every ItemInspector::Analyze (one file per item type)
/// shares — the opening of Analyze (image checks, grey, sharpness) and the stage timer. Include it
/// only from the inspectors' .cc files; it carries OpenCV types.

#include <chrono>
#include <opencv2/core.hpp>

#include "inspect/image/item_inspector.h"

namespace preflight::image {

using Clock = std::chrono::steady_clock;

/// Seconds since t0 (the stage timings of ViewAnalysis::timings_s).
double Seconds(Clock::time_point t0);

/// The image of one view, opened for analysis.
struct OpenedView {
  const CameraIntrinsics* K = nullptr;  ///< calibrated intrinsics of the commanded zoom step
  cv::Mat rgb;                          ///< header over the image's bytes (CV_8UC3, RGB); empty for a grey image
  cv::Mat gray;                         ///< CV_8UC1 copy (BT.601, as cv::COLOR_RGB2GRAY)
};

/// The opening every Analyze shares: checks that the image is there, well formed and of the
/// calibrated size of the commanded zoom (and RGB when `need_rgb`), converts it to grey and
/// measures its sharpness into `a` (stage "grey"). Returns false, with a->detection.reason set,
/// when the image cannot be analysed (not found is a value, never an exception).
bool OpenView(const ItemContext& ctx, const ViewInput& view, bool need_rgb, ViewAnalysis* a, OpenedView* out);

}  // namespace preflight::image
