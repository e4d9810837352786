// Whole-model tests of the built-in A320: published dimensions, catalog/geometry consistency,
// states that change only their item, checkpoints that see every item from 3–6 m, and blind
// pointing that centres every item (thesis §2.5).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "assets/a320.h"
#include "assets/model_measure.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"

namespace preflight {
namespace {

const Aircraft& Nominal() {
  static const Aircraft ac = BuildA320();
  return ac;
}

// Distance from p to the nearest vertex/triangle centroid of a part (coarse but conservative
// enough for "the point lies on or inside the part").
double DistanceToPart(const Part& part, const Eigen::Vector3d& p) {
  double best = 1e9;
  for (const auto& t : part.mesh.triangles) {
    const Eigen::Vector3d c = (part.mesh.positions[t[0]] + part.mesh.positions[t[1]] + part.mesh.positions[t[2]])
                                  .cast<double>() / 3.0;
    best = std::min(best, (c - p).norm());
  }
  return best;
}

TEST(A320Dimensions, MatchPublishedFigures) {
  const ModelDimensions d = MeasureAircraft(Nominal());
  // Tolerances: the generated shape is an approximation of published drawings; 1 % on the
  // overall figures, 3 cm on the fuselage section and gear (published to the cm).
  EXPECT_NEAR(d.length_m, 37.57, 0.01 * 37.57);
  EXPECT_NEAR(d.wingspan_m, 34.1, 0.01 * 34.1);
  EXPECT_NEAR(d.height_m, 11.76, 0.01 * 11.76);
  EXPECT_NEAR(d.fuselage_width_m, 3.95, 0.03);
  EXPECT_NEAR(d.fuselage_height_m, 4.14, 0.03);
  EXPECT_NEAR(d.fuselage_axis_z_m, 3.90, 0.05);
  EXPECT_NEAR(d.main_gear_track_m, 7.59, 0.03);
  EXPECT_NEAR(d.wheelbase_m, 12.64, 0.03);
  EXPECT_NEAR(d.nose_gear_x_m, 5.07, 0.03);
}

TEST(A320Dimensions, TyreSizes) {
  const Aircraft& ac = Nominal();
  for (const auto& it : ac.catalog.items) {
    if (it.type != ItemType::kTyre) continue;
    const bool nose = it.id.find("nose") != std::string::npos;
    // Tyre size from the tyre part's bounds: diameter along X/Z, width along Y. 1 cm tolerance.
    Eigen::AlignedBox3d box;
    for (const Part* p : ac.model.PartsOfItem(it.id))
      if (p->material == "rubber_black") box.extend(p->mesh.Bounds());
    ASSERT_FALSE(box.isEmpty()) << it.id;
    EXPECT_NEAR(box.sizes().x(), nose ? 0.762 : 1.168, 0.01) << it.id;
    EXPECT_NEAR(box.sizes().z(), nose ? 0.762 : 1.168, 0.02) << it.id;  // contact flattening allowed
    EXPECT_NEAR(box.sizes().y(), nose ? 0.224 : 0.43, 0.01) << it.id;
    EXPECT_NEAR(box.min().z(), 0.0, 0.02) << it.id << " must touch the ground";
  }
}

TEST(A320Catalog, EveryBuiltinItemOnceWithItsParts) {
  const Aircraft& ac = Nominal();
  const auto ids = BuiltinItemIds();
  ASSERT_EQ(ac.catalog.items.size(), ids.size());
  for (const auto& it : ac.catalog.items) {
    EXPECT_FALSE(it.checkpoints.empty()) << it.id << " is inspected from no checkpoint";
    const bool removed_chock = it.type == ItemType::kWheelChock;  // nominal chock: no geometry
    if (!removed_chock) {
      EXPECT_FALSE(ac.model.PartsOfItem(it.id).empty()) << it.id << " has no part";
    }
    for (const auto& name : it.cad_parts) {
      if (removed_chock) continue;
      const Part* part = ac.model.FindPart(name);
      ASSERT_NE(part, nullptr) << it.id << " names missing CAD part " << name;
      EXPECT_EQ(part->item_id, it.id) << name;
    }
    EXPECT_GT(it.size_m, 0.0) << it.id;
  }
}

TEST(A320Catalog, CentreOfGravityAndKeyPointsLieOnTheItem) {
  const Aircraft& ac = Nominal();
  for (const auto& it : ac.catalog.items) {
    if (it.type == ItemType::kWheelChock) continue;  // absent in the nominal world
    double best = 1e9;
    for (const Part* p : ac.model.PartsOfItem(it.id)) best = std::min(best, DistanceToPart(*p, it.p_AI));
    // The centre of gravity of a hollow part (tyre, nacelle) is inside it, up to half its size
    // from the nearest surface; of a flat part (door, frame) on it.
    EXPECT_LT(best, 0.5 * it.size_m + 0.02) << it.id;
    Eigen::AlignedBox3d box;
    for (const Part* p : ac.model.PartsOfItem(it.id)) box.extend(p->mesh.Bounds());
    const double margin = 0.05;  // key points may sit on a rim edge
    for (const auto& kp : it.key_points) {
      EXPECT_TRUE(box.exteriorDistance(kp.p_A) < margin) << it.id << " key point " << kp.name;
    }
  }
}

// Every non-nominal state of every item changes that item's parts and only them.
TEST(A320States, EachStateChangesOnlyItsItem) {
  const Aircraft& base = Nominal();
  for (const auto& id : BuiltinItemIds()) {
    const ItemType type = BuiltinItemType(id);
    for (const auto& spec : StatesOf(type)) {
      if (&spec == &StatesOf(type).front()) continue;
      ItemStates states;
      states[id] = MakeItemState(type, spec.name, {});
      const Aircraft ac = BuildA320({}, states);
      bool item_changed = false;
      std::set<std::string> names;
      for (const auto& p : ac.model.parts) names.insert(p.name);
      for (const auto& p : base.model.parts) names.insert(p.name);
      for (const auto& name : names) {
        const Part* a = base.model.FindPart(name);
        const Part* b = ac.model.FindPart(name);
        const bool same = a && b && a->mesh.positions == b->mesh.positions && a->mesh.triangles == b->mesh.triangles;
        const std::string owner = a ? a->item_id : b->item_id;
        if (owner == id) {
          item_changed |= !same;
        } else {
          EXPECT_TRUE(same) << id << "=" << spec.name << " changed part " << name << " of " << owner;
        }
      }
      EXPECT_TRUE(item_changed) << id << "=" << spec.name << " did not change its geometry";
      // The catalog (the prior) is the same whatever the state.
      EXPECT_TRUE(ac.catalog.Item(id).p_AI.isApprox(base.catalog.Item(id).p_AI, 1e-12)) << id;
    }
  }
}

TEST(A320Checkpoints, AtLeastTwelveAndEveryItemFromThreeToSixMetres) {
  const Aircraft& ac = Nominal();
  const PtzCameraConfig cam = BuiltinPtzCamera();
  EXPECT_GE(ac.catalog.checkpoints.size(), 12u);
  for (const auto& cp : ac.catalog.checkpoints) {
    const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
    // Facing along the fuselage (thesis §2.7): heading 0 or 180 degrees.
    const double h = std::abs(WrapAngle(cp.heading));
    EXPECT_TRUE(h < 1e-9 || std::abs(h - M_PI) < 1e-9) << cp.id;
    for (const auto& id : cp.items) {
      const Eigen::Vector3d p_M = (X_AR.inverse() * ac.catalog.Item(id).p_AI) - cam.t_RM;
      EXPECT_GE(p_M.norm(), 3.0) << cp.id << " -> " << id;
      EXPECT_LE(p_M.norm(), 6.0) << cp.id << " -> " << id;
    }
  }
}

// Thesis §2.5: zero pose error and no quantization => the item centre lands on the principal
// point within 1 px, for every item and each of its checkpoints, at the catalog zoom.
TEST(A320Pointing, BlindPointingCentresEveryItem) {
  const Aircraft& ac = Nominal();
  const PtzCameraConfig cam = BuiltinPtzCamera();
  for (const auto& it : ac.catalog.items) {
    for (const auto& cpid : it.checkpoints) {
      const Checkpoint& cp = ac.catalog.GetCheckpoint(cpid);
      const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
      const PtzState s = BlindPoint(cam, X_AR, it.p_AI, it.zoom);
      Eigen::Vector2d px;
      ASSERT_TRUE(ProjectPoint(cam, X_AR, s, it.p_AI, &px)) << it.id << " from " << cpid;
      const CameraIntrinsics& K = cam.IntrinsicsAt(s.zoom);
      EXPECT_NEAR(px.x(), K.cx, 1.0) << it.id << " from " << cpid;
      EXPECT_NEAR(px.y(), K.cy, 1.0) << it.id << " from " << cpid;
      EXPECT_TRUE(Command(cam, s, nullptr).reachable) << it.id << " from " << cpid;
    }
  }
}

TEST(A320HeightOffset, RaisesTheAirframeNotTheTyres) {
  A320Params p;
  p.height_offset = 0.4;
  const Aircraft up = BuildA320(p);
  const ModelDimensions d0 = MeasureAircraft(Nominal());
  const ModelDimensions d1 = MeasureAircraft(up);
  EXPECT_NEAR(d1.fuselage_axis_z_m - d0.fuselage_axis_z_m, 0.4, 1e-3);
  EXPECT_NEAR(up.model.Bounds().min().z(), 0.0, 0.02);
  A320Params bad;
  bad.height_offset = 0.7;
  std::string err;
  EXPECT_FALSE(bad.IsValid(&err));
  EXPECT_NE(err.find("height_offset_m"), std::string::npos) << err;
}

TEST(A320Catalog, JsonRoundTrip) {
  const Catalog& c = Nominal().catalog;
  const Catalog back = CatalogFromJson(CatalogToJson(c), "roundtrip.json");
  EXPECT_EQ(CatalogToJson(back), CatalogToJson(c));
}

}  // namespace
}  // namespace preflight
