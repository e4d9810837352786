// The dataset writer's sampling and hashing (scenarios/dataset.h); the rendered dataset itself is
// checked by tests/tools/dataset_reader_test.py (an independent reader) and the CLI tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>

#include "scenarios/case_record.h"
#include "scenarios/dataset.h"
#include "scenarios/sweep.h"
#include "scenarios/world.h"

namespace preflight {
namespace {

const std::string kTransit = std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/nominal_transit.yaml";

TEST(DatasetSha256, KnownVectors) {
  // FIPS 180-2 examples.
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(DatasetPolygons, OuterContoursOfEachComponent) {
  // Two components: a 4x3 rectangle at (2, 1) and a single pixel (dropped: under 3 points).
  const int w = 10, h = 6;
  std::vector<uint8_t> m(w * h, 0);
  for (int y = 1; y <= 3; ++y)
    for (int x = 2; x <= 5; ++x) m[y * w + x] = 1;
  m[5 * w + 9] = 1;
  const auto polys = MaskPolygons(m, w, h);
  ASSERT_EQ(polys.size(), 1u);
  // CHAIN_APPROX_SIMPLE keeps the 4 corners of the rectangle (pixel centres), as x, y pairs.
  ASSERT_EQ(polys[0].size(), 8u);
  double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
  for (size_t i = 0; i < polys[0].size(); i += 2) {
    xmin = std::min(xmin, polys[0][i]), xmax = std::max(xmax, polys[0][i]);
    ymin = std::min(ymin, polys[0][i + 1]), ymax = std::max(ymax, polys[0][i + 1]);
  }
  EXPECT_EQ(xmin, 2);
  EXPECT_EQ(xmax, 5);
  EXPECT_EQ(ymin, 1);
  EXPECT_EQ(ymax, 3);
}

TEST(DatasetItems, EveryImageItemOfTheVisitedCheckpoints) {
  const Sweep sw = LoadSweep(kTransit, 1);
  const CaseRecord c = SampleCase(sw, 0);
  const Catalog cat = WorldBelievedCatalog(c.world, c.seed);
  const auto items = DatasetItems(c, cat);
  ASSERT_FALSE(items.empty());
  for (const auto& [cp, id] : items) {
    EXPECT_NE(cat.FindItem(id), nullptr) << id;
    EXPECT_NE(cat.FindItem(id)->strategy, Strategy::kCloud) << id;
  }
}

// The achieved irregular fraction per item type is the requested one within sampling error
// (4 sigma of a binomial: a false failure once in ~16 000 runs per type; the seeds are fixed,
// so the test is deterministic), states are valid and the cases stay valid case records.
TEST(DatasetPositives, AchievedFractionPerTypeMatchesTheRequest) {
  const Sweep sw = LoadSweep(kTransit, 300);
  // The checkpoints' item lists do not depend on the case (the believed catalog moves positions).
  const CaseRecord c0 = SampleCase(sw, 0);
  std::vector<std::string> ids;
  for (const auto& [cp, id] : DatasetItems(c0, WorldBelievedCatalog(c0.world, c0.seed))) ids.push_back(id);
  for (const double f : {0.0, 0.3, 0.5, 1.0}) {
    std::map<ItemType, std::pair<int, int>> per_type;  // (items, irregular)
    for (int64_t k = 0; k < sw.Count(); ++k) {
      CaseRecord c = SampleCase(sw, k);
      CaseRecord again = c;
      ApplyPositives(&c, ids, f);
      ApplyPositives(&again, ids, f);
      ASSERT_EQ(c, again) << "not deterministic";
      if (k < 3) {
        ASSERT_EQ(CaseFromJson(CaseToJson(c), "x.json"), c) << "not a valid case record";
      }
      std::set<std::string> unique(ids.begin(), ids.end());
      for (const std::string& id : unique) {
        const ItemType t = c.world.item_types.at(id);
        auto& [n, m] = per_type[t];
        ++n;
        m += !IsRegular(t, c.world.items.at(id));
      }
    }
    ASSERT_GE(per_type.size(), 5u);
    for (const auto& [t, nm] : per_type) {
      const auto [n, m] = nm;
      bool has_irregular = false;
      for (const auto& s : StatesOf(t)) has_irregular |= !s.regular;
      const double want = has_irregular ? f : 0.0;
      const double sigma = std::sqrt(want * (1 - want) / n);
      EXPECT_LE(std::abs(static_cast<double>(m) / n - want), 4 * sigma + 1e-12)
          << ToString(t) << ": " << m << " of " << n << " irregular, requested " << f;
    }
  }
}

}  // namespace
}  // namespace preflight
