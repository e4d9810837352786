// CFM56-5B class engines of the built-in A320 (SPEC §4, thesis §3.6.4): nacelle with a rounded
// inlet lip, dark inlet duct, cowling, exhaust nozzle and plug, pylon to the wing; fan with hub,
// ogive spinner (painted spiral mark) and 36 twisted cambered blades; engine items with the
// clear / foreign_object / missing_blade states.

#include <algorithm>
#include <cmath>

#include "assets/a320_internal.h"
#include "assets/a320_parts_internal.h"
#include "assets/mesh_builder.h"
#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight::a320 {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

double SmoothStep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// AddGrid with the orientation chosen so that the surface faces `outward` at (0.5, 0.5).
void AddGridFacing(TriangleMesh* mesh, int nu, int nv, const std::function<Vector3d(double, double)>& f,
                   bool closed_u, bool closed_v, const Vector3d& outward) {
  const double h = 1e-3;
  const Vector3d du = f(0.5 + h, 0.5) - f(0.5 - h, 0.5);
  const Vector3d dv = f(0.5, 0.5 + h) - f(0.5, 0.5 - h);
  AddGrid(mesh, nu, nv, f, closed_u, closed_v, du.cross(dv).dot(outward) < 0);
}

// --- nacelle profiles, (x relative to the fan face, r) ---

// Inlet lip: inner branch (throat -> highlight) and outer branch (highlight -> cowl), two
// quarter ellipses with vertical tangents at the highlight (a torus-like rounded lip).
std::vector<Vector2d> LipProfile(const EngineGeometry& g, int tess) {
  std::vector<Vector2d> pr;
  const double xh = g.highlight_dx, rh = g.highlight_radius;
  const double throat_r = 0.845, inner_len = 0.15, outer_len = 0.30;
  const int n = 14 * tess;
  for (int k = 0; k <= n; ++k) {  // t: -pi/2 -> -pi
    const double t = -0.5 * M_PI - 0.5 * M_PI * k / n;
    pr.emplace_back(xh + inner_len + inner_len * std::cos(t), rh + (rh - throat_r) * std::sin(t));
  }
  for (int k = 1; k <= n; ++k) {  // t: pi -> pi/2
    const double t = M_PI - 0.5 * M_PI * k / n;
    pr.emplace_back(xh + outer_len + outer_len * std::cos(t), rh + (g.lip_outer_radius - rh) * std::sin(t));
  }
  return pr;
}

double CowlRadius(const EngineGeometry& g, double x) {
  const double x_max = 0.8, x_exit = g.highlight_dx + g.length;
  if (x <= x_max) {
    const double u = (x_max - x) / (x_max - (g.highlight_dx + 0.30));
    return g.lip_outer_radius + (g.max_radius - g.lip_outer_radius) * (1.0 - u * u);
  }
  return g.max_radius - 0.38 * std::pow((x - x_max) / (x_exit - x_max), 1.8);
}

std::vector<Vector2d> CowlProfile(const EngineGeometry& g, int tess) {
  std::vector<Vector2d> pr;
  const double x0 = g.highlight_dx + 0.30, x1 = g.highlight_dx + g.length;
  const int n = 44 * tess;
  for (int k = 0; k <= n; ++k) {
    const double x = x0 + (x1 - x0) * k / n;
    pr.emplace_back(x, CowlRadius(g, x));
  }
  return pr;
}

// Inlet duct from the rear closure disc (behind the hub, dark) forward to the throat.
std::vector<Vector2d> DuctProfile(const EngineGeometry& g, int tess) {
  const double casing = g.fan_radius + 0.0045, x_back = 0.45;
  std::vector<Vector2d> pr = {{x_back, 0.0}, {x_back, casing}};
  const int n = 16 * tess;
  const double x_throat = g.highlight_dx + 0.15;
  for (int k = 1; k <= n; ++k) {
    const double x = x_back + (x_throat - x_back) * k / n;
    const double u = (x - x_throat) / (-0.05 - x_throat);  // 0 at the throat, 1 at the fan casing
    pr.emplace_back(x, 0.845 + (casing - 0.845) * SmoothStep(u));
  }
  return pr;
}

std::vector<Vector2d> ExhaustProfile(const EngineGeometry& g) {
  const double x1 = g.highlight_dx + g.length, r1 = CowlRadius(g, x1);
  return {{x1, r1}, {x1 - 0.006, r1 - 0.014}, {x1 - 0.35, r1 + 0.02}, {x1 - 0.35, 0.0}};
}

