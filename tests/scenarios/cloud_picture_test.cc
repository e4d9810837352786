// Cloud height-map pictures (scenarios/cloud_picture.h): synthetic skin clouds in S with known
// defects; the picture must show a dent blue, a protrusion red, sound skin near white, in the
// scanner's orientation, with byte-identical PNGs and errors that name the bad option.

#include "scenarios/cloud_picture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "sim/error.h"
#include "sim/rng.h"

#if __has_include(<opencv2/imgcodecs.hpp>)
#include <opencv2/imgcodecs.hpp>
#define PREFLIGHT_TEST_HAS_OPENCV 1
#endif

namespace preflight {
namespace {

constexpr double kMm = 1e-3;

// A fuselage-like cylinder (radius 1.95 m, axis along x_S) seen from 0.7 m, sampled on a grid in
// (x, arc length), with a spherical-cap dent, a round flat protrusion and Gaussian range noise.
struct SkinSpec {
  double half_x = 60 * kMm, half_y = 45 * kMm;
  double pitch = 0.5 * kMm;
  double sigma = 0.1 * kMm;
  double radius = 1.95, standoff = 0.7;
  Eigen::Vector2d dent_c{-25 * kMm, 0};   // (x, arc) of the dent centre
  double dent_depth = 1.0 * kMm, dent_diameter = 40 * kMm;
  Eigen::Vector2d bump_c{30 * kMm, 15 * kMm};
  double bump_height = 0.3 * kMm, bump_diameter = 8 * kMm;
  Eigen::Vector2d hole_c{30 * kMm, -25 * kMm};  // square hole with no points (a shadow)
  double hole_side = 0;                         // 0 = none
  uint64_t seed = 7;
};

// Surface point (x, arc, displacement along the outward normal) in S: the scanner at the
// origin looks along +z_S at the cylinder's near side.
Eigen::Vector3d SkinPoint(const SkinSpec& s, double x, double arc, double outward) {
  const double phi = arc / s.radius;
  const double r = s.radius + outward;
  return {x, r * std::sin(phi), s.standoff + s.radius - r * std::cos(phi)};
}

double Displacement(const SkinSpec& s, double x, double arc) {
  double d = 0;
  const double a = 0.5 * s.dent_diameter;
  const double rho = std::hypot(x - s.dent_c.x(), arc - s.dent_c.y());
  if (s.dent_depth > 0 && rho < a) {
    const double rs = (a * a + s.dent_depth * s.dent_depth) / (2 * s.dent_depth);  // cap sphere radius
    d -= std::sqrt(rs * rs - rho * rho) - (rs - s.dent_depth);
  }
  if (std::hypot(x - s.bump_c.x(), arc - s.bump_c.y()) < 0.5 * s.bump_diameter) d += s.bump_height;
  return d;
}

std::vector<Eigen::Vector3f> MakeSkin(const SkinSpec& s) {
  Rng rng(DeriveSeed(s.seed, "noise"));
  std::vector<Eigen::Vector3f> pts;
  const int nx = static_cast<int>(std::lround(2 * s.half_x / s.pitch));
  const int ny = static_cast<int>(std::lround(2 * s.half_y / s.pitch));
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) {
      const double x = -s.half_x + i * s.pitch, arc = -s.half_y + j * s.pitch;
      if (s.hole_side > 0 && std::abs(x - s.hole_c.x()) < 0.5 * s.hole_side &&
          std::abs(arc - s.hole_c.y()) < 0.5 * s.hole_side)
        continue;
      const Eigen::Vector3d p = SkinPoint(s, x, arc, Displacement(s, x, arc));
      const double range_noise = rng.Normal(0.0, s.sigma);  // along the viewing ray
      pts.push_back((p + range_noise * p.normalized()).cast<float>());
    }
  return pts;
}

// Mean RGB over a (2r+1)² block of the picture around a continuous pixel position.
Eigen::Vector3d MeanRgb(const CloudPicture& pic, const Eigen::Vector2d& px, int r) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  const int cu = static_cast<int>(std::floor(px.x())), cv = static_cast<int>(std::floor(px.y()));
  for (int v = cv - r; v <= cv + r; ++v)
    for (int u = cu - r; u <= cu + r; ++u) {
      if (u < 0 || v < 0 || u >= pic.width_px || v >= pic.height_px) continue;
      const uint8_t* c = &pic.rgb[(static_cast<size_t>(v) * pic.width_px + u) * 3];
      sum += Eigen::Vector3d(c[0], c[1], c[2]);
      ++n;
    }
  return n ? Eigen::Vector3d(sum / n) : sum;
}

