#pragma once
/// @file INTERNAL to inspect/image (and its tests): OpenCV glue and the image toolkit of thesis
/// §3.3–3.6 on cv::Mat. Include it only from .cc files — public headers of inspect/ carry no
/// OpenCV type (HOUSE_STYLE "Build"). Every function here is a pure function of its inputs
/// (no global state), documented with the thesis section it implements and its parameters.
///
/// Pixels: OpenCV convention, (0, 0) top-left, x right, y down. Grey images are CV_8UC1.

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "sim/camera.h"
#include "sim/image.h"
#include "sim/ptz_camera.h"

namespace preflight::image {

// --- glue ---------------------------------------------------------------------------------------

/// A cv::Mat header over the Image8's bytes (no copy; CV_8UC1 or CV_8UC3 in RGB order). The Mat
/// must not outlive `img`. @throws std::invalid_argument when the image is not well formed.
cv::Mat WrapImage(const Image8& img);
/// Grey (CV_8UC1, BT.601 weights of the sRGB values, as cv::COLOR_RGB2GRAY) copy of the image.
cv::Mat ToGray(const Image8& img);
/// Image8 copy of a CV_8UC1 or CV_8UC3 (RGB order) Mat.
Image8 FromMat(const cv::Mat& m);
std::vector<cv::Point> ToCvPoints(const std::vector<Eigen::Vector2d>& pts);
std::vector<Eigen::Vector2d> ToEigen(const std::vector<cv::Point>& pts);
/// K and (k1, k2, p1, p2, k3) as OpenCV wants them (CV_64F).
cv::Mat CameraMatrix(const CameraIntrinsics& k);
cv::Mat DistortionCoeffs(const CameraIntrinsics& k);
/// Sharpness: variance of the Laplacian (3×3) of the grey image, computed on a 2× decimated
/// copy for speed. A focused 1080p render of the fuselage reads ≳ 30, a defocused one ≲ 10.
double Sharpness(const cv::Mat& gray);

// --- §3.3 background removal --------------------------------------------------------------------

struct BackgroundOptions {
  int smooth_kernel = 5;      ///< Gaussian pre-smoothing (pixels, odd)
  int average_window = 15;    ///< neighbourhood averaging of |Laws response| (pixels, odd)
  int dilation = 7;           ///< dilation of the averaged texture (pixels, odd)
  int ransac_iterations = 200;
  double ransac_inlier_px = 6.0;
  uint64_t seed = 1;          ///< RANSAC sampling (deterministic)
};

struct BackgroundResult {
  cv::Mat texture;            ///< CV_8UC1 texture energy after averaging, dilation, contrast stretch (high = textured)
  cv::Mat textured;           ///< CV_8UC1 255 = textured region grown from the lower image border
  std::vector<cv::Point2d> border_points;  ///< per column, the top of the region grown from below
  bool line_found = false;
  cv::Vec3d line{0, 0, 0};    ///< a x + b y + c = 0 with (a, b) unit and b > 0 (kept side: a x + b y + c < 0)
  cv::Mat keep;               ///< CV_8UC1 255 = above the border line (the aircraft), 0 = removed background
};

/// §3.3: texture enhancement with the 5×5 Laws kernel [1 −4 6 −4 1]ᵀ × [−1 0 2 0 −1] on the
/// smoothed grey image, neighbourhood averaging of the absolute response, dilation and contrast
/// stretching; region growing (Otsu threshold of the texture, the connected textured regions
/// that touch the lower border); the top of that region per column; RANSAC straight line
/// through those points (the aircraft/background border, the aircraft above it).
/// When no textured region touches the lower border, line_found = false and keep is all 255.
BackgroundResult RemoveBackground(const cv::Mat& gray, const BackgroundOptions& options = {});

/// The Laws kernel of §3.3 (5×5, CV_32F): [1 −4 6 −4 1]ᵀ × [−1 0 2 0 −1].
cv::Mat LawsKernel();

// --- §3.4.1 straight lines -----------------------------------------------------------------------

/// A line in Hough normal form: x cos θ + y sin θ = ρ, θ ∈ [0, π).
struct HoughLine {
  double rho = 0;
  double theta = 0;
  int votes = 0;
};

struct HoughOptions {
  double theta_step_rad = CV_PI / 180.0;  ///< §3.4.1.1: θ quantization 1°
  double rho_step_px = 1.0;               ///< ρ quantization 1 px
  int keep = 15;                          ///< keep the 15 strongest lines (no vote threshold)
  double cluster_theta_rad = 10.0 * CV_PI / 180.0;  ///< cluster lines within 10° ...
  double cluster_rho_px = 40.0;                     ///< ... and 40 px; one line per cluster
};

/// §3.4.1.1: standard Hough transform on a binary edge image, the `keep` strongest lines, then
/// clustering (a line within 10° and 40 px of a stronger kept one is dropped; θ near 0 and near
/// π with opposite ρ are the same line). Sorted by votes, strongest first.
std::vector<HoughLine> HoughLinesClustered(const cv::Mat& edges, const HoughOptions& options = {});

struct Segment {
  cv::Point2d a, b;
  double Length() const { return cv::norm(b - a); }
  /// Direction angle in [0, π).
  double Angle() const;
  cv::Point2d Mid() const { return 0.5 * (a + b); }
};

/// §3.4.1.2: LSD segments (cv::createLineSegmentDetector, standard refinement) longer than `min_length_px`.
std::vector<Segment> DetectSegmentsLsd(const cv::Mat& gray, double min_length_px = 10.0);
/// §3.4.1.2: EDLines segments (cv::ximgproc::EdgeDrawing::detectLines) longer than `min_length_px`.
std::vector<Segment> DetectSegmentsEdLines(const cv::Mat& gray, double min_length_px = 10.0);

struct SegmentMergeOptions {
  double angle_tol_rad = 3.0 * CV_PI / 180.0;  ///< aligned: directions within this angle ...
  double offset_tol_px = 3.0;                  ///< ... and both end points within this of the common ray
  double gap_tol_px = 10.0;                    ///< projections on the ray overlapping or closer than this are merged
};

/// §3.4.1.2: merging of aligned segments: groups of segments on approximately one ray (angle and
/// perpendicular offset), the average ray (length-weighted), the segments projected onto it and
/// split into clusters of overlapping or nearby projections; each cluster becomes one segment
/// spanning its projections. Deterministic (longest segments seed the groups).
std::vector<Segment> MergeAlignedSegments(const std::vector<Segment>& segments,
                                          const SegmentMergeOptions& options = {});

// --- §3.4.2 ellipses -----------------------------------------------------------------------------

struct EllipseFeature {
  cv::Point2d centre;
  double a = 0, b = 0;     ///< semi-axes (pixels), a >= b
  double angle_rad = 0;    ///< direction of the a axis from +x (toward +y), [0, π)
  double Area() const { return CV_PI * a * b; }
  /// Points on the ellipse (n samples).
  std::vector<cv::Point2d> Sample(int n = 64) const;
  /// Value of the implicit form at p: < 1 inside, 1 on, > 1 outside.
  double Implicit(const cv::Point2d& p) const;
};

/// §3.4.2: EDCircles (cv::ximgproc::EdgeDrawing::detectEllipses, parameter-free): circles and
/// ellipses in the grey image.
std::vector<EllipseFeature> DetectEllipsesEd(const cv::Mat& gray);

/// §3.4.2.1: post-processing of EDCircles: ellipses that intersect, or lie within each other
/// (nested on nearly the same location), are merged into one ellipse fitted (cv::fitEllipse,
/// [100] in the thesis) on the sample points of the whole group. Transitive; separate ellipses
/// are returned unchanged. `nested_centre_frac`: nested ellipses merge when their centres are
/// closer than this fraction of the inner one's minor semi-axis (a small ellipse inside a large
/// one elsewhere — a window inside a logo — stays separate).
std::vector<EllipseFeature> MergeEllipses(const std::vector<EllipseFeature>& ellipses, double nested_centre_frac = 0.5);

// --- §3.5 CAD/image primitive matching -------------------------------------------------------

/// A primitive for matching: a segment (size = length) or an ellipse (size = area).
struct Primitive {
  cv::Point2d centre;
  double size = 0;         ///< class c1 attribute (ratio): length of a segment, area of an ellipse
  double orientation = 0;  ///< class c2 attribute, radians, modulo π
  static Primitive FromSegment(const Segment& s);
  static Primitive FromEllipse(const EllipseFeature& e);
};

struct SimilarityParams {
  double delta_centre_px = 100;                 ///< δ of the centre distance (Eq. 3.3)
  double delta_orientation_rad = CV_PI / 6;     ///< δ of the orientation difference (Eq. 3.3)
  double w_size = 1.0 / 3, w_centre = 1.0 / 3, w_orientation = 1.0 / 3;  ///< w_i of Eq. 3.4
};

/// Eq. 3.2–3.4: s = w_size·min/max(size) + w_centre·(δc − |Δc|)/δc + w_orient·(δθ − |Δθ|)/δθ.
/// ≤ 1; may be negative (beyond the accepted disparities).
double PrimitiveSimilarity(const Primitive& model, const Primitive& image, const SimilarityParams& params = {});

struct PrimitiveMatch {
  int model = -1, image = -1;
  double score = 0;
};

/// §3.5.1.2: matching matrix of Eq. 3.4 scores, edges kept when score >= threshold (and in
/// [0, 1]), best image match per model primitive; when several model primitives chose the same
/// image primitive, only the mutual best is kept (the others stay unmatched). One-to-one.
/// Sorted by model index.
std::vector<PrimitiveMatch> MatchPrimitives(const std::vector<Primitive>& model, const std::vector<Primitive>& image,
                                            double threshold, const SimilarityParams& params = {});

// --- §3.6.1.2 shape similarity -----------------------------------------------------------------

/// Eq. 3.6: S(C1, C2) = max_k |1/z1_k − 1/z2_k| / |1/z1_k| with z_k = sign(h_k) log|h_k|, h_k the
/// seven Hu invariants of the filled shapes (region moments, Eq. 3.5/3.7); invariants below 1e-5
/// in either shape are skipped (numerical noise, as in OpenCV's matchShapes). 0 for identical
/// shapes, larger = less similar. C1 is the query (the projection). Returns a large value (1e9)
/// for degenerate contours (fewer than 3 points or zero area).
double HuShapeDistance(const std::vector<cv::Point>& query, const std::vector<cv::Point>& candidate);
/// Eq. 3.8: s = (δ − d)/δ, d the distance between the centroids.
double DistanceTerm(const cv::Point2d& c1, const cv::Point2d& c2, double delta_px);
/// Eq. 3.9: S / s; +infinity when s <= 0 (the region is too far from the projection: rejected).
double ShapeScore(const std::vector<cv::Point>& query, const std::vector<cv::Point>& candidate, double delta_px);
/// Centroid of a contour's filled region (cv::moments), or the mean of its points when the area is 0.
cv::Point2d ContourCentroid(const std::vector<cv::Point>& contour);
/// Elongation of a contour: long / short side of its minimum-area rectangle (short side ≥ 1).
double Elongation(const std::vector<cv::Point>& contour);
/// The contour scaled by `s` about `origin` (rounded to pixels).
std::vector<cv::Point> ScaledContour(const std::vector<cv::Point>& contour, const cv::Point2d& origin, double s);

// --- §3.6.1.5 contour refinement -----------------------------------------------------------------

/// §3.6.1.5: iterative removal of non-convex irregularities (e.g. a self-adhesive marker across
/// the door seam): convexity defects deeper than `min_depth_px`; the two defects whose farthest
/// points are closest; the contour points between those farthest points (the shorter way round)
/// removed and the contour re-connected; repeated while at least two significant defects remain
/// (at most `max_iterations`).
std::vector<cv::Point> RefineConvexContour(const std::vector<cv::Point>& contour, double min_depth_px,
                                           int max_iterations = 10);

// --- §3.6.1.6 pose re-estimation ------------------------------------------------------------------

struct PnpResult {
  bool ok = false;
  Eigen::Isometry3d X_AC = Eigen::Isometry3d::Identity();
  double rms_px = 0;
  std::string reason;
};

/// §3.6.1.6: PnP by Levenberg–Marquardt (cv::solvePnP SOLVEPNP_ITERATIVE) from 3D points in A and
/// their pixels, with the calibrated intrinsics (distortion included) and X_AC_guess as the
/// initial guess. Needs >= 4 points. ok = false (with a reason) when OpenCV fails, the result is
/// not finite, the camera ends up behind the points, or rms > max_rms_px.
PnpResult SolvePnp(const std::vector<Eigen::Vector3d>& p_A, const std::vector<Eigen::Vector2d>& px,
                   const CameraIntrinsics& intrinsics, const Eigen::Isometry3d& X_AC_guess,
                   double max_rms_px = 1e9);

/// Our improvement on §3.6.1.6 (documented in oxygen_bay.cc): the same Levenberg–Marquardt
/// reprojection fit, but over the robot's pose on the ground — x, y, heading, and a height
/// offset (the aircraft sits ±0.5 m off the model) — with the camera on its mount at the
/// commanded pan/tilt (X_AC = X_AR · X_RC). Six-DOF PnP on a 0.45 m door seen from 3 m is
/// ill-conditioned (depth against rotation: on renders it moved the camera by 1 m where the
/// error was 0.6 m); the robot's 4 DOF are not. `X_AR_guess` starts the fit. ok = false when it
/// does not converge or rms > max_rms_px.
struct RobotPoseResult {
  bool ok = false;
  Eigen::Isometry3d X_AR = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_AC = Eigen::Isometry3d::Identity();
  double rms_px = 0;
  int iterations = 0;
  std::string reason;
};
RobotPoseResult SolveRobotPose(const std::vector<Eigen::Vector3d>& p_A, const std::vector<Eigen::Vector2d>& px,
                               const PtzCameraConfig& camera, const PtzState& commanded,
                               const Eigen::Isometry3d& X_AR_guess, double max_rms_px = 1e9);

/// §3.6.1.6 image points from a detected contour: the centroid, and where the rays from the
/// centroid in the given directions (unit, pixels) leave the contour (last crossing). With the
/// directions of the projected side mid-points and corners this gives the thesis's "side
/// mid-points and diagonal/contour intersections". Returns false when a ray misses the contour.
bool ContourRayPoints(const std::vector<cv::Point>& contour, const cv::Point2d& centre,
                      const std::vector<cv::Point2d>& directions, std::vector<cv::Point2d>* points);

// --- §3.6.1.4 CAD-guided watershed segmentation -------------------------------------------------

struct WatershedOptions {
  int binarize_threshold = 40;       ///< §3.6.1.4: keep only very dark pixels (grey < 40)
  double max_area_ratio = 3.0;       ///< drop regions larger than this × the projected area
  double min_area_ratio = 0.2;       ///< candidates smaller than this × the projected area are not scored
  double delta_px = 400;             ///< δ of Eq. 3.8 (the only parameter of the thesis method)
  bool background_marker = true;     ///< see SegmentCandidates
  /// Our addition (0 = the thesis's fixed threshold only): a pixel is also dark when it is below
  /// this fraction of its local background (grey closing over `local_window_px`). See SegmentCandidates.
  double relative_dark = 0.75;
  int local_window_px = 0;           ///< 0 = 4 % of the projection's size (odd, >= 5)
  /// Our addition: thin dark lines (grey black-hat over local_window_px) darker than their
  /// surroundings by at least max(min_line_contrast, line_noise_factor × the noise σ) are dark
  /// too (0 disables). See SegmentCandidates.
  double min_line_contrast = 20;
  double line_noise_factor = 5;
  /// Markers (filled dark components) at least this × the projected area span the region of
  /// interest the watershed runs in (speed: the door's marker is nearly the whole door).
  double seed_area_ratio = 0.1;
  /// Our addition: an open dark curve whose convex hull is covered along at least this fraction
  /// of its outline (within 2 px) is filled as its hull (a seam with a gap). 0 disables.
  double hull_coverage = 0.85;
  /// Our addition: pixels farther than this × the projection's size from every marker are
  /// background markers (see SegmentCandidates).
  double background_margin_frac = 0.06;
  /// Our addition: a candidate's elongation (long/short side of its minimum-area rectangle) must
  /// be within this factor of the projection's. 0 disables.
  double max_elongation_ratio = 1.3;
};

struct RegionCandidate {
  std::vector<cv::Point> contour;
  cv::Point2d centroid;
  double area = 0;
  double hu = 0;       ///< Eq. 3.6
  double score = 0;    ///< Eq. 3.9 (lower is better; inf = rejected)
};

/// §3.6.1.4 segmentation and candidate scoring. `gray` the image, `dark_threshold_image` the
/// image the binarization at `binarize_threshold` is applied to (normally `gray`), `query` the
/// projected CAD outline. Binarize (dark = 255), find and fill the external contours, label the
/// connected components → markers (label 0 = unknown), Sobel gradient magnitude, marker-controlled
/// watershed (cv::watershed), drop regions larger than max_area_ratio × the projected area,
/// merge touching regions, score every remaining region by Eq. 3.9 against the query. Sorted
/// best first. Differences to the thesis (documented, measured on renders):
/// - `relative_dark`: the thesis's "grey < 40" keeps a door seam that is several pixels wide and
///   black; at the wide zoom the 4 mm seam covers 1–2 pixels, whose grey (partly skin) reads
///   45–60 on a lit skin of 120: the binarized seam is broken, the contour cannot be filled and
///   the door is not found. A pixel darker than `relative_dark` × its local background (a grey
///   closing) is dark as well, and so is a thin line darker than its surroundings by
///   `min_line_contrast` (and 5 noise σ): on an over-exposed dusk image the lit side of the seam
///   reads 200 on a skin of 250. The dark mask is closed by 3×3 to bridge one-pixel breaks.
/// - `background_marker`: the border ring of the processed region is one more marker, so that
///   the door's marker cannot flood the whole image when nothing else is dark (the thesis's
///   hangar/tarmac images always had other dark regions).
/// - speed: the watershed runs only in the bounding box of the markers that are at least
///   `seed_area_ratio` × the projection (a door is filled from its seam), plus a margin.
/// The binarization step of SegmentCandidates (255 = dark), exposed for tests and overlays.
cv::Mat DarkMask(const cv::Mat& gray, double query_area, const WatershedOptions& options);

std::vector<RegionCandidate> SegmentCandidates(const cv::Mat& gray, const std::vector<cv::Point>& query,
                                               double query_area, const WatershedOptions& options,
                                               cv::Mat* labels_out = nullptr);


// --- §3.6.1.7 / §3.6.1.8 decisions -----------------------------------------------------------------

struct SlidingWindowResult {
  double mean_difference = 0;        ///< thesis statistic: mean over windows of |inner − outer| (normalized grey, 0..1)
  double high_quantile = 0;          ///< the 90th percentile of the per-window differences
  double median = 0;                 ///< the median of the per-window differences
  /// Improvement: the largest mean over a run of consecutive windows covering 15 % of the
  /// contour (circular) — an opening concentrated on one side (the door swung about its hinge)
  /// is not diluted by the rest of the contour.
  double max_run_mean = 0;
  std::vector<double> differences;   ///< per window position
  std::vector<cv::Point> positions;  ///< window centres (contour points)
};

/// §3.6.1.7: a square window of side `window_px` slid along the contour every `step_px` pixels of
/// arc length; in each window the mean grey (normalized to 0..1) of the pixels inside the
/// contour's region and of those outside, and their absolute difference. `equalized` is the
/// histogram-equalized grey image (the thesis equalizes first). Windows with fewer than 10 % of
/// their pixels on either side are skipped.
SlidingWindowResult SlidingWindowContrast(const cv::Mat& equalized, const std::vector<cv::Point>& contour,
                                          int window_px, double step_px);

/// Our addition to §3.6.1.7 for barely open doors: the width of the dark band just inside the
/// contour, measured along the inward normal every `step_px` of arc length up to `depth_px`
/// (dark: below `relative_dark` × the skin level just outside the contour). A closed door's band
/// is its seam, the same all round; a door swung a few degrees about its hinge shows the cavity
/// through a wider gap along the opposite edges. The statistic is self-calibrated on the same
/// door: the largest mean width over a run of windows covering 15 % of the contour divided by
/// the median width. Positions whose normal leaves the image are skipped.
struct DarkBandResult {
  std::vector<double> widths_px;
  std::vector<cv::Point> positions;
  double median_px = 0;
  double max_run_px = 0;
  double ratio = 0;  ///< max_run_px / max(median_px, 1)
  /// Mean over positions of (panel − skin) / skin: the grey just inside the dark band (the door
  /// panel) against the grey just outside the contour (the skin), both beyond the seam. A closed
  /// door is flush with the skin (≈ 0); a door swung a few degrees has another normal, hence
  /// another shading. Signed; the decision uses |·|.
  double panel_step = 0;
  /// The largest fraction, over runs of windows covering 15 % of the contour, of positions where
  /// no seam is seen at all (the darkest sample within the band is within max(10, 8 %) of the
  /// skin). A closed door's seam runs all round; a door swung a few degrees toward the camera
  /// hides it under its raised edge.
  double missing_run = 0;
  /// Median over positions of the seam's contrast (skin − darkest sample) / skin: how visible
  /// the seam is where it is. missing_run is only evidence when the seam is clearly visible.
  double seam_contrast = 0;
};
DarkBandResult DarkBandAlongContour(const cv::Mat& gray, const std::vector<cv::Point>& contour, double step_px,
                                    double depth_px, double relative_dark = 0.75);

/// §3.6.1.8: the handle ROI: convex hull of the Canny edge points inside the upper half (image
/// y) of the door region, the region first eroded by `border_margin_px` so that the door seam
/// itself is not an edge of the handle. Empty when fewer than 5 edge points.
/// `within` (optional, our addition): only edges inside this polygon count — the reprojected CAD
/// handle recess, grown, once the pose is re-estimated, so that a streak or a marker crossing
/// the upper half does not inflate the hull.
std::vector<cv::Point> HandleRoiFromEdges(const cv::Mat& gray, const std::vector<cv::Point>& door_contour,
                                          int border_margin_px, const std::vector<cv::Point>& within = {});

/// §3.6.1.8: Otsu binarization of the grey pixels inside `roi` and the ratio of the black
/// (below-threshold) area to the ROI area, in [0, 1]. `otsu_threshold` (optional) receives the
/// threshold. 0 for an empty ROI.
double BlackAreaRatio(const cv::Mat& gray, const std::vector<cv::Point>& roi, double* otsu_threshold = nullptr);

/// Our addition to §3.6.1.8: the length of the largest bright (above `threshold`) blob inside
/// `roi` — the handle — over the ROI's length (long sides of their minimum-area rectangles).
/// A flush handle spans its recess (110 of 130 mm on the A320's); one swung out of the skin is
/// foreshortened or displaced. 0 when there is no bright blob.
double BrightBlobLengthRatio(const cv::Mat& gray, const std::vector<cv::Point>& roi, double threshold);

}  // namespace preflight::image
