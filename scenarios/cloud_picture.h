#pragma once
/// @file Pictures of scanner clouds for reports (issues 5 and 6): a height map of the cloud seen
/// along its mean normal, coloured by the residual from a smooth fitted surface, with outlines
/// (true defects, detected defects) drawn over it. Harness-side (it may draw ground truth).
///
/// Frames: points and outlines in the scanner frame S (metres; OpenCV optical convention, +z
/// the viewing axis, +x image right, +y image down). The picture plane Q: origin at the cloud
/// centroid, z_Q = the cloud's mean normal (least-squares plane) oriented towards the scanner
/// (the side of S's origin, ≈ −z_S: outward on the skin), x_Q = x_S projected on the plane,
/// y_Q = z_Q × x_Q (≈ −y_S). The picture is the skin as seen from the scanner: image right =
/// +x_Q (≈ +x_S), image down = −y_Q (≈ +y_S), so it reads like the scanner's own image.
/// Residual = height along z_Q minus a robust least-squares polynomial h(x_Q, y_Q) (degree
/// `fit_degree`, 3 passes rejecting residuals > 3 σ, σ = 1.4826 · MAD): < 0 inward (dent,
/// scratch: blue), > 0 outward (rivet head, protrusion, repair doubler: red), ≈ 0 near white.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace preflight {

/// A closed polyline (≥ 2 points, in S) drawn over the picture with an optional text label.
/// It is projected orthographically on the picture plane; a dark halo keeps it visible on any
/// colour.
struct CloudPictureMark {
  std::vector<Eigen::Vector3d> outline_S;
  std::array<uint8_t, 3> rgb = {255, 255, 255};
  int thickness_px = 2;   ///< 1..20
  bool dashed = false;
  std::string label;   ///< drawn next to the outline's first point (printable ASCII)
};

struct CloudPictureOptions {
  int width_px = 640;              ///< output width, 64..8192; the map's height follows the cloud's aspect ratio
  /// Colour range of the residual (m): ±range maps to the ends of the diverging colour map;
  /// 0 = automatic (robust: 4 × the residual's MAD-σ, at least 0.2 mm). Valid: 0 or (0, 1].
  double residual_range_m = 0.0;
  /// Strip below the map: colour bar with ±range in mm, scale bar (50 mm when it fits), σ.
  bool legend = true;
  std::string title;               ///< strip above the map, left-aligned (printable ASCII); none when empty
  int fit_degree = 4;              ///< degree of the fitted surface polynomial, 1..6 (lowered for tiny clouds)
};

/// The picture before PNG encoding, with the mapping from S to its pixels.
struct CloudPicture {
  int width_px = 0;                ///< whole image (= options.width_px)
  int height_px = 0;               ///< whole image: title strip + map + legend strip
  int map_top_px = 0;              ///< first image row of the height map (height of the title strip)
  int map_height_px = 0;           ///< rows of the height map
  std::vector<uint8_t> rgb;        ///< 8-bit RGB, row-major, top row first, width_px · height_px · 3 bytes
  Eigen::Isometry3d X_SQ = Eigen::Isometry3d::Identity();  ///< picture plane frame Q in S
  double pixel_m = 0;              ///< pixel size on the picture plane (cloud extent along x_Q / width_px)
  double x_min_m = 0;              ///< x_Q of the map's left edge
  double y_max_m = 0;              ///< y_Q of the map's top edge
  double residual_range_m = 0;     ///< colour range used (automatic or the option)
  double residual_sigma_m = 0;     ///< robust σ (1.4826 · MAD) of the per-point residuals
  double point_spacing_px = 0;     ///< estimated mean point spacing in map pixels
  size_t points = 0;               ///< finite points drawn

  /// Continuous image coordinates (column, row; pixel (c, r) covers [c, c+1) × [r, r+1)) of a
  /// point in S, projected along z_Q. Rows count from the top of the whole image.
  Eigen::Vector2d PixelOf(const Eigen::Vector3d& p_S) const;
};

/// Renders the height map. Each map pixel shows the mean residual of its points; where the
/// cloud is sparser than the pixels (point spacing > 1.25 px, e.g. a one-shot cloud at 640 px)
/// every pixel shows a Gaussian-weighted mean over about one point spacing instead (normalized
/// convolution), so the map does not show the point lattice. Gaps of the sampling are filled the
/// same way: a morphological closing of the occupied pixels with a disk of radius max(2 px,
/// spacing/√2, 95th percentile of the distance to the nearest point — uneven sweeps), plus any
/// empty pinhole smaller than 4 points' area. Larger holes (triangulation shadows) and the area
/// outside the cloud are dark grey (72, 72, 72). Deterministic: same inputs, same pixels, whatever OpenCV's thread count.
/// @throws InputError when there are fewer than 10 finite points, the cloud has no extent on
/// the picture plane, or an option/mark is invalid (the message names it and the valid range).
CloudPicture RenderCloudPicture(const std::vector<Eigen::Vector3f>& points_S, const std::vector<CloudPictureMark>& marks,
                                const CloudPictureOptions& options = {});

/// PNG bytes of a rendered picture (deterministic).
/// @throws InputError when `picture.rgb` does not hold width_px · height_px · 3 bytes;
/// RuntimeFailure when OpenCV cannot encode.
std::string CloudPicturePng(const CloudPicture& picture);

/// PNG bytes of the height map: CloudPicturePng(RenderCloudPicture(...)). Deterministic (same
/// inputs, same bytes). Pixels no point falls in (beyond small gaps) are dark grey. A cloud with
/// fewer than 10 finite points (a scan that saw nothing) gives a dark panel with the title and
/// "no height map: the cloud has N finite points" instead of an error.
/// @throws InputError for an invalid option or mark, or a cloud with no extent (RenderCloudPicture).
std::string CloudHeightMapPng(const std::vector<Eigen::Vector3f>& points_S, const std::vector<CloudPictureMark>& marks,
                              const CloudPictureOptions& options = {});

}  // namespace preflight