std::vector<Vector2d> PlugProfile(const EngineGeometry& g, int tess) {
  const double x0 = g.highlight_dx + g.length - 0.40, len = 0.95, r0 = 0.44;
  std::vector<Vector2d> pr;
  const int n = 20 * tess;
  for (int k = 0; k <= n; ++k) {
    const double u = 1.0 - std::pow(1.0 - static_cast<double>(k) / n, 1.5);  // denser at the tip
    pr.emplace_back(x0 + len * u, k == n ? 0.0 : r0 * std::pow(1.0 - u * u, 0.8));
  }
  return pr;
}

// "Coniptical" spinner (CFM56-5B): a cone of about 45 deg half angle near the tip, blending
// into the hub radius with a horizontal tangent at the base; then a short cylinder.
constexpr double kSpinnerTipDx = -0.47;
constexpr double kSpinnerBaseDx = 0.03;

double SpinnerRadius(const EngineGeometry& g, double x) {
  const double L = kSpinnerBaseDx - kSpinnerTipDx;
  const double u = std::clamp((x - kSpinnerTipDx) / L, 0.0, 1.0);
  return g.hub_radius * (1.0 - std::pow(1.0 - u, 1.6));
}

std::vector<Vector2d> SpinnerProfile(const EngineGeometry& g, int tess) {
  std::vector<Vector2d> pr;
  const int n = 24 * tess;
  for (int k = 0; k <= n; ++k) {
    const double x = kSpinnerTipDx + (kSpinnerBaseDx - kSpinnerTipDx) * k / n;
    pr.emplace_back(x, k == 0 ? 0.0 : SpinnerRadius(g, x));
  }
  pr.emplace_back(kSpinnerBaseDx + 0.02, g.hub_radius);
  return pr;
}

// Painted spiral on the spinner (one and a half turns from near the tip to the base).
void AddSpinnerMark(TriangleMesh* mesh, const EngineGeometry& g, const Vector3d& c, int tess) {
  const double L = kSpinnerBaseDx - kSpinnerTipDx;
  const double half_w = 0.014, lift = 0.0015;
  auto surf = [&](double x, double ang, double offset) {
    const double r = SpinnerRadius(g, x);
    const double h = 1e-4;
    const double dr = (SpinnerRadius(g, x + h) - SpinnerRadius(g, x - h)) / (2 * h);
    const Vector2d n = Vector2d(-dr, 1.0).normalized();
    const Vector3d radial(0, std::cos(ang), std::sin(ang));
    return Vector3d(c + Vector3d(x + offset * n.x(), 0, 0) + (r + offset * n.y()) * radial);
  };
  auto f = [&](double u, double v) {
    const double x = kSpinnerTipDx + L * (0.12 + 0.80 * v);
    const double r = std::max(0.02, SpinnerRadius(g, x));
    const double ang = 0.3 + 3.0 * M_PI * v + (u - 0.5) * 2.0 * half_w / r;
    return surf(x, ang, lift);
  };
  const double xm = kSpinnerTipDx + L * 0.52;
  const Vector3d outward = surf(xm, 0.3 + 1.5 * M_PI, 1.0) - surf(xm, 0.3 + 1.5 * M_PI, 0.0);
  AddGridFacing(mesh, 2, 60 * tess, f, false, false, outward);
}

