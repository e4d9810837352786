// Tests of the analytic fuselage shape, the skin mesh with real cut-outs and the skin items
// (assets/fuselage_shape.h, a320_fuselage.cc, a320_skin_items.cc). BuildFuselage is tested
// directly (BuildA320 needs every builder).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include "assets/a320_fuselage_internal.h"
#include "assets/a320_internal.h"
#include "assets/fuselage_shape.h"
#include "assets/materials.h"
#include "sim/rng.h"

namespace preflight {
namespace {

using Eigen::Vector3d;

ItemStates NominalStates() {
  ItemStates s;
  for (const auto& d : a320::BuiltinItems()) s[d.id] = NominalState(d.type);
  return s;
}

struct Built {
  Model model;
  std::vector<CatalogItem> items;
  double seconds = 0;      // wall
  double cpu_seconds = 0;  // process CPU (the machine is shared: wall time is inflated)
};

Built Build(const A320Params& p, const ItemStates& states) {
  Built b;
  a320::BuildContext ctx{p, states, &b.model, &b.items, p.height_offset, p.tessellation};
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  a320::BuildFuselage(ctx);
  b.cpu_seconds = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  b.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return b;
}

const Built& Nominal() {
  static const Built b = Build(A320Params{}, NominalStates());
  return b;
}

// Published figures (SPEC §4) are the definition of the shape: analytic, so tight.
constexpr double kAnalyticTol = 1e-9;
// Mesh vs analytic surface: the grid has vertices exactly at phi = 0, 90, 180, 270 deg.
constexpr double kMeshTol = 1e-4;

TEST(FuselageShape, SectionMatchesPublishedFigures) {
  const A320Params p;
  const FuselageShape s(p);
  for (double x : {7.0, 12.0, 20.0, 23.9}) {
    const FuselageSection sec = s.Section(x);
    EXPECT_NEAR(2 * sec.half_width, 3.95, kAnalyticTol) << x;
    EXPECT_NEAR(sec.half_height_top + sec.half_height_bottom, 4.14, kAnalyticTol) << x;
    EXPECT_NEAR(sec.zc, 3.90, kAnalyticTol) << x;
    EXPECT_NEAR(sec.zc - sec.half_height_bottom, 1.83, kAnalyticTol) << x;
  }
  EXPECT_NEAR(s.length(), 37.57, kAnalyticTol);
  const Vector3d tip = s.Point(0, 0);
  EXPECT_NEAR(tip.x(), 0, kAnalyticTol);
  EXPECT_NEAR(tip.z(), 3.40, kAnalyticTol);
  // Tail cone end centre ~ Z 5.2 (SPEC §4 estimate: 0.1 m tolerance) with a small exhaust.
  const FuselageSection end = s.Section(s.length());
  EXPECT_NEAR(end.zc, 5.2, 0.1);
  EXPECT_LT(end.half_width, 0.3);
  // Raised airframe: everything moves by dz.
  const FuselageShape r(p, 0.3);
  EXPECT_NEAR(r.Section(12).zc, 4.20, kAnalyticTol);
  EXPECT_NEAR(r.Point(0, 0).z(), 3.70, kAnalyticTol);
  // Radome latch zone (SPEC §4: lower joint Z ~2.6 at Y ~ +-0.8; 0.1 m: an estimate).
  const FuselageSection j = s.Section(p.radome_length);
  const double a = std::asin(0.8 / j.half_width);
  EXPECT_NEAR(s.Point(p.radome_length, M_PI - a).z(), 2.6, 0.1);
}

TEST(FuselageShape, PhiConventionAndProfilesMonotone) {
  const FuselageShape s{A320Params{}};
  EXPECT_GT(s.Point(12, 0.5 * M_PI).y(), 1.9);   // +90 deg = starboard
  EXPECT_LT(s.Point(12, 1.5 * M_PI).y(), -1.9);  // 270 deg = port
  EXPECT_GT(s.Point(12, 0).z(), 5.9);
  EXPECT_LT(s.Point(12, M_PI).z(), 1.9);
  EXPECT_NEAR(s.Normal(12, 0.5 * M_PI).y(), 1.0, 1e-12);
  EXPECT_NEAR(s.Normal(0, 0).x(), -1.0, 1e-12);
  double prev_w = 0;
  for (double x = 0.01; x < 6.5; x += 0.01) {  // the nose grows monotonically
    const double w = s.Section(x).half_width;
    EXPECT_GE(w, prev_w) << x;
    prev_w = w;
  }
  // The nose tip droops below the axis; the lower line is flatter than the upper one.
  const FuselageSection n = s.Section(2.0);
  EXPECT_GT(n.zc + n.half_height_top - 3.40, 3.40 - (n.zc - n.half_height_bottom));
}

TEST(FuselageShape, PointNormalProjectConsistent) {
  const FuselageShape s{A320Params{}};
  Rng rng(20160101);
  for (int i = 0; i < 2000; ++i) {
    const double x = rng.Uniform(0.3, 37.3), phi = rng.Uniform(0, 2 * M_PI), d = rng.Uniform(-0.15, 0.15);
    Vector3d px, pp;
    s.Tangents(x, phi, &px, &pp);
    const Vector3d n = s.Normal(x, phi);
    ASSERT_NEAR(n.norm(), 1.0, 1e-12);
    ASSERT_NEAR(n.dot(px.normalized()), 0.0, 1e-12);
    ASSERT_NEAR(n.dot(pp.normalized()), 0.0, 1e-12);
    // Analytic tangents vs central differences (1e-6 step; error O(h^2) * curvature).
    const double h = 1e-6;
    const Vector3d fx = (s.Point(x + h, phi) - s.Point(x - h, phi)) / (2 * h);
    const Vector3d fp = (s.Point(x, phi + h) - s.Point(x, phi - h)) / (2 * h);
    ASSERT_LT((fx - px).norm(), 1e-5) << x;
    ASSERT_LT((fp - pp).norm(), 1e-5) << x;
    // Outward: the normal points away from the section centre.
    const FuselageSection sec = s.Section(x);
    ASSERT_GT(n.dot(s.Point(x, phi) - Vector3d(x, 0, sec.zc)), 0);
    // Round trip (Gauss-Newton converges to ~1e-9 for points within 0.15 m).
    const Vector3d p = s.Point(x, phi) + d * n;
    double xr, phir;
    const double sd = s.Project(p, &xr, &phir);
    ASSERT_NEAR(xr, x, 1e-6) << x << " " << phi << " " << d;
    ASSERT_NEAR(std::remainder(phir - phi, 2 * M_PI), 0.0, 1e-6);
    ASSERT_NEAR(sd, d, 1e-6);
  }
  EXPECT_TRUE(s.Contains(Vector3d(15, 0, 3.9)));
  EXPECT_FALSE(s.Contains(Vector3d(15, 2.5, 3.9)));
}

TEST(FuselageShape, SmoothAcrossSectionJoins) {
  const FuselageShape s{A320Params{}};
  // C1: normals continuous where the nose meets the constant section and across tail knots.
  for (double x : {s.nose_end_x(), s.tail_start_x(), 29.0, 30.0, 33.0, 35.5})
    for (double phi = 0; phi < 2 * M_PI; phi += 0.3) {
      const double e = 1e-7;
      EXPECT_LT((s.Normal(x - e, phi) - s.Normal(x + e, phi)).norm(), 1e-5) << x << " " << phi;
    }
}

TEST(FuselageShape, ArcToPhiInvertsArcLength) {
  const FuselageShape s{A320Params{}};
  for (double x : {2.3, 4.7, 12.0, 31.0})
    for (double arc : {-0.9, -0.2, 0.1, 0.6}) {
      const double phi = s.ArcToPhi(x, 1.9, arc);
      EXPECT_NEAR(s.ArcLength(x, 1.9, phi), arc, 1e-9);
      // Chord shorter than arc, but close for small arcs on a ~2 m radius.
      EXPECT_LE((s.Point(x, phi) - s.Point(x, 1.9)).norm(), std::abs(arc) + 1e-12);
    }
}

// ---- the mesh ------------------------------------------------------------------------------

using Key = std::tuple<float, float, float>;
Key KeyOf(const Eigen::Vector3f& p) { return {p.x(), p.y(), p.z()}; }

const char* kSkinParts[] = {"radome/skin", "radome/joint", "fuselage/skin", "fuselage/belly",
                            "fuselage/apu_exhaust"};

TEST(FuselageMesh, BoundsMatchPublishedFigures) {
  const Built& b = Nominal();
  Eigen::AlignedBox3d box;
  for (const char* n : {"radome/skin", "fuselage/skin", "fuselage/belly"}) {
    const Part* part = b.model.FindPart(n);
    ASSERT_NE(part, nullptr) << n;
    box.extend(part->mesh.Bounds());
  }
  EXPECT_NEAR(box.min().x(), 0.0, kMeshTol);
  EXPECT_NEAR(box.max().x(), 37.57, kMeshTol);
  EXPECT_NEAR(box.max().y() - box.min().y(), 3.95, kMeshTol);
  EXPECT_NEAR(box.max().z(), 3.90 + 2.07, kMeshTol);
  EXPECT_NEAR(box.min().z(), 1.83, kMeshTol);
  // Door 1 (SPEC §4): at X 5.04, 0.81 m wide (panel = rim minus a 4 mm seam each side).
  const Part* door = b.model.FindPart("door_1l/panel");
  ASSERT_NE(door, nullptr);
  const auto db = door->mesh.Bounds();
  EXPECT_NEAR(db.center().x(), 5.04, 2e-3);
  EXPECT_NEAR(db.sizes().x(), 0.81 - 0.008, 0.01);  // panel curvature moves X extent a little
  EXPECT_LT(db.center().y(), 0);                     // left = port = -Y
}

TEST(FuselageMesh, SkinWatertightExceptExactRims) {
  const Built& b = Nominal();
  const A320Params p;
  const FuselageShape shape(p, 0.0);
  const ItemStates states = NominalStates();
  Model dummy;
  std::vector<CatalogItem> items;
  a320::BuildContext ctx{p, states, &dummy, &items, 0.0, 1};
  std::vector<a320::fus::CutOut> cuts = a320::fus::StructureCutOuts(shape, ctx);
  for (auto& c : a320::fus::SkinItemCutOuts(shape, ctx)) cuts.push_back(c);
  std::map<Key, int> rim_of;  // rim vertex -> cut-out index
  for (size_t i = 0; i < cuts.size(); ++i)
    for (const auto& q : cuts[i].rim_p) rim_of[KeyOf(q.cast<float>())] = static_cast<int>(i);

  std::map<Key, int> weld;
  std::map<std::pair<int, int>, int> edges;
  std::map<std::pair<int, int>, int> directed;
  size_t folded = 0;
  for (const char* name : kSkinParts) {
    const Part* part = b.model.FindPart(name);
    ASSERT_NE(part, nullptr) << name;
    const auto& m = part->mesh;
    std::vector<int> id(m.positions.size());
    for (size_t v = 0; v < m.positions.size(); ++v)
      id[v] = weld.emplace(KeyOf(m.positions[v]), static_cast<int>(weld.size())).first->second;
    for (const auto& t : m.triangles) {
      const Eigen::Vector3f fn = (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
      if (fn.dot(m.normals[t[0]] + m.normals[t[1]] + m.normals[t[2]]) <= 0) ++folded;
      for (int k = 0; k < 3; ++k) {
        const int a = id[t[k]], c = id[t[(k + 1) % 3]];
        ++edges[{std::min(a, c), std::max(a, c)}];
        ++directed[{a, c}];
      }
    }
  }
  EXPECT_EQ(folded, 0u) << "skin triangles facing inward (a fold in a ring triangulation)";
  std::vector<Key> keys(weld.size());
  for (const auto& [k, i] : weld) keys[i] = k;
  size_t boundary = 0, nonmanifold = 0, off_rim = 0, flipped = 0;
  std::set<int> rims_seen;
  std::map<int, int> parent;
  std::function<int(int)> find = [&](int a) { return parent[a] == a ? a : parent[a] = find(parent[a]); };
  for (const auto& [e, n] : edges) {
    if (n > 2) ++nonmanifold;
    if (n == 2 && directed.count({e.first, e.second}) != 1) ++flipped;  // consistent winding
    if (n != 1) continue;
    ++boundary;
    for (int v : {e.first, e.second}) {
      auto it = rim_of.find(keys[v]);
      if (it == rim_of.end()) ++off_rim;
      else rims_seen.insert(it->second);
      if (!parent.count(v)) parent[v] = v;
    }
    parent[find(e.first)] = find(e.second);
  }
  std::set<int> loops;
  for (const auto& [v, pv] : parent) loops.insert(find(v));
  EXPECT_EQ(nonmanifold, 0u);
  EXPECT_EQ(flipped, 0u);
  EXPECT_EQ(off_rim, 0u) << "boundary vertices that are not on a cut-out rim";
  EXPECT_EQ(rims_seen.size(), cuts.size()) << "every cut-out is a real hole";
  EXPECT_EQ(loops.size(), cuts.size()) << "one boundary loop per cut-out";
  size_t rim_points = 0;
  for (const auto& c : cuts) rim_points += c.rim_p.size();
  EXPECT_EQ(boundary, rim_points) << "each rim is one closed loop of exactly its outline points";
  // Cavities start exactly at the rims (no crack between skin and cavity wall).
  std::set<Key> cavity_vertices;
  for (const auto& part : b.model.parts)
    if (part.material == "cavity_dark")
      for (const auto& v : part.mesh.positions) cavity_vertices.insert(KeyOf(v));
  size_t missing = 0;
  for (const auto& [k, i] : rim_of)
    if (!cavity_vertices.count(k)) ++missing;
  EXPECT_EQ(missing, 0u);
}

TEST(FuselageMesh, NamesMaterialsAndBudget) {
  const Built& b = Nominal();
  std::set<std::string> names;
  size_t total = 0;
  std::printf("part triangles (tess=1):\n");
  for (const auto& part : b.model.parts) {
    EXPECT_TRUE(names.insert(part.name).second) << part.name;
    EXPECT_NE(part.name.find('/'), std::string::npos) << part.name;
    EXPECT_NE(FindMaterial(part.material), nullptr) << part.material;
    EXPECT_EQ(part.mesh.positions.size(), part.mesh.normals.size());
    for (const auto& n : part.mesh.normals) ASSERT_NEAR(n.norm(), 1.0f, 1e-3f) << part.name;
    total += part.mesh.TriangleCount();
    std::printf("  %-34s %-18s %-22s %8zu\n", part.name.c_str(), part.material.c_str(), part.item_id.c_str(),
                part.mesh.TriangleCount());
  }
  std::printf("total %zu triangles, build %.3f s wall, %.3f s CPU\n", total, b.seconds, b.cpu_seconds);
  EXPECT_LE(total, 450000u);  // budget from the task (rasterizer frame time)
  EXPECT_EQ(b.model.FindPart("cockpit/side_window_left")->material, "glass_dark");
}

TEST(FuselageMesh, TessellationTwoBuilds) {
  A320Params p;
  p.tessellation = 2;
  const Built b = Build(p, NominalStates());
  std::printf("tess=2: %zu triangles, build %.3f s wall, %.3f s CPU\n", b.model.TriangleCount(), b.seconds,
              b.cpu_seconds);
  EXPECT_GT(b.model.TriangleCount(), Nominal().model.TriangleCount() * 3);
  EXPECT_EQ(b.model.parts.size(), Nominal().model.parts.size());
}

// ---- the items -----------------------------------------------------------------------------

const std::set<std::string> kFuselageItems = {
    "radome_latch_left",    "radome_latch_right",    "pitot_left_fwd",        "pitot_left_aft",
    "pitot_right_fwd",      "pitot_right_aft",       "aoa_left",              "aoa_right",
    "oxygen_bay",           "oxygen_indicator",      "static_port_left_fwd",  "static_port_left_aft",
    "static_port_right_fwd", "static_port_right_aft", "air_inlet_vent_left", "air_inlet_vent_right"};

TEST(SkinItems, CatalogEntries) {
  const Built& b = Nominal();
  const FuselageShape shape{A320Params{}};
  std::set<std::string> ids;
  for (const auto& it : b.items) {
    EXPECT_TRUE(ids.insert(it.id).second) << it.id;
    EXPECT_TRUE(kFuselageItems.count(it.id)) << it.id;
    EXPECT_EQ(it.type, BuiltinItemType(it.id));
    EXPECT_TRUE(it.checkpoints.empty());
    ASSERT_FALSE(it.cad_parts.empty()) << it.id;
    const Part* main = b.model.FindPart(it.cad_parts.front());
    ASSERT_NE(main, nullptr) << it.id;
    EXPECT_EQ(main->item_id, it.id);
    // p_AI on/near its part (nearest vertex within 3 cm) and the skin (probes stand 8.5 cm off).
    double best = 1e9;
    for (const auto& v : main->mesh.positions) best = std::min(best, (v.cast<double>() - it.p_AI).norm());
    EXPECT_LT(best, 0.03) << it.id;
    const bool probe = it.type == ItemType::kPitotProbe || it.type == ItemType::kAoaProbe;
    EXPECT_LT(std::abs(shape.SignedDistance(it.p_AI)), probe ? 0.10 : 0.005) << it.id;
    EXPECT_NEAR(it.n_A.norm(), 1.0, 1e-9);
    double x, phi;
    shape.Project(it.p_AI, &x, &phi);
    EXPECT_GT(it.n_A.dot(shape.Normal(x, phi)), 0.99) << it.id;
    EXPECT_FALSE(it.key_points.empty());
    EXPECT_GT(it.size_m, 0.04);
    EXPECT_EQ(it.in_cad_prior, it.type != ItemType::kRadomeLatch);
    const bool left = it.id.find("left") != std::string::npos || it.id.rfind("oxygen", 0) == 0;
    EXPECT_EQ(it.p_AI.y() < 0, left) << it.id;
    for (const Part* part : b.model.PartsOfItem(it.id)) EXPECT_EQ(part->name.rfind(it.id + "/", 0), 0u);
  }
  EXPECT_EQ(ids, kFuselageItems);
  const CatalogItem* ox = nullptr;
  for (const auto& it : b.items)
    if (it.id == "oxygen_bay") ox = &it;
  ASSERT_NE(ox, nullptr);
  EXPECT_EQ(ox->key_points.size(), 9u);  // §3.6.1.6
  // SPEC §4 placement estimates (0.15 m: the estimates are rounded to 0.1 m).
  EXPECT_NEAR(ox->p_AI.x(), 4.75, 0.15);
  EXPECT_NEAR(ox->p_AI.z(), 2.9, 0.15);
}

bool SameMesh(const TriangleMesh& a, const TriangleMesh& b) {
  return a.positions == b.positions && a.normals == b.normals && a.triangles == b.triangles;
}

TEST(SkinItems, EachStateChangesOnlyItsItem) {
  const Built& nom = Nominal();
  std::vector<std::pair<std::string, ItemState>> cases;
  for (const auto& id : kFuselageItems) {
    const ItemType t = BuiltinItemType(id);
    const auto& specs = StatesOf(t);
    for (size_t k = 1; k < specs.size(); ++k) cases.emplace_back(id, MakeItemState(t, specs[k].name, {}));
  }
  cases.emplace_back("oxygen_bay", MakeItemState(ItemType::kOxygenBay, "open", {{"open_angle_deg", 1.0}}));
  cases.emplace_back("oxygen_bay", MakeItemState(ItemType::kOxygenBay, "open", {{"open_angle_deg", 90.0}}));
  cases.emplace_back("pitot_left_fwd", MakeItemState(ItemType::kPitotProbe, "broken",
                                                     {{"broken_fraction", 1.0}, {"bend_deg", 30.0}}));
  cases.emplace_back("pitot_right_aft", MakeItemState(ItemType::kPitotProbe, "broken",
                                                      {{"broken_fraction", 0.2}, {"bend_deg", 45.0}}));
  for (const auto& [id, st] : cases) {
    ItemStates states = NominalStates();
    states[id] = st;
    const Built b = Build(A320Params{}, states);
    ASSERT_EQ(b.model.parts.size(), nom.model.parts.size()) << id << " " << st.ToString();
    bool changed = false;
    for (size_t i = 0; i < b.model.parts.size(); ++i) {
      const Part& a = b.model.parts[i];
      const Part& n = nom.model.parts[i];
      ASSERT_EQ(a.name, n.name);
      ASSERT_EQ(a.material, n.material);
      ASSERT_EQ(a.item_id, n.item_id);
      const bool same = SameMesh(a.mesh, n.mesh);
      if (a.item_id == id) changed |= !same;
      else EXPECT_TRUE(same) << id << " " << st.ToString() << " changed " << a.name;
    }
    EXPECT_TRUE(changed) << id << " " << st.ToString();
    // The catalog does not depend on the state.
    ASSERT_EQ(b.items.size(), nom.items.size());
    for (size_t i = 0; i < b.items.size(); ++i) {
      EXPECT_EQ(b.items[i].p_AI, nom.items[i].p_AI) << b.items[i].id;
      EXPECT_EQ(b.items[i].key_points.size(), nom.items[i].key_points.size());
    }
  }
}

TEST(SkinItems, StateGeometry) {
  const FuselageShape shape{A320Params{}};
  // Oxygen bay barely open: the aft edge leaves the skin by ~ w * sin(angle).
  ItemStates s = NominalStates();
  s["oxygen_bay"] = MakeItemState(ItemType::kOxygenBay, "open", {{"open_angle_deg", 5.0}});
  const Built open = Build(A320Params{}, s);
  double max_out = 0;
  for (const auto& v : open.model.FindPart("oxygen_bay/door")->mesh.positions)
    max_out = std::max(max_out, shape.SignedDistance(v.cast<double>()));
  EXPECT_NEAR(max_out, 0.45 * std::sin(5.0 * M_PI / 180), 0.006);  // door thickness + curvature
  // Vent open: the flap goes inward only.
  s = NominalStates();
  s["air_inlet_vent_left"] = MakeItemState(ItemType::kAirInletVent, "open", {{"open_angle_deg", 30.0}});
  const Built vent = Build(A320Params{}, s);
  double vmin = 0, vmax = -1;
  for (const auto& v : vent.model.FindPart("air_inlet_vent_left/flap")->mesh.positions) {
    const double d = shape.SignedDistance(v.cast<double>());
    vmin = std::min(vmin, d), vmax = std::max(vmax, d);
  }
  EXPECT_LT(vmin, -0.05);
  EXPECT_LT(vmax, 1e-3);
  // Broken Pitot: the tube is shorter (tip removed).
  s = NominalStates();
  s["pitot_left_fwd"] = MakeItemState(ItemType::kPitotProbe, "broken", {{"broken_fraction", 0.5}});
  const Built br = Build(A320Params{}, s);
  const double nominal_min_x = Nominal().model.FindPart("pitot_left_fwd/probe")->mesh.Bounds().min().x();
  const double broken_min_x = br.model.FindPart("pitot_left_fwd/probe")->mesh.Bounds().min().x();
  EXPECT_NEAR(broken_min_x - nominal_min_x, 0.5 * 0.23, 0.01);
  EXPECT_NEAR(Nominal().model.FindPart("pitot_left_fwd/probe")->mesh.Bounds().sizes().x(), 0.23, 0.01);
  // Indicator discharged: the green disc is gone.
  s = NominalStates();
  s["oxygen_indicator"] = MakeItemState(ItemType::kOxygenIndicator, "discharged", {});
  EXPECT_TRUE(Build(A320Params{}, s).model.FindPart("oxygen_indicator/disc")->mesh.Empty());
}


}  // namespace
}  // namespace preflight
