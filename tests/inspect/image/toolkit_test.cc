// The image toolkit of thesis §3.3–3.6 (inspect/image/image_internal.h), each function on a
// synthetic image or data set with a known answer.

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "inspect/image/image_internal.h"

namespace preflight::image {
namespace {

// A grey image with a white filled rectangle (and its edges).
cv::Mat Rectangle(cv::Size size, cv::Rect r, int bg = 40, int fg = 220) {
  cv::Mat m(size, CV_8UC1, cv::Scalar(bg));
  cv::rectangle(m, r, cv::Scalar(fg), cv::FILLED);
  return m;
}

TEST(Laws, KernelIsTheOuterProductOfTheThesisVectors) {
  const cv::Mat k = LawsKernel();
  ASSERT_EQ(k.rows, 5);
  ASSERT_EQ(k.cols, 5);
  const float r[5] = {1, -4, 6, -4, 1}, s[5] = {-1, 0, 2, 0, -1};
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 5; ++x) EXPECT_FLOAT_EQ(k.at<float>(y, x), r[y] * s[x]);
}

TEST(Background, BorderLineBetweenUniformTopAndTexturedBottom) {
  // Uniform "aircraft" above a slanted line y = 600 + 0.1 x, random texture below (tarmac).
  cv::Mat g(1080, 1920, CV_8UC1, cv::Scalar(180));
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> u(0, 255);
  for (int y = 0; y < g.rows; ++y)
    for (int x = 0; x < g.cols; ++x)
      if (y > 600 + 0.1 * x) g.at<uint8_t>(y, x) = static_cast<uint8_t>(u(rng));
  const BackgroundResult r = RemoveBackground(g);
  ASSERT_TRUE(r.line_found);
  // The texture energy is averaged and dilated, so the border moves up by about half the
  // averaging window plus the dilation (7 + 3 px) and the Laws support (2 px).
  constexpr double kBorderTolPx = 20;
  for (int x : {100, 960, 1800}) {
    const double y_line = -(r.line[0] * x + r.line[2]) / r.line[1];
    EXPECT_NEAR(y_line, 600 + 0.1 * x, kBorderTolPx) << "x = " << x;
  }
  EXPECT_EQ(r.keep.at<uint8_t>(300, 960), 255);  // aircraft kept
  EXPECT_EQ(r.keep.at<uint8_t>(1000, 960), 0);   // tarmac removed
}

TEST(Hough, RectangleGivesItsFourLinesAfterClustering) {
  cv::Mat g = Rectangle({640, 480}, cv::Rect(100, 120, 300, 200));
  cv::Mat edges;
  cv::Canny(g, edges, 50, 150);
  const std::vector<HoughLine> lines = HoughLinesClustered(edges);
  ASSERT_GE(lines.size(), 4u);
  // Expected (ρ, θ): x = 100, x = 399, y = 120, y = 319 (Canny puts the edge on either side of the step).
  const double expect[4][2] = {{100, 0}, {399, 0}, {120, CV_PI / 2}, {319, CV_PI / 2}};
  constexpr double kRhoTolPx = 2.0, kThetaTol = 1.5 * CV_PI / 180;  // 1 px / 1° quantization + edge side
  for (const auto& e : expect) {
    bool found = false;
    for (size_t i = 0; i < 4; ++i)
      if (std::abs(lines[i].rho - e[0]) < kRhoTolPx && std::abs(lines[i].theta - e[1]) < kThetaTol) found = true;
    EXPECT_TRUE(found) << "line rho " << e[0] << " theta " << e[1] << " not among the 4 strongest";
  }
  // Clustering: no two kept lines within 10° and 40 px.
  for (size_t i = 0; i < lines.size(); ++i)
    for (size_t j = i + 1; j < lines.size(); ++j)
      EXPECT_FALSE(std::abs(lines[i].theta - lines[j].theta) < 10 * CV_PI / 180 &&
                   std::abs(lines[i].rho - lines[j].rho) < 40)
          << i << " and " << j;
}

TEST(Segments, LsdAndEdLinesFindTheRectangleSidesAfterMerging) {
  cv::Mat g = Rectangle({640, 480}, cv::Rect(100, 120, 300, 200));
  for (int which = 0; which < 2; ++which) {
    const std::vector<Segment> raw = which == 0 ? DetectSegmentsLsd(g) : DetectSegmentsEdLines(g);
    const std::vector<Segment> merged = MergeAlignedSegments(raw);
    // Each side: a merged segment near it, at least 80 % of its length (corners are cut).
    const Segment sides[4] = {{{100, 120}, {400, 120}}, {{100, 320}, {400, 320}},
                              {{100, 120}, {100, 320}}, {{400, 120}, {400, 320}}};
    constexpr double kMidTolPx = 3.0, kMinLengthFrac = 0.8;
    for (const Segment& s : sides) {
      bool found = false;
      for (const Segment& m : merged)
        if (cv::norm(m.Mid() - s.Mid()) < kMidTolPx && m.Length() > kMinLengthFrac * s.Length()) found = true;
      EXPECT_TRUE(found) << (which == 0 ? "LSD" : "EDLines") << " side at " << s.Mid();
    }
  }
}

TEST(Segments, MergeJoinsAlignedPiecesOnlyAcrossSmallGaps) {
  const std::vector<Segment> in = {
      {{0, 100}, {100, 100}}, {{105, 101}, {200, 101}},   // aligned, 5 px gap: one segment 0..200
      {{300, 100.5}, {400, 100.5}},                      // same ray, 100 px gap: separate
      {{50, 0}, {50, 80}},                               // perpendicular: separate
  };
  const std::vector<Segment> out = MergeAlignedSegments(in);
  ASSERT_EQ(out.size(), 3u);
  int long_ones = 0;
  for (const Segment& s : out) {
    if (std::abs(s.Length() - 200) < 2) ++long_ones;
  }
  EXPECT_EQ(long_ones, 1);
}

TEST(Ellipses, EdCirclesFindsADrawnEllipseAndCircle) {
  cv::Mat g(480, 640, CV_8UC1, cv::Scalar(30));
  cv::ellipse(g, cv::Point(200, 240), cv::Size(120, 60), 30, 0, 360, cv::Scalar(220), cv::FILLED);
  cv::circle(g, cv::Point(500, 200), 50, cv::Scalar(220), cv::FILLED);
  const std::vector<EllipseFeature> es = DetectEllipsesEd(g);
  constexpr double kCentreTolPx = 3, kAxisTolPx = 4, kAngleTol = 5 * CV_PI / 180;
  bool ellipse = false, circle = false;
  for (const auto& e : es) {
    if (cv::norm(e.centre - cv::Point2d(200, 240)) < kCentreTolPx && std::abs(e.a - 120) < kAxisTolPx &&
        std::abs(e.b - 60) < kAxisTolPx && std::abs(e.angle_rad - 30 * CV_PI / 180) < kAngleTol)
      ellipse = true;
    if (cv::norm(e.centre - cv::Point2d(500, 200)) < kCentreTolPx && std::abs(e.a - 50) < kAxisTolPx &&
        std::abs(e.b - 50) < kAxisTolPx)
      circle = true;
  }
  EXPECT_TRUE(ellipse);
  EXPECT_TRUE(circle);
}

TEST(Ellipses, MergeNestedAndIntersectingKeepSeparate) {
  EllipseFeature a{{100, 100}, 50, 30, 0}, a_in{{101, 100}, 45, 27, 0};  // nested, same place
  EllipseFeature b{{300, 100}, 40, 40, 0}, b_x{{340, 100}, 40, 40, 0};   // intersecting
  EllipseFeature c{{600, 400}, 20, 10, 1.0};                             // alone
  EllipseFeature far_in{{100, 100}, 200, 150, 0}, small{{180, 150}, 10, 8, 0};  // small inside big, elsewhere
  const std::vector<EllipseFeature> out = MergeEllipses({a, a_in, b, b_x, c});
  ASSERT_EQ(out.size(), 3u);
  // Sorted by centre x: merged a, merged b (centre between the two), c unchanged.
  EXPECT_NEAR(out[0].centre.x, 100.5, 1.0);
  EXPECT_NEAR(out[1].centre.x, 320, 2.0);
  EXPECT_GT(out[1].a, 55);  // spans both circles
  EXPECT_DOUBLE_EQ(out[2].centre.x, 600);
  EXPECT_EQ(MergeEllipses({far_in, small}).size(), 2u);
}

TEST(Matching, SimilarityFollowsEquations32To34) {
  SimilarityParams p;
  p.delta_centre_px = 100;
  p.delta_orientation_rad = 0.5;
  const Primitive x{{0, 0}, 100, 0.1}, y{{30, 40}, 50, 0.2};  // distance 50, ratio 0.5, Δθ 0.1
  const double expect = (0.5 + (100 - 50) / 100.0 + (0.5 - 0.1) / 0.5) / 3;
  EXPECT_NEAR(PrimitiveSimilarity(x, y, p), expect, 1e-12);
  EXPECT_NEAR(PrimitiveSimilarity(x, x, p), 1.0, 1e-12);
  // Orientation is axial: 0.05 and π − 0.05 differ by 0.1.
  const Primitive r1{{0, 0}, 10, 0.05}, r2{{0, 0}, 10, CV_PI - 0.05};
  EXPECT_NEAR(PrimitiveSimilarity(r1, r2, p), (1 + 1 + 0.8) / 3, 1e-9);
}

TEST(Matching, MutualBestResolvesConflicts) {
  // Model 0 and 1 both prefer image 0; image 0 is closer to model 1: model 1 keeps it, model 0
  // stays unmatched (the thesis's Fig. 3.13 conflict 2−12 / 2−13).
  const std::vector<Primitive> model = {{{0, 0}, 100, 0}, {{20, 0}, 100, 0}, {{500, 500}, 100, 0}};
  const std::vector<Primitive> image = {{{15, 0}, 100, 0}, {{200, 0}, 100, 0}, {{505, 500}, 90, 0}};
  const std::vector<PrimitiveMatch> m = MatchPrimitives(model, image, 0.5);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].model, 1);
  EXPECT_EQ(m[0].image, 0);
  EXPECT_EQ(m[1].model, 2);
  EXPECT_EQ(m[1].image, 2);
}

