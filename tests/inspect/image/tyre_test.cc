// The tyre inspector (thesis §3.7.2): the ridge stage on a synthetic tread pattern with a worn
// band (known answer: 4 grooves above and below the band, none across it, its length), and the
// verdicts on views of the built-in A320 painted from its parts (tyre_scene.h): new tyres USABLE,
// fully or partly worn tyres USED, the tyre behind a chock inspected above it, the nose tyres.

#include <gtest/gtest.h>

#include "inspect/image/tyre_internal.h"
#include "tyre_scene.h"

namespace preflight {
namespace {

using tyre_scene::Inspect;
using tyre_scene::Scene;

// A 120 × 400 px tread, 4 grooves 3 px wide and 20 DN darker, none over rows [150, 250).
cv::Mat Tread() {
  cv::Mat t(400, 120, CV_32F, cv::Scalar(40));
  for (int x : {22, 46, 72, 96}) {
    t(cv::Rect(x, 0, 3, 150)).setTo(20);
    t(cv::Rect(x, 250, 3, 150)).setTo(20);
  }
  return t;
}

TEST(TyreStages, FrangiFindsTheFourGroovesAndTheWornBand) {
  const cv::Mat v = image::Frangi(Tread(), {1.0, 1.5, 2.0}, 0.5, 6.0);
  const cv::Mat r = v > 0.35;
  std::vector<int> counts;
  for (int y = 0; y < r.rows; ++y) counts.push_back(image::CountRuns(r.ptr<uint8_t>(y), 5, 115, 2));
  EXPECT_EQ(counts[50], 4);
  EXPECT_EQ(counts[350], 4);
  EXPECT_EQ(counts[200], 0);
  // The discontinuity: the worn band (100 rows), give or take the grooves' rounded ends.
  EXPECT_NEAR(image::LongestShortRun(counts, 4), 100, 8);
}

TEST(TyreStages, LongestShortRunBridgesOneLine) {
  EXPECT_EQ(image::LongestShortRun({4, 4, 3, 3, 4, 3, 3, 4, 4, 4}, 4), 5);
  EXPECT_EQ(image::LongestShortRun({4, 4, 4}, 4), 0);
  EXPECT_EQ(image::LongestShortRun({0, 0, 0}, 4), 3);
}

// The left main gear from P7 at the tyre's inspection zoom.
TEST(Tyre, NewTyresAreUsable) {
  for (const char* id : {"tyre_main_left_outer", "tyre_main_left_inner"}) {
    const auto r = Inspect(ItemType::kTyre, id, Scene{});
    ASSERT_TRUE(r.analysis.detection.found) << id << ": " << r.analysis.detection.reason;
    EXPECT_EQ(r.verdict.outcome, Outcome::kRegular) << id << ": " << r.verdict.reason;
    EXPECT_EQ(r.verdict.type, Verification::kUsableUsed);
  }
}

TEST(Tyre, WornTyresAreUsed) {
  Scene all;
  all.all_worn = true;
  Scene band;
  band.worn_from = 0.35;
  band.worn_to = 0.6;
  for (const Scene& sc : {all, band}) {
    const auto r = Inspect(ItemType::kTyre, "tyre_main_left_outer", sc);
    ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
    EXPECT_EQ(r.verdict.outcome, Outcome::kIrregular) << r.verdict.reason;
  }
}

// A band narrower than the user's threshold (§3.7.2.3) is not a USED tyre.
TEST(Tyre, ShortWornBandIsBelowTheThreshold) {
  Scene sc;
  sc.worn_from = 0.45;
  sc.worn_to = 0.48;
  const auto r = Inspect(ItemType::kTyre, "tyre_main_left_outer", sc);
  ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
  EXPECT_EQ(r.verdict.outcome, Outcome::kRegular) << r.verdict.reason;
}

// The precondition: with the chock in front, the new tyre is inspected above the chock (USABLE),
// and the worn one still USED.
TEST(Tyre, TyreBehindAChockIsInspectedAboveIt) {
  Scene sc;
  sc.chock_state = "in_place";
  const auto r = Inspect(ItemType::kTyre, "tyre_main_left_outer", sc);
  ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
  EXPECT_EQ(r.verdict.outcome, Outcome::kRegular) << r.verdict.reason;
  EXPECT_NE(r.verdict.reason.find("chock"), std::string::npos) << r.verdict.reason;
  sc.all_worn = true;
  const auto w = Inspect(ItemType::kTyre, "tyre_main_left_outer", sc);
  ASSERT_TRUE(w.analysis.detection.found) << w.analysis.detection.reason;
  EXPECT_EQ(w.verdict.outcome, Outcome::kIrregular) << w.verdict.reason;
}

TEST(Tyre, NoseTyresAtP5) {
  Scene sc;
  sc.checkpoint = "P5";
  for (bool worn : {false, true}) {
    sc.all_worn = worn;
    for (const char* id : {"tyre_nose_left", "tyre_nose_right"}) {
      const auto r = Inspect(ItemType::kTyre, id, sc);
      ASSERT_TRUE(r.analysis.detection.found) << id << ": " << r.analysis.detection.reason;
      EXPECT_EQ(r.verdict.outcome, worn ? Outcome::kIrregular : Outcome::kRegular) << id << ": " << r.verdict.reason;
    }
  }
}

// The wide (blind-pointing) image of a nose tyre (catalog zoom 2): detection only, no verdict.
TEST(Tyre, WideImageDetectsWithoutVerdict) {
  Scene sc;
  sc.checkpoint = "P5";
  const auto r = Inspect(ItemType::kTyre, "tyre_nose_left", sc, 1.0);
  ASSERT_TRUE(r.analysis.detection.found) << r.analysis.detection.reason;
  EXPECT_TRUE(r.analysis.evidence.empty());
}

}  // namespace
}  // namespace preflight
