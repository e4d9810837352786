// The wheel chock inspector (thesis §3.7.3): the chock test on a synthetic image per stage (a
// horizontal bar under a dark disc; the same disc with its shadow and no bar: the thesis's rule
// fires, ours does not), and the verdicts on views of the built-in A320 painted from its parts
// (tyre_scene.h) with the chock removed or in place — in front, moved off, turned, of either
// material — and the world's chock placement parameters.

#include <gtest/gtest.h>

#include "inspect/image/tyre_internal.h"
#include "tyre_scene.h"

namespace preflight {
namespace {

using tyre_scene::Inspect;
using tyre_scene::Scene;

// A dark disc (the tyre seen from the front: a tall ellipse) on grey ground, optionally a
// horizontal bar of another colour under it (a chock) or a dark band of the same ground (a
// shadow).
struct Disc {
  image::OpenedView view;
  image::TyreSegment tyre;
};

Disc MakeDisc(bool bar, bool shadow, cv::Scalar bar_rgb = {190, 140, 20}) {
  cv::Mat rgb(600, 800, CV_8UC3, cv::Scalar(125, 122, 118));
  const cv::Point c(400, 260);
  const cv::Size axes(70, 200);
  if (shadow) cv::rectangle(rgb, cv::Rect(250, 440, 300, 40), cv::Scalar(56, 55, 53), cv::FILLED);
  cv::ellipse(rgb, c, axes, 0, 0, 360, cv::Scalar(38, 38, 40), cv::FILLED);
  Disc d;
  d.tyre.mask = cv::Mat::zeros(rgb.size(), CV_8U);
  cv::ellipse(d.tyre.mask, c, axes, 0, 0, 360, cv::Scalar(255), cv::FILLED);
  if (bar) {
    // The chock in front hides the tyre's bottom: the bar from 0.1 of the height above the contact
    // to 0.1 below it; the segmented tyre stops at the bar's top.
    const cv::Rect b(300, 420, 200, 70);
    cv::rectangle(rgb, b, bar_rgb, cv::FILLED);
    d.tyre.mask(cv::Rect(0, b.y, rgb.cols, rgb.rows - b.y)).setTo(0);
  }
  d.view.rgb = rgb;
  cv::cvtColor(rgb, d.view.gray, cv::COLOR_RGB2GRAY);
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(d.tyre.mask.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  d.tyre.outline = cs.at(0);
  d.tyre.box = cv::boundingRect(d.tyre.outline);
  d.tyre.found = true;
  return d;
}

TEST(WheelChockStages, BarUnderDarkDiscIsAChock) {
  for (cv::Scalar col : {cv::Scalar(190, 140, 20), cv::Scalar(110, 68, 35)}) {
    const Disc d = MakeDisc(true, false, col);
    const image::ChockFinding f = image::FindChock(d.view, d.tyre, nullptr);
    EXPECT_TRUE(f.thesis_in_place) << f.reason;
    EXPECT_TRUE(f.in_place) << f.reason;
    EXPECT_GE(f.longest_line_px, 0.6 * d.tyre.box.width) << f.reason;
    EXPECT_LE(f.chock_top_y, f.contact_y + 5);
  }
}

TEST(WheelChockStages, DiscAloneIsNoChock) {
  const Disc d = MakeDisc(false, false);
  const image::ChockFinding f = image::FindChock(d.view, d.tyre, nullptr);
  EXPECT_FALSE(f.thesis_in_place) << f.reason;
  EXPECT_FALSE(f.in_place) << f.reason;
  EXPECT_NEAR(f.contact_y, 460, 3);
}

// The thesis's own remark (Fig. 3.91a: "additional horizontal part … is a shadow, not a chock"):
// the published rule takes the shadow's far edge for a chock; ours sees darker ground, not a chock.
TEST(WheelChockStages, ShadowFoolsTheThesisRuleNotOurs) {
  const Disc d = MakeDisc(false, true);
  const image::ChockFinding f = image::FindChock(d.view, d.tyre, nullptr);
  EXPECT_TRUE(f.thesis_in_place) << f.reason;
  EXPECT_FALSE(f.in_place) << f.reason;
}

// Views of the A320 at P7 (left main gear) at the wide zoom, where the whole tyre is in view (the
// chock's catalog zoom shows only the tyre's bottom: that image gives no verdict, below).
TEST(WheelChock, RemovedIsRemovedInPlaceIsInPlace) {
  Scene sc;
  const auto r0 = Inspect(ItemType::kWheelChock, "chock_main_left", sc, 1.0);
  ASSERT_TRUE(r0.analysis.detection.found) << r0.analysis.detection.reason;
  EXPECT_EQ(r0.verdict.outcome, Outcome::kRegular) << r0.verdict.reason;
  sc.chock_state = "in_place";
  const auto r1 = Inspect(ItemType::kWheelChock, "chock_main_left", sc, 1.0);
  ASSERT_TRUE(r1.analysis.detection.found) << r1.analysis.detection.reason;
  EXPECT_EQ(r1.verdict.outcome, Outcome::kIrregular) << r1.verdict.reason;
}

TEST(WheelChock, ChocksOffTurnedAndOfEitherMaterialAreInPlace) {
  for (const char* st : {"in_place:gap_mm=150", "in_place:yaw_deg=20", "in_place:yaw_deg=-25,gap_mm=80",
                         "in_place:material=wood"}) {
    Scene sc;
    sc.chock_state = st;
    const auto r = Inspect(ItemType::kWheelChock, "chock_main_left", sc, 1.0);
    ASSERT_TRUE(r.analysis.detection.found) << st << ": " << r.analysis.detection.reason;
    EXPECT_EQ(r.verdict.outcome, Outcome::kIrregular) << st << ": " << r.verdict.reason;
  }
}

TEST(WheelChock, NoseChockAtP5) {
  Scene sc;
  sc.checkpoint = "P5";
  sc.chock_id = "chock_nose";
  const auto r0 = Inspect(ItemType::kWheelChock, "chock_nose", sc, 1.0);
  ASSERT_TRUE(r0.analysis.detection.found) << r0.analysis.detection.reason;
  EXPECT_EQ(r0.verdict.outcome, Outcome::kRegular) << r0.verdict.reason;
  sc.chock_state = "in_place";
  const auto r1 = Inspect(ItemType::kWheelChock, "chock_nose", sc, 1.0);
  ASSERT_TRUE(r1.analysis.detection.found) << r1.analysis.detection.reason;
  EXPECT_EQ(r1.verdict.outcome, Outcome::kIrregular) << r1.verdict.reason;
}

// At the chock's catalog zoom the tyre is cut by the frame: no detection and no verdict from that
// image (the loop keeps the wide image's), never a guess.
TEST(WheelChock, ZoomedViewWithTheTyreCutGivesNoVerdict) {
  Scene sc;
  sc.chock_state = "in_place";
  const auto r = Inspect(ItemType::kWheelChock, "chock_main_left", sc);
  EXPECT_FALSE(r.analysis.detection.found) << r.analysis.detection.reason;
  EXPECT_TRUE(r.analysis.evidence.empty());
}

// The world (issue 18): the in_place parameters move the chock's part; the defaults are the chock
// before them; the catalog's place of the chock does not move (the robot does not know where the
// chock stands).
TEST(WheelChockWorld, PlacementParametersMoveThePartNotTheCatalog) {
  const Aircraft& def = tyre_scene::World({"P7", "in_place"});
  const Aircraft& behind = tyre_scene::World({"P7", "in_place:side=behind"});
  const Aircraft& gap = tyre_scene::World({"P7", "in_place:gap_mm=200"});
  const Aircraft& wood = tyre_scene::World({"P7", "in_place:material=wood"});
  auto centre_x = [](const Aircraft& a) {
    const Part* p = a.model.FindPart("chock_main_left/chock");
    EXPECT_TRUE(p);
    double x = 0;
    for (const auto& v : p->mesh.positions) x += v.x();
    return x / static_cast<double>(p->mesh.positions.size());
  };
  const double tyre_x = def.catalog.Item("tyre_main_left_outer").p_AI.x();
  EXPECT_LT(centre_x(def), tyre_x);
  EXPECT_GT(centre_x(behind), tyre_x);
  EXPECT_NEAR(centre_x(gap), centre_x(def) - 0.2, 1e-4);
  EXPECT_EQ(def.model.FindPart("chock_main_left/chock")->material, "chock_yellow");
  EXPECT_EQ(wood.model.FindPart("chock_main_left/chock")->material, "chock_wood");
  EXPECT_EQ(def.catalog.Item("chock_main_left").p_AI, behind.catalog.Item("chock_main_left").p_AI);
  // The defaults are the chock before the parameters: "in_place" parses to them.
  const ItemState st = ParseItemState(ItemType::kWheelChock, "in_place");
  EXPECT_EQ(st.Choice(ItemType::kWheelChock, "side"), "front");
  EXPECT_EQ(st.params.at("gap_mm"), 0);
  EXPECT_EQ(st.params.at("yaw_deg"), 0);
  EXPECT_EQ(st.Choice(ItemType::kWheelChock, "material"), "item");
}

}  // namespace
}  // namespace preflight
