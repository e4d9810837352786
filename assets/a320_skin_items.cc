// The inspectable items on the A320 fuselage skin (SPEC §4 table; thesis ch. 3): oxygen bay
// door (+ discharge indicator), Pitot probes (+ covers), AOA probes, static ports with their red
// frames and covers, air inlet vents, radome latches. Every item's state (ctx.StateOf) drives
// only that item's parts; every item always owns the same parts (possibly empty in a state),
// so part indices (= instance ids) do not depend on the states.

#include <algorithm>
#include <cmath>

#include "assets/a320_fuselage_internal.h"
#include "assets/a320_internal.h"
#include "assets/mesh_builder.h"
#include "sim/frames.h"

namespace preflight::a320 {
namespace fus {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// --- placement (frame A at dz = 0; refined from published A320 drawings, SPEC §4) ----------
constexpr double kPitotX[2] = {3.70, 4.15}, kPitotZ[2] = {3.55, 3.35};  // fwd, aft (§2.6)
constexpr double kAoaX = 4.35, kAoaZ = 4.20;
constexpr double kOxyX = 4.72, kOxyZ = 2.90;                          // §3.6.1
constexpr double kOxyW = 0.45, kOxyH = 0.30, kOxyR = 0.05;            // rounded-corner rectangle
constexpr double kIndicatorX = 5.13, kIndicatorZ = 2.95;
constexpr double kStaticX[2] = {5.75, 6.22}, kStaticZ[2] = {3.30, 3.15};  // §3.7.1
constexpr double kStaticFrame = 0.28, kStaticBand = 0.02;
constexpr double kVentX = 6.72, kVentZ = 3.25, kVentW = 0.22, kVentH = 0.11;  // §3.6.3
constexpr double kLatchY = 0.80;                                       // §3.6.2, lower radome joint

constexpr double kOxySeam = 0.004, kOxyDoorThickness = 0.004, kOxyCavityDepth = 0.14;
constexpr double kVentSeam = 0.003, kVentCavityDepth = 0.22;
constexpr double kUnlatchedHandleAngle = 35.0 * M_PI / 180.0;  // oxygen bay handle out

SkinChart SubChart(const SkinChart& c, double u, double v) {
  const double x = c.x0() + u;
  return SkinChart(&c.shape(), x, c.shape().ArcToPhi(x, c.phi0(), v));
}

SkinChart LatchChart(const FuselageShape& shape, double x, bool port) {
  const FuselageSection s = shape.Section(x);
  const double a = std::asin(std::clamp(kLatchY / s.half_width, -1.0, 1.0));
  return SkinChart(&shape, x, port ? M_PI + a : M_PI - a);
}

CutOut OxygenBayCutOut(const FuselageShape& shape, const BuildContext& ctx) {
  const SkinChart c = SkinChart::AtZ(&shape, kOxyX, kOxyZ + ctx.dz, true);
  return MakeCutOut("oxygen_bay", c,
                    SampleOutline(Outline{Outline::kRoundedRect, kOxyW, kOxyH, kOxyR}, 0.008 / ctx.tess));
}

CutOut VentCutOut(const FuselageShape& shape, const BuildContext& ctx, bool port) {
  const SkinChart c = SkinChart::AtZ(&shape, kVentX, kVentZ + ctx.dz, port);
  return MakeCutOut(port ? "air_inlet_vent_left" : "air_inlet_vent_right", c,
                    SampleOutline(Outline{Outline::kEllipse, kVentW, kVentH, 0}, 0.006 / ctx.tess));
}

// Rotation sign about (p0, axis) so that `probe` moves along `dir`.
double RotationSign(const Vector3d& p0, const Vector3d& axis, const Vector3d& probe, const Vector3d& dir) {
  const Vector3d moved = Eigen::AngleAxisd(0.1, axis.normalized()) * (probe - p0);
  return (moved - (probe - p0)).dot(dir) >= 0 ? 1.0 : -1.0;
}

// Point on a rounded rectangle outline along the ray from the centre toward (du, dv).
Vector2d RoundedRectRay(const Outline& o, double du, double dv) {
  auto inside = [&](double u, double v) {
    const double r = o.r;
    const double qx = std::abs(u) - (0.5 * o.w - r), qy = std::abs(v) - (0.5 * o.h - r);
    const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0);
    return std::sqrt(ox * ox + oy * oy) + std::min(std::max(qx, qy), 0.0) - r <= 0;
  };
  double lo = 0, hi = 2.0;
  const Vector2d d = Vector2d(du, dv).normalized() * std::max(o.w, o.h);
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (inside(mid * d.x(), mid * d.y())) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi) * d;
}

Part& NewPart(BuildContext& ctx, const std::string& name, const std::string& material, const std::string& item) {
  return ctx.model->AddPart(name, material, item);
}

// Local probe frame at a chart point: x forward (-X_A along the skin), z outward, y = z x x.
Eigen::Isometry3d ProbeFrame(const SkinChart& c) {
  Vector3d eu, ev, n;
  c.Frame(0, 0, &eu, &ev, &n);
  const Vector3d x = -eu, z = n, y = z.cross(x);
  Eigen::Isometry3d F = Eigen::Isometry3d::Identity();
  F.linear().col(0) = x;
  F.linear().col(1) = y;
  F.linear().col(2) = z;
  F.translation() = c.Point(0, 0);
  return F;
}