Eigen::Vector3d At(const CloudPicture& pic, const SkinSpec& s, double x, double arc, int r = 2) {
  return MeanRgb(pic, pic.PixelOf(SkinPoint(s, x, arc, 0)), r);
}

// Colour decisions on 8-bit channels. Blue-ish/red-ish: the dominant channel leads the other
// by a margin no noise speckle of sound skin reaches (sound skin stays within ~25 of grey).
constexpr double kHueMargin = 60;
// Sound skin: light (every channel ≥ 200 of 255) and nearly neutral.
constexpr double kLight = 200, kNeutral = 30;

uint32_t BigEndian32(const std::string& b, size_t at) {
  return (uint32_t(uint8_t(b[at])) << 24) | (uint32_t(uint8_t(b[at + 1])) << 16) | (uint32_t(uint8_t(b[at + 2])) << 8) |
         uint32_t(uint8_t(b[at + 3]));
}

TEST(CloudPicture, SizeFollowsTheCloudAspectAndPngHeaderMatches) {
  const SkinSpec s;
  const auto pts = MakeSkin(s);
  CloudPictureOptions o;
  o.legend = false;
  const CloudPicture bare = RenderCloudPicture(pts, {}, o);
  EXPECT_EQ(bare.width_px, 640);
  EXPECT_EQ(bare.map_top_px, 0);
  EXPECT_EQ(bare.height_px, bare.map_height_px);
  // 120 × 90 mm (the 90 mm arc projects to a chord shorter by < 0.01 %): ±1 px of rounding.
  EXPECT_NEAR(bare.map_height_px, 640.0 * 90 / 120, 1.0);
  // Range noise along oblique rays (≤ 5° off z_S) moves the extreme points by ≤ ~40 µm: 0.1 %.
  EXPECT_NEAR(bare.pixel_m, 120 * kMm / 640, 1e-3 * 120 * kMm / 640);
  EXPECT_EQ(bare.rgb.size(), size_t(bare.width_px) * bare.height_px * 3);

  o.legend = true;
  o.title = "A320 skin, forward left";
  const CloudPicture full = RenderCloudPicture(pts, {}, o);
  EXPECT_EQ(full.map_height_px, bare.map_height_px);
  EXPECT_GT(full.map_top_px, 0);
  EXPECT_GT(full.height_px, full.map_top_px + full.map_height_px);  // legend strip below

  const std::string png = CloudPicturePng(full);
  ASSERT_GT(png.size(), 33u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(BigEndian32(png, 16), uint32_t(full.width_px));
  EXPECT_EQ(BigEndian32(png, 20), uint32_t(full.height_px));
  EXPECT_EQ(uint8_t(png[24]), 8);  // bit depth
  EXPECT_EQ(uint8_t(png[25]), 2);  // colour type: RGB
#ifdef PREFLIGHT_TEST_HAS_OPENCV
  const std::vector<uchar> buf(png.begin(), png.end());
  const cv::Mat img = cv::imdecode(buf, cv::IMREAD_COLOR);
  ASSERT_EQ(img.cols, full.width_px);
  ASSERT_EQ(img.rows, full.height_px);
  for (int v = 0; v < img.rows; v += 7)
    for (int u = 0; u < img.cols; u += 5) {
      const cv::Vec3b bgr = img.at<cv::Vec3b>(v, u);
      const uint8_t* rgb = &full.rgb[(size_t(v) * full.width_px + u) * 3];
      ASSERT_EQ(bgr[2], rgb[0]);
      ASSERT_EQ(bgr[1], rgb[1]);
      ASSERT_EQ(bgr[0], rgb[2]);
    }
#endif
}

TEST(CloudPicture, FitRemovesTheCylinder) {
  SkinSpec s;
  s.dent_depth = 0;
  s.bump_height = 0;
  for (int degree : {2, 4}) {
    CloudPictureOptions o;
    o.fit_degree = degree;
    const CloudPicture pic = RenderCloudPicture(MakeSkin(s), {}, o);
    // Residual σ = the range noise: the MAD of 43 000 samples scatters by < 1 %, the range
    // noise projects on z_Q with cos ≥ 0.996, and a quadric misfits the 1.95 m circle by
    // < 0.1 µm over ±45 mm. 3 % catches any real misfit (the sag of the arc is 0.5 mm).
    EXPECT_NEAR(pic.residual_sigma_m, s.sigma, 0.03 * s.sigma) << "degree " << degree;
    EXPECT_NEAR(pic.residual_range_m, 4 * s.sigma, 4 * 0.03 * s.sigma) << "degree " << degree;
  }
  // A plane (degree 1) cannot follow the arc: σ grows well beyond the noise.
  CloudPictureOptions plane;
  plane.fit_degree = 1;
  EXPECT_GT(RenderCloudPicture(MakeSkin(s), {}, plane).residual_sigma_m, 1.5 * s.sigma);
}

TEST(CloudPicture, DentIsBlueProtrusionRedSoundSkinNearWhite) {
  const SkinSpec s;
  const CloudPicture pic = RenderCloudPicture(MakeSkin(s), {});
  // The dent's shallow rim (depth < 3σ over 4 % of this small patch) is not rejected: it
  // inflates the robust σ a little. 20 % still tells a fit that follows the cylinder (σ
  // 0.1 mm) from one that does not (the 1 mm sag of the 90 mm arc).
  EXPECT_NEAR(pic.residual_sigma_m, s.sigma, 0.2 * s.sigma);
  EXPECT_NEAR(pic.residual_range_m, 4 * pic.residual_sigma_m, 1e-12);  // automatic range

  const Eigen::Vector3d dent = At(pic, s, s.dent_c.x(), s.dent_c.y());
  EXPECT_GT(dent.z(), dent.x() + kHueMargin) << dent.transpose();
  const Eigen::Vector3d bump = At(pic, s, s.bump_c.x(), s.bump_c.y());
  EXPECT_GT(bump.x(), bump.z() + kHueMargin) << bump.transpose();
  for (const Eigen::Vector2d& sound : {Eigen::Vector2d(0, -30 * kMm), Eigen::Vector2d(45 * kMm, -10 * kMm),
                                      Eigen::Vector2d(-50 * kMm, 35 * kMm)}) {
    const Eigen::Vector3d c = At(pic, s, sound.x(), sound.y(), 7);
    EXPECT_GT(c.minCoeff(), kLight) << c.transpose();
    EXPECT_LT(c.maxCoeff() - c.minCoeff(), kNeutral) << c.transpose();
  }
}

TEST(CloudPicture, ImageLooksLikeTheScannerView) {
  const SkinSpec s;
  const CloudPicture pic = RenderCloudPicture(MakeSkin(s), {});
  // z_Q points back at the scanner, x_Q along x_S: image right = +x_S, image down = +y_S.
  EXPECT_GT(pic.X_SQ.linear().col(2).dot(Eigen::Vector3d(0, 0, -1)), 0.999);
  EXPECT_GT(pic.X_SQ.linear().col(0).dot(Eigen::Vector3d(1, 0, 0)), 0.999);
  const Eigen::Vector2d right = pic.PixelOf(SkinPoint(s, 40 * kMm, 0, 0));
  const Eigen::Vector2d left = pic.PixelOf(SkinPoint(s, -40 * kMm, 0, 0));
  const Eigen::Vector2d down = pic.PixelOf(SkinPoint(s, 0, 30 * kMm, 0));
  const Eigen::Vector2d up = pic.PixelOf(SkinPoint(s, 0, -30 * kMm, 0));
  EXPECT_GT(right.x(), left.x() + 400);  // 80 mm at 0.1875 mm/px ≈ 427 px
  EXPECT_GT(down.y(), up.y() + 300);     // 60 mm ≈ 320 px
  // The bump (x +30 mm, y +15 mm) is red in the lower right quadrant of the map.
  const Eigen::Vector2d bump = pic.PixelOf(SkinPoint(s, s.bump_c.x(), s.bump_c.y(), 0));
  EXPECT_GT(bump.x(), pic.width_px / 2.0);
  EXPECT_GT(bump.y(), pic.map_top_px + pic.map_height_px / 2.0);
}

TEST(CloudPicture, DenseCloudUsesPixelMeans) {
  // 0.5 mm points at 0.75 mm/px: more than one point per pixel, each pixel its own mean.
  const SkinSpec s;
  CloudPictureOptions o;
  o.width_px = 160;
  const CloudPicture pic = RenderCloudPicture(MakeSkin(s), {}, o);
  EXPECT_LT(pic.point_spacing_px, 1.0);
  const Eigen::Vector3d dent = At(pic, s, s.dent_c.x(), s.dent_c.y(), 1);
  EXPECT_GT(dent.z(), dent.x() + kHueMargin) << dent.transpose();
  const Eigen::Vector3d bump = At(pic, s, s.bump_c.x(), s.bump_c.y(), 1);
  EXPECT_GT(bump.x(), bump.z() + kHueMargin) << bump.transpose();
  const Eigen::Vector3d sound = At(pic, s, 0, -30 * kMm, 3);
  EXPECT_GT(sound.minCoeff(), kLight) << sound.transpose();
}

TEST(CloudPicture, FillsLatticeGapsButKeepsRealHolesDark) {
  // A sparse one-shot-like lattice (2 mm pitch, ≈ 3.4 px at 640 px over 120 mm) with a 20 mm
  // square shadow: between lattice points the map is filled; the shadow stays no-data grey.
  SkinSpec s;
  s.pitch = 2.0 * kMm;
  s.hole_side = 20 * kMm;
  const CloudPicture pic = RenderCloudPicture(MakeSkin(s), {});
  EXPECT_NEAR(pic.point_spacing_px, 2.0 * kMm / pic.pixel_m, 0.5);
  const Eigen::Vector3d grey(72, 72, 72);  // no-data colour
  EXPECT_LT((At(pic, s, s.hole_c.x(), s.hole_c.y(), 5) - grey).norm(), 1e-9);
  // Every pixel of a row through sound skin (away from the hole and the borders) has data.
  const Eigen::Vector2d row = pic.PixelOf(SkinPoint(s, 0, 30 * kMm, 0));
  const int v = static_cast<int>(row.y());
  int no_data = 0;
  for (int u = 10; u < pic.width_px - 10; ++u) {
    const uint8_t* c = &pic.rgb[(size_t(v) * pic.width_px + u) * 3];
    no_data += c[0] == 72 && c[1] == 72 && c[2] == 72;
  }
  EXPECT_EQ(no_data, 0);
  // The sparse map still shows the dent and the bump.
  const Eigen::Vector3d dent = At(pic, s, s.dent_c.x(), s.dent_c.y());
  EXPECT_GT(dent.z(), dent.x() + kHueMargin) << dent.transpose();
}

void WriteFileForDebug(const std::string& path, const std::string& bytes) {
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
  }
}

