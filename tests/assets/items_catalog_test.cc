// Item states (parse/validate) and the catalog file format: bad input names the value and
// what is valid (non-negotiable 4).
#include <gtest/gtest.h>

#include "assets/a320.h"
#include "assets/catalog.h"
#include "assets/items.h"
#include "sim/error.h"

namespace preflight {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ItemStates, ParseFillsDefaultsAndConvertsUnits) {
  const ItemState s = ParseItemState(ItemType::kOxygenBay, "open:open_angle_deg=4");
  EXPECT_EQ(s.name, "open");
  EXPECT_DOUBLE_EQ(s.params.at("open_angle_deg"), 4.0);
  EXPECT_NEAR(s.Si(ItemType::kOxygenBay, "open_angle_deg"), 4.0 * M_PI / 180.0, 1e-15);
  const ItemState d = ParseItemState(ItemType::kOxygenBay, "open");
  EXPECT_DOUBLE_EQ(d.params.at("open_angle_deg"), 5.0);  // the spec default
  const ItemState fo = ParseItemState(ItemType::kEngine, "foreign_object:shape=bag,size_mm=200");
  EXPECT_EQ(fo.Choice(ItemType::kEngine, "shape"), "bag");
  EXPECT_EQ(ParseItemState(ItemType::kEngine, fo.ToString().substr(0, fo.ToString().find(':'))).name,
            "foreign_object");
  EXPECT_TRUE(IsRegular(ItemType::kTyre, NominalState(ItemType::kTyre)));
  EXPECT_FALSE(IsRegular(ItemType::kTyre, ParseItemState(ItemType::kTyre, "worn")));
}

TEST(ItemStates, ToStringRoundTrips) {
  // Every state, choice parameters included: they print by name (shape=bag), as --state reads them.
  for (ItemType t : AllItemTypes())
    for (const auto& spec : StatesOf(t)) {
      const ItemState s = MakeItemState(t, spec.name, {});
      EXPECT_EQ(ParseItemState(t, s.ToString()), s) << s.ToString();
    }
  const ItemState fo = ParseItemState(ItemType::kEngine, "foreign_object:shape=bottle,size_mm=200");
  EXPECT_NE(fo.ToString().find("shape=bottle"), std::string::npos) << fo.ToString();
  EXPECT_EQ(fo.ToString().find("shape=3"), std::string::npos) << fo.ToString();
}

TEST(ItemStates, BadInputNamesValueAndChoices) {
  EXPECT_EQ(ErrorOf([] { ParseItemState(ItemType::kOxygenBay, "ajar"); }),
            "state 'ajar': unknown state 'ajar' for oxygen_bay (valid: closed_latched, closed_unlatched, open)");
  EXPECT_EQ(ErrorOf([] { ParseItemState(ItemType::kOxygenBay, "open:open_angle_deg=120"); }),
            "state 'open:open_angle_deg=120': parameter 'open_angle_deg' = 120 is out of range (valid: 0.5 .. 90)");
  EXPECT_EQ(ErrorOf([] { ParseItemState(ItemType::kOxygenBay, "open:angle=3"); }),
            "state 'open:angle=3': unknown parameter 'angle' for state 'open' of oxygen_bay (valid: open_angle_deg)");
  EXPECT_EQ(ErrorOf([] { ParseItemState(ItemType::kEngine, "foreign_object:shape=cat"); }),
            "bad value 'cat' for 'shape' in 'foreign_object:shape=cat' (valid: box, sphere, bag, bottle)");
  EXPECT_EQ(ErrorOf([] { ParseItemState(ItemType::kTyre, "worn:tread_depth_fraction=abc"); }),
            "bad number 'abc' for 'tread_depth_fraction' in 'worn:tread_depth_fraction=abc'");
  const std::string unknown = ErrorOf([] { BuiltinItemType("pitot_middle"); });
  EXPECT_EQ(unknown.rfind("unknown item 'pitot_middle' (valid: radome_latch_left, ", 0), 0u) << unknown;
}

Catalog SmallCatalog() {
  Catalog c;
  c.model_name = "test";
  CatalogItem it;
  it.id = "probe";
  it.type = ItemType::kPitotProbe;
  it.verifications = {Verification::kIntactBroken};
  it.strategy = Strategy::kCadImage;
  it.p_AI = {1, 2, 3};
  it.cad_parts = {"probe/tube"};
  it.key_points = {{"tip", {1, 2, 3.1}}};
  it.checkpoints = {"P1"};
  it.zoom = 4;
  it.size_m = 0.23;
  c.items.push_back(it);
  c.checkpoints.push_back({"P1", -3, 0, 0, {"probe"}, "note"});
  return c;
}

TEST(CatalogFile, RoundTripIsExact) {
  const Catalog c = SmallCatalog();
  const std::string text = CatalogToJson(c);
  const Catalog back = CatalogFromJson(text, "c.json");
  EXPECT_EQ(CatalogToJson(back), text);
  EXPECT_EQ(back.Item("probe").p_AI, Eigen::Vector3d(1, 2, 3));
}

TEST(CatalogFile, ErrorsNameTheKeyPath) {
  std::string text = CatalogToJson(SmallCatalog());
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto pos = t.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    return t.replace(pos, from.size(), to);
  };
  EXPECT_EQ(ErrorOf([&] { CatalogFromJson(with("\"zoom\": 4", "\"zom\": 4"), "c.json"); }),
            "c.json: unknown key 'items[0].zom' (valid: id, type, verifications, strategy, p_AI, n_A, cad_parts, "
            "in_cad_prior, key_points, checkpoints, zoom, size_m)");
  EXPECT_EQ(ErrorOf([&] { CatalogFromJson(with("\"zoom\": 4", "\"zoom\": 40"), "c.json"); }),
            "c.json: items[0].zoom: value 40 is out of range (valid: 1 .. 20)");
  EXPECT_EQ(ErrorOf([&] { CatalogFromJson(with("\"pitot_probe\"", "\"pitot\""), "c.json"); }),
            "c.json: items[0].type: unknown item type 'pitot' (valid: oxygen_bay, oxygen_indicator, pitot_probe, "
            "aoa_probe, static_port, air_inlet_vent, radome_latch, engine, tyre, wheel_chock)");
  EXPECT_EQ(ErrorOf([&] { CatalogFromJson(with("\"checkpoints\": [\n        \"P1\"", "\"checkpoints\": [\n        \"P9\""), "c.json"); }),
            "c.json: items[0].checkpoints: unknown checkpoint 'P9' (valid: P1)");
  EXPECT_EQ(ErrorOf([&] { CatalogFromJson("{ \"format\": ", "c.json"); }).rfind("c.json: malformed JSON: ", 0), 0u);
}

}  // namespace
}  // namespace preflight
