// Nose and main landing gear of the built-in A320 (SPEC §4): struts, braces, doors, wheels with
// tyres that carry 4 circumferential grooves (thesis §3.7.2) and wheel chocks (§3.7.3). Tyres
// stay on the ground (z = 0) whatever the airframe offset dz; the struts take up the difference.

#include <algorithm>
#include <array>
#include <cmath>

#include "assets/a320_internal.h"
#include "assets/a320_parts_internal.h"
#include "assets/mesh_builder.h"
#include "sim/frames.h"

namespace preflight::a320 {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

double SmoothStep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Cross-section shape: a superellipse (exponent 4) above the widest point, a flatter one
// (exponent 3) from the widest point down to the rim flange.
struct SectionShape {
  double a, rho_m, b_up, b_low;
};

SectionShape ShapeOf(const TyreGeometry& g) {
  SectionShape s;
  s.a = 0.5 * g.width;
  s.rho_m = g.rim_radius + 0.47 * (g.radius - g.rim_radius);
  s.b_up = g.radius - s.rho_m;
  s.b_low = 1.25 * (s.rho_m - g.rim_radius);
  return s;
}

TyreGeometry FinishGeometry(TyreGeometry g) {
  // Axial half width where the lower superellipse meets the rim radius.
  const SectionShape s = ShapeOf(g);
  const double sin_t0 = std::pow((s.rho_m - g.rim_radius) / s.b_low, 1.5);
  const double cos_t0 = std::sqrt(1.0 - sin_t0 * sin_t0);
  g.rim_half_width = s.a * std::pow(cos_t0, 2.0 / 3.0);
  return g;
}

struct ProfilePoint {
  Vector2d p;           // (w axial, rho radial)
  bool crease;          // split normals here (groove top edges)
  bool groove = false;  // the segment to the next point is a groove wall or floor
};

// Outward normal of a profile segment traversed from +w to -w over the crown: the direction
// rotated by -90 degrees in (w, rho).
Vector2d SegmentNormal(const Vector2d& a, const Vector2d& b) {
  const Vector2d d = b - a;
  const double len = d.norm();
  if (len < 1e-12) return Vector2d(0, 1);
  return Vector2d(d.y(), -d.x()) / len;
}

// Sidewall and shoulder from the rim flange (+w side) up to the tread edge, resampled at equal
// arc length.
std::vector<Vector2d> SidewallPolyline(const TyreGeometry& g, int n) {
  const SectionShape s = ShapeOf(g);
  std::vector<Vector2d> dense;
  const double sin_t0 = std::pow((s.rho_m - g.rim_radius) / s.b_low, 1.5);
  const double t0 = std::asin(std::min(1.0, sin_t0));
  const int m = 600;
  for (int k = 0; k <= m; ++k) {  // lower part: t from t0 down to 0
    const double t = t0 * (1.0 - static_cast<double>(k) / m);
    dense.emplace_back(s.a * std::pow(std::cos(t), 2.0 / 3.0), s.rho_m - s.b_low * std::pow(std::sin(t), 2.0 / 3.0));
  }
  const double c_edge = std::pow(g.tread_half_width / s.a, 2.0);
  const double t_edge = std::acos(std::min(1.0, c_edge));
  for (int k = 1; k <= m; ++k) {  // upper part: t from 0 up to the tread edge
    const double t = t_edge * static_cast<double>(k) / m;
    dense.emplace_back(s.a * std::sqrt(std::cos(t)), s.rho_m + s.b_up * std::sqrt(std::sin(t)));
  }
  std::vector<double> arc(dense.size(), 0.0);
  for (size_t k = 1; k < dense.size(); ++k) arc[k] = arc[k - 1] + (dense[k] - dense[k - 1]).norm();
  std::vector<Vector2d> out;
  size_t j = 0;
  for (int k = 0; k <= n; ++k) {
    const double target = arc.back() * k / n;
    while (j + 2 < dense.size() && arc[j + 1] < target) ++j;
    const double f = (target - arc[j]) / std::max(1e-12, arc[j + 1] - arc[j]);
    out.push_back(dense[j] + std::clamp(f, 0.0, 1.0) * (dense[j + 1] - dense[j]));
  }
  out.back() = Vector2d(g.tread_half_width, TyreCrownRadius(g, g.tread_half_width));
  return out;
}

// Full cross-section for groove depths `depths` (one per groove, in groove_offsets order):
// sidewall (+w), tread ribs and 4 grooves (U-shaped, creased top edges), sidewall (-w).
std::vector<ProfilePoint> TyreProfile(const TyreGeometry& g, const std::vector<Vector2d>& side,
                                      const std::array<double, 4>& depths, int tess) {
  std::vector<ProfilePoint> pr;
  for (const auto& q : side) pr.push_back({q, false});
  auto crown = [&](double w) { return Vector2d(w, TyreCrownRadius(g, w)); };
  auto rib = [&](double w0, double w1) {  // (w0, w1], w0 > w1
    const int n = 3 * tess;
    for (int k = 1; k <= n; ++k) pr.push_back({crown(w0 + (w1 - w0) * k / n), false});
  };
  const double h = 0.5 * g.groove_width;
  double w = g.tread_half_width;
  for (int k = 0; k < 4; ++k) {
    const double gc = g.groove_offsets[k], depth = depths[k];
    rib(w, gc + h);
    pr.back().crease = true;  // groove top edge
    pr.back().groove = true;
    // The floor follows the crown's curvature, so a groove worn to nothing is the crown itself
    // (same normals: no line left on a fully worn tyre).
    auto below = [&](double x, double f) { return Vector2d(gc + x * h, TyreCrownRadius(g, gc + x * h) - f * depth); };
    pr.push_back({below(0.9, 0.75), false, true});
    pr.push_back({below(0.5, 0.97), false, true});
    pr.push_back({below(0.0, 1.0), false, true});
    pr.push_back({below(-0.5, 0.97), false, true});
    pr.push_back({below(-0.9, 0.75), false, true});
    pr.push_back({crown(gc - h), true});
    w = gc - h;
  }
  rib(w, -g.tread_half_width);
  for (int k = static_cast<int>(side.size()) - 2; k >= 0; --k)
    pr.push_back({Vector2d(-side[k].x(), side[k].y()), false});
  return pr;
}

// The triangles `tris` of `grid` as a mesh of their own vertices (in grid order).
TriangleMesh SubMesh(const TriangleMesh& grid, const std::vector<Eigen::Vector3i>& tris) {
  std::vector<int> index(grid.positions.size(), -1);
  for (const auto& t : tris)
    for (int k = 0; k < 3; ++k) index[t[k]] = 0;
  TriangleMesh out;
  for (size_t v = 0; v < index.size(); ++v) {
    if (index[v] < 0) continue;
    index[v] = static_cast<int>(out.positions.size());
    out.positions.push_back(grid.positions[v]);
    out.normals.push_back(grid.normals[v]);
  }
  for (const auto& t : tris) out.AddTriangle(index[t[0]], index[t[1]], index[t[2]]);
  return out;
}

// Tyre surface in frame A: axle along Y through `c`; psi = 0 at the ground contact, increasing
// forward (-X) then up. Grooves are shallower inside the worn arc (TyreGrooveRemaining: uneven
// wear); the tread surface is kept (the groove bottoms rise), so the tyre still rests on the
// ground. The walls and floors of the grooves, at every depth (a fully worn groove is a flat
// strip of the crown), go to `grooves`, the rest of the surface to `tread`; both are the same
// rubber, and their darkening in the groove comes from the groove's depth and width in the
// rasterizer (shaders.cc TyreSkin: sky view factor of the slot, sun shadow into it). The wear
// indicator bars are rings whose groove floors are raised by the bar height.
void AddTyre(TriangleMesh* tread, TriangleMesh* grooves, const TyreGeometry& g, const Vector3d& c,
             const ItemState& st, int tess, bool nose) {
  const int n_psi = (nose ? 128 : 160) * tess;
  const std::vector<Vector2d> side = SidewallPolyline(g, (nose ? 16 : 22) * tess);
  const bool worn = st.name == "worn";
  const double frac = worn ? st.Si(ItemType::kTyre, "tread_depth_fraction") : 1.0;
  const double start = worn ? st.Si(ItemType::kTyre, "wear_start_deg") : 0.0;
  const double extent = worn ? st.Si(ItemType::kTyre, "wear_extent_deg") : 0.0;

  // Rings: n_psi evenly spaced, plus two at each end of every bar (a near-vertical step 0.5 mm
  // long), the bar's rings flagged.
  struct Ring {
    double psi;
    bool bar;
  };
  std::vector<Ring> rings;
  for (int j = 0; j < n_psi; ++j) rings.push_back({2.0 * M_PI * j / n_psi, false});
  const double half_bar = 0.5 * kTyreBarLengthM / g.radius, eps = 0.0005 / g.radius;
  for (int b = 0; b < kTyreBars; ++b) {
    const double pb = 2.0 * M_PI * (b + 0.5) / kTyreBars;
    for (const double e : {-half_bar, half_bar}) {
      rings.push_back({pb + e - eps, e > 0});
      rings.push_back({pb + e + eps, e < 0});
    }
  }
  // Evenly spaced rings strictly inside a bar are bar rings too.
  for (Ring& r : rings)
    for (int b = 0; b < kTyreBars && !r.bar; ++b) {
      const double pb = 2.0 * M_PI * (b + 0.5) / kTyreBars;
      if (std::abs(r.psi - pb) < half_bar - eps) r.bar = true;
    }
  std::sort(rings.begin(), rings.end(), [](const Ring& a, const Ring& b) { return a.psi < b.psi; });

  // Slots: one vertex per profile point, two at creases; `link` = connect to the next slot.
  struct Slot {
    int point;
    int normal_mode;  // 0 averaged, 1 incoming segment, 2 outgoing segment
    bool link;
  };
  const std::array<double, 4> new_depths = {g.groove_depth, g.groove_depth, g.groove_depth, g.groove_depth};
  const std::vector<ProfilePoint> ref = TyreProfile(g, side, new_depths, tess);
  std::vector<Slot> slots;
  for (int i = 0; i < static_cast<int>(ref.size()); ++i) {
    if (ref[i].crease) {
      slots.push_back({i, 1, false});
      slots.push_back({i, 2, true});
    } else {
      slots.push_back({i, 0, true});
    }
  }
  const int ns = static_cast<int>(slots.size());
  const int nr = static_cast<int>(rings.size());
  TriangleMesh local;
  local.positions.reserve(static_cast<size_t>(ns) * nr);
  local.normals.reserve(static_cast<size_t>(ns) * nr);
  for (const Ring& ring : rings) {
    const double psi = ring.psi;
    const double weight = TyreWearWeight(psi, start, extent);
    std::array<double, 4> depths;
    for (int k = 0; k < 4; ++k) {
      depths[k] = g.groove_depth * TyreGrooveRemaining(k, psi, frac, weight);
      if (ring.bar) depths[k] = std::max(0.0, depths[k] - kTyreBarHeightFraction * g.groove_depth);
    }
    const std::vector<ProfilePoint> pr = TyreProfile(g, side, depths, tess);
    const int np = static_cast<int>(pr.size());
    for (const Slot& s : slots) {
      const int i = s.point;
      const Vector2d n_in = i > 0 ? SegmentNormal(pr[i - 1].p, pr[i].p) : Vector2d(0, 0);
      const Vector2d n_out = i + 1 < np ? SegmentNormal(pr[i].p, pr[i + 1].p) : Vector2d(0, 0);
      Vector2d n = s.normal_mode == 1 ? n_in : s.normal_mode == 2 ? n_out : Vector2d(n_in + n_out);
      if (n.norm() < 1e-9) n = Vector2d(0, 1);
      n.normalize();
      const double sp = std::sin(psi), cp = std::cos(psi);
      const Vector2d q = pr[i].p;
      local.AddVertex(c + Vector3d(-q.y() * sp, q.x(), -q.y() * cp), Vector3d(-n.y() * sp, n.x(), -n.y() * cp));
    }
  }
  std::vector<Eigen::Vector3i> tread_tris, groove_tris;
  for (int j = 0; j < nr; ++j) {
    const int j1 = (j + 1) % nr;
    for (int k = 0; k + 1 < ns; ++k) {
      if (!slots[k].link) continue;
      const int a = j * ns + k, b = j * ns + k + 1, cc = j1 * ns + k + 1, d = j1 * ns + k;
      auto& tris = ref[slots[k].point].groove ? groove_tris : tread_tris;
      tris.emplace_back(a, b, cc);
      tris.emplace_back(a, cc, d);
    }
  }
  // Static flattening: the tyre centre sits `deflection` below the unloaded radius; the tread
  // below the ground becomes a flat contact patch at z = 0.
  for (size_t v = 0; v < local.positions.size(); ++v) {
    if (local.positions[v].z() < 0.0f) {
      local.positions[v].z() = 0.0f;
      local.normals[v] = Eigen::Vector3f(0, 0, -1);
    }
  }
  tread->Append(SubMesh(local, tread_tris));
  grooves->Append(SubMesh(local, groove_tris));
}

// Wheel (rim, dish, hub boss) as a closed surface of revolution about the axle; its dished
// face towards `outward`.
void AddWheelHub(TriangleMesh* mesh, const TyreGeometry& g, const Vector3d& c, int outward, int tess) {
  const double hw = g.rim_half_width, R = g.rim_radius;
  const std::vector<Vector2d> prof = {
      {-0.50 * hw, 0.0},       {-0.50 * hw, 0.70 * R}, {-1.00 * hw, 0.80 * R}, {-1.04 * hw, 0.82 * R},
      {-1.04 * hw, 1.03 * R},  {-0.97 * hw, 1.06 * R}, {-0.93 * hw, 0.98 * R}, {0.93 * hw, 0.98 * R},
      {0.97 * hw, 1.06 * R},   {1.04 * hw, 1.03 * R},  {1.04 * hw, 0.82 * R},  {1.00 * hw, 0.80 * R},
      {0.45 * hw, 0.74 * R},   {0.42 * hw, 0.40 * R},  {0.55 * hw, 0.28 * R},  {0.62 * hw, 0.18 * R},
      {0.64 * hw, 0.0}};
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = Vector3d(0, outward, 0);
  X.linear().col(1) = Vector3d(1, 0, 0);
  X.linear().col(2) = Vector3d(0, 0, -outward);
  X.translation() = c;
  AddRevolution(mesh, prof, 96 * tess, X, 40.0);
}

// Thin flat plate (door) of half extents h centred at `centre`, axis aligned.
void AddPlate(TriangleMesh* mesh, const Vector3d& centre, const Vector3d& h) {
  AddBox(mesh, h, Eigen::Isometry3d(Eigen::Translation3d(centre)));
}

struct ChockShape {
  std::vector<Vector2d> outline;  // (x, z), CCW
  double y_min, y_max;
};

// Wedge whose sloped back face is tangent to the tyre (contact at 45 deg below the front of the
// axle) in front (-X) of the wheel(s), spanning [y_min, y_max].
ChockShape MakeChock(const TyreGeometry& g, const Vector3d& c, double y_min, double y_max, double height,
                     double top_len, double front_run) {
  const double phi = 45.0 * kDegToRad;
  const Vector2d centre(c.x(), c.z());
  const Vector2d n(std::cos(phi), std::sin(phi));
  const Vector2d t = centre - g.radius * n;  // contact point on the crown circle
  const double x_b1 = t.x() + t.y() * std::tan(phi);
  const double x_b2 = t.x() - (height - t.y()) * std::tan(phi);
  ChockShape s;
  s.outline = {{x_b1, 0.0}, {x_b2, height}, {x_b2 - top_len, height}, {x_b2 - top_len - front_run, 0.0}};
  s.y_min = y_min;
  s.y_max = y_max;
  return s;
}

Vector3d ChockCentroid(const ChockShape& s) {
  // Area centroid of the (x, z) polygon.
  double a = 0, cx = 0, cz = 0;
  const size_t n = s.outline.size();
  for (size_t i = 0; i < n; ++i) {
    const Vector2d& p = s.outline[i];
    const Vector2d& q = s.outline[(i + 1) % n];
    const double cr = p.x() * q.y() - q.x() * p.y();
    a += cr;
    cx += (p.x() + q.x()) * cr;
    cz += (p.y() + q.y()) * cr;
  }
  a *= 0.5;
  return {cx / (6 * a), 0.5 * (s.y_min + s.y_max), cz / (6 * a)};
}

// The chock of an in_place state (issue 18: the world varies): moved `gap` away from the tyre
// along X, mirrored about the axle to stand behind it (side = behind), turned by `yaw` about the
// vertical through its centroid (mesh only: the item's catalog place stays the default chock's).
struct ChockPlacement {
  bool behind = false;
  double gap = 0, yaw = 0, axle_x = 0;
};

ChockShape Placed(ChockShape s, const ChockPlacement& pl) {
  for (Vector2d& q : s.outline) {
    q.x() -= pl.gap;
    if (pl.behind) q.x() = 2.0 * pl.axle_x - q.x();
  }
  if (pl.behind) std::reverse(s.outline.begin(), s.outline.end());  // keep it CCW
  return s;
}

void AddChockMesh(TriangleMesh* mesh, const ChockShape& s, double yaw = 0) {
  // Local x -> A x, local y -> A z, local z -> A -y; extruded from y_max down to y_min.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = Vector3d(1, 0, 0);
  X.linear().col(1) = Vector3d(0, 0, 1);
  X.linear().col(2) = Vector3d(0, -1, 0);
  X.translation() = Vector3d(0, s.y_max, 0);
  const Vector3d c = ChockCentroid(s);
  const Eigen::Isometry3d R =
      Eigen::Translation3d(c.x(), c.y(), 0) * Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::Translation3d(-c.x(), -c.y(), 0);
  AddExtrudedPolygon(mesh, s.outline, s.y_max - s.y_min, R * X);
}

void AddChockItem(BuildContext& ctx, const std::string& id, const ChockShape& s, const std::string& material,
                  double axle_x) {
  const ItemState& st = ctx.StateOf(id);
  if (st.name == "in_place") {
    const ItemType t = ItemType::kWheelChock;
    ChockPlacement pl;
    pl.behind = st.Choice(t, "side") == "behind";
    pl.gap = st.Si(t, "gap_mm");
    pl.yaw = st.Si(t, "yaw_deg");
    pl.axle_x = axle_x;
    const std::string m = st.Choice(t, "material");
    Part& part = ctx.model->AddPart(id + "/chock", m == "wood" ? "chock_wood" : m == "yellow_rubber" ? "chock_yellow" : material, id);
    AddChockMesh(&part.mesh, Placed(s, pl), pl.yaw);
  }
  CatalogItem item;
  item.id = id;
  item.type = ItemType::kWheelChock;
  item.verifications = {Verification::kRemovedInPlace};
  item.strategy = Strategy::kImage;
  item.p_AI = ChockCentroid(s);  // where the chock is when in place, whatever the state
  item.n_A = Vector3d(-1, 0, 0);
  item.cad_parts = {};
  item.in_cad_prior = false;  // chocks are ground equipment, not in the aircraft CAD model
  const Vector2d ft = s.outline[2], fb = s.outline[3];
  item.key_points = {{"front_top_left", Vector3d(ft.x(), s.y_min, ft.y())},
                     {"front_top_right", Vector3d(ft.x(), s.y_max, ft.y())},
                     {"front_bottom_left", Vector3d(fb.x(), s.y_min, 0.0)},
                     {"front_bottom_right", Vector3d(fb.x(), s.y_max, 0.0)}};
  item.size_m = std::max(s.y_max - s.y_min, s.outline[0].x() - s.outline[3].x());
  ctx.items->push_back(item);
}

void BuildWheel(BuildContext& ctx, const WheelPlacement& wp, int tess) {
  const TyreGeometry g = wp.nose ? NoseTyreGeometry(ctx.p) : MainTyreGeometry(ctx.p);
  const std::string id = wp.tyre_id;
  TriangleMesh tread, grooves;
  AddTyre(&tread, &grooves, g, wp.centre, ctx.StateOf(id), tess, wp.nose);
  // The rasterizer's tyre shading (shaders.cc TyreSkin) needs the axle height and the crown
  // (TyreCrownRadius) to know how deep below the tread a point of the grooves lies.
  const SectionShape sh = ShapeOf(g);
  const std::array<float, 6> shading = {static_cast<float>(wp.centre.z()), static_cast<float>(sh.a),
                                        static_cast<float>(sh.rho_m),       static_cast<float>(sh.b_up),
                                        static_cast<float>(0.5 * g.groove_width), 0.0f};
  Part& tyre = ctx.model->AddPart(id + "/tyre", "rubber_black", id);
  tyre.mesh = std::move(tread);
  tyre.shading = shading;
  Part& groove_part = ctx.model->AddPart(id + "/grooves", "rubber_black", id);
  groove_part.mesh = std::move(grooves);
  groove_part.shading = shading;
  Part& hub = ctx.model->AddPart(id + "/hub", "wheel_hub", id);
  AddWheelHub(&hub.mesh, g, wp.centre, wp.outward, tess);

  CatalogItem item;
  item.id = id;
  item.type = ItemType::kTyre;
  item.verifications = {Verification::kUsableUsed};
  item.strategy = Strategy::kImage;
  item.p_AI = wp.centre;
  item.n_A = Vector3d(0, wp.outward, 0);
  item.cad_parts = {id + "/tyre", id + "/hub"};
  const Vector3d& c = wp.centre;
  item.key_points = {{"centre", c},
                     {"tread_top", c + Vector3d(0, 0, g.radius)},
                     {"tread_bottom", Vector3d(c.x(), c.y(), 0.0)},
                     {"tread_front", c - Vector3d(g.radius, 0, 0)},
                     {"tread_back", c + Vector3d(g.radius, 0, 0)}};
  item.size_m = 2.0 * g.radius;
  ctx.items->push_back(item);
}

}  // namespace