TEST(CloudPicture, OverlappingFramesLeaveNoPinholes) {
  // Scanning mode: 5 frames of a 2 mm lattice at random sub-pitch offsets merge into one
  // irregular cloud whose widest gaps exceed its mean spacing; at 0.094 mm/px the map must
  // not show the union's pinholes, while the 20 mm shadow stays no-data grey.
  SkinSpec s;
  s.pitch = 2.0 * kMm;
  s.hole_side = 20 * kMm;
  std::vector<Eigen::Vector3f> merged;
  Rng offsets(DeriveSeed(11, "frame_offsets"));
  for (int f = 0; f < 5; ++f) {
    SkinSpec frame = s;
    frame.seed = 100 + f;
    frame.half_x -= offsets.Uniform(0, s.pitch);  // shifts the lattice: it starts at −half_x
    frame.half_y -= offsets.Uniform(0, s.pitch);
    const auto pts = MakeSkin(frame);
    merged.insert(merged.end(), pts.begin(), pts.end());
  }
  CloudPictureOptions o;
  o.width_px = 1280;
  const CloudPicture pic = RenderCloudPicture(merged, {}, o);
  int no_data = 0, pixels = 0;
  for (double arc_mm : {-40.0, -10.0, 20.0, 40.0}) {  // rows through sound skin, off the hole (arc −35..−15)
    const int v = static_cast<int>(pic.PixelOf(SkinPoint(s, 0, arc_mm * kMm, 0)).y());
    for (int u = pic.width_px / 10; u < pic.width_px * 9 / 10; ++u, ++pixels) {  // frames end at different x
      const uint8_t* c = &pic.rgb[(size_t(v) * pic.width_px + u) * 3];
      no_data += c[0] == 72 && c[1] == 72 && c[2] == 72;
    }
  }
  EXPECT_EQ(no_data, 0) << "of " << pixels;
  if (no_data)  // the picture to look at
    WriteFileForDebug(std::string(PREFLIGHT_BINARY_DIR) + "/cloud_picture_overlap_failure.png", CloudPicturePng(pic));
  const Eigen::Vector3d grey(72, 72, 72);
  EXPECT_LT((At(pic, s, s.hole_c.x(), s.hole_c.y(), 5) - grey).norm(), 1e-9);
}

