// Ground truth of the rasterizer after the lens distortion remap: the per-part / per-item
// statistics and contours describe the frame's own instance mask, and the occlusion statistics
// (drawn per item, 32 items per pass, read back over the items' window rectangles only) equal
// the visible statistics of a render without the occluder across more than one pass of 32 items
// (one item pair, with and without distortion: raster_geometry_test.cc OcclusionAndBorderCut).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "render/raster/rasterizer.h"
#include "tests/render/raster_test_scenes.h"

namespace preflight {
namespace {

using raster_test::At;
using raster_test::DistortedSmallCamera;
using raster_test::LookAt;

struct MaskStats {
  int count = 0;
  std::array<int, 4> bbox{{1 << 30, 1 << 30, -1, -1}};
};

MaskStats StatsOf(const RasterFrame& f, const std::set<uint16_t>& ids) {
  MaskStats s;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x)
      if (ids.count(f.instance[static_cast<size_t>(y) * f.width + x])) {
        ++s.count;
        s.bbox = {std::min(s.bbox[0], x), std::min(s.bbox[1], y), std::max(s.bbox[2], x), std::max(s.bbox[3], y)};
      }
  return s;
}

double ShoelaceArea(const std::vector<std::array<int, 2>>& c) {
  double a = 0;
  for (size_t i = 0; i < c.size(); ++i) {
    const auto& p = c[i];
    const auto& q = c[(i + 1) % c.size()];
    a += static_cast<double>(p[0]) * q[1] - static_cast<double>(q[0]) * p[1];
  }
  return std::abs(a) / 2;
}

// The statistics and contours of `o` describe the mask of `ids` in the frame.
void ExpectDescribesMask(const RasterFrame& f, const VisibleObject& o, const std::set<uint16_t>& ids) {
  SCOPED_TRACE(o.name);
  const MaskStats m = StatsOf(f, ids);
  EXPECT_EQ(o.pixel_count, m.count);
  EXPECT_EQ(o.bbox, m.bbox);
  const bool touches = m.count > 0 && (m.bbox[0] == 0 || m.bbox[1] == 0 || m.bbox[2] == f.width - 1 ||
                                       m.bbox[3] == f.height - 1);
  if (touches) {
    EXPECT_TRUE(o.cut_by_border);
  }
  ASSERT_FALSE(o.contours.empty());
  // External contours through boundary pixels of the mask: every vertex is a mask pixel and the
  // vertices span the mask's bounding box; largest first.
  std::array<int, 4> span{{1 << 30, 1 << 30, -1, -1}};
  double previous_area = 1e300;
  for (const auto& c : o.contours) {
    ASSERT_FALSE(c.empty());
    for (const auto& p : c) {
      ASSERT_TRUE(p[0] >= 0 && p[1] >= 0 && p[0] < f.width && p[1] < f.height);
      EXPECT_TRUE(ids.count(f.instance[static_cast<size_t>(p[1]) * f.width + p[0]])) << p[0] << "," << p[1];
      span = {std::min(span[0], p[0]), std::min(span[1], p[1]), std::max(span[2], p[0]), std::max(span[3], p[1])};
    }
    const double area = ShoelaceArea(c);
    EXPECT_LE(area, previous_area + 1e-9);
    previous_area = area;
  }
  EXPECT_EQ(span, m.bbox);
}

TEST(RasterGtFast, PartAndItemStatisticsDescribeTheDistortedInstanceMask) {
  Model m = raster_test::DoorScene(0.6);
  Part& tyre = m.AddPart("tyre", "rubber_black", "tyre");
  AddCylinder(&tyre.mesh, 0.5, 0.4, 64, At(5, -1.2, 0.5));
  RasterEnvironment env;
  env.clutter_density = 1.5;  // environment parts too (ids from kClutterInstanceIdBase)
  env.seed = 5;
  auto r = MakeRasterizer();
  r->SetModel(m);
  r->SetEnvironment(env);
  for (const CameraIntrinsics& k : {raster_test::SmallCamera(), DistortedSmallCamera()}) {
    SCOPED_TRACE(k.HasDistortion() ? "distorted" : "pinhole");
    const RasterFrame f = r->Render(k, LookAt({2.5, -1.8, 1.5}, {6, 0, 1.4}));
    ASSERT_GE(f.parts.size(), 4u);
    // Every id in the frame is listed once, in increasing id order, and describes its mask.
    std::set<uint16_t> in_frame(f.instance.begin(), f.instance.end());
    in_frame.erase(0);
    std::vector<uint16_t> listed;
    for (const VisibleObject& o : f.parts) {
      listed.push_back(o.instance_id);
      ExpectDescribesMask(f, o, {o.instance_id});
    }
    EXPECT_EQ(listed, std::vector<uint16_t>(in_frame.begin(), in_frame.end()));
    // Items: the union of their parts' masks (the bay is its cavity and its door).
    ASSERT_NE(raster_test::FindObject(f.items, "bay"), nullptr);
    ASSERT_NE(raster_test::FindObject(f.items, "tyre"), nullptr);
    for (const VisibleObject& item : f.items) {
      std::set<uint16_t> ids;
      for (const VisibleObject& p : f.parts)
        if (p.item_id == item.item_id) ids.insert(p.instance_id);
      ASSERT_FALSE(ids.empty()) << item.name;
      if (item.name == "bay") {
        EXPECT_EQ(ids.size(), 2u);
      }
      ExpectDescribesMask(f, item, ids);
    }
  }
}

// 40 small items on a wall of 8 x 5 (two occlusion passes of 32 items, many separate window
// rectangles); a structure part ("shield", not an item) hides part of item_35 (second pass).
Model ItemWall(bool shield) {
  Model m;
  const Eigen::Vector3d cam(0, 0, 1.5);
  Eigen::Vector3d p35 = Eigen::Vector3d::Zero();
  for (int i = 0; i < 40; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "item_%02d", i);
    const Eigen::Vector3d p(10, -5.25 + 1.5 * (i % 8), 0.5 + 0.8 * (i / 8));
    Part& part = m.AddPart(std::string(name) + "/box", "paint_white", name);
    AddBox(&part.mesh, {0.1, 0.25, 0.25}, At(p.x(), p.y(), p.z()));
    if (i == 35) p35 = p;
  }
  if (shield) {
    const Eigen::Vector3d q = cam + 0.7 * (p35 - cam);
    Part& s = m.AddPart("shield", "decal_red");
    AddBox(&s.mesh, {0.05, 0.1, 0.1}, At(q.x(), q.y() + 0.08, q.z()));
  }
  return m;
}