// One fan blade: a thin twisted cambered surface from the hub to the tip (closed, tip capped).
// Stagger (chord angle from the axis) grows from 30 deg at the hub to 60 deg at the tip, so the
// fan face shows the periodic pattern of §3.6.4 (36 blades, 10 deg apart).
void AddBlade(TriangleMesh* mesh, const EngineGeometry& g, const Vector3d& c, double theta, int tess) {
  const int n_chord = 10 * tess, n_span = 18 * tess;
  const int nu = 2 * n_chord;
  const double r0 = g.hub_radius - 0.015, r1 = g.blade_tip_radius;
  std::vector<double> s(n_chord + 1);
  for (int i = 0; i <= n_chord; ++i) s[i] = 0.5 * (1.0 - std::cos(M_PI * i / n_chord));
  auto point = [&](int iu, int iv) {
    const double t = static_cast<double>(iv) / n_span;
    const double r = r0 + (r1 - r0) * t;
    const double beta = (30.0 + 30.0 * std::pow(t, 0.9)) * kDegToRad;
    const double chord = 0.20 + 0.11 * t;
    const double camber = 0.06 - 0.04 * t;
    const double tmax = 0.08 - 0.055 * t;
    const bool upper = iu >= n_chord;
    const double sc = upper ? s[iu - n_chord] : s[n_chord - iu];
    const double yc = camber * 4.0 * sc * (1.0 - sc);
    const double yt = 5.0 * tmax *
                      (0.2969 * std::sqrt(sc) - 0.1260 * sc - 0.3516 * sc * sc + 0.2843 * sc * sc * sc -
                       0.1036 * sc * sc * sc * sc);
    const double h = chord * (yc + (upper ? yt : -yt));
    const Vector2d e(std::cos(beta), std::sin(beta)), m(-std::sin(beta), std::cos(beta));
    const Vector2d ab = Vector2d(0.0, -0.5 * chord * std::sin(beta)) + sc * chord * e + h * m;
    return Vector3d(c + Vector3d(ab.x(), 0, 0) + r * FanDirection(theta + ab.y() / r));
  };
  auto f = [&](double u, double v) {
    return point(static_cast<int>(std::lround(u * nu)), static_cast<int>(std::lround(v * n_span)));
  };
  AddGrid(mesh, nu, n_span, f, false, false, false);
  // Tip cap: strip between the two sides of the tip section, facing outward (radially).
  TriangleMesh cap;
  for (int i = 0; i <= nu; ++i) cap.AddVertex(point(i, n_span), FanDirection(theta));
  for (int i = 0; i < n_chord; ++i) {
    const int a = i, b = i + 1, cc = nu - i - 1, d = nu - i;
    for (auto tri : {Eigen::Vector3i(a, b, cc), Eigen::Vector3i(a, cc, d)}) {
      const Vector3d p0 = cap.positions[tri[0]].cast<double>(), p1 = cap.positions[tri[1]].cast<double>(),
                     p2 = cap.positions[tri[2]].cast<double>();
      if ((p1 - p0).cross(p2 - p0).dot(FanDirection(theta)) < 0) std::swap(tri[1], tri[2]);
      cap.triangles.push_back(tri);
    }
  }
  mesh->Append(cap);
}

// Hub behind the spinner (the blade roots are buried in it).
std::vector<Vector2d> HubProfile(const EngineGeometry& g) {
  const double r = g.hub_radius;
  return {{0.0, r - 0.003}, {0.12, r + 0.008}, {0.26, r + 0.012}, {0.34, r - 0.01}, {0.36, 0.0}};
}

// Deterministic crumpled blob (a plastic bag) of mean radius `radius`.
void AddCrumpledBag(TriangleMesh* mesh, double radius, const Eigen::Isometry3d& X, uint64_t seed, int tess) {
  Rng rng(seed);
  struct Wave {
    Vector3d dir;
    double freq, phase, amp;
  };
  std::vector<Wave> waves;
  for (int k = 0; k < 9; ++k) {
    Vector3d d(rng.Normal(), rng.Normal(), rng.Normal());
    if (d.norm() < 1e-6) d = Vector3d::UnitX();
    waves.push_back({d.normalized(), rng.Uniform(2.0, 9.0), rng.Uniform(0.0, 2.0 * M_PI),
                     (k < 3 ? 0.16 : 0.06) * rng.Uniform(0.6, 1.0)});
  }
  const Vector3d squash(1.0, 0.85, 0.6);
  auto f = [&](double u, double v) {
    const double lon = 2.0 * M_PI * u, lat = M_PI * (v - 0.5);
    const Vector3d d(std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat));
    double k = 1.0;
    for (const auto& w : waves) k += w.amp * std::sin(w.freq * d.dot(w.dir) + w.phase);
    return Vector3d(radius * k * d.cwiseProduct(squash));
  };
  TriangleMesh local;
  AddGridFacing(&local, 32 * tess, 20 * tess, f, true, false, f(0.5, 0.5));
  mesh->Append(local, X);
}