TEST(CloudPicture, MarksSolidAndDashed) {
  const SkinSpec s;
  const auto pts = MakeSkin(s);
  // Circles of radius 25 mm around the dent (green, solid) and the bump (8 mm, magenta, dashed).
  auto circle = [&](const Eigen::Vector2d& c, double r) {
    std::vector<Eigen::Vector3d> o;
    for (int k = 0; k < 72; ++k) {
      const double a = 2 * M_PI * k / 72;
      o.push_back(SkinPoint(s, c.x() + r * std::cos(a), c.y() + r * std::sin(a), 0));
    }
    return o;
  };
  CloudPictureMark solid{circle(s.dent_c, 25 * kMm), {0, 255, 0}, 3, false, "dent 1.0 mm"};
  CloudPictureMark dashed{circle(s.bump_c, 12 * kMm), {255, 0, 255}, 3, true, ""};
  const CloudPicture pic = RenderCloudPicture(pts, {solid, dashed});
  auto fraction_on = [&](const CloudPictureMark& m, const std::array<uint8_t, 3>& rgb) {
    int on = 0, n = 0;
    for (size_t k = 0; k < m.outline_S.size(); ++k) {
      // Sample the middle of each outline segment (the sub-pixel-centred line covers it).
      const Eigen::Vector2d px = pic.PixelOf(0.5 * (m.outline_S[k] + m.outline_S[(k + 1) % m.outline_S.size()]));
      const Eigen::Vector3d c = MeanRgb(pic, px, 0);
      on += (c - Eigen::Vector3d(rgb[0], rgb[1], rgb[2])).norm() < 60;  // antialiasing margin
      ++n;
    }
    return double(on) / n;
  };
  EXPECT_GT(fraction_on(solid, solid.rgb), 0.95);
  const double dash_on = fraction_on(dashed, dashed.rgb);
  EXPECT_GT(dash_on, 0.3);
  EXPECT_LT(dash_on, 0.8);
  // The dent centre is still visible inside the outline.
  const Eigen::Vector3d dent = At(pic, s, s.dent_c.x(), s.dent_c.y());
  EXPECT_GT(dent.z(), dent.x() + kHueMargin);
}