// --- oxygen bay (§3.6.1) -----------------------------------------------------------------------

void BuildOxygenBay(BuildContext& ctx, const CutOut& cut) {
  const std::string id = "oxygen_bay";
  const ItemState& st = ctx.StateOf(id);
  const ItemType type = ItemType::kOxygenBay;
  const SkinChart& c = cut.chart;
  const double up = c.up();
  const int tess = ctx.tess;
  const Outline outline{Outline::kRoundedRect, kOxyW, kOxyH, kOxyR};
  const double max_seg = 0.008 / tess;

  // Door panel: the rim outline shrunk by the seam gap, lying exactly on the skin when closed.
  TriangleMesh door = SurfacePanel(c, SampleOutline(outline.Offset(-kOxySeam), max_seg, &outline), 0.0,
                                   kOxyDoorThickness, 6 * tess, true);
  // Flush lever handle in the upper half of the door (§3.6.1.8: handle ROI in the upper half),
  // aft of centre, over a dark recess.
  const Vector2d hc(0.10, 0.075 * up);
  const SkinChart hchart = SubChart(c, hc.x(), hc.y());
  const Outline recess_o{Outline::kRoundedRect, 0.130, 0.050, 0.020};
  const Outline handle_o{Outline::kRoundedRect, 0.110, 0.034, 0.017};
  TriangleMesh recess = SurfacePanel(hchart, SampleOutline(recess_o, 0.004 / tess), 0.0002, 0.0, 3, false);
  TriangleMesh handle =
      SurfacePanel(hchart, SampleOutline(handle_o, 0.004 / tess), 0.0008, 0.003, 3 * tess, true);
  const Vector3d nominal_centroid = door.SurfaceCentroid();

  const bool open = st.name == "open";
  const bool handle_out = st.name == "closed_unlatched" || open;
  if (handle_out) {
    // Lever hinged at its forward end; the aft end comes out of the skin.
    Vector3d eu, ev, n;
    hchart.Frame(-0.055, 0, &eu, &ev, &n);
    const Vector3d p0 = hchart.Point(-0.055, 0, 0.0008);
    const double sgn = RotationSign(p0, ev, hchart.Point(0.055, 0), n);
    RotateAbout(&handle, p0, ev, sgn * kUnlatchedHandleAngle);
  }
  if (open) {
    // Hinge along the forward edge (items.cc: "swung open about its forward hinge").
    const double hu = -0.5 * kOxyW + kOxySeam;
    const Vector3d p1 = c.Point(hu, -0.5 * kOxyH + kOxyR), p2 = c.Point(hu, 0.5 * kOxyH - kOxyR);
    const Vector3d axis = (p2 - p1).normalized();
    const double sgn = RotationSign(p1, axis, c.Point(0, 0), c.Normal(0, 0));
    const double a = sgn * st.Si(type, "open_angle_deg");
    RotateAbout(&door, p1, axis, a);
    RotateAbout(&handle, p1, axis, a);
    RotateAbout(&recess, p1, axis, a);
  }
  NewPart(ctx, "oxygen_bay/door", "paint_white", id).mesh = std::move(door);
  NewPart(ctx, "oxygen_bay/handle", "paint_white", id).mesh = std::move(handle);
  NewPart(ctx, "oxygen_bay/handle_recess", "cavity_dark", id).mesh = std::move(recess);
  // Cavity: walls, back plate, and inner structure (oxygen bottle, valve, frames).
  TriangleMesh cav = CavityMesh(cut, kOxyCavityDepth, 5 * tess, 0.0, max_seg);
  const Eigen::Isometry3d C = c.Pose(0, 0);
  AddCylinder(&cav, 0.045, 0.32, 24 * tess,
              C * Eigen::Translation3d(-0.16, 0.01 * up, -0.085) * Eigen::Isometry3d::Identity(), true);
  AddBox(&cav, Vector3d(0.005, 0.13, 0.05), C * Eigen::Translation3d(-0.195, 0, -0.085));
  AddBox(&cav, Vector3d(0.005, 0.13, 0.05), C * Eigen::Translation3d(0.195, 0, -0.085));
  AddBox(&cav, Vector3d(0.025, 0.025, 0.02), C * Eigen::Translation3d(0.175, -0.07 * up, -0.06));
  AddCylinder(&cav, 0.008, 0.10, 12 * tess,
              C * Eigen::Translation3d(0.16, -0.07 * up, -0.06) * Eigen::Isometry3d::Identity(), false);
  NewPart(ctx, "oxygen_bay/cavity", "cavity_dark", id).mesh = std::move(cav);

  CatalogItem item;
  item.id = id;
  item.type = type;
  item.verifications = {Verification::kClosedOpen, Verification::kLatchedUnlatched};
  item.strategy = Strategy::kCadImage;
  item.p_AI = nominal_centroid;
  item.n_A = c.Normal(0, 0);
  item.cad_parts = {"oxygen_bay/door", "oxygen_bay/handle"};
  // §3.6.1.6: centre, side mid-points, and the contour points on the bounding-box diagonals.
  const double w2 = 0.5 * kOxyW, h2 = 0.5 * kOxyH;
  item.key_points.push_back({"centre", c.Point(0, 0)});
  item.key_points.push_back({"mid_fwd", c.Point(-w2, 0)});
  item.key_points.push_back({"mid_aft", c.Point(w2, 0)});
  item.key_points.push_back({"mid_top", c.Point(0, h2 * up)});
  item.key_points.push_back({"mid_bottom", c.Point(0, -h2 * up)});
  const char* corner_names[4] = {"corner_fwd_top", "corner_aft_top", "corner_aft_bottom", "corner_fwd_bottom"};
  const double cu[4] = {-w2, w2, w2, -w2}, cb[4] = {h2, h2, -h2, -h2};
  for (int k = 0; k < 4; ++k) {
    const Vector2d q = RoundedRectRay(outline, cu[k], cb[k] * up);
    item.key_points.push_back({corner_names[k], c.Point(q.x(), q.y())});
  }
  item.size_m = kOxyW;
  ctx.items->push_back(item);
}