void AddForeignObject(TriangleMesh* mesh, const ItemState& st, const EngineGeometry& g, const Vector3d& c,
                      const std::string& item_id, int tess) {
  const std::string shape = st.Choice(ItemType::kEngine, "shape");
  const double angle = st.Si(ItemType::kEngine, "angle_deg");
  const double rf = st.Si(ItemType::kEngine, "radius_fraction");
  const double size = st.Si(ItemType::kEngine, "size_mm");
  const Vector3d radial = FanDirection(angle);
  const Vector3d tangential = FanDirection(angle + 0.5 * M_PI);
  // Lodged between the blades: the rear quarter of the object reaches in behind the blades'
  // leading-edge plane (the fan face).
  const Vector3d centre = c + rf * g.fan_radius * radial - Vector3d(0.25 * size, 0, 0);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = centre;
  if (shape == "box") {
    X.linear() = RotZ(0.4) * RotX(0.7) * RotY(0.3);
    AddBox(mesh, size * Vector3d(0.5, 0.38, 0.28), X);
  } else if (shape == "sphere") {
    std::vector<Vector2d> prof;
    const int n = 16 * tess;
    for (int k = 0; k <= n; ++k) {
      const double a = M_PI * k / n;
      prof.emplace_back(-0.5 * size * std::cos(a), k == 0 || k == n ? 0.0 : 0.5 * size * std::sin(a));
    }
    AddRevolution(mesh, prof, 32 * tess, X, 90.0);
  } else if (shape == "bag") {
    X.linear() = RotX(0.9) * RotZ(0.5);
    AddCrumpledBag(mesh, 0.5 * size, X, DeriveSeed(0x5EEDBA6ull, item_id), tess);
  } else {  // bottle: axis mostly radial, leaning aft and sideways
    const Vector3d axis = (radial + 0.5 * Vector3d::UnitX() + 0.4 * tangential).normalized();
    const Vector3d y = axis.unitOrthogonal();
    X.linear().col(0) = axis;
    X.linear().col(1) = y;
    X.linear().col(2) = axis.cross(y);
    X.translation() = centre - 0.5 * size * axis;
    const double rb = 0.16 * size;
    const std::vector<Vector2d> prof = {{0.0, 0.0},          {0.0, 0.9 * rb},      {0.03 * size, rb},
                                        {0.58 * size, rb},   {0.66 * size, 0.8 * rb}, {0.74 * size, 0.45 * rb},
                                        {0.82 * size, 0.36 * rb}, {0.93 * size, 0.36 * rb}, {0.94 * size, 0.44 * rb},
                                        {size, 0.44 * rb},   {size, 0.0}};
    AddRevolution(mesh, prof, 24 * tess, X, 40.0);
  }
}

// Pylon from the nacelle top to the wing (right side; mirrored for the left engine).
void AddPylon(TriangleMesh* mesh, const A320Params& p, const EngineGeometry& g, double dz, int tess) {
  const WingPlanform w = MakeWingPlanform(p, dz);
  const double y = p.engine_y;
  const Vector3d c = FanCentre(p, dz, +1);
  const double z_top = w.ZChord(y) + 0.04, z_bot = c.z() + 0.80;
  const double x_top_le = w.XLe(y) + 0.15, x_top_te = w.XTe(y) - 0.5;
  const double x_bot_le = c.x() + 0.45, x_bot_te = c.x() + g.highlight_dx + g.length + 0.35;
  std::vector<SpanStation> st;
  const int n = 8 * tess;
  for (int k = 0; k <= n; ++k) {  // top to bottom: spine -Z, thickness along +Y
    const double f = static_cast<double>(k) / n;
    SpanStation s;
    s.spine_yz = Vector2d(y, z_top + (z_bot - z_top) * f);
    s.normal_yz = Vector2d(1, 0);
    s.x_le = x_top_le + (x_bot_le - x_top_le) * f;
    s.chord = (x_top_te + (x_bot_te - x_top_te) * f) - s.x_le;
    s.thickness = 0.36 / s.chord;
    st.push_back(s);
  }
  const SpanStation last = st.back();
  for (int k = 1; k <= 5 * tess; ++k) {  // rounded lower edge
    const double a = 0.5 * M_PI * k / (5 * tess);
    SpanStation s = last;
    s.spine_yz.y() -= 0.12 * std::sin(a);
    s.thickness_scale = std::cos(a);
    st.push_back(s);
  }
  AddLiftingSurface(mesh, st, 24 * tess);
}