TEST(CloudPicture, BytesAreDeterministic) {
  const SkinSpec s;
  const auto pts = MakeSkin(s);
  CloudPictureMark m{{SkinPoint(s, 0, 0, 0), SkinPoint(s, 20 * kMm, 0, 0), SkinPoint(s, 20 * kMm, 20 * kMm, 0)},
                     {255, 255, 0}, 2, true, "detected"};
  CloudPictureOptions o;
  o.title = "determinism";
  const std::string a = CloudHeightMapPng(pts, {m}, o);
  const std::string b = CloudHeightMapPng(pts, {m}, o);
  EXPECT_EQ(a, b);
  // And the picture depends on its input: another noise seed changes the bytes.
  SkinSpec s2 = s;
  s2.seed = 8;
  EXPECT_NE(a, CloudHeightMapPng(MakeSkin(s2), {m}, o));
}

TEST(CloudPicture, NonFinitePointsAreSkipped) {
  const SkinSpec s;
  auto pts = MakeSkin(s);
  const CloudPicture ref = RenderCloudPicture(pts, {});
  const size_t n = pts.size();
  pts.insert(pts.begin() + 100, Eigen::Vector3f(NAN, 0, 0));
  pts.push_back(Eigen::Vector3f(0, INFINITY, 1));
  const CloudPicture pic = RenderCloudPicture(pts, {});
  EXPECT_EQ(pic.points, n);
  EXPECT_EQ(pic.rgb, ref.rgb);
}

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(CloudPicture, ACloudThatSawNothingGetsAPanelNotAnError) {
  // A close-up that aimed off the skin: points, but none finite (or none at all).
  CloudPictureOptions o;
  o.title = "case-000001 / S1 (survey defect 0: not covered)";
  for (const std::vector<Eigen::Vector3f>& pts :
       {std::vector<Eigen::Vector3f>(500, Eigen::Vector3f(NAN, NAN, NAN)), std::vector<Eigen::Vector3f>{}}) {
    const std::string png = CloudHeightMapPng(pts, {}, o);
    const cv::Mat img = cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8UC1, const_cast<char*>(png.data())),
                                     cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty());
    EXPECT_EQ(img.cols, o.width_px);
    EXPECT_EQ(png, CloudHeightMapPng(pts, {}, o));  // deterministic
  }
  // Invalid options are still errors.
  o.width_px = 10;
  EXPECT_THROW(CloudHeightMapPng({}, {}, o), InputError);
}