std::vector<cv::Point> RectContour(cv::Point2d c, double w, double h, double angle = 0) {
  cv::Point2f p[4];
  cv::RotatedRect(cv::Point2f(c), cv::Size2f(w, h), angle).points(p);
  return {p[0], p[1], p[2], p[3]};
}

std::vector<cv::Point> EllipseContour(cv::Point2d c, double a, double b) {
  std::vector<cv::Point> pts;
  cv::ellipse2Poly(cv::Point(c), cv::Size(a, b), 0, 0, 360, 5, pts);
  return pts;
}

TEST(Shape, HuDistanceIsZeroForTheSameShapeAndInvariantToScaleAndRotation) {
  const auto r = RectContour({200, 200}, 150, 100);
  EXPECT_NEAR(HuShapeDistance(r, r), 0, 1e-12);
  // Scaled 2× and rotated 90°: nearly the same invariants (integer vertices: a small residue).
  const double same = HuShapeDistance(r, RectContour({600, 400}, 300, 200, 90));
  constexpr double kInvariantTol = 0.02;
  EXPECT_LT(same, kInvariantTol);
  // A square and a thin ellipse are farther from the rectangle than its scaled copy. (Eq. 3.6 on
  // log-invariants is weak on the aspect ratio: 1.5:1 vs 1:1 reads only ≈ 0.045.)
  EXPECT_GT(HuShapeDistance(r, RectContour({200, 200}, 120, 120)), 2 * same);
  EXPECT_GT(HuShapeDistance(r, EllipseContour({200, 200}, 150, 25)), 0.1);
}