// --- shared (a320_parts_internal.h) ---

double TyreGrooveRemaining(int k, double psi, double frac, double weight) {
  // Uneven wear, as on tyres in service: the centre grooves wear faster than the shoulder ones
  // (remaining frac^1.15 against frac^0.87: equal when new and fully worn), and the worn depth
  // varies slowly round the circumference (+-6 % of the wear at mid life, 2 periods, a phase
  // per groove: flat spots from braking, uneven compound).
  const bool centre = k == 1 || k == 2;
  const double f = std::pow(std::clamp(frac, 0.0, 1.0), centre ? 1.15 : 0.87);
  const double wobble = 1.0 + 0.06 * std::sin(2.0 * psi + 1.7 * k) * 4.0 * f * (1.0 - f);
  return std::clamp(1.0 - weight * (1.0 - f) * wobble, 0.0, 1.0);
}

TyreGeometry MainTyreGeometry(const A320Params& p) {
  TyreGeometry g;
  g.radius = 0.5 * p.main_wheel_diameter;
  g.width = p.main_wheel_width;
  g.rim_radius = 0.30;  // 20 in rim (0.254 m bead) + flange
  g.tread_half_width = 0.35 * g.width;
  g.groove_width = 0.011;
  g.groove_depth = 0.0095;
  const double tw = g.tread_half_width;
  g.groove_offsets = {0.62 * tw, 0.21 * tw, -0.21 * tw, -0.62 * tw};
  g.deflection = 0.004;
  g.wheel_spacing = p.main_wheel_spacing;
  return FinishGeometry(g);
}