TEST(CloudPicture, ErrorsNameTheProblem) {
  const SkinSpec s;
  const auto pts = MakeSkin(s);
  std::vector<Eigen::Vector3f> few(pts.begin(), pts.begin() + 9);
  few.push_back(Eigen::Vector3f(NAN, NAN, NAN));
  const std::string e_few = ErrorOf([&] { RenderCloudPicture(few, {}); });
  EXPECT_NE(e_few.find("points_S has 9 finite points"), std::string::npos) << e_few;
  EXPECT_NE(e_few.find("at least 10"), std::string::npos) << e_few;

  std::vector<Eigen::Vector3f> same(20, Eigen::Vector3f(0, 0, 0.7f));
  EXPECT_NE(ErrorOf([&] { RenderCloudPicture(same, {}); }).find("no extent"), std::string::npos);

  auto option_error = [&](CloudPictureOptions o, const std::vector<CloudPictureMark>& marks = {}) {
    return ErrorOf([&] { CloudHeightMapPng(pts, marks, o); });
  };
  CloudPictureOptions o;
  o.width_px = 10;
  const std::string e_w = option_error(o);
  EXPECT_NE(e_w.find("width_px = 10"), std::string::npos) << e_w;
  EXPECT_NE(e_w.find("64..8192"), std::string::npos) << e_w;
  o = {};
  o.residual_range_m = -1e-3;
  EXPECT_NE(option_error(o).find("residual_range_m = -0.001"), std::string::npos) << option_error(o);
  o.residual_range_m = NAN;
  EXPECT_NE(option_error(o).find("residual_range_m"), std::string::npos);
  o = {};
  o.fit_degree = 0;
  EXPECT_NE(option_error(o).find("fit_degree = 0: valid 1..6"), std::string::npos) << option_error(o);
  o = {};
  o.title = "line\nbreak";
  EXPECT_NE(option_error(o).find("title: only printable ASCII"), std::string::npos) << option_error(o);

  const CloudPictureMark ok{{SkinPoint(s, 0, 0, 0), SkinPoint(s, 0.01, 0, 0)}, {255, 0, 0}, 2, false, ""};
  CloudPictureMark bad = ok;
  bad.thickness_px = 0;
  const std::string e_t = option_error({}, {ok, bad});
  EXPECT_NE(e_t.find("marks[1].thickness_px = 0: valid 1..20"), std::string::npos) << e_t;
  bad = ok;
  bad.outline_S.resize(1);
  EXPECT_NE(option_error({}, {bad}).find("marks[0].outline_S has 1 points"), std::string::npos);
  bad = ok;
  bad.outline_S[1].x() = NAN;
  EXPECT_NE(option_error({}, {bad}).find("marks[0].outline_S[1] is not finite"), std::string::npos);
  bad = ok;
  bad.label = "d\xc3\xa9" "faut";
  EXPECT_NE(option_error({}, {bad}).find("marks[0].label: only printable ASCII"), std::string::npos);

  CloudPicture broken = RenderCloudPicture(pts, {});
  broken.rgb.pop_back();
  EXPECT_NE(ErrorOf([&] { CloudPicturePng(broken); }).find("expected"), std::string::npos);
}

}  // namespace
}  // namespace preflight