TEST(RasterGtFast, OcclusionOverTwoPassesEqualsTheRenderWithoutTheOccluder) {
  RasterEnvironment env;
  env.clutter_density = 0;
  const Eigen::Isometry3d X_AC = LookAt({0, 0, 1.5}, {10, 0, 1.5});
  auto r = MakeRasterizer();
  r->SetEnvironment(env);
  for (const CameraIntrinsics& k : {raster_test::SmallCamera(), DistortedSmallCamera()}) {
    SCOPED_TRACE(k.HasDistortion() ? "distorted" : "pinhole");
    r->SetModel(ItemWall(false));
    const RasterFrame open = r->Render(k, X_AC);
    r->SetModel(ItemWall(true));
    const RasterFrame hidden = r->Render(k, X_AC);
    ASSERT_EQ(open.items.size(), 40u);
    ASSERT_EQ(hidden.items.size(), 40u);
    for (size_t i = 0; i < 40; ++i) {
      const VisibleObject& o = open.items[i];
      const VisibleObject& h = hidden.items[i];
      SCOPED_TRACE(h.name);
      ASSERT_EQ(o.name, h.name);
      EXPECT_EQ(o.unoccluded_pixel_count, o.pixel_count);
      EXPECT_EQ(h.unoccluded_pixel_count, o.pixel_count);
      EXPECT_EQ(h.cut_by_border, o.cut_by_border);
      if (h.name == "item_35") {
        EXPECT_LT(h.pixel_count, o.pixel_count);
        EXPECT_GT(h.occluded_fraction, 0.05);
      } else {
        EXPECT_EQ(h.pixel_count, o.pixel_count);
        EXPECT_EQ(h.occluded_fraction, 0.0);
      }
    }
  }
}

}  // namespace
}  // namespace preflight