TyreGeometry NoseTyreGeometry(const A320Params& p) {
  TyreGeometry g;
  g.radius = 0.5 * p.nose_wheel_diameter;
  g.width = p.nose_wheel_width;
  g.rim_radius = 0.21;  // 15 in rim (0.19 m bead) + flange
  g.tread_half_width = 0.35 * g.width;
  g.groove_width = 0.009;
  g.groove_depth = 0.008;
  const double tw = g.tread_half_width;
  g.groove_offsets = {0.62 * tw, 0.21 * tw, -0.21 * tw, -0.62 * tw};
  g.deflection = 0.003;
  g.wheel_spacing = p.nose_wheel_spacing;
  return FinishGeometry(g);
}

double TyreCrownRadius(const TyreGeometry& g, double w) {
  const SectionShape s = ShapeOf(g);
  const double u = std::min(1.0, std::abs(w) / s.a);
  return s.rho_m + s.b_up * std::pow(1.0 - u * u * u * u, 0.25);
}

double TyreWearWeight(double psi, double start, double extent) {
  if (extent >= 2.0 * M_PI - 1e-9) return 1.0;
  if (extent <= 0.0) return 0.0;
  double rel = std::fmod(psi - start, 2.0 * M_PI);
  if (rel < 0) rel += 2.0 * M_PI;
  if (rel > extent) return 0.0;
  const double ramp = std::min(8.0 * kDegToRad, 0.25 * extent);
  return SmoothStep(rel / ramp) * SmoothStep((extent - rel) / ramp);
}

