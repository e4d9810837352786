// Tests of the A320 wing/tail, engine and landing-gear builders against the published figures
// (SPEC §4) and the item states (thesis §3.6.4 engine, §3.7.2 tyres, §3.7.3 chocks). BuildA320
// needs every builder, so these tests call the three builders directly.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <functional>

#include "assets/a320_internal.h"
#include "assets/a320_parts_internal.h"
#include "assets/materials.h"
#include "sim/frames.h"

namespace preflight::a320 {
namespace {

using Eigen::Vector3d;

struct Built {
  Model model;
  std::vector<CatalogItem> items;
};

ItemStates NominalStates() {
  ItemStates s;
  for (const auto& d : BuiltinItems()) s[d.id] = NominalState(d.type);
  return s;
}

Built BuildMine(const A320Params& p, const ItemStates& states) {
  Built b;
  BuildContext ctx{p, states, &b.model, &b.items, p.height_offset, p.tessellation};
  BuildWingsAndTail(ctx);
  BuildEngines(ctx);
  BuildLandingGear(ctx);
  return b;
}

Built BuildMine(const A320Params& p = {}) { return BuildMine(p, NominalStates()); }

Built BuildWithState(const std::string& id, const std::string& state_text, const A320Params& p = {}) {
  ItemStates s = NominalStates();
  s[id] = ParseItemState(BuiltinItemType(id), state_text);
  return BuildMine(p, s);
}

const Part& GetPart(const Model& m, const std::string& name) {
  const Part* p = m.FindPart(name);
  if (!p) throw std::runtime_error("missing part " + name);
  return *p;
}

const CatalogItem& GetItem(const Built& b, const std::string& id) {
  for (const auto& it : b.items)
    if (it.id == id) return it;
  throw std::runtime_error("missing catalog item " + id);
}

bool SameMesh(const Part& a, const Part& b) {
  return a.material == b.material && a.item_id == b.item_id && a.mesh.positions == b.mesh.positions &&
         a.mesh.normals == b.mesh.normals && a.mesh.triangles == b.mesh.triangles;
}

// Connected components of a mesh, vertices with identical positions merged.
std::vector<std::vector<int>> Components(const TriangleMesh& m) {
  std::vector<int> parent(m.positions.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  auto unite = [&](int a, int b) { parent[find(a)] = find(b); };
  std::map<std::array<float, 3>, int> by_pos;
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const std::array<float, 3> key = {m.positions[i].x(), m.positions[i].y(), m.positions[i].z()};
    auto [it, inserted] = by_pos.emplace(key, static_cast<int>(i));
    if (!inserted) unite(static_cast<int>(i), it->second);
  }
  for (const auto& t : m.triangles) {
    unite(t[0], t[1]);
    unite(t[0], t[2]);
  }
  std::map<int, std::vector<int>> groups;
  for (size_t i = 0; i < m.positions.size(); ++i) groups[find(static_cast<int>(i))].push_back(static_cast<int>(i));
  std::vector<std::vector<int>> out;
  for (auto& [k, v] : groups) out.push_back(std::move(v));
  return out;
}

// Blade components of an engine's fan part: components from the hub radius (the hub itself
// starts on the axis) reaching farther than 0.3 m out.
std::vector<std::vector<int>> Blades(const Part& fan, const Vector3d& c) {
  std::vector<std::vector<int>> blades;
  for (auto& comp : Components(fan.mesh)) {
    double rmin = 1e9, rmax = 0;
    for (int v : comp) {
      const Vector3d q = fan.mesh.positions[v].cast<double>() - c;
      const double r = std::hypot(q.y(), q.z());
      rmin = std::min(rmin, r);
      rmax = std::max(rmax, r);
    }
    if (rmin > 0.2 && rmax - rmin > 0.3) blades.push_back(comp);
  }
  return blades;
}

// Angle (0 = up, clockwise seen from the front) of the centroid of a vertex set around the axis.
double FanAngleOf(const Part& fan, const std::vector<int>& comp, const Vector3d& c) {
  Vector3d s = Vector3d::Zero();
  for (int v : comp) s += fan.mesh.positions[v].cast<double>() - c;
  double a = std::atan2(-s.y(), s.z());
  return a < 0 ? a + 2 * M_PI : a;
}

double AngleDiff(double a, double b) { return std::abs(WrapAngle(a - b)); }

bool IsMine(const std::string& id) {
  return id.rfind("engine_", 0) == 0 || id.rfind("tyre_", 0) == 0 || id.rfind("chock_", 0) == 0;
}

// --- wings and tail ---

// The tip is built to the exact semi-span; 2 cm covers the float round-off and the fence plate.
constexpr double kSpanTol = 0.02;

TEST(WingsAndTail, WingspanIsPublishedFigure) {
  const Built b = BuildMine();
  const double span = GetPart(b.model, "wing_right").mesh.Bounds().max().y() -
                      GetPart(b.model, "wing_left").mesh.Bounds().min().y();
  EXPECT_NEAR(span, 34.1, kSpanTol);
  A320Params p;
  p.sharklets = true;
  const Built s = BuildMine(p);
  const auto box = GetPart(s.model, "wing_right").mesh.Bounds();
  EXPECT_NEAR(box.max().y() - GetPart(s.model, "wing_left").mesh.Bounds().min().y(), 35.8, kSpanTol);
  // Sharklet about 2.4 m tall above the wing tip (published figure ~2.4 m; 0.4 m margin).
  const WingPlanform w = MakeWingPlanform(p, 0.0);
  EXPECT_NEAR(box.max().z() - w.ZChord(w.y_tip), 2.4, 0.4);
}

TEST(WingsAndTail, PlanformSweepDihedralAndChords) {
  const A320Params p;
  const WingPlanform w = MakeWingPlanform(p, 0.0);
  // Outer-panel quarter-chord sweep is 25 deg by construction.
  const double tan_qc = (w.XLe(w.y_tip) + 0.25 * w.Chord(w.y_tip) - w.XLe(w.y_kink) - 0.25 * w.Chord(w.y_kink)) /
                        (w.y_tip - w.y_kink);
  EXPECT_NEAR(std::atan(tan_qc) / kDegToRad, 25.0, 1e-9);
  EXPECT_NEAR(w.XLe(w.y_side), 12.4, 1e-12);
  EXPECT_NEAR(w.Chord(w.y_side), 6.0, 1e-12);
  EXPECT_NEAR(w.Chord(w.y_tip), 1.5, 1e-12);
  EXPECT_NEAR(w.y_kink / w.y_tip, 1.0 / 3.0, 0.03);
  EXPECT_NEAR(w.ZChord(10.0) - w.ZChord(0.0), 10.0 * std::tan(5.0 * kDegToRad), 1e-12);
  // The mesh follows the planform: leading edge and thickness at y = 10 m (5 cm = sampling).
  const Built b = BuildMine();
  const Part& wing = GetPart(b.model, "wing_right");
  double x_min = 1e9, z_min = 1e9, z_max = -1e9;
  for (const auto& q : wing.mesh.positions)
    if (std::abs(q.y() - 10.0) < 0.25) {
      x_min = std::min<double>(x_min, q.x());
      if (std::abs(q.x() - (w.XLe(10.0) + 0.3 * w.Chord(10.0))) < 0.2) {
        z_min = std::min<double>(z_min, q.z());
        z_max = std::max<double>(z_max, q.z());
      }
    }
  EXPECT_NEAR(x_min, w.XLe(10.0), 0.05);
  const double t_over_c = (z_max - z_min) / w.Chord(10.0);
  EXPECT_GT(t_over_c, 0.10);  // 11-12 % thick outboard
  EXPECT_LT(t_over_c, 0.14);
  // Low wing: the root is inside the lower half of the fuselage section.
  EXPECT_LT(w.ZChord(0.0), p.fuselage_axis_z - 0.5);
  EXPECT_GT(w.SurfaceZ(14.0, 0.0, false), p.fuselage_axis_z - 0.5 * p.fuselage_height);
}

TEST(WingsAndTail, HorizontalTailSpanAndFinTop) {
  for (double dz : {0.0, 0.3}) {
    A320Params p;
    p.height_offset = dz;
    const Built b = BuildMine(p);
    const auto r = GetPart(b.model, "htail_right").mesh.Bounds();
    const auto l = GetPart(b.model, "htail_left").mesh.Bounds();
    EXPECT_NEAR(r.max().y() - l.min().y(), 12.45, kSpanTol);
    EXPECT_GT(r.min().x(), 31.5);
    EXPECT_LT(r.max().x(), 37.57);  // ends ahead of the tail tip
    EXPECT_NEAR(r.min().z(), 5.5 + dz, 0.3);
    const auto fin = GetPart(b.model, "fin").mesh.Bounds();
    EXPECT_NEAR(fin.max().z(), p.fin_top_z + dz, 0.005);  // the cap ends exactly at fin_top_z
    EXPECT_LT(fin.max().x(), 37.57);
    EXPECT_NEAR(fin.min().x(), 31.3, 0.01);
  }
}

// --- engines ---

TEST(Engines, FanDiameterBladeCountAndCentreline) {
  for (double dz : {-0.5, 0.0, 0.5}) {
    A320Params p;
    p.height_offset = dz;
    const Built b = BuildMine(p);
    for (int side : {-1, 1}) {
      const std::string id = side < 0 ? "engine_left" : "engine_right";
      const Vector3d c(p.fan_face_x, side * p.engine_y, p.engine_axis_z + dz);
      const CatalogItem& it = GetItem(b, id);
      EXPECT_LT((it.p_AI - c).norm(), 1e-12);
      EXPECT_EQ(it.n_A, Vector3d(-1, 0, 0));
      EXPECT_EQ(it.strategy, Strategy::kCadImage);
      ASSERT_EQ(it.verifications.size(), 1u);
      EXPECT_EQ(it.verifications[0], Verification::kClearUnclear);
      EXPECT_TRUE(it.checkpoints.empty());
      for (const auto& cp : it.cad_parts) EXPECT_NE(b.model.FindPart(cp), nullptr) << cp;
      const Part& fan = GetPart(b.model, id + "/fan");
      EXPECT_EQ(fan.item_id, id);
      double r_max = 0;
      for (const auto& q : fan.mesh.positions) {
        const Vector3d d = q.cast<double>() - c;
        r_max = std::max(r_max, std::hypot(d.y(), d.z()));
      }
      EXPECT_NEAR(2.0 * r_max, p.fan_diameter, 0.01);  // blade tips 4 mm inside the casing
      EXPECT_LE(r_max, 0.5 * p.fan_diameter);
      EXPECT_EQ(Blades(fan, c).size(), 36u);
      // Nacelle: centred on the engine axis, max diameter ~2.0 m, ~3.6 m long.
      const auto nb = GetPart(b.model, id + "/nacelle").mesh.Bounds();
      EXPECT_NEAR(nb.center().y(), c.y(), 1e-3);
      EXPECT_NEAR(nb.center().z(), c.z(), 1e-3);
      EXPECT_NEAR(nb.sizes().z(), 2.0, 0.02);
      const auto lb = GetPart(b.model, id + "/inlet_lip").mesh.Bounds();
      EXPECT_NEAR(nb.max().x() - lb.min().x(), 3.6, 0.1);
      EXPECT_LT(lb.min().x(), p.fan_face_x);  // inlet ahead of the fan face
      // The nacelle clears the wing: its top stays below the wing's lower surface.
      const WingPlanform w = MakeWingPlanform(p, dz);
      EXPECT_LT(nb.max().z(), w.SurfaceZ(nb.max().x(), p.engine_y, false));
    }
  }
}

TEST(Engines, BladesAreEvenlySpacedAndTwisted) {
  const A320Params p;
  const Built b = BuildMine(p);
  const Vector3d c = FanCentre(p, 0.0, +1);
  const Part& fan = GetPart(b.model, "engine_right/fan");
  std::vector<double> angles;
  for (const auto& comp : Blades(fan, c)) angles.push_back(FanAngleOf(fan, comp, c));
  std::sort(angles.begin(), angles.end());
  ASSERT_EQ(angles.size(), 36u);
  const double offset = angles[0];
  for (size_t k = 0; k < angles.size(); ++k)
    EXPECT_NEAR(AngleDiff(angles[k], offset + k * 10.0 * kDegToRad), 0.0, 1e-3) << k;
  // Stagger grows toward the tip: the angular extent of a blade section is larger at the tip.
  const EngineGeometry g = MakeEngineGeometry(p);
  auto extent_at = [&](double r0) {
    double amin = 1e9, amax = -1e9;
    for (const auto& q : fan.mesh.positions) {
      const Vector3d d = q.cast<double>() - c;
      if (std::abs(std::hypot(d.y(), d.z()) - r0) > 0.02) continue;
      const double a = std::atan2(-d.y(), d.z());
      if (std::abs(a) > 0.25) continue;  // the blade at the top only (index 0)
      amin = std::min(amin, a);
      amax = std::max(amax, a);
    }
    return (amax - amin) * r0;  // tangential projection of the chord, m
  };
  EXPECT_GT(extent_at(g.blade_tip_radius - 0.03), 1.8 * extent_at(g.hub_radius + 0.06));
}

TEST(Engines, MissingBladeLeaves35) {
  const A320Params p;
  for (int index : {0, 9, 35}) {
    const Built b = BuildWithState("engine_left", "missing_blade:blade_index=" + std::to_string(index));
    const Vector3d c = FanCentre(p, 0.0, -1);
    const Part& fan = GetPart(b.model, "engine_left/fan");
    const auto blades = Blades(fan, c);
    ASSERT_EQ(blades.size(), 35u);
    // Blade k's centroid sits at k * 10 deg (index 0 = top, clockwise seen from the front) plus a
    // common offset (the twist); take the offset from a nominal fan and check the gap is empty.
    const Built nom = BuildMine();
    const Part& nfan = GetPart(nom.model, "engine_left/fan");
    double off = 1e9;
    for (const auto& comp : Blades(nfan, c)) {
      const double a = FanAngleOf(nfan, comp, c);
      if (AngleDiff(a, 0.0) < std::abs(off)) off = WrapAngle(a);
    }
    double closest = 1e9;
    for (const auto& comp : blades)
      closest = std::min(closest, AngleDiff(FanAngleOf(fan, comp, c), index * 10.0 * kDegToRad + off));
    EXPECT_GT(closest, 8.0 * kDegToRad) << "blade " << index << " still present";
  }
}

TEST(Engines, ForeignObjectLodgedInFrontOfTheFan) {
  const A320Params p;
  const EngineGeometry g = MakeEngineGeometry(p);
  const Vector3d c = FanCentre(p, 0.0, +1);
  for (const char* shape : {"box", "sphere", "bag", "bottle"}) {
    const Built b = BuildWithState(
        "engine_right",
        std::string("foreign_object:shape=") + shape + ",angle_deg=120,radius_fraction=0.6,size_mm=200");
    const Part& fo = GetPart(b.model, "engine_right/foreign_object");
    EXPECT_EQ(fo.material, "foreign_object");
    EXPECT_EQ(fo.item_id, "engine_right");
    const Vector3d q = fo.mesh.SurfaceCentroid() - c;
    // Centre within a quarter of the object's size of the requested spot.
    const double r = std::hypot(q.y(), q.z());
    EXPECT_NEAR(r, 0.6 * g.fan_radius, 0.05) << shape;
    double a = std::atan2(-q.y(), q.z());
    if (a < 0) a += 2 * M_PI;
    EXPECT_NEAR(a / kDegToRad, 120.0, 6.0) << shape;
    const auto box = fo.mesh.Bounds();
    EXPECT_LT(box.min().x(), p.fan_face_x) << shape;  // in front of the fan face
    EXPECT_GT(box.max().x(), p.fan_face_x - 0.2) << shape;  // touching the blade region
    EXPECT_NEAR(box.sizes().maxCoeff(), 0.2, 0.08) << shape;
  }
  // Nominal: no foreign object part.
  EXPECT_EQ(BuildMine().model.FindPart("engine_right/foreign_object"), nullptr);
}

// --- landing gear ---

TEST(LandingGear, TyreDimensionsTrackAndWheelbase) {
  const A320Params p;
  const Built b = BuildMine(p);
  const TyreGeometry gm = MainTyreGeometry(p), gn = NoseTyreGeometry(p);
  std::map<std::string, Vector3d> centre;
  for (const auto& wp : WheelPlacements(p)) {
    const CatalogItem& it = GetItem(b, wp.tyre_id);
    centre[wp.tyre_id] = it.p_AI;
    const TyreGeometry& g = wp.nose ? gn : gm;
    const auto box = GetPart(b.model, std::string(wp.tyre_id) + "/tyre").mesh.Bounds();
    // Diameter along X (the flat patch only affects Z): 1 mm = float + profile sampling.
    EXPECT_NEAR(box.sizes().x(), wp.nose ? 0.762 : 1.168, 1e-3) << wp.tyre_id;
    EXPECT_NEAR(box.sizes().y(), wp.nose ? 0.224 : 0.43, 1e-3) << wp.tyre_id;
    EXPECT_NEAR(box.center().y(), it.p_AI.y(), 1e-4);
    EXPECT_NEAR(it.size_m, 2 * g.radius, 1e-12);
    EXPECT_EQ(it.n_A.norm(), 1.0);
    EXPECT_EQ(it.verifications, std::vector<Verification>{Verification::kUsableUsed});
    EXPECT_EQ(it.strategy, Strategy::kImage);
    // Outward axle direction: away from the pair's centre.
    const double pair_y = wp.nose ? 0.0 : (it.p_AI.y() < 0 ? -0.5 : 0.5) * p.main_gear_track;
    EXPECT_GT(it.n_A.y() * (it.p_AI.y() - pair_y), 0.0) << wp.tyre_id;
  }
  EXPECT_NEAR(centre["tyre_nose_right"].y() - centre["tyre_nose_left"].y(), 0.50, 1e-9);
  EXPECT_NEAR(centre["tyre_main_left_inner"].y() - centre["tyre_main_left_outer"].y(), 0.93, 1e-9);
  EXPECT_NEAR(centre["tyre_main_right_outer"].y() - centre["tyre_main_right_inner"].y(), 0.93, 1e-9);
  const double left = 0.5 * (centre["tyre_main_left_inner"].y() + centre["tyre_main_left_outer"].y());
  const double right = 0.5 * (centre["tyre_main_right_inner"].y() + centre["tyre_main_right_outer"].y());
  EXPECT_NEAR(right - left, 7.59, 1e-9);
  EXPECT_NEAR(centre["tyre_main_left_outer"].x() - centre["tyre_nose_left"].x(), 12.64, 1e-9);
  EXPECT_NEAR(centre["tyre_nose_left"].x(), 5.07, 1e-12);
  EXPECT_LT(centre["tyre_main_left_outer"].y(), centre["tyre_main_left_inner"].y());  // left = -Y, outer farther
}

TEST(LandingGear, TyresTouchTheGroundAndStrutsFollowTheAirframe) {
  double prev_strut = 0;
  for (double dz : {-0.5, 0.0, 0.5}) {
    A320Params p;
    p.height_offset = dz;
    const Built b = BuildMine(p);
    for (const auto& wp : WheelPlacements(p)) {
      const auto box = GetPart(b.model, std::string(wp.tyre_id) + "/tyre").mesh.Bounds();
      EXPECT_NEAR(box.min().z(), 0.0, 1e-6) << wp.tyre_id << " dz " << dz;
    }
    const WingPlanform w = MakeWingPlanform(p, dz);
    const auto strut = GetPart(b.model, "gear_main_left/strut").mesh.Bounds();
    EXPECT_GT(strut.max().z(), w.SurfaceZ(17.71, 3.795, false));  // reaches into the wing
    if (dz > -0.5) {
      EXPECT_NEAR(strut.sizes().z() - prev_strut, 0.5, 1e-3);  // lengthens with dz
    }
    prev_strut = strut.sizes().z();
    const auto nose = GetPart(b.model, "gear_nose/strut").mesh.Bounds();
    EXPECT_GT(nose.max().z(), p.fuselage_axis_z - 0.5 * p.fuselage_height + dz);  // into the belly
  }
}

// The whole tread surface of a tyre item: its "/tyre" part and its "/grooves" part (every state).
TriangleMesh TreadMesh(const Model& m, const std::string& id) {
  TriangleMesh t = GetPart(m, id + "/tyre").mesh;
  t.Append(GetPart(m, id + "/grooves").mesh);
  return t;
}

// Radial distance from the axle and angle psi (0 = ground contact, increasing forward then up).
void TyreCoords(const Vector3d& q, const Vector3d& c, double* rho, double* psi, double* w) {
  const Vector3d d = q - c;
  *rho = std::hypot(d.x(), d.z());
  *psi = std::atan2(-d.x(), -d.z());
  if (*psi < 0) *psi += 2 * M_PI;
  *w = d.y();
}

TEST(LandingGear, NewTyreHasFourGrooves) {
  const A320Params p;
  const Built b = BuildMine(p);
  for (const char* id : {"tyre_main_right_outer", "tyre_nose_left"}) {
    const bool nose = std::string(id).find("nose") != std::string::npos;
    const TyreGeometry g = nose ? NoseTyreGeometry(p) : MainTyreGeometry(p);
    const Vector3d c = GetItem(b, id).p_AI;
    const TriangleMesh tread = TreadMesh(b.model, id);
    // Vertices on the top ring (psi = 180 deg): the groove bottoms are the points deeper than
    // half the groove depth below the crown.
    std::vector<double> bottoms;
    for (const auto& q : tread.positions) {
      double rho, psi, w;
      TyreCoords(q.cast<double>(), c, &rho, &psi, &w);
      if (std::abs(psi - M_PI) > 1e-4 || std::abs(w) > g.tread_half_width) continue;
      const double depth = TyreCrownRadius(g, w) - rho;
      if (depth > 0.5 * g.groove_depth) bottoms.push_back(w);
      EXPECT_LT(depth, g.groove_depth + 1e-4);  // ≤ 9.5 mm (main) / 8 mm (nose), float slack
    }
    std::sort(bottoms.begin(), bottoms.end());
    int grooves = bottoms.empty() ? 0 : 1;
    for (size_t k = 1; k < bottoms.size(); ++k)
      if (bottoms[k] - bottoms[k - 1] > g.groove_width) ++grooves;
    EXPECT_EQ(grooves, 4) << id;
    EXPECT_GE(g.groove_width, 0.008);  // ≈ 1 cm wide, 8–10 mm deep (brief)
    EXPECT_LE(g.groove_width, 0.012);
    EXPECT_GE(g.groove_depth, 0.008);
    EXPECT_LE(g.groove_depth, 0.010);
  }
}

// Real photos show the grooves as dark bands on grey rubber (thesis Fig. 3.75a; the inspector
// looks for intensity valleys, §3.7.2). The darkening is the slot's occlusion, computed by the
// rasterizer from the groove's depth and width (render/raster TyreSkin), so the grooves are the
// same rubber as the tread, in their own part at every state (down to a flat strip when fully
// worn), and both parts carry the crown parameters the shading needs.
TEST(LandingGear, GroovesAreTreadRubberInTheirOwnPartAtEveryWear) {
  const A320Params p;
  const std::string id = "tyre_main_right_outer";
  const TyreGeometry g = MainTyreGeometry(p);
  const Built nb = BuildMine(p);
  const Part& grooves = GetPart(nb.model, id + "/grooves");
  const Part& tyre = GetPart(nb.model, id + "/tyre");
  EXPECT_EQ(grooves.item_id, id);  // part of the item's ground-truth mask
  EXPECT_EQ(grooves.material, tyre.material);
  const Vector3d c = GetItem(nb, id).p_AI;
  for (const Part* part : {&tyre, &grooves}) {
    EXPECT_FLOAT_EQ(part->shading[0], static_cast<float>(c.z()));          // axle height
    EXPECT_FLOAT_EQ(part->shading[4], static_cast<float>(0.5 * g.groove_width));
    // Crown: rho_m + b_up = the unloaded radius, the section half width = half the width.
    EXPECT_NEAR(part->shading[2] + part->shading[3], g.radius, 1e-6);
    EXPECT_NEAR(part->shading[1], 0.5 * g.width, 1e-6);
  }
  // Every groove floor vertex (more than half the depth below the crown) is in the groove part.
  for (const auto& q : tyre.mesh.positions) {
    double rho, psi, w;
    TyreCoords(q.cast<double>(), c, &rho, &psi, &w);
    if (std::abs(w) < g.tread_half_width && q.z() > 0.1) {
      EXPECT_LT(TyreCrownRadius(g, w) - rho, 0.5 * g.groove_depth) << "groove floor in the tread part";
    }
  }
  // Worn (partly or fully): the same parts and triangles, the grooves shallower.
  for (const char* state : {"worn:tread_depth_fraction=0.25,wear_start_deg=30,wear_extent_deg=90", "worn"}) {
    const Built wb = BuildWithState(id, state, p);
    EXPECT_EQ(GetPart(wb.model, id + "/grooves").mesh.TriangleCount(), grooves.mesh.TriangleCount()) << state;
    EXPECT_EQ(TreadMesh(wb.model, id).TriangleCount(), TreadMesh(nb.model, id).TriangleCount()) << state;
  }
  // Fully worn all round (the state's default): every groove vertex is on the crown.
  const Built fw = BuildWithState(id, "worn", p);
  for (const auto& q : GetPart(fw.model, id + "/grooves").mesh.positions) {
    double rho, psi, w;
    TyreCoords(q.cast<double>(), c, &rho, &psi, &w);
    if (q.z() > 0.1) {
      EXPECT_NEAR(TyreCrownRadius(g, w) - rho, 0.0, 2e-4);
    }
  }
}

// Uneven wear (centre grooves faster, a slow wobble round the circumference) keeps the remaining
// depth continuous and monotonic in tread_depth_fraction, with the ends exact.
TEST(LandingGear, GrooveRemainingDepthIsMonotonicInTheWearFraction) {
  for (int k = 0; k < 4; ++k)
    for (double psi = 0; psi < 2 * M_PI; psi += 0.37) {
      EXPECT_DOUBLE_EQ(TyreGrooveRemaining(k, psi, 1.0, 1.0), 1.0);
      EXPECT_DOUBLE_EQ(TyreGrooveRemaining(k, psi, 0.0, 1.0), 0.0);
      EXPECT_DOUBLE_EQ(TyreGrooveRemaining(k, psi, 0.3, 0.0), 1.0);
      double prev = -1;
      for (double f = 0; f <= 1.0 + 1e-9; f += 0.01) {
        const double r = TyreGrooveRemaining(k, psi, f, 1.0);
        EXPECT_GT(r, prev - 1e-12) << "k " << k << " psi " << psi << " f " << f;
        EXPECT_LT(std::abs(r - f), 0.12);  // near the state's fraction
        prev = r;
      }
    }
  // The centre grooves are shallower than the shoulder ones in mid life.
  EXPECT_LT(TyreGrooveRemaining(1, 0.0, 0.5, 1.0), TyreGrooveRemaining(0, 0.0, 0.5, 1.0));
}

// Wear indicator bars: the groove floor is raised by the bar height over kTyreBars short arcs,
// so a groove worn to the bar's height is interrupted there (flush with the tread).
TEST(LandingGear, WearIndicatorBarsRaiseTheGrooveFloor) {
  const A320Params p;
  const std::string id = "tyre_main_left_outer";
  const TyreGeometry g = MainTyreGeometry(p);
  for (double frac : {1.0, 0.5, 0.15}) {  // groove 0 (a shoulder) keeps 0.15^0.87 = 19 % at 0.15
    const std::string state = frac == 1.0 ? "new" : "worn:tread_depth_fraction=" + std::to_string(frac);
    const Built b = BuildWithState(id, state, p);
    const Vector3d c = GetItem(b, id).p_AI;
    double deepest_in_bar = 0, deepest_off_bar = 0;
    for (const auto& q : GetPart(b.model, id + "/grooves").mesh.positions) {
      double rho, psi, w;
      TyreCoords(q.cast<double>(), c, &rho, &psi, &w);
      if (q.z() < 0.1 || std::abs(w - g.groove_offsets[0]) > 1e-4) continue;  // floor of groove 0
      const double pb = 2 * M_PI * 1.5 / kTyreBars;  // the bar in front (psi 90 deg)
      const double arc = std::abs(psi - pb) * g.radius;
      const double depth = TyreCrownRadius(g, w) - rho;
      if (arc < 0.5 * kTyreBarLengthM - 0.002) deepest_in_bar = std::max(deepest_in_bar, depth);
      if (arc > 0.5 * kTyreBarLengthM + 0.002 && arc < 0.1) deepest_off_bar = std::max(deepest_off_bar, depth);
    }
    EXPECT_NEAR(deepest_off_bar - deepest_in_bar,
                std::min(deepest_off_bar, kTyreBarHeightFraction * g.groove_depth), 3e-4) << state;
    if (frac <= kTyreBarHeightFraction + 1e-9) {
      EXPECT_LT(deepest_in_bar, 1e-4) << "bar flush when worn to it";
    }
  }
}

TEST(LandingGear, WornTyreHasShallowerGroovesOnlyInsideItsArc) {
  const A320Params p;
  const TyreGeometry g = MainTyreGeometry(p);
  const std::string id = "tyre_main_left_outer";
  const Built nb = BuildMine(p);
  const Built wb = BuildWithState(id, "worn:tread_depth_fraction=0.25,wear_start_deg=30,wear_extent_deg=90", p);
  // Vertices are matched by where they sit on the tyre (axial offset w, angle psi), which wear
  // does not change.
  const TriangleMesh n = TreadMesh(nb.model, id), wt = TreadMesh(wb.model, id);
  const Vector3d c = GetItem(nb, id).p_AI;
  std::set<std::array<float, 3>> nominal_points;
  std::map<long, std::vector<std::pair<double, double>>> nominal_by_w;  // w -> (psi, rho)
  for (const auto& q : n.positions) {
    nominal_points.insert({q.x(), q.y(), q.z()});
    double rho, psi, w;
    TyreCoords(q.cast<double>(), c, &rho, &psi, &w);
    nominal_by_w[std::lround(w * 1e5)].push_back({psi, rho});
  }
  // Radius of the nominal vertex at the same (w, psi); NaN if none (or not unique in rho).
  auto nominal_rho = [&](double w, double psi) {
    double found = std::nan("");
    for (const auto& [pn, rn] : nominal_by_w[std::lround(w * 1e5)])
      if (std::abs(pn - psi) < 1e-4) {
        if (!std::isnan(found) && std::abs(found - rn) > 1e-6) return std::nan("");
        found = rn;
      }
    return found;
  };
  int inside_bottoms = 0, changed = 0;
  for (const auto& q : wt.positions) {
    double rho_w, psi, w;
    TyreCoords(q.cast<double>(), c, &rho_w, &psi, &w);
    const double deg = psi / kDegToRad;
    if (!nominal_points.count({q.x(), q.y(), q.z()})) {
      ++changed;
      EXPECT_GT(deg, 30.0 - 1e-6) << "changed outside the worn arc at " << deg;
      EXPECT_LT(deg, 120.0 + 1e-6) << "changed outside the worn arc at " << deg;
      const double rho_n = nominal_rho(w, psi);
      ASSERT_FALSE(std::isnan(rho_n)) << "no nominal vertex at w " << w << " psi " << deg;
      EXPECT_GT(rho_w, rho_n - 1e-6);  // grooves only get shallower
    }
    // Groove bottoms well inside the arc (ramps are 8 deg) and off the wear bars: the remaining
    // depth of that groove at a quarter of the life (TyreGrooveRemaining: ~25 %, uneven).
    for (int k = 0; k < 4; ++k) {
      const double gc = g.groove_offsets[k];
      const double to_bar = std::abs(std::remainder(psi - M_PI / kTyreBars, 2 * M_PI / kTyreBars)) * g.radius;
      if (std::abs(w - gc) < 1e-4 && deg > 40.0 && deg < 110.0 && to_bar > 0.5 * kTyreBarLengthM + 0.001) {
        ++inside_bottoms;
        EXPECT_NEAR(TyreCrownRadius(g, gc) - rho_w, TyreGrooveRemaining(k, psi, 0.25, 1.0) * g.groove_depth, 2e-4);
        EXPECT_NEAR(TyreCrownRadius(g, gc) - nominal_rho(w, psi), g.groove_depth, 2e-4);
      }
    }
  }
  EXPECT_GT(inside_bottoms, 4 * 25);  // every groove sampled around the arc (off the bars)
  EXPECT_GT(changed, 0);
  // The weight function itself: 0 outside, 1 inside, smooth ramps.
  EXPECT_EQ(TyreWearWeight(20 * kDegToRad, 30 * kDegToRad, 90 * kDegToRad), 0.0);
  EXPECT_EQ(TyreWearWeight(75 * kDegToRad, 30 * kDegToRad, 90 * kDegToRad), 1.0);
  const double mid_ramp = TyreWearWeight(34 * kDegToRad, 30 * kDegToRad, 90 * kDegToRad);
  EXPECT_GT(mid_ramp, 0.2);
  EXPECT_LT(mid_ramp, 0.8);
  EXPECT_EQ(TyreWearWeight(1.0, 0.0, 2 * M_PI), 1.0);
  EXPECT_GT(TyreWearWeight(5 * kDegToRad, 350 * kDegToRad, 30 * kDegToRad), 0.99);  // wraps through 0
}

TEST(LandingGear, ChocksTouchTheirTyresAndVanishWhenRemoved) {
  const A320Params p;
  const Built nominal = BuildMine(p);
  for (const char* id : {"chock_nose", "chock_main_left", "chock_main_right"}) {
    EXPECT_TRUE(nominal.model.PartsOfItem(id).empty()) << id;  // removed: no geometry at all
    const Built b = BuildWithState(id, "in_place", p);
    const auto parts = b.model.PartsOfItem(id);
    ASSERT_EQ(parts.size(), 1u) << id;
    const auto box = parts[0]->mesh.Bounds();
    EXPECT_NEAR(box.min().z(), 0.0, 1e-6);
    const CatalogItem& it = GetItem(b, id);
    EXPECT_LT((it.p_AI - GetItem(nominal, id).p_AI).norm(), 1e-12);  // same p_AI in both states
    EXPECT_TRUE(box.contains(it.p_AI));
    EXPECT_EQ(it.n_A, Vector3d(-1, 0, 0));
    EXPECT_EQ(it.verifications, std::vector<Verification>{Verification::kRemovedInPlace});
    // Touching the tyre: the closest chock vertex to a tyre axle is at about the tyre radius, and
    // the chock lies in front (-X) of the tyre.
    const std::string tyre = std::string(id) == "chock_nose"        ? "tyre_nose_left"
                             : std::string(id) == "chock_main_left" ? "tyre_main_left_outer"
                                                                    : "tyre_main_right_outer";
    const Vector3d c = GetItem(b, tyre).p_AI;
    const double r = 0.5 * GetItem(b, tyre).size_m;
    EXPECT_LT(box.max().x(), c.x());
    EXPECT_LE(box.min().y(), c.y() - 0.1);
    EXPECT_GE(box.max().y(), c.y() + 0.1);
    // Distance from the axle to the sloped face (a line in XZ): exactly the radius (tangent).
    const auto& m = parts[0]->mesh;
    double best = 1e9;
    for (const auto& t : m.triangles) {
      const Vector3d a = m.positions[t[0]].cast<double>(), bb = m.positions[t[1]].cast<double>(),
                     cc = m.positions[t[2]].cast<double>();
      const Vector3d nrm = (bb - a).cross(cc - a).normalized();
      if (nrm.x() < 0.5 || nrm.z() < 0.5) continue;  // the sloped back face faces +X and up
      best = std::min(best, std::abs((c - a).dot(nrm)));
    }
    EXPECT_NEAR(best, r, 1e-3) << id;
  }
}

// --- states and invariants ---

TEST(States, EachNonNominalStateChangesOnlyItsItem) {
  const A320Params p;
  const Built nominal = BuildMine(p);
  const Built again = BuildMine(p);
  ASSERT_EQ(nominal.model.parts.size(), again.model.parts.size());
  for (size_t i = 0; i < nominal.model.parts.size(); ++i)
    EXPECT_TRUE(SameMesh(nominal.model.parts[i], again.model.parts[i])) << "not deterministic";

  std::vector<std::pair<std::string, std::string>> cases;
  for (const char* e : {"engine_left", "engine_right"}) {
    for (const char* shape : {"box", "sphere", "bag", "bottle"})
      cases.push_back({e, std::string("foreign_object:shape=") + shape});
    cases.push_back({e, "missing_blade:blade_index=7"});
  }
  for (const auto& wp : WheelPlacements(p)) {
    cases.push_back({wp.tyre_id, "worn"});
    cases.push_back({wp.tyre_id, "worn:tread_depth_fraction=0.5,wear_start_deg=300,wear_extent_deg=40"});
  }
  for (const char* c : {"chock_nose", "chock_main_left", "chock_main_right"}) cases.push_back({c, "in_place"});

  for (const auto& [id, state] : cases) {
    const Built b = BuildWithState(id, state, p);
    std::map<std::string, const Part*> parts;
    for (const auto& part : b.model.parts) parts[part.name] = &part;
    bool item_changed = false;
    for (const auto& part : nominal.model.parts) {
      auto it = parts.find(part.name);
      if (part.item_id == id) {
        if (it == parts.end() || !SameMesh(part, *it->second)) item_changed = true;
        continue;
      }
      ASSERT_NE(it, parts.end()) << id << " " << state << " removed " << part.name;
      EXPECT_TRUE(SameMesh(part, *it->second)) << id << " " << state << " changed " << part.name;
    }
    for (const auto& [name, part] : parts)
      if (!nominal.model.FindPart(name)) {
        EXPECT_EQ(part->item_id, id) << "new part " << name << " for " << id;
        item_changed = true;
      }
    EXPECT_TRUE(item_changed) << id << " " << state << " changed nothing";
  }
}

TEST(Invariants, CatalogMaterialsNormalsAndBudget) {
  const A320Params p;
  const auto t0 = std::chrono::steady_clock::now();
  const Built b = BuildMine(p);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Exactly my items, once each.
  std::multiset<std::string> ids;
  for (const auto& it : b.items) ids.insert(it.id);
  for (const auto& d : BuiltinItems())
    EXPECT_EQ(ids.count(d.id), IsMine(d.id) ? 1u : 0u) << d.id;
  for (const auto& it : b.items) {
    EXPECT_EQ(it.type, BuiltinItemType(it.id));
    EXPECT_FALSE(it.key_points.empty());
    EXPECT_GT(it.size_m, 0.1);
    EXPECT_NEAR(it.n_A.norm(), 1.0, 1e-12);
    EXPECT_EQ(it.zoom, 1.0);  // left to the lead
  }
  size_t total = 0;
  for (const auto& part : b.model.parts) {
    EXPECT_NE(FindMaterial(part.material), nullptr) << part.name << ": " << part.material;
    EXPECT_FALSE(part.mesh.Empty()) << part.name;
    EXPECT_EQ(part.mesh.normals.size(), part.mesh.positions.size());
    if (!part.item_id.empty()) {
      EXPECT_TRUE(IsMine(part.item_id)) << part.name;
    }
    // Stored normals agree with the winding (smooth shading of outward faces) on ≥ 98 % of the
    // area; the rest are creases and degenerate pole triangles.
    double agree = 0, area = 0;
    for (const auto& t : part.mesh.triangles) {
      const Vector3d a = part.mesh.positions[t[0]].cast<double>(), q = part.mesh.positions[t[1]].cast<double>(),
                     r = part.mesh.positions[t[2]].cast<double>();
      const Vector3d fn = (q - a).cross(r - a);
      const Vector3d vn =
          (part.mesh.normals[t[0]] + part.mesh.normals[t[1]] + part.mesh.normals[t[2]]).cast<double>();
      area += fn.norm();
      if (fn.dot(vn) > 0) agree += fn.norm();
    }
    EXPECT_GT(agree, 0.98 * area) << part.name;
    total += part.mesh.TriangleCount();
    std::printf("  %-32s %8zu triangles\n", part.name.c_str(), part.mesh.TriangleCount());
  }
  std::printf("  total %zu triangles, build %.3f s\n", total, seconds);
  EXPECT_LE(total, 450000u);
}

TEST(Invariants, SurfacesFaceOutward) {
  const A320Params p;
  const Built b = BuildMine(p);
  // Within a slab of the part where the surface is smooth, the extreme vertex along a direction
  // has its normal along that direction (outward shading normals).
  using Filter = std::function<bool(const Vector3d&)>;
  auto extreme_normal = [&](const std::string& name, const Vector3d& dir, const Filter& keep) {
    const Part& part = GetPart(b.model, name);
    double best_d = -1e9, best_n = -2;
    for (size_t v = 0; v < part.mesh.positions.size(); ++v) {
      const Vector3d q = part.mesh.positions[v].cast<double>();
      if (!keep(q) || q.dot(dir) <= best_d) continue;
      best_d = q.dot(dir);
      best_n = part.mesh.normals[v].cast<double>().dot(dir);
    }
    return best_n;
  };
  const Vector3d up(0, 0, 1), down(0, 0, -1), left(0, -1, 0), right(0, 1, 0), fwd(-1, 0, 0);
  auto y_near = [](double y0) { return [y0](const Vector3d& q) { return std::abs(q.y() - y0) < 0.5; }; };
  auto z_near = [](double z0) { return [z0](const Vector3d& q) { return std::abs(q.z() - z0) < 0.5; }; };
  const Filter all = [](const Vector3d&) { return true; };
  EXPECT_GT(extreme_normal("wing_right", up, y_near(10.0)), 0.95);
  EXPECT_GT(extreme_normal("wing_right", down, y_near(10.0)), 0.95);
  EXPECT_GT(extreme_normal("wing_left", up, y_near(-10.0)), 0.95);
  EXPECT_GT(extreme_normal("wing_left", down, y_near(-10.0)), 0.95);
  EXPECT_GT(extreme_normal("htail_left", up, y_near(-3.0)), 0.95);
  EXPECT_GT(extreme_normal("htail_right", down, y_near(3.0)), 0.95);
  EXPECT_GT(extreme_normal("fin", right, z_near(8.5)), 0.95);
  EXPECT_GT(extreme_normal("fin", left, z_near(8.5)), 0.95);
  EXPECT_GT(extreme_normal("engine_left/pylon", right, z_near(2.7)), 0.95);
  EXPECT_GT(extreme_normal("engine_left/nacelle", up, all), 0.95);
  EXPECT_GT(extreme_normal("engine_right/nacelle", left, all), 0.95);
  EXPECT_GT(extreme_normal("engine_right/spinner", up, all), 0.95);
  EXPECT_GT(extreme_normal("engine_right/spinner", fwd, all), 0.6);  // cone tip, 45 deg half angle
  EXPECT_GT(extreme_normal("engine_right/inlet_lip", fwd, all), 0.95);
  EXPECT_GT(extreme_normal("tyre_main_left_outer/tyre", up, all), 0.95);
  EXPECT_GT(extreme_normal("tyre_main_left_outer/tyre", left, all), 0.95);
  EXPECT_GT(extreme_normal("tyre_nose_right/tyre", fwd, all), 0.95);
  // Hub boss of a left outer wheel faces -Y; of a right outer wheel +Y.
  const Vector3d cl = GetItem(b, "tyre_main_left_outer").p_AI, cr = GetItem(b, "tyre_main_right_outer").p_AI;
  auto near_axle = [](const Vector3d& c) {
    return [c](const Vector3d& q) { return std::hypot(q.x() - c.x(), q.z() - c.z()) < 0.05; };
  };
  EXPECT_GT(extreme_normal("tyre_main_left_outer/hub", left, near_axle(cl)), 0.95);
  EXPECT_GT(extreme_normal("tyre_main_right_outer/hub", right, near_axle(cr)), 0.95);
  // The inlet duct is seen from inside: at its top its normal points down, into the duct.
  const double xf = p.fan_face_x;
  EXPECT_LT(extreme_normal("engine_left/inlet_duct", up, [xf](const Vector3d& q) { return q.x() < xf + 0.3; }), -0.95);
}

TEST(Invariants, FinerTessellationKeepsTheFigures) {
  A320Params p;
  p.tessellation = 2;
  const Built fine = BuildMine(p);
  const Built coarse = BuildMine();
  EXPECT_GT(fine.model.TriangleCount(), 3 * coarse.model.TriangleCount());
  const double span = GetPart(fine.model, "wing_right").mesh.Bounds().max().y() -
                      GetPart(fine.model, "wing_left").mesh.Bounds().min().y();
  EXPECT_NEAR(span, 34.1, kSpanTol);
  EXPECT_EQ(Blades(GetPart(fine.model, "engine_left/fan"), FanCentre(p, 0, -1)).size(), 36u);
  EXPECT_NEAR(GetPart(fine.model, "tyre_main_left_inner/tyre").mesh.Bounds().sizes().x(), 1.168, 1e-3);
}

}  // namespace
}  // namespace preflight::a320
