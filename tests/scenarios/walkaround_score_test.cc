// The walk-around's judge (issue 16 "Scores", issue 25 "the same standard for the walk-around
// scorer"): the truth table per verification, the named totals over hand-built outcomes with the
// exact counts and rates, and the gate's section names (valid names, clear errors, undefined fails).
#include <gtest/gtest.h>

#include <cmath>

#include "assets/a320.h"
#include "scenarios/metrics.h"
#include "scenarios/walkaround.h"
#include "scenarios/walkaround_report.h"
#include "sim/error.h"

namespace preflight {
namespace {

ItemState State(ItemType t, const std::string& text) { return ParseItemState(t, text); }

TEST(WalkaroundTruth, OxygenBayVerifications) {
  const ItemType t = ItemType::kOxygenBay;
  EXPECT_FALSE(TruthIrregular(t, State(t, "closed_latched"), Verification::kClosedOpen));
  EXPECT_FALSE(TruthIrregular(t, State(t, "closed_latched"), Verification::kLatchedUnlatched));
  EXPECT_FALSE(TruthIrregular(t, State(t, "closed_unlatched"), Verification::kClosedOpen));
  EXPECT_TRUE(TruthIrregular(t, State(t, "closed_unlatched"), Verification::kLatchedUnlatched));
  // An open door, even by 0.5°, is OPEN and not latched.
  EXPECT_TRUE(TruthIrregular(t, State(t, "open:open_angle_deg=0.5"), Verification::kClosedOpen));
  EXPECT_TRUE(TruthIrregular(t, State(t, "open:open_angle_deg=0.5"), Verification::kLatchedUnlatched));
  EXPECT_THROW(TruthIrregular(t, State(t, "open"), Verification::kUsableUsed), std::logic_error);
}

TEST(WalkaroundTruth, PitotAndSingleVerificationItems) {
  const ItemType p = ItemType::kPitotProbe;
  EXPECT_TRUE(TruthIrregular(p, State(p, "broken"), Verification::kIntactBroken));
  EXPECT_FALSE(TruthIrregular(p, State(p, "broken"), Verification::kRemovedInPlace));
  EXPECT_TRUE(TruthIrregular(p, State(p, "covered"), Verification::kRemovedInPlace));
  EXPECT_FALSE(TruthIrregular(p, State(p, "covered"), Verification::kIntactBroken));
  EXPECT_TRUE(TruthIrregular(ItemType::kTyre, State(ItemType::kTyre, "worn"), Verification::kUsableUsed));
  EXPECT_FALSE(TruthIrregular(ItemType::kTyre, State(ItemType::kTyre, "new"), Verification::kUsableUsed));
}

// A hand-built item outcome with one score per (verification, truth, outcome, detection).
ItemOutcome Item(const std::string& id, ItemType type,
                 std::vector<std::tuple<std::string, bool, std::string, std::string>> rows) {
  ItemOutcome it;
  it.checkpoint_id = "P3";
  it.item_id = id;
  it.type = type;
  for (const auto& [verif, irregular, outcome, detection] : rows) {
    VerdictScore s;
    s.item_id = id;
    s.item_type = ToString(type);
    s.verification = verif;
    s.truth_irregular = irregular;
    s.outcome = outcome;
    s.detection = detection;
    if (outcome != "not_found") {
      const bool said = outcome == "irregular";
      s.tp = said && irregular, s.fp = said && !irregular, s.tn = !said && !irregular, s.fn = !said && irregular;
    }
    it.scores.push_back(s);
  }
  it.images.resize(3);
  return it;
}

TEST(WalkaroundValues, ExactCountsAndRates) {
  const ItemType ox = ItemType::kOxygenBay;
  std::vector<ItemOutcome> items = {
      // open door seen open on both: 2 TP, detected.
      Item("oxygen_bay", ox, {{"closed_open", true, "irregular", "success"}, {"latched_unlatched", true, "irregular", "success"}}),
      // closed unlatched, latch missed: TN + FN.
      Item("oxygen_bay", ox, {{"closed_open", false, "regular", "success"}, {"latched_unlatched", true, "regular", "success"}}),
      // closed latched, false alarm on CLOSED/OPEN from a false detection: FP + TN.
      Item("oxygen_bay", ox, {{"closed_open", false, "irregular", "false"}, {"latched_unlatched", false, "regular", "false"}}),
      // not found: no confusion counts at all.
      Item("oxygen_bay", ox, {{"closed_open", true, "not_found", "not_found"}, {"latched_unlatched", true, "not_found", "not_found"}}),
  };
  std::vector<const ItemOutcome*> ptrs;
  for (const auto& i : items) ptrs.push_back(&i);
  const auto v = WalkaroundValues(ptrs);
  EXPECT_EQ(v.at("oxygen_bay.items"), 4);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.detection"), 0.5);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.false_detection"), 0.25);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.not_found"), 0.25);
  EXPECT_EQ(v.at("oxygen_bay.tp"), 2);
  EXPECT_EQ(v.at("oxygen_bay.fn"), 1);
  EXPECT_EQ(v.at("oxygen_bay.fp"), 1);
  EXPECT_EQ(v.at("oxygen_bay.tn"), 2);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.fnr"), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.fpr"), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.closed_open.fnr"), 0.0);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.closed_open.fpr"), 0.5);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.latched_unlatched.fnr"), 0.5);
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.latched_unlatched.fpr"), 0.0);
  EXPECT_DOUBLE_EQ(v.at("walkaround.fnr"), v.at("oxygen_bay.fnr"));
  EXPECT_DOUBLE_EQ(v.at("oxygen_bay.images_mean"), 3.0);
  // No irregular truth at all: FNR is undefined (NaN), not 0.
  const auto clean = WalkaroundValues({&items[2]});
  EXPECT_TRUE(std::isnan(clean.at("oxygen_bay.fnr")));
}