void BuildOxygenIndicator(BuildContext& ctx, const FuselageShape& shape) {
  const std::string id = "oxygen_indicator";
  const ItemState& st = ctx.StateOf(id);
  const SkinChart c = SkinChart::AtZ(&shape, kIndicatorX, kIndicatorZ + ctx.dz, true);
  const int tess = ctx.tess;
  const Outline outer{Outline::kEllipse, 0.085, 0.085, 0}, inner{Outline::kEllipse, 0.056, 0.056, 0};
  TriangleMesh frame =
      SurfaceAnnulus(c, SampleOutline(outer, 0.004 / tess), SampleOutline(inner, 0.004 / tess, &outer), 0.0008);
  TriangleMesh port = SurfacePanel(c, SampleOutline(inner, 0.004 / tess), 0.0003, 0.0, 2, false);
  TriangleMesh disc =
      SurfacePanel(c, SampleOutline(Outline{Outline::kEllipse, 0.050, 0.050, 0}, 0.003 / tess), 0.0009, 0.0006,
                   3, false);
  const Vector3d nominal_centroid = disc.SurfaceCentroid();
  if (st.name == "discharged") disc = TriangleMesh();  // green disc blown out: dark port visible
  NewPart(ctx, "oxygen_indicator/disc", "indicator_green", id).mesh = std::move(disc);
  NewPart(ctx, "oxygen_indicator/frame", "metal_bare", id).mesh = std::move(frame);
  NewPart(ctx, "oxygen_indicator/port", "cavity_dark", id).mesh = std::move(port);
  CatalogItem item;
  item.id = id;
  item.type = ItemType::kOxygenIndicator;
  item.verifications = {Verification::kIntactBroken};  // INTACT / DISCHARGED (disc blown out)
  item.strategy = Strategy::kImage;
  item.p_AI = nominal_centroid;
  item.n_A = c.Normal(0, 0);
  item.cad_parts = {"oxygen_indicator/disc", "oxygen_indicator/frame"};
  item.key_points.push_back({"centre", c.Point(0, 0)});
  for (int k = 0; k < 4; ++k) {
    const double a = 0.5 * M_PI * k;
    item.key_points.push_back(
        {"frame_" + std::to_string(k), c.Point(0.0425 * std::cos(a), 0.0425 * std::sin(a))});
  }
  item.size_m = 0.085;
  ctx.items->push_back(item);
}

// --- Pitot probes (§2.6, §3.6.5, §3.6.6) ----------------------------------------------------------

constexpr double kStrutH = 0.085;                      // tube axis height above the skin
constexpr double kTubeAft = -0.060, kTubeTip = 0.170;  // tube ends along the local forward x
constexpr double kTubeR = 0.009, kTubeTipR = 0.0055, kTubeBoreR = 0.003, kTaperStart = 0.10;
constexpr double kBendX = 0.045;                       // bend/break root: strut top leading edge

double NacaHalf(double s, double t) {
  s = std::clamp(s, 0.0, 1.0);
  return 5.0 * t * (0.2969 * std::sqrt(s) - 0.1260 * s - 0.3516 * s * s + 0.2843 * s * s * s - 0.1036 * s * s * s * s);
}

// Lathe along local x at height kStrutH: stations (x, r) with profile normals (nx, nr).
struct Station {
  double x, r, nx, nr;
};

void AddLathe(TriangleMesh* m, const Eigen::Isometry3d& F, const std::vector<Station>& st, int seg,
              const std::vector<double>* jag = nullptr) {
  const int base = static_cast<int>(m->positions.size());
  const int n = static_cast<int>(st.size());
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < seg; ++j) {
      const double a = 2 * M_PI * j / seg;
      const double ca = std::cos(a), sa = std::sin(a);
      double x = st[k].x;
      if (jag && k == n - 1) x += (*jag)[j];
      const Vector3d p(x, st[k].r * ca, kStrutH + st[k].r * sa);
      const Vector3d nn(st[k].nx, st[k].nr * ca, st[k].nr * sa);
      m->AddVertex(F * p, F.linear() * nn.normalized());
    }
  const size_t first = m->triangles.size();
  for (int k = 0; k + 1 < n; ++k)
    for (int j = 0; j < seg; ++j) {
      const int a = base + k * seg + j, b = base + k * seg + (j + 1) % seg;
      const int c = base + (k + 1) * seg + (j + 1) % seg, d = base + (k + 1) * seg + j;
      if (st[k].r > 1e-9) m->AddTriangle(a, b, c);
      if (st[k + 1].r > 1e-9) m->AddTriangle(a, c, d);
    }
  OrientByNormals(m, first);
}