TEST(Shape, DistanceTermEquations38And39) {
  EXPECT_DOUBLE_EQ(DistanceTerm({0, 0}, {30, 40}, 100), 0.5);
  const auto q = RectContour({200, 200}, 150, 100);
  const auto near = RectContour({210, 200}, 160, 100), far = RectContour({290, 200}, 160, 100);
  EXPECT_LT(ShapeScore(q, near, 100), ShapeScore(q, far, 100));  // same shape, nearer wins
  EXPECT_NEAR(ShapeScore(q, far, 100), HuShapeDistance(q, far) / 0.1, 1e-6);
  EXPECT_TRUE(std::isinf(ShapeScore(q, RectContour({400, 200}, 150, 100), 100)));  // beyond δ
}

TEST(Refine, ConvexityDefectsRemoveAMarkerBump) {
  // A 200×100 rectangle whose top side carries a 30×40 bump (a self-adhesive marker across the
  // seam, thesis Fig. 3.24): two convexity defects at the bump's feet.
  std::vector<cv::Point> c;
  for (int x = 0; x <= 80; x += 2) c.emplace_back(x, 0);
  for (int y = -2; y >= -40; y -= 2) c.emplace_back(80, y);
  for (int x = 82; x <= 110; x += 2) c.emplace_back(x, -40);
  for (int y = -38; y <= 0; y += 2) c.emplace_back(110, y);
  for (int x = 112; x <= 200; x += 2) c.emplace_back(x, 0);
  for (int y = 2; y <= 100; y += 2) c.emplace_back(200, y);
  for (int x = 198; x >= 0; x -= 2) c.emplace_back(x, 100);
  for (int y = 98; y > 0; y -= 2) c.emplace_back(0, y);
  const std::vector<cv::Point> r = RefineConvexContour(c, 5.0);
  int above = 0;
  for (const auto& p : r) above += p.y < 0;
  EXPECT_EQ(above, 0) << "the bump's points are removed";
  constexpr double kAreaTol = 1.0;  // the re-connected contour is the rectangle again (integer vertices)
  EXPECT_NEAR(cv::contourArea(r), 200.0 * 100.0, kAreaTol);
  // A convex contour is returned unchanged.
  const auto rect = RectContour({100, 100}, 80, 40);
  EXPECT_EQ(RefineConvexContour(rect, 5.0), rect);
}

