#pragma once
/// @file INTERNAL to inspect/image: what the tyre (§3.7.2) and wheel chock (§3.7.3) inspectors
/// share — the tyre detection and segmentation of §3.7.2.2 (the chock search starts from the
/// segmented tyre, Fig. 3.88b) and the chock test of §3.7.3 (the precondition of the tyre
/// inspection). Include it only from tyre.cc and wheel_chock.cc (and their tests); it carries
/// OpenCV types.

#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "inspect/image/inspector_internal.h"

namespace preflight::image {

/// One tyre found on an image (thesis §3.7.2.2).
struct TyreSegment {
  bool found = false;
  std::string reason;               ///< how found / why not, one line
  cv::Mat mask;                     ///< full image, CV_8U, 255 = the tyre (GrabCut + clean-up)
  cv::Rect box;                     ///< bounding box of mask
  std::vector<cv::Point> outline;   ///< largest external contour of mask
  cv::Rect projected_box;           ///< the CAD projection's box from the prior pose (clipped to the image)
  bool projected_cut = false;       ///< the projection touches the image border (the tyre is cut by the frame)
  double width_px = 0;              ///< width of one tyre (a union of tyres keeps the widest one's)
  double px_per_m = 0;              ///< image scale at the tyre (projected height / diameter)
  double ncc = 0;                   ///< NCC score of the matched region (Eq. 3.10, mean-subtracted)
  int support = 0;                  ///< other tyres of the catalog found where the common offset puts them
};

/// Detects and segments `tyre` on the opened view: CAD projection from the prior pose (size and
/// the search window grown by δ), bilateral filter, NCC template matching, binarized score map,
/// vertical elongated regions (ellipse fit, height > 2 × width), the region consistent with the
/// other tyres' projections, GrabCut seeded by it, erode / open / dilate. Stage timings go to
/// `timings` ("tyre_match", "tyre_grabcut").
TyreSegment SegmentTyre(const ItemContext& ctx, const ViewInput& view, const OpenedView& opened, const CatalogItem& tyre,
                        std::map<std::string, double>* timings);

/// Frangi vesselness (Frangi et al. 1998) for DARK ridges (grooves) on a CV_32F image, the
/// maximum over the scales: at each σ the Hessian of the σ-Gaussian (scale-normalised by σ²), its
/// eigenvalues |λ1| ≤ |λ2|; V = 0 unless λ2 > 0, else exp(−Rb²/2β²)(1 − exp(−S²/2c²)) with
/// Rb = λ1/λ2, S = √(λ1² + λ2²); c ≤ 0 = Frangi's choice, half the largest S of the image.
cv::Mat Frangi(const cv::Mat& img, const std::vector<double>& sigmas, double beta, double c);

/// Runs of set pixels along row[x0, x1) (runs separated by gaps of at least `min_gap` px).
int CountRuns(const uint8_t* row, int x0, int x1, int min_gap);

/// The longest run of consecutive profile lines (one-line interruptions bridged) whose count is
/// below `need` (§3.7.2.3: the length of the tread's discontinuity).
int LongestShortRun(const std::vector<int>& counts, int need);

/// The chock test of §3.7.3 under one segmented tyre.
struct ChockFinding {
  bool in_place = false;            ///< our decision
  bool thesis_in_place = false;     ///< the thesis's rule as published (a long horizontal PHT line off the contact edge)
  cv::Rect window;                  ///< search window (full-image pixels)
  int contact_y = 0;                ///< the tyre's contact edge (bottom of the tyre mask), image row
  int chock_top_y = 0;              ///< when in place: the highest row of the chock evidence (≤ contact_y)
  double longest_line_px = 0;       ///< longest PHT line off the contact edge (thesis)
  double band_contrast = 0;         ///< ours: colour contrast of the band above the best line against the ground below
  std::vector<cv::Point> evidence;  ///< the chock line's band (quadrilateral), empty when none
  std::string reason;
};

/// Adaptive Gaussian threshold, Otsu tyre mask (subtracted), median filter, Sobel |y| − |x|,
/// probabilistic Hough; a long near-horizontal line away from the contact edge = chock (the
/// thesis). Ours: the band between the contact edge and the line must differ from the ground
/// beyond it in chroma or be brighter (a shadow is darker ground of the same chroma).
ChockFinding FindChock(const OpenedView& opened, const TyreSegment& tyre, std::map<std::string, double>* timings);

}  // namespace preflight::image