// The probe mesh (plate, airfoil strut, tube) in state terms: cut = fraction of the tube
// removed from the tip (0 = intact), bend (rad) of the remaining tube about the local normal.
TriangleMesh PitotProbe(const Eigen::Isometry3d& F, double cut, double bend, int tess) {
  TriangleMesh m;
  // Base plate (elliptical doubler), embedded 2 mm in the skin.
  AddExtrudedPolygon(&m, Ellipse(0.055, 0.035, 40 * tess), 0.005,
                     F * Eigen::Translation3d(0.01, 0, -0.002) * Eigen::Isometry3d::Identity());
  // Strut: NACA 0024-like section, chord 60 -> 42 mm, leaning forward.
  {
    const int nu = 20 * tess, nv = 4;
    TriangleMesh s;
    AddGrid(
        &s, nu, nv,
        [&](double u, double v) {
          const double z = -0.001 + v * (kStrutH + 0.001);
          const double c = 0.060 - 0.018 * v;
          const double le = 0.025 + 0.020 * v;
          const double xi = 0.5 * (1 + std::cos(2 * M_PI * u));
          const double half = NacaHalf(xi, 0.24) * c;
          const double y = (u < 0.5 ? 1.0 : -1.0) * half;
          return Vector3d(le - xi * c, y, z);
        },
        true, false, true);  // flip: (df/du x df/dv) points into the section
    // Cap the strut top (normally hidden inside the tube).
    std::vector<Vector2d> top;
    for (int i = 0; i < nu; ++i) {
      const Eigen::Vector3f p = s.positions[nv + i * (nv + 1)];
      top.emplace_back(p.x(), p.y());
    }
    std::reverse(top.begin(), top.end());
    s.Transform(F);
    m.Append(s);
    TriangleMesh cap;
    AddPolygon(&cap, top, F * Eigen::Translation3d(0, 0, kStrutH) * Eigen::Isometry3d::Identity());
    OrientByNormals(&cap);
    m.Append(cap);
  }
  // Tube: rounded aft end, cylinder, taper, tip face and bore (Ø 18 mm, 23 cm long).
  std::vector<Station> st;
  for (int k = 0; k <= 6; ++k) {
    const double th = 0.5 * M_PI * k / 6;
    st.push_back({kTubeAft + kTubeR * (1 - std::cos(th)), kTubeR * std::sin(th), -std::cos(th), std::sin(th)});
  }
  const double slope = (kTubeTipR - kTubeR) / (kTubeTip - kTaperStart);
  auto radius = [&](double x) { return x < kTaperStart ? kTubeR : kTubeR + slope * (x - kTaperStart); };
  const int ncyl = 6 * tess;
  for (int k = 1; k <= ncyl; ++k) {
    const double x = kTubeAft + kTubeR + (kTaperStart - kTubeAft - kTubeR) * k / ncyl;
    st.push_back({x, kTubeR, 0, 1});
  }
  for (int k = 1; k <= 6; ++k) {
    const double x = kTaperStart + (kTubeTip - kTaperStart) * k / 6;
    st.push_back({x, radius(x), -slope, 1});
  }
  const int seg = 20 * tess;
  const double x_cut = kTubeTip - cut * (kTubeTip - kTubeAft);
  const size_t v_tube = m.positions.size();
  if (cut <= 0) {
    AddLathe(&m, F, st, seg);
    std::vector<Station> tip = {{kTubeTip, kTubeTipR, 1, 0}, {kTubeTip, kTubeBoreR, 1, 0}};
    AddLathe(&m, F, tip, seg);
    std::vector<Station> bore = {{kTubeTip, kTubeBoreR, 0, -1}, {kTubeTip - 0.02, kTubeBoreR, 0, -1}};
    AddLathe(&m, F, bore, seg);
    std::vector<Station> bottom = {{kTubeTip - 0.02, kTubeBoreR, 1, 0}, {kTubeTip - 0.02, 0, 1, 0}};
    AddLathe(&m, F, bottom, seg);
  } else if (x_cut > kTubeAft + 0.012) {
    std::vector<Station> kept;
    for (const auto& s : st)
      if (s.x < x_cut - 1e-4) kept.push_back(s);
    kept.push_back({x_cut, radius(x_cut), x_cut < kTaperStart ? 0 : -slope, 1});
    // Jagged fracture: deterministic tooth pattern along the cut ring.
    std::vector<double> jag(seg);
    for (int j = 0; j < seg; ++j) jag[j] = 0.0035 * (((j * 7919 + 13) % 11) / 10.0 - 0.5);
    AddLathe(&m, F, kept, seg, &jag);
    const int ring = static_cast<int>(m.positions.size()) - seg;
    const Vector3d cen = F * Vector3d(x_cut - 0.003, 0, kStrutH);
    const int ci = m.AddVertex(cen, F.linear() * Vector3d(1, 0, 0));
    const size_t first = m.triangles.size();
    // Fracture face: own vertices (creased), facing forward.
    const int fb = static_cast<int>(m.positions.size());
    for (int j = 0; j < seg; ++j) m.AddVertex(m.positions[ring + j].cast<double>(), F.linear() * Vector3d(1, 0, 0));
    for (int j = 0; j < seg; ++j) m.AddTriangle(ci, fb + j, fb + (j + 1) % seg);
    OrientByNormals(&m, first);
  }
  if (bend != 0 && cut < 1.0) {
    // Bend the tube forward of the strut top, ramped over 15 mm (no kink).
    const Vector3d pivot = F * Vector3d(kBendX, 0, kStrutH);
    const Vector3d axis = F.linear().col(2);
    const Vector3d down(0, 0, -1);
    const double sgn = RotationSign(pivot, axis, F * Vector3d(kTubeTip, 0, kStrutH), down);
    for (size_t i = v_tube; i < m.positions.size(); ++i) {
      const Vector3d pl = F.inverse() * m.positions[i].cast<double>();
      const double ramp = std::clamp((pl.x() - kBendX) / 0.015, 0.0, 1.0);
      if (ramp <= 0) continue;
      const Eigen::Matrix3d R = Eigen::AngleAxisd(sgn * bend * ramp, axis).toRotationMatrix();
      m.positions[i] = (pivot + R * (m.positions[i].cast<double>() - pivot)).cast<float>();
      m.normals[i] = (R.cast<float>() * m.normals[i]).normalized();
    }
  }
  return m;
}