TEST(Pnp, RecoversAKnownPoseFromNinePoints) {
  CameraIntrinsics k;
  k.fx = k.fy = 3600;
  k.cx = 960;
  k.cy = 540;
  k.k1 = -0.05;
  // A slightly curved door-sized point set around (4.7, −1.9, 2.9) in A.
  std::vector<Eigen::Vector3d> p_A;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) p_A.emplace_back(4.7 + 0.22 * i, -1.9 - 0.01 * (i * i + j * j), 2.9 + 0.15 * j);
  Eigen::Isometry3d X_AC = Eigen::Isometry3d::Identity();
  // Camera at (4.5, −4.5, 1.4) looking at the door (+Y_A), image down = −Z_A.
  Eigen::Matrix3d R;
  R.col(2) = (Eigen::Vector3d(4.7, -1.9, 2.9) - Eigen::Vector3d(4.5, -4.5, 1.4)).normalized();
  R.col(0) = Eigen::Vector3d(0, 0, -1).cross(R.col(2)).normalized();
  R.col(1) = R.col(2).cross(R.col(0));
  X_AC.linear() = R;
  X_AC.translation() = Eigen::Vector3d(4.5, -4.5, 1.4);
  std::vector<Eigen::Vector2d> px;
  for (const auto& p : p_A) {
    Eigen::Vector2d q;
    ASSERT_TRUE(k.Project(X_AC.inverse() * p, &q));
    px.push_back(q);
  }
  // Initial guess: 0.5 m and 8° off (the navigation error at a checkpoint).
  Eigen::Isometry3d guess = X_AC;
  guess.translation() += Eigen::Vector3d(0.5, 0.2, -0.1);
  guess.linear() = Eigen::AngleAxisd(8 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
  const PnpResult r = SolvePnp(p_A, px, k, guess);
  ASSERT_TRUE(r.ok) << r.reason;
  constexpr double kTransTolM = 1e-4, kRotTolRad = 1e-5, kRmsTolPx = 1e-3;  // exact data: LM converges
  EXPECT_LT((r.X_AC.translation() - X_AC.translation()).norm(), kTransTolM);
  EXPECT_LT(Eigen::AngleAxisd(r.X_AC.linear() * X_AC.linear().transpose()).angle(), kRotTolRad);
  EXPECT_LT(r.rms_px, kRmsTolPx);
  // Fewer than 4 points: a reason, not an exception.
  const PnpResult bad = SolvePnp({p_A[0], p_A[1]}, {px[0], px[1]}, k, guess);
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.reason.find(">= 4"), std::string::npos);
}