std::vector<WheelPlacement> WheelPlacements(const A320Params& p) {
  const TyreGeometry gn = NoseTyreGeometry(p), gm = MainTyreGeometry(p);
  const double zn = gn.radius - gn.deflection, zm = gm.radius - gm.deflection;
  const double xm = p.nose_gear_x + p.wheelbase, ym = 0.5 * p.main_gear_track;
  const double hn = 0.5 * p.nose_wheel_spacing, hm = 0.5 * p.main_wheel_spacing;
  return {{"tyre_nose_left", {p.nose_gear_x, -hn, zn}, -1, true},
          {"tyre_nose_right", {p.nose_gear_x, hn, zn}, +1, true},
          {"tyre_main_left_outer", {xm, -ym - hm, zm}, -1, false},
          {"tyre_main_left_inner", {xm, -ym + hm, zm}, +1, false},
          {"tyre_main_right_inner", {xm, ym - hm, zm}, -1, false},
          {"tyre_main_right_outer", {xm, ym + hm, zm}, +1, false}};
}

void BuildLandingGear(BuildContext& ctx) {
  const A320Params& p = ctx.p;
  const int tess = std::max(1, ctx.tess);
  const double dz = ctx.dz;
  const WingPlanform w = MakeWingPlanform(p, dz);
  const TyreGeometry gn = NoseTyreGeometry(p), gm = MainTyreGeometry(p);
  const std::vector<WheelPlacement> wheels = WheelPlacements(p);
  for (const auto& wp : wheels) BuildWheel(ctx, wp, tess);

  // Nose gear: oleo piston from the axle, strut into the fuselage, drag brace forward.
  {
    const double x = p.nose_gear_x, za = gn.radius - gn.deflection;
    const double belly = p.fuselage_axis_z - 0.5 * p.fuselage_height + dz;
    Part& strut = ctx.model->AddPart("gear_nose/strut", "gear_grey");
    const double hub_in = 0.5 * gn.wheel_spacing - 0.45 * gn.rim_half_width;
    AddTube(&strut.mesh, Vector3d(x, -hub_in, za), Vector3d(x, hub_in, za), 0.04, 20 * tess);
    AddTube(&strut.mesh, Vector3d(x, 0, za + 0.40), Vector3d(x, 0, belly + 0.45), 0.09, 32 * tess);
    AddTube(&strut.mesh, Vector3d(x, 0, za - 0.06), Vector3d(x, 0, za + 0.10), 0.075, 24 * tess);  // axle fork
    const double z_att = std::max(za + 0.6, belly - 0.55);
    AddTube(&strut.mesh, Vector3d(x, 0, z_att), Vector3d(x - 0.9, 0, belly + 0.3), 0.045, 20 * tess);
    Part& oleo = ctx.model->AddPart("gear_nose/oleo", "metal_chrome");
    AddTube(&oleo.mesh, Vector3d(x, 0, za + 0.05), Vector3d(x, 0, za + 0.55), 0.055, 24 * tess);
    Part& doors = ctx.model->AddPart("gear_nose/doors", "paint_white");
    const double zd0 = belly - 0.55, zd1 = belly + 0.3;
    for (int s : {-1, 1})
      AddPlate(&doors.mesh, Vector3d(x + 0.95, s * 0.42, 0.5 * (zd0 + zd1)), Vector3d(0.5, 0.012, 0.5 * (zd1 - zd0)));
  }
  // Main gear: oleo, strut into the wing, V side brace inboard, leg door outboard.
  for (int s : {-1, 1}) {
    const std::string g = s < 0 ? "gear_main_left" : "gear_main_right";
    const double x = p.nose_gear_x + p.wheelbase, y = s * 0.5 * p.main_gear_track;
    const double za = gm.radius - gm.deflection;
    const double z_top = w.ZChord(y) + 0.05;
    Part& strut = ctx.model->AddPart(g + "/strut", "gear_grey");
    const double axle_half = 0.5 * gm.wheel_spacing - 0.45 * gm.rim_half_width;
    AddTube(&strut.mesh, Vector3d(x, y - axle_half, za), Vector3d(x, y + axle_half, za), 0.07, 24 * tess);
    AddTube(&strut.mesh, Vector3d(x, y, za - 0.10), Vector3d(x, y, za + 0.16), 0.12, 32 * tess);  // axle beam
    AddTube(&strut.mesh, Vector3d(x, y, za + 0.65), Vector3d(x, y, z_top), 0.13, 40 * tess);
    const double z_att = w.ZChord(y) - 0.9;
    const double y_in = s * 2.1;
    for (double dx : {-0.3, 0.3}) {
      const double z_in = w.SurfaceZ(x + dx, y_in, false) + 0.08;
      AddTube(&strut.mesh, Vector3d(x, y, z_att), Vector3d(x + dx, y_in, z_in), 0.05, 20 * tess);
    }
    Part& oleo = ctx.model->AddPart(g + "/oleo", "metal_chrome");
    AddTube(&oleo.mesh, Vector3d(x, y, za + 0.1), Vector3d(x, y, za + 0.75), 0.085, 32 * tess);
    Part& door = ctx.model->AddPart(g + "/door", "paint_white");
    const double zd0 = za + 0.75, zd1 = w.ZChord(y) - 0.1;
    AddPlate(&door.mesh, Vector3d(x, y + s * 0.19, 0.5 * (zd0 + zd1)), Vector3d(0.36, 0.012, 0.5 * (zd1 - zd0)));
  }

  // Wheel chocks (§3.7.3): across both nose wheels; in front of each main gear's outer tyre.
  const Vector3d cn = wheels[0].centre;
  const double yn = 0.5 * gn.wheel_spacing + 0.5 * gn.width + 0.04;
  AddChockItem(ctx, "chock_nose", MakeChock(gn, cn, -yn, yn, 0.14, 0.06, 0.08), "chock_wood", cn.x());
  for (const WheelPlacement* wp : {&wheels[2], &wheels[5]}) {
    const double yc = wp->centre.y(), half = 0.5 * gm.width + 0.04;
    const std::string id = wp->centre.y() < 0 ? "chock_main_left" : "chock_main_right";
    AddChockItem(ctx, id, MakeChock(gm, wp->centre, yc - half, yc + half, 0.20, 0.08, 0.10), "chock_yellow",
                 wp->centre.x());
  }
}

}  // namespace preflight::a320
