// Wings (sweep, dihedral, taper, Yehudi kink, wingtip fence or sharklet, flap-track fairings),
// horizontal and vertical stabilizers of the built-in A320 (SPEC §4), plus the small geometry
// helpers shared with the engine and gear builders (a320_parts_internal.h).

#include <algorithm>
#include <cmath>

#include "assets/a320_internal.h"
#include "assets/a320_parts_internal.h"
#include "assets/mesh_builder.h"
#include "sim/frames.h"

namespace preflight::a320 {
namespace {

// NACA 4-digit (closed trailing edge) half thickness at chord fraction s, for t/c = t.
double NacaThickness(double s, double t) {
  s = std::clamp(s, 0.0, 1.0);
  return 5.0 * t *
         (0.2969 * std::sqrt(s) - 0.1260 * s - 0.3516 * s * s + 0.2843 * s * s * s - 0.1036 * s * s * s * s);
}

// NACA 4-digit camber line (max camber m at p = 0.4): height and slope.
void NacaCamber(double s, double m, double* yc, double* dyc) {
  constexpr double p = 0.4;
  if (s < p) {
    *yc = m / (p * p) * (2 * p * s - s * s);
    *dyc = 2 * m / (p * p) * (p - s);
  } else {
    *yc = m / ((1 - p) * (1 - p)) * ((1 - 2 * p) + 2 * p * s - s * s);
    *dyc = 2 * m / ((1 - p) * (1 - p)) * (p - s);
  }
}

// Point of the section (s in [0,1] from LE, upper or lower side) in (chord fraction, height/c).
Eigen::Vector2d AirfoilPoint(double s, bool upper, double t, double m, double tscale) {
  double yc = 0, dyc = 0;
  NacaCamber(s, m, &yc, &dyc);
  const double yt = tscale * NacaThickness(s, t);
  const double th = std::atan(dyc);
  const double sign = upper ? 1.0 : -1.0;
  return {s - sign * yt * std::sin(th), yc + sign * yt * std::cos(th)};
}

// Stations of a rounded tip cap: the last station `last` is continued along the spine
// direction `dir` by `length`, the thickness shrinking elliptically to zero and the leading edge
// moving aft a little (a rounded planform corner).
void AppendTipCap(std::vector<SpanStation>* st, const Eigen::Vector2d& dir, double length, int n) {
  const SpanStation last = st->back();
  for (int k = 1; k <= n; ++k) {
    const double a = 0.5 * M_PI * k / n;
    SpanStation s = last;
    s.spine_yz = last.spine_yz + dir * (length * std::sin(a));
    s.thickness_scale = last.thickness_scale * std::cos(a);
    const double shrink = 0.12 * (1.0 - std::cos(a)) * last.chord;
    s.x_le = last.x_le + shrink;
    s.chord = last.chord - 1.3 * shrink;
    st->push_back(s);
  }
}

Eigen::Vector2d Rot90(const Eigen::Vector2d& t) { return {-t.y(), t.x()}; }

// Stations of the right wing (y >= 0) of the basic wing, with the tip fence or the sharklet.
std::vector<SpanStation> WingStations(const A320Params& p, const WingPlanform& w, int tess) {
  std::vector<SpanStation> st;
  const Eigen::Vector2d t(std::cos(std::atan(w.tan_dihedral)), std::sin(std::atan(w.tan_dihedral)));
  const Eigen::Vector2d n = Rot90(t);
  auto station_at = [&](double y) {
    SpanStation s;
    s.spine_yz = Eigen::Vector2d(y, w.ZChord(y));
    s.normal_yz = n;
    s.x_le = w.XLe(y);
    s.chord = w.Chord(y);
    s.thickness = w.ThicknessRatio(y);
    s.camber = 0.02;
    return s;
  };
  // Inner panel (from the centreline, hidden inside the fuselage) to the kink; outer panel to the
  // tip. Stations exactly at y_side and y_kink so the planform breaks are represented.
  const int n_in = 10 * tess, n_out = 36 * tess;
  for (int k = 0; k < n_in; ++k) {
    const double y = k < 2 ? w.y_side * k / 2.0 : w.y_side + (w.y_kink - w.y_side) * (k - 2) / (n_in - 2.0);
    st.push_back(station_at(y));
  }
  const double cap_len = 0.10;
  if (!p.sharklets) {
    const double y_end = w.y_tip - 0.03 - cap_len;  // fence half thickness + cap stay inside y_tip
    for (int k = 0; k <= n_out; ++k) st.push_back(station_at(w.y_kink + (y_end - w.y_kink) * k / n_out));
    AppendTipCap(&st, t, cap_len, 6 * tess);
    return st;
  }
  // Sharklet (A320neo/ceo retrofit): the spine bends up through an arc of radius rb from the
  // dihedral to 75 deg elevation, then runs straight; span 35.8 m tip to tip (+0.85 m a side).
  const double rb = 0.9, elev_end = 75.0 * kDegToRad, elev0 = std::atan(w.tan_dihedral);
  const double y_end = w.y_tip + 0.85;
  const double cap = 0.08;
  const double l_straight = 1.9;
  const double y_bend =
      y_end - rb * (std::sin(elev_end) - std::sin(elev0)) - (l_straight + cap) * std::cos(elev_end);
  for (int k = 0; k <= n_out; ++k) st.push_back(station_at(w.y_kink + (y_bend - w.y_kink) * k / n_out));
  const SpanStation base = st.back();
  const Eigen::Vector2d centre = base.spine_yz + rb * n;  // bend centre above the spine
  const int n_arc = 14 * tess, n_up = 10 * tess;
  const double total = rb * (elev_end - elev0) + l_straight;
  auto sharklet_station = [&](const Eigen::Vector2d& pt, double elev, double arc) {
    SpanStation s = base;
    s.spine_yz = pt;
    const Eigen::Vector2d dir(std::cos(elev), std::sin(elev));
    s.normal_yz = Rot90(dir);
    const double f = arc / total;  // 0 at the bend start, 1 at the sharklet tip
    s.chord = base.chord * (1.0 - 0.72 * std::pow(f, 0.8));
    s.x_le = base.x_le + (base.chord - s.chord) * 0.92;  // strongly swept leading edge, TE nearly straight
    s.thickness = 0.10;
    s.camber = 0.02 * (1.0 - f);
    return s;
  };
  for (int k = 1; k <= n_arc; ++k) {
    const double e = elev0 + (elev_end - elev0) * k / n_arc;
    const Eigen::Vector2d pt = centre - rb * Rot90(Eigen::Vector2d(std::cos(e), std::sin(e)));
    st.push_back(sharklet_station(pt, e, rb * (e - elev0)));
  }
  const Eigen::Vector2d dir_up(std::cos(elev_end), std::sin(elev_end));
  const Eigen::Vector2d arc_end = st.back().spine_yz;
  for (int k = 1; k <= n_up; ++k) {
    const double l = l_straight * k / n_up;
    st.push_back(sharklet_station(arc_end + dir_up * l, elev_end, rb * (elev_end - elev0) + l));
  }
  AppendTipCap(&st, dir_up, cap, 6 * tess);
  return st;
}

// Wingtip fence of the A320 classic: an arrowhead plate above and below the tip.
void AddTipFence(TriangleMesh* mesh, const WingPlanform& w, int tess) {
  const double y = w.y_tip - 0.02;
  const double z0 = w.ZChord(w.y_tip);
  const double x_te = w.XTe(w.y_tip);
  const double c_mid = w.Chord(w.y_tip) + 0.45;  // extends ahead of the wing leading edge
  std::vector<SpanStation> st;
  const int n = 12 * tess;
  const double z_lo = z0 - 0.42, z_hi = z0 + 0.62;
  for (int k = 0; k <= n; ++k) {
    const double z = z_hi + (z_lo - z_hi) * k / n;  // top to bottom: spine -Z, normal +Y
    const double f = z >= z0 ? (z - z0) / (z_hi - z0) : (z0 - z) / (z0 - z_lo);
    SpanStation s;
    s.spine_yz = Eigen::Vector2d(y, z);
    s.normal_yz = Eigen::Vector2d(1, 0);
    s.chord = c_mid * (1.0 - 0.65 * f);
    s.x_le = x_te - s.chord;
    s.thickness = 0.035 / s.chord;  // ~3.5 cm thick plate, rounded leading edge
    st.push_back(s);
  }
  // Round both ends: a cap above the top station (built upward, then reversed so the stations
  // keep running downward) and one below the bottom station.
  std::vector<SpanStation> all = {st.front()};
  AppendTipCap(&all, Eigen::Vector2d(0, 1), 0.02, 3 * tess);
  std::reverse(all.begin(), all.end());
  for (auto& s : all) s.normal_yz = Eigen::Vector2d(1, 0);
  all.insert(all.end(), st.begin() + 1, st.end());
  AppendTipCap(&all, Eigen::Vector2d(0, -1), 0.02, 3 * tess);
  AddLiftingSurface(mesh, all, 10 * tess);
}

// Flap-track fairings ("canoes") under the trailing edge: bodies of revolution along X whose top
// is buried in the wing and whose tail extends aft of the trailing edge.
void AddFlapTracks(TriangleMesh* mesh, const WingPlanform& w, int tess) {
  const double stations[] = {w.y_kink + 0.9, w.y_kink + 3.5, w.y_kink + 6.1, w.y_kink + 8.4};
  for (double y : stations) {
    const double c = w.Chord(y);
    const double x0 = w.XLe(y) + 0.50 * c;
    const double len = 0.50 * c + 0.85;
    const double r_max = 0.10 + 0.025 * c;
    std::vector<Eigen::Vector2d> prof;
    const int n = 18 * tess;
    for (int k = 0; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      const double r = k == 0 || k == n ? 0.0 : r_max * 1.55 * std::pow(u, 0.45) * std::pow(1.0 - u, 0.75);
      prof.emplace_back(len * u, r);
    }
    const double z_axis = w.ZChord(y) - 0.04 * c;
    AddRevolution(mesh, prof, 20 * tess, Eigen::Translation3d(x0, y, z_axis) * Eigen::Isometry3d::Identity(), 60.0);
  }
}

// Vertical fin: root chord 5.5 m at the fuselage crown, LE sweep 35 deg, top at fin_top_z.
std::vector<SpanStation> FinStations(const A320Params& p, double dz, int tess) {
  const double z_crown = p.fuselage_axis_z + 0.5 * p.fuselage_height + dz;
  const double z_bottom = z_crown - 0.85;  // buried in the tail cone
  const double cap = 0.07;
  const double z_top = p.fin_top_z + dz;
  const double x_le_root = 31.3, c_root = 5.5, c_tip = 1.8;
  const double tan_le = std::tan(35.0 * kDegToRad);
  std::vector<SpanStation> st;
  const int n = 24 * tess;
  for (int k = 0; k <= n; ++k) {
    const double z = k == 0 ? z_bottom : z_crown + (z_top - cap - z_crown) * (k - 1) / (n - 1.0);
    const double f = std::max(0.0, (z - z_crown) / (z_top - z_crown));
    SpanStation s;
    s.spine_yz = Eigen::Vector2d(0, z);
    s.normal_yz = Eigen::Vector2d(-1, 0);  // spine +Z rotated +90 deg
    s.x_le = x_le_root + std::max(0.0, z - z_crown) * tan_le;
    s.chord = c_root + (c_tip - c_root) * f;
    s.thickness = 0.10 - 0.01 * f;
    st.push_back(s);
  }
  AppendTipCap(&st, Eigen::Vector2d(0, 1), cap, 6 * tess);
  return st;
}

// Right horizontal stabilizer: span 12.45 m, LE sweep 32 deg, dihedral 6 deg, root in the cone.
std::vector<SpanStation> HtailStations(const A320Params& p, double dz, int tess) {
  const double semi = 0.5 * p.htail_span;
  const double cap = 0.06;
  const double dih = 6.0 * kDegToRad;
  const double x_le0 = 32.1, c0 = 4.0, c_tip = 1.25, tan_le = std::tan(32.0 * kDegToRad);
  const double z0 = 5.5 + dz;
  const Eigen::Vector2d t(std::cos(dih), std::sin(dih));
  std::vector<SpanStation> st;
  const int n = 22 * tess;
  const double y_end = semi - cap;
  for (int k = 0; k <= n; ++k) {
    const double y = y_end * k / n;
    const double f = y / semi;
    SpanStation s;
    s.spine_yz = Eigen::Vector2d(y, z0 + y * std::tan(dih));
    s.normal_yz = Rot90(t);
    s.x_le = x_le0 + y * tan_le;
    s.chord = c0 + (c_tip - c0) * f;
    s.thickness = 0.11 - 0.02 * f;
    st.push_back(s);
  }
  // The cap runs along +Y (not along the dihedral) so that the span is exactly htail_span.
  AppendTipCap(&st, Eigen::Vector2d(1, 0), cap, 5 * tess);
  return st;
}

void AddMirroredPair(BuildContext& ctx, const std::string& left, const std::string& right,
                     const std::string& material, const TriangleMesh& right_mesh) {
  Part& l = ctx.model->AddPart(left, material);
  l.mesh = right_mesh;
  MirrorY(&l.mesh);
  Part& r = ctx.model->AddPart(right, material);
  r.mesh = right_mesh;
}

}  // namespace

// --- shared helpers (declared in a320_parts_internal.h) ---

WingPlanform MakeWingPlanform(const A320Params& p, double dz) {
  WingPlanform w;
  w.y_side = 0.5 * p.fuselage_width;
  w.y_tip = 0.5 * p.wingspan;
  w.y_kink = 0.35 * w.y_tip;  // Yehudi at about a third of the semi-span
  w.x_le_side = p.wing_root_le_x;
  const double c_root = 6.0;
  w.x_te_inner = w.x_le_side + c_root;
  w.chord_tip = 1.5;
  // Outer-panel quarter-chord sweep: tan_qc = tan_le + (c_tip - c_kink) / (4 (y_tip - y_kink)),
  // with c_kink = c_root - (y_kink - y_side) tan_le. Solve the linear equation for tan_le.
  const double tan_qc = std::tan(p.wing_sweep_deg * kDegToRad);
  const double L = 4.0 * (w.y_tip - w.y_kink);
  w.tan_le = (tan_qc - (w.chord_tip - c_root) / L) / (1.0 + (w.y_kink - w.y_side) / L);
  w.tan_dihedral = std::tan(p.wing_dihedral_deg * kDegToRad);
  // Low wing: the chord plane at the centreline lies 1.25 m below the fuselage axis, so the
  // root is buried in the lower fuselage and the nacelle clears the wing's lower surface.
  w.z_root = p.fuselage_axis_z - 1.25 + dz;
  return w;
}

double WingPlanform::XLe(double y) const { return x_le_side + (std::abs(y) - y_side) * tan_le; }

double WingPlanform::XTe(double y) const {
  y = std::abs(y);
  if (y <= y_kink) return x_te_inner;
  const double x_te_kink = x_te_inner;
  const double x_te_tip = XLe(y_tip) + chord_tip;
  return x_te_kink + (x_te_tip - x_te_kink) * (y - y_kink) / (y_tip - y_kink);
}

double WingPlanform::ZChord(double y) const { return z_root + std::abs(y) * tan_dihedral; }

double WingPlanform::ThicknessRatio(double y) const {
  y = std::abs(y);
  if (y <= y_side) return 0.15;
  if (y <= y_kink) return 0.15 - 0.03 * (y - y_side) / (y_kink - y_side);
  return 0.12 - 0.01 * std::min(1.0, (y - y_kink) / (y_tip - y_kink));
}

double WingPlanform::SurfaceZ(double x, double y, bool upper) const {
  const double c = Chord(y);
  const double s = std::clamp((x - XLe(y)) / c, 0.0, 1.0);
  const Eigen::Vector2d q = AirfoilPoint(s, upper, ThicknessRatio(y), 0.02, 1.0);
  return ZChord(y) + c * q.y();
}

void MirrorY(TriangleMesh* mesh) {
  for (auto& p : mesh->positions) p.y() = -p.y();
  for (auto& n : mesh->normals) n.y() = -n.y();
  for (auto& t : mesh->triangles) std::swap(t[1], t[2]);
}

void AddTube(TriangleMesh* mesh, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius,
             int segments) {
  const Eigen::Vector3d d = p1 - p0;
  const double len = d.norm();
  if (len < 1e-9) return;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d x = d / len;
  const Eigen::Vector3d y = x.unitOrthogonal();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = x.cross(y);
  X.translation() = p0;
  AddCylinder(mesh, radius, len, segments, X, true);
}

void AddLiftingSurface(TriangleMesh* mesh, const std::vector<SpanStation>& stations, int n_chord) {
  const int nu = 2 * n_chord;
  const int nv = static_cast<int>(stations.size()) - 1;
  if (nv < 1) return;
  std::vector<double> s(n_chord + 1);
  for (int i = 0; i <= n_chord; ++i) s[i] = 0.5 * (1.0 - std::cos(M_PI * i / n_chord));
  auto f = [&](double u, double v) {
    const int iu = static_cast<int>(std::lround(u * nu));
    const int iv = static_cast<int>(std::lround(v * nv));
    const SpanStation& st = stations[iv];
    const bool upper = iu >= n_chord;
    const double sc = upper ? s[iu - n_chord] : s[n_chord - iu];
    const Eigen::Vector2d q = AirfoilPoint(sc, upper, st.thickness, st.camber, st.thickness_scale);
    const Eigen::Vector2d yz = st.spine_yz + st.normal_yz * (q.y() * st.chord);
    return Eigen::Vector3d(st.x_le + q.x() * st.chord, yz.x(), yz.y());
  };
  AddGrid(mesh, nu, nv, f, false, false, false);
}

void BuildWingsAndTail(BuildContext& ctx) {
  const A320Params& p = ctx.p;
  const int tess = std::max(1, ctx.tess);
  const WingPlanform w = MakeWingPlanform(p, ctx.dz);

  TriangleMesh wing;
  AddLiftingSurface(&wing, WingStations(p, w, tess), 40 * tess);
  if (!p.sharklets) AddTipFence(&wing, w, tess);
  AddMirroredPair(ctx, "wing_left", "wing_right", "paint_white", wing);

  TriangleMesh tracks;
  AddFlapTracks(&tracks, w, tess);
  AddMirroredPair(ctx, "wing_left/flap_tracks", "wing_right/flap_tracks", "paint_white", tracks);

  TriangleMesh htail;
  AddLiftingSurface(&htail, HtailStations(p, ctx.dz, tess), 28 * tess);
  AddMirroredPair(ctx, "htail_left", "htail_right", "paint_white", htail);

  Part& fin = ctx.model->AddPart("fin", "paint_white");
  AddLiftingSurface(&fin.mesh, FinStations(p, ctx.dz, tess), 36 * tess);
}

}  // namespace preflight::a320