TEST(Pnp, ContourRayPointsAreTheSideMidpointsAndCorners) {
  const std::vector<cv::Point> r = {{0, 0}, {200, 0}, {200, 100}, {0, 100}};
  std::vector<cv::Point2d> pts;
  ASSERT_TRUE(ContourRayPoints(r, {100, 50}, {{1, 0}, {0, -1}, {2, 1}, {-2, -1}}, &pts));
  EXPECT_NEAR(cv::norm(pts[0] - cv::Point2d(200, 50)), 0, 1e-9);
  EXPECT_NEAR(cv::norm(pts[1] - cv::Point2d(100, 0)), 0, 1e-9);
  EXPECT_NEAR(cv::norm(pts[2] - cv::Point2d(200, 100)), 0, 1e-9);
  EXPECT_NEAR(cv::norm(pts[3] - cv::Point2d(0, 0)), 0, 1e-9);
}

TEST(Watershed, FindsAFilledSeamRectangleAmongDistractors) {
  // Skin 190, a door outlined by a 3 px dark seam, a dark blob (a vent) and a long dark stripe.
  cv::Mat g(600, 800, CV_8UC1, cv::Scalar(190));
  cv::rectangle(g, cv::Rect(300, 200, 220, 150), cv::Scalar(20), 3);
  cv::circle(g, cv::Point(120, 450), 40, cv::Scalar(15), cv::FILLED);
  cv::rectangle(g, cv::Rect(0, 560, 800, 10), cv::Scalar(10), cv::FILLED);
  // Query: the projected door, 30 px off (pose error).
  const std::vector<cv::Point> query = RectContour({440, 300}, 220, 150);
  WatershedOptions o;
  o.delta_px = 300;
  const std::vector<RegionCandidate> c = SegmentCandidates(g, query, 220 * 150, o);
  ASSERT_FALSE(c.empty());
  constexpr double kCentreTolPx = 3, kAreaTol = 0.08;  // the contour follows the seam's outer edge
  EXPECT_LT(cv::norm(c[0].centroid - cv::Point2d(410, 275)), kCentreTolPx);
  EXPECT_NEAR(c[0].area / (222.0 * 152.0), 1.0, kAreaTol);
  EXPECT_LT(c[0].score, 0.2);
}

TEST(Decisions, SlidingWindowSeesADarkGapInsideTheContour) {
  cv::Mat closed(400, 600, CV_8UC1, cv::Scalar(180));
  const std::vector<cv::Point> door = RectContour({300, 200}, 300, 200);
  cv::Mat open = closed.clone();
  // Open: the inner 15 px along the whole contour is dark (cavity seen through the gap).
  cv::rectangle(open, cv::Rect(150, 100, 300, 200), cv::Scalar(20), cv::FILLED);
  cv::rectangle(open, cv::Rect(165, 115, 270, 170), cv::Scalar(180), cv::FILLED);
  const SlidingWindowResult rc = SlidingWindowContrast(closed, door, 21, 10);
  const SlidingWindowResult ro = SlidingWindowContrast(open, door, 21, 10);
  ASSERT_FALSE(rc.differences.empty());
  EXPECT_LT(rc.mean_difference, 0.01);
  EXPECT_GT(ro.mean_difference, 0.3);
}