void BuildPitot(BuildContext& ctx, const FuselageShape& shape, const std::string& id, double x, double z,
                bool port) {
  const ItemState& st = ctx.StateOf(id);
  const ItemType type = ItemType::kPitotProbe;
  const SkinChart c = SkinChart::AtZ(&shape, x, z + ctx.dz, port);
  const Eigen::Isometry3d F = ProbeFrame(c);
  const int tess = ctx.tess;
  const TriangleMesh nominal = PitotProbe(F, 0.0, 0.0, tess);
  TriangleMesh probe = nominal;
  if (st.name == "broken") probe = PitotProbe(F, st.Si(type, "broken_fraction"), st.Si(type, "bend_deg"), tess);
  TriangleMesh cover, flag;
  if (st.name == "covered") {
    // Red sleeve over the tube head, closed and rounded at the front (§3.6.6).
    const double r = 0.016, x0 = -0.012, x1 = kTubeTip + 0.015;
    std::vector<Vector2d> prof = {{x0, 0.0}, {x0, r}};
    for (int k = 0; k <= 8; ++k) {
      const double a = 0.5 * M_PI * k / 8;
      prof.emplace_back(x1 - r + r * std::sin(a), r * std::cos(a));
    }
    AddRevolution(&cover, prof, 24 * tess, F * Eigen::Translation3d(0, 0, kStrutH) * Eigen::Isometry3d::Identity(),
                  40.0);
    // "Remove before flight" streamer hanging from the sleeve (gravity: -Z_A), slightly wavy.
    const Vector3d top = F * Vector3d(0.0, 0, kStrutH) + Vector3d(0, 0, -r);
    const Vector3d d(0, 0, -1);
    Vector3d w = F.linear().col(0);
    w = (w - w.dot(d) * d).normalized();
    const Vector3d nr = d.cross(w);
    TriangleMesh sheet;
    AddGrid(
        &sheet, 2, 12 * tess,
        [&](double a, double b) {
          const double L = 0.30 * b;
          return Vector3d(top + d * L + w * (0.05 * (a - 0.5)) + nr * (0.006 * std::sin(2 * M_PI * L / 0.15)));
        },
        false, false, false);
    AddDoubleSided(&flag, sheet, 0.0005);
  }
  NewPart(ctx, id + "/probe", "probe_metal", id).mesh = std::move(probe);
  NewPart(ctx, id + "/cover", "cover_red", id).mesh = std::move(cover);
  NewPart(ctx, id + "/flag", "flag_red", id).mesh = std::move(flag);
  CatalogItem item;
  item.id = id;
  item.type = type;
  item.verifications = {Verification::kIntactBroken, Verification::kRemovedInPlace};
  item.strategy = Strategy::kCadImage;
  item.p_AI = nominal.SurfaceCentroid();
  item.n_A = c.Normal(0, 0);
  item.cad_parts = {id + "/probe"};
  item.key_points = {{"base", F * Vector3d(0.01, 0, 0)},
                     {"strut_top", F * Vector3d(0.045, 0, kStrutH)},
                     {"tube_tip", F * Vector3d(kTubeTip, 0, kStrutH)},
                     {"tube_aft", F * Vector3d(kTubeAft, 0, kStrutH)}};
  item.size_m = kTubeTip - kTubeAft;
  ctx.items->push_back(item);
}