TEST(WalkaroundGate, SectionNamesParseAndEvaluate) {
  const auto terms = ParseGate("oxygen_bay.fnr<=0, oxygen_bay.latched_unlatched.fpr<=0.02,walkaround.detection>=0.98,fnr<=0");
  ASSERT_EQ(terms.size(), 4u);
  RunMetrics m;
  m.fnr = 0;
  const std::map<std::string, double> sections = {
      {"oxygen_bay.fnr", 0.0}, {"oxygen_bay.latched_unlatched.fpr", 0.05}, {"walkaround.detection", 1.0}};
  const auto r = EvaluateGate(m, terms, sections);
  EXPECT_TRUE(r[0].passed);
  EXPECT_FALSE(r[1].passed);  // 5 % > 2 %
  EXPECT_TRUE(r[2].passed);
  EXPECT_TRUE(r[3].passed);
  // A section the run does not have is undefined and fails.
  const auto u = EvaluateGate(m, ParseGate("tyre.fnr<=0"), sections);
  EXPECT_FALSE(u[0].passed);
  EXPECT_TRUE(std::isnan(u[0].value));
}

TEST(WalkaroundGate, UnknownSectionsAndMetricsAreClearErrors) {
  auto msg = [](const std::string& g) {
    try {
      ParseGate(g);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(msg("oxygen_baay.fnr<=0").find("unknown section 'oxygen_baay'"), std::string::npos) << msg("oxygen_baay.fnr<=0");
  EXPECT_NE(msg("oxygen_bay.recall<=0").find("unknown metric 'recall'"), std::string::npos);
  EXPECT_NE(msg("oxygen_bay.usable_used.fnr<=0").find("has no verification 'usable_used'"), std::string::npos);
  EXPECT_NE(msg("oxygen_bay.closed_open.recall<=0").find("unknown metric 'recall'"), std::string::npos);
  EXPECT_NE(msg("fnrr<=0").find("unknown metric 'fnrr'"), std::string::npos);
}

}  // namespace
}  // namespace preflight