TEST(Decisions, HandleRoiAndBlackRatio) {
  cv::Mat g(400, 600, CV_8UC1, cv::Scalar(180));
  const std::vector<cv::Point> door = RectContour({300, 200}, 300, 200);
  cv::polylines(g, std::vector<std::vector<cv::Point>>{door}, true, cv::Scalar(20), 3);
  // Handle recess in the upper half: latched = thin dark frame around a white handle.
  cv::Mat latched = g.clone(), unlatched = g.clone();
  cv::rectangle(latched, cv::Rect(320, 130, 80, 30), cv::Scalar(25), cv::FILLED);
  cv::rectangle(latched, cv::Rect(326, 136, 68, 18), cv::Scalar(180), cv::FILLED);
  cv::rectangle(unlatched, cv::Rect(320, 130, 80, 30), cv::Scalar(25), cv::FILLED);
  cv::rectangle(unlatched, cv::Rect(326, 136, 20, 18), cv::Scalar(180), cv::FILLED);
  const auto roi_l = HandleRoiFromEdges(latched, door, 10);
  const auto roi_u = HandleRoiFromEdges(unlatched, door, 10);
  ASSERT_GE(roi_l.size(), 3u);
  ASSERT_GE(roi_u.size(), 3u);
  // The ROI is the handle, not the door seam.
  const cv::Rect bl = cv::boundingRect(roi_l);
  EXPECT_LT(bl.width, 100);
  EXPECT_LT(bl.height, 45);
  const double rl = BlackAreaRatio(latched, roi_l), ru = BlackAreaRatio(unlatched, roi_u);
  EXPECT_LT(rl, 0.6);
  EXPECT_GT(ru, rl + 0.2);
  EXPECT_EQ(BlackAreaRatio(latched, {}), 0);
}

TEST(Decisions, DarkBandSeesAWiderGapAndAMissingSeam) {
  // A 300×200 door outlined by a 4 px seam just inside its contour, on a 180 skin.
  const std::vector<cv::Point> door = RectContour({300, 200}, 300, 200);
  cv::Mat closed(400, 600, CV_8UC1, cv::Scalar(180));
  cv::rectangle(closed, cv::Rect(150, 100, 300, 200), cv::Scalar(30), cv::FILLED);
  cv::rectangle(closed, cv::Rect(154, 104, 292, 192), cv::Scalar(180), cv::FILLED);
  cv::Mat gap = closed.clone(), hidden = closed.clone();
  cv::rectangle(gap, cv::Rect(420, 100, 30, 200), cv::Scalar(30), cv::FILLED);      // 30 px gap, aft edge
  cv::rectangle(hidden, cv::Rect(154, 290, 292, 10), cv::Scalar(180), cv::FILLED);  // bottom seam hidden
  const DarkBandResult c = DarkBandAlongContour(closed, door, 2.0, 40);
  const DarkBandResult g = DarkBandAlongContour(gap, door, 2.0, 40);
  const DarkBandResult h = DarkBandAlongContour(hidden, door, 2.0, 40);
  ASSERT_FALSE(c.widths_px.empty());
  constexpr double kSeamTolPx = 2.0;  // the contour's own pixel and the −2 px start of the profile
  EXPECT_NEAR(c.median_px, 4.0, kSeamTolPx);
  EXPECT_LT(c.ratio, 1.3);
  EXPECT_EQ(c.missing_run, 0.0);
  EXPECT_GT(g.ratio, 3.0);
  EXPECT_GT(h.missing_run, 0.5);
}

TEST(Decisions, HandleLengthWithinItsRecess) {
  cv::Mat g(200, 300, CV_8UC1, cv::Scalar(180));
  const std::vector<cv::Point> recess = RectContour({150, 100}, 130, 50);
  cv::rectangle(g, cv::Rect(85, 75, 130, 50), cv::Scalar(30), cv::FILLED);
  cv::Mat flush = g.clone(), out = g.clone();
  cv::rectangle(flush, cv::Rect(95, 83, 110, 34), cv::Scalar(180), cv::FILLED);  // 110 of 130
  cv::rectangle(out, cv::Rect(95, 83, 70, 34), cv::Scalar(180), cv::FILLED);     // foreshortened
  constexpr double kLengthTol = 0.02;  // one pixel of 130
  EXPECT_NEAR(BrightBlobLengthRatio(flush, recess, 100), 110.0 / 130.0, kLengthTol);
  EXPECT_NEAR(BrightBlobLengthRatio(out, recess, 100), 70.0 / 130.0, kLengthTol);
  EXPECT_EQ(BrightBlobLengthRatio(g, recess, 100), 0.0);  // no handle at all
}

TEST(Glue, SharpnessDropsWithBlur) {
  cv::Mat g(540, 960, CV_8UC1);
  cv::randu(g, 0, 255);
  cv::Mat b;
  cv::GaussianBlur(g, b, cv::Size(0, 0), 4);
  EXPECT_GT(Sharpness(g), 10 * Sharpness(b));
}

}  // namespace
}  // namespace preflight::image