void BuildAoa(BuildContext& ctx, const FuselageShape& shape, const std::string& id, bool port) {
  (void)ctx.StateOf(id);  // single nominal state
  const SkinChart c = SkinChart::AtZ(&shape, kAoaX, kAoaZ + ctx.dz, port);
  const Eigen::Isometry3d F = ProbeFrame(c);
  TriangleMesh m;
  AddExtrudedPolygon(&m, Ellipse(0.065, 0.065, 48 * ctx.tess), 0.005,
                     F * Eigen::Translation3d(0, 0, -0.002) * Eigen::Isometry3d::Identity());
  // Swept vane in the (forward, outward) plane, 8 mm thick.
  Eigen::Matrix3d Rv;
  Rv.col(0) = Vector3d(1, 0, 0);
  Rv.col(1) = Vector3d(0, 0, 1);
  Rv.col(2) = Vector3d(0, -1, 0);
  const Eigen::Isometry3d V = F * MakePose(Rv, Vector3d(0, 0.004, 0.002));
  AddExtrudedPolygon(&m, {{0.035, 0.0}, {-0.008, 0.085}, {-0.035, 0.085}, {-0.045, 0.0}}, 0.008, V);
  NewPart(ctx, id + "/probe", "probe_metal", id).mesh = m;
  CatalogItem item;
  item.id = id;
  item.type = ItemType::kAoaProbe;
  item.strategy = Strategy::kImage;
  item.p_AI = m.SurfaceCentroid();
  item.n_A = c.Normal(0, 0);
  item.cad_parts = {id + "/probe"};
  item.key_points = {{"base", F * Vector3d(0, 0, 0)}, {"vane_tip", F * Vector3d(-0.02, 0, 0.087)}};
  item.size_m = 0.13;
  ctx.items->push_back(item);
}

// --- static ports (§3.7.1) --------------------------------------------------------------------