void BuildOneEngine(BuildContext& ctx, const std::string& id, int side) {
  const A320Params& p = ctx.p;
  const int tess = std::max(1, ctx.tess);
  const EngineGeometry g = MakeEngineGeometry(p);
  const Vector3d c = FanCentre(p, ctx.dz, side);
  const ItemState& st = ctx.StateOf(id);
  // Engine frame E: axis along +X_A, origin at the fan centre.
  const Eigen::Isometry3d X_AE = Eigen::Translation3d(c) * Eigen::Isometry3d::Identity();
  const int seg = 144 * tess;

  Part& lip = ctx.model->AddPart(id + "/inlet_lip", "metal_bare", id);
  AddRevolution(&lip.mesh, LipProfile(g, tess), seg, X_AE, 60.0);
  Part& cowl = ctx.model->AddPart(id + "/nacelle", "paint_white", id);
  AddRevolution(&cowl.mesh, CowlProfile(g, tess), seg, X_AE, 60.0);
  Part& duct = ctx.model->AddPart(id + "/inlet_duct", "cavity_dark", id);
  AddRevolution(&duct.mesh, DuctProfile(g, tess), seg, X_AE, 45.0);
  Part& exhaust = ctx.model->AddPart(id + "/exhaust", "metal_dark", id);
  AddRevolution(&exhaust.mesh, ExhaustProfile(g), 96 * tess, X_AE, 45.0);
  Part& plug = ctx.model->AddPart(id + "/plug", "metal_exhaust", id);
  AddRevolution(&plug.mesh, PlugProfile(g, tess), 72 * tess, X_AE, 60.0);

  Part& fan = ctx.model->AddPart(id + "/fan", "metal_blade", id);
  AddRevolution(&fan.mesh, HubProfile(g), 72 * tess, X_AE, 45.0);
  const int missing = st.name == "missing_blade" ? static_cast<int>(st.params.at("blade_index")) : -1;
  for (int k = 0; k < p.fan_blades; ++k) {
    if (k == missing) continue;  // §3.6.4: one blade absent breaks the periodic pattern
    AddBlade(&fan.mesh, g, c, 2.0 * M_PI * k / p.fan_blades, tess);
  }
  Part& spinner = ctx.model->AddPart(id + "/spinner", "spinner_paint", id);
  AddRevolution(&spinner.mesh, SpinnerProfile(g, tess), 96 * tess, X_AE, 30.0);
  Part& mark = ctx.model->AddPart(id + "/spinner_mark", "paint_white", id);
  AddSpinnerMark(&mark.mesh, g, c, tess);

  if (st.name == "foreign_object") {
    Part& fo = ctx.model->AddPart(id + "/foreign_object", "foreign_object", id);
    AddForeignObject(&fo.mesh, st, g, c, id, tess);
  }

  Part& pylon = ctx.model->AddPart(id + "/pylon", "paint_white");
  AddPylon(&pylon.mesh, p, g, ctx.dz, tess);
  if (side < 0) MirrorY(&pylon.mesh);

  CatalogItem item;
  item.id = id;
  item.type = ItemType::kEngine;
  item.verifications = {Verification::kClearUnclear};
  item.strategy = Strategy::kCadImage;
  item.p_AI = c;  // centre of the fan face disc (nominal state)
  item.n_A = Vector3d(-1, 0, 0);
  item.cad_parts = {id + "/inlet_lip", id + "/nacelle", id + "/spinner"};
  const double xh = c.x() + g.highlight_dx, rh = g.highlight_radius;
  item.key_points = {{"fan_centre", c},
                     {"inlet_lip_top", Vector3d(xh, c.y(), c.z() + rh)},
                     {"inlet_lip_bottom", Vector3d(xh, c.y(), c.z() - rh)},
                     {"inlet_lip_left", Vector3d(xh, c.y() - rh, c.z())},
                     {"inlet_lip_right", Vector3d(xh, c.y() + rh, c.z())},
                     {"spinner_tip", Vector3d(c.x() + kSpinnerTipDx, c.y(), c.z())}};
  item.size_m = 2.0 * g.lip_outer_radius;
  ctx.items->push_back(item);
}

}  // namespace

EngineGeometry MakeEngineGeometry(const A320Params& p) {
  EngineGeometry g;
  g.fan_radius = 0.5 * p.fan_diameter;
  g.blade_tip_radius = g.fan_radius - 0.004;
  g.hub_radius = 0.32;
  g.highlight_dx = -0.60;
  g.highlight_radius = 0.935;
  g.lip_outer_radius = 0.99;
  g.max_radius = 1.0;
  g.length = 3.55;
  return g;
}

Eigen::Vector3d FanCentre(const A320Params& p, double dz, int side) {
  return {p.fan_face_x, side * p.engine_y, p.engine_axis_z + dz};
}

Eigen::Vector3d FanDirection(double angle) { return {0.0, -std::sin(angle), std::cos(angle)}; }

void BuildEngines(BuildContext& ctx) {
  BuildOneEngine(ctx, "engine_left", -1);
  BuildOneEngine(ctx, "engine_right", +1);
}

}  // namespace preflight::a320