void BuildStaticPort(BuildContext& ctx, const FuselageShape& shape, const std::string& id, double x, double z,
                     bool port, int variant) {
  const ItemState& st = ctx.StateOf(id);
  const SkinChart c = SkinChart::AtZ(&shape, x, z + ctx.dz, port);
  const double up = c.up();
  const int tess = ctx.tess;
  const double seg = 0.004 / tess;
  // Red warning frame decal (raised 0.5 mm against z-fighting): variant 1 small corner radius,
  // variant 2 large corner radius with a double line.
  TriangleMesh frame;
  const Outline outer{Outline::kRoundedRect, kStaticFrame, kStaticFrame, variant == 1 ? 0.035 : 0.09};
  frame.Append(SurfaceAnnulus(c, SampleOutline(outer, seg), SampleOutline(outer.Offset(-kStaticBand), seg, &outer),
                              0.0005));
  if (variant == 2) {
    const Outline o2 = outer.Offset(-0.030), i2 = outer.Offset(-0.038);
    frame.Append(SurfaceAnnulus(c, SampleOutline(o2, seg, &outer), SampleOutline(i2, seg, &outer), 0.0005));
  }
  // Port plate: elongated ellipse of polished stainless with small dark bores, flush-mounted in
  // a 2.5 mm bead of dark sealant (the plate's edge stays visible whatever the light: a real
  // plate reads as a mirror disc in a dark ring, not as the skin's paint).
  const Outline plate_o{Outline::kEllipse, 0.15, 0.07, 0};
  TriangleMesh plate = SurfacePanel(c, SampleOutline(plate_o, seg), 0.0004, 0.0004, 4 * tess, false);
  const Outline bead_o = plate_o.Offset(0.0025);
  TriangleMesh sealant =
      SurfaceAnnulus(c, SampleOutline(bead_o, seg, &plate_o), SampleOutline(plate_o, seg), 0.0002);
  TriangleMesh holes;
  for (int i = -1; i <= 1; ++i)
    for (int k = -1; k <= 1; k += 2) {
      const SkinChart hcx = SubChart(c, 0.03 * i, 0.012 * k);
      holes.Append(SurfacePanel(hcx, SampleOutline(Outline{Outline::kEllipse, 0.005, 0.005, 0}, 0.002), 0.0007,
                                0.0, 1, false));
    }
  const Vector3d nominal_centroid = plate.SurfaceCentroid();
  TriangleMesh cover, cup, flag, streamer_text;
  // "REMOVE BEFORE FLIGHT" in white on the streamer (flag): one small raised block per letter,
  // in a column down the streamer's long axis (the lettering is what a person reads; blocks
  // 60 % of the streamer's width, 6 mm per letter, a gap at each space).
  auto lettering = [&](double u, double b, double w, double h, double lift) {
    const std::string text = "REMOVE BEFORE FLIGHT";
    const double pitch = std::min(0.008, 0.9 * h / text.size());
    double t = 0.5 * pitch * (text.size() - 1);
    for (char ch : text) {
      if (ch != ' ') {
        const SkinChart lc = SubChart(c, u, (b + t) * up);
        streamer_text.Append(SurfacePanel(lc, SampleOutline(Outline{Outline::kRoundedRect, 0.6 * w, 0.7 * pitch, 0.0005}, 0.002),
                                          lift, 0.0, 1, false));
      }
      t -= pitch;
    }
  };
  auto strap = [&](double u, double b, double w, double h, double lift, double thick, TriangleMesh* out) {
    const SkinChart sc = SubChart(c, u, b * up);
    out->Append(SurfacePanel(sc, SampleOutline(Outline{Outline::kRoundedRect, w, h, 0.008}, 0.006 / tess), lift,
                             thick, 4, false));
  };
  if (st.name == "covered_type1") {
    // Rectangular pad over the plate with a strap and flag hanging down: the segmented red
    // region (pad + strap) is concave (§3.7.1.2).
    cover.Append(SurfacePanel(c, SampleOutline(Outline{Outline::kRoundedRect, 0.17, 0.10, 0.015}, 0.005 / tess),
                              0.0130, 0.0125, 4 * tess, false));
    strap(0.04, -0.19, 0.035, 0.28, 0.0016, 0.0012, &cover);
    strap(0.04, -0.41, 0.07, 0.16, 0.0016, 0.0008, &flag);
    lettering(0.04, -0.41, 0.07, 0.16, 0.0026);
  } else if (st.name == "covered_type2") {
    // Round suction cup with a short strap and a square flag.
    std::vector<Vector2d> prof = {{-0.0005, 0.0}, {-0.0005, 0.068}, {0.004, 0.070}, {0.012, 0.064},
                                  {0.022, 0.050}, {0.030, 0.030},   {0.034, 0.012}, {0.035, 0.0}};
    Eigen::Matrix3d R;
    const Eigen::Isometry3d P = c.Pose(0, 0);
    R.col(0) = P.linear().col(2);
    R.col(1) = P.linear().col(0);
    R.col(2) = P.linear().col(1);
    AddRevolution(&cup, prof, 48 * tess, MakePose(R, P.translation()), 50.0);
    strap(0.0, -0.15, 0.03, 0.16, 0.0016, 0.0012, &cup);
    strap(0.0, -0.28, 0.09, 0.10, 0.0016, 0.0008, &flag);
    lettering(0.0, -0.28, 0.09, 0.10, 0.0026);
  }
  NewPart(ctx, id + "/frame", "decal_red", id).mesh = std::move(frame);
  NewPart(ctx, id + "/plate", "metal_polished", id).mesh = std::move(plate);
  NewPart(ctx, id + "/sealant", "sealant_dark", id).mesh = std::move(sealant);
  NewPart(ctx, id + "/holes", "cavity_dark", id).mesh = std::move(holes);
  // The two cover types are different products (thesis Fig. 3.74c, 3.74i), each its own part
  // (parts and materials do not depend on the state): a fabric pad (type 1) and a rubber cup
  // (type 2), neither with the frame's paint.
  NewPart(ctx, id + "/cover", "cover_fabric_orange_red", id).mesh = std::move(cover);
  NewPart(ctx, id + "/cup", "cover_rubber_dark_red", id).mesh = std::move(cup);
  NewPart(ctx, id + "/flag", "flag_red", id).mesh = std::move(flag);
  NewPart(ctx, id + "/flag_text", "paint_white", id).mesh = std::move(streamer_text);
  CatalogItem item;
  item.id = id;
  item.type = ItemType::kStaticPort;
  item.verifications = {Verification::kUncoveredCovered};
  item.strategy = Strategy::kImage;
  item.p_AI = nominal_centroid;
  item.n_A = c.Normal(0, 0);
  item.cad_parts = {id + "/plate", id + "/frame"};
  item.key_points.push_back({"centre", c.Point(0, 0)});
  const double h2 = 0.5 * kStaticFrame;
  const char* names[4] = {"frame_fwd_top", "frame_aft_top", "frame_aft_bottom", "frame_fwd_bottom"};
  const double cu[4] = {-h2, h2, h2, -h2}, cb[4] = {h2, h2, -h2, -h2};
  for (int k = 0; k < 4; ++k) {
    const Vector2d q = RoundedRectRay(outer, cu[k], cb[k] * up);
    item.key_points.push_back({names[k], c.Point(q.x(), q.y())});
  }
  item.size_m = kStaticFrame;
  ctx.items->push_back(item);
}

// --- air inlet vents (§3.6.3) ------------------------------------------------------------------

void BuildVent(BuildContext& ctx, const CutOut& cut, const std::string& id) {
  const ItemState& st = ctx.StateOf(id);
  const ItemType type = ItemType::kAirInletVent;
  const SkinChart& c = cut.chart;
  const int tess = ctx.tess;
  const Outline o{Outline::kEllipse, kVentW, kVentH, 0};
  TriangleMesh flap =
      SurfacePanel(c, SampleOutline(o.Offset(-kVentSeam), 0.006 / tess, &o), 0.0, 0.004, 4 * tess, true);
  const Vector3d nominal_centroid = flap.SurfaceCentroid();
  if (st.name == "open") {
    // Hinged at the forward edge, the aft part swings into the duct.
    const double hu = -0.5 * kVentW + kVentSeam;
    Vector3d eu, ev, n;
    c.Frame(hu, 0, &eu, &ev, &n);
    const Vector3d p0 = c.Point(hu, 0, -0.002);
    const double sgn = RotationSign(p0, ev, c.Point(0, 0), -c.Normal(0, 0));
    RotateAbout(&flap, p0, ev, sgn * st.Si(type, "open_angle_deg"));
  }
  NewPart(ctx, id + "/flap", "paint_white", id).mesh = std::move(flap);
  NewPart(ctx, id + "/cavity", "cavity_dark", id).mesh = CavityMesh(cut, kVentCavityDepth, 4 * tess, 0.0, 0.006);
  CatalogItem item;
  item.id = id;
  item.type = type;
  item.verifications = {Verification::kClosedOpen};
  item.strategy = Strategy::kCadImage;
  item.p_AI = nominal_centroid;
  item.n_A = c.Normal(0, 0);
  item.cad_parts = {id + "/flap"};
  item.key_points = {{"centre", c.Point(0, 0)},
                     {"fwd", c.Point(-0.5 * kVentW, 0)},
                     {"aft", c.Point(0.5 * kVentW, 0)},
                     {"top", c.Point(0, 0.5 * kVentH * c.up())},
                     {"bottom", c.Point(0, -0.5 * kVentH * c.up())}};
  item.size_m = kVentW;
  ctx.items->push_back(item);
}

// --- radome latches (§3.6.2) --------------------------------------------------------------------

void BuildLatch(BuildContext& ctx, const FuselageShape& shape, const std::string& id, bool port) {
  const ItemState& st = ctx.StateOf(id);
  const ItemType type = ItemType::kRadomeLatch;
  const SkinChart c = LatchChart(shape, ctx.p.radome_length, port);
  const int tess = ctx.tess;
  const Outline handle_o{Outline::kRoundedRect, 0.10, 0.035, 0.012};
  const Outline recess_o{Outline::kRoundedRect, 0.116, 0.050, 0.018};
  TriangleMesh handle = SurfacePanel(c, SampleOutline(handle_o, 0.004 / tess), 0.0008, 0.003, 3 * tess, true);
  TriangleMesh recess = SurfacePanel(c, SampleOutline(recess_o, 0.004 / tess), 0.0002, 0.0, 3, false);
  const Vector3d nominal_centroid = handle.SurfaceCentroid();
  if (st.name == "unlatched") {
    // Hinged at its aft end (fuselage side), the forward end comes out of the skin.
    Vector3d eu, ev, n;
    c.Frame(0.05, 0, &eu, &ev, &n);
    const Vector3d p0 = c.Point(0.05, 0, 0.0008);
    const double sgn = RotationSign(p0, ev, c.Point(-0.05, 0), n);
    RotateAbout(&handle, p0, ev, sgn * st.Si(type, "handle_angle_deg"));
  }
  NewPart(ctx, id + "/handle", "metal_bare", id).mesh = std::move(handle);
  NewPart(ctx, id + "/recess", "cavity_dark", id).mesh = std::move(recess);
  CatalogItem item;
  item.id = id;
  item.type = type;
  item.verifications = {Verification::kLatchedUnlatched};
  item.strategy = Strategy::kCadImage;  // via the captain window (§3.6.2.1)
  item.in_cad_prior = false;            // measured by hand in the thesis
  item.p_AI = nominal_centroid;
  item.n_A = c.Normal(0, 0);
  item.cad_parts = {id + "/handle"};
  item.key_points = {{"centre", c.Point(0, 0)}, {"fwd", c.Point(-0.05, 0)}, {"aft", c.Point(0.05, 0)}};
  item.size_m = 0.10;
  ctx.items->push_back(item);
}

}  // namespace

std::vector<CutOut> SkinItemCutOuts(const FuselageShape& shape, const BuildContext& ctx) {
  return {OxygenBayCutOut(shape, ctx), VentCutOut(shape, ctx, true), VentCutOut(shape, ctx, false)};
}

void BuildSkinItems(BuildContext& ctx, const FuselageShape& shape, const std::vector<CutOut>& cuts) {
  BuildLatch(ctx, shape, "radome_latch_left", true);
  BuildLatch(ctx, shape, "radome_latch_right", false);
  BuildPitot(ctx, shape, "pitot_left_fwd", kPitotX[0], kPitotZ[0], true);
  BuildPitot(ctx, shape, "pitot_left_aft", kPitotX[1], kPitotZ[1], true);
  BuildPitot(ctx, shape, "pitot_right_fwd", kPitotX[0], kPitotZ[0], false);
  BuildPitot(ctx, shape, "pitot_right_aft", kPitotX[1], kPitotZ[1], false);
  BuildAoa(ctx, shape, "aoa_left", true);
  BuildAoa(ctx, shape, "aoa_right", false);
  BuildOxygenBay(ctx, cuts.at(0));
  BuildOxygenIndicator(ctx, shape);
  BuildStaticPort(ctx, shape, "static_port_left_fwd", kStaticX[0], kStaticZ[0], true, 1);
  BuildStaticPort(ctx, shape, "static_port_left_aft", kStaticX[1], kStaticZ[1], true, 2);
  BuildStaticPort(ctx, shape, "static_port_right_fwd", kStaticX[0], kStaticZ[0], false, 1);
  BuildStaticPort(ctx, shape, "static_port_right_aft", kStaticX[1], kStaticZ[1], false, 2);
  BuildVent(ctx, cuts.at(1), "air_inlet_vent_left");
  BuildVent(ctx, cuts.at(2), "air_inlet_vent_right");
}

}  // namespace fus
}  // namespace preflight::a320
