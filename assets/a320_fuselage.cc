// The A320 fuselage (SPEC §4): the skin generated on an (x, phi) grid of the analytic
// FuselageShape with real cut-outs (cockpit and cabin windows, passenger doors, overwing exits,
// cargo doors and the item cut-outs of a320_skin_items.cc), the radome with its joint groove,
// the APU exhaust, the structure panels/glass and their cavities. The skin items are built by
// a320_skin_items.cc (BuildSkinItems).
//
// Cut-out scheme: the block of grid cells containing a cut-out (plus a margin) is removed and
// re-filled with a ring triangulation between the block's boundary grid vertices and the rim
// outline (both star-shaped about the centre, zipped by angle). The skin stays watertight
// except for the exact rims; the cavity walls start at exactly the rim points.

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "assets/a320_fuselage_internal.h"
#include "assets/a320_internal.h"
#include "assets/mesh_builder.h"
#include "sim/frames.h"

namespace preflight::a320 {
namespace fus {

// ---------------------------------------------------------------------------------------------
// Shared helpers (declared in a320_fuselage_internal.h)

Outline Outline::Offset(double d) const {
  Outline o = *this;
  o.w = std::max(w + 2 * d, 1e-4);
  o.h = std::max(h + 2 * d, 1e-4);
  if (kind == kRoundedRect) o.r = std::max(r + d, 5e-4);
  return o;
}

namespace {
struct OutlineCounts {
  int nu = 1, nv = 1, na = 0, ne = 0;
};
OutlineCounts CountsOf(const Outline& o, double max_seg) {
  OutlineCounts c;
  if (o.kind == Outline::kEllipse) {
    const double a = 0.5 * o.w, b = 0.5 * o.h;
    const double per = M_PI * (3 * (a + b) - std::sqrt((3 * a + b) * (a + 3 * b)));
    c.ne = std::max(24, static_cast<int>(std::ceil(per / max_seg)));
    c.ne = (c.ne + 3) / 4 * 4;  // symmetric
    return c;
  }
  const double r = std::min(o.r, 0.5 * std::min(o.w, o.h));
  c.nu = std::max(1, static_cast<int>(std::ceil((o.w - 2 * r) / max_seg)));
  c.nv = std::max(1, static_cast<int>(std::ceil((o.h - 2 * r) / max_seg)));
  c.na = std::max(6, static_cast<int>(std::ceil(0.5 * M_PI * r / (0.75 * max_seg))));
  return c;
}
}  // namespace

std::vector<Eigen::Vector2d> SampleOutline(const Outline& o, double max_seg, const Outline* ref) {
  const OutlineCounts c = CountsOf(ref ? *ref : o, max_seg);
  std::vector<Eigen::Vector2d> pts;
  if (o.kind == Outline::kEllipse) {
    for (int i = 0; i < c.ne; ++i) {
      const double t = 2.0 * M_PI * i / c.ne;
      pts.emplace_back(0.5 * o.w * std::cos(t), 0.5 * o.h * std::sin(t));
    }
    return pts;
  }
  const double r = std::min(o.r, 0.5 * std::min(o.w, o.h));
  const double hu = 0.5 * o.w - r, hv = 0.5 * o.h - r;
  auto side = [&](Eigen::Vector2d a, Eigen::Vector2d b, int n) {
    for (int k = 0; k < n; ++k) pts.push_back(a + (b - a) * (static_cast<double>(k) / n));
  };
  auto arc = [&](double cu, double cv, double a0) {
    for (int k = 0; k < c.na; ++k) {
      const double a = a0 + 0.5 * M_PI * k / c.na;
      pts.emplace_back(cu + r * std::cos(a), cv + r * std::sin(a));
    }
  };
  side({0.5 * o.w, -hv}, {0.5 * o.w, hv}, c.nv);
  arc(hu, hv, 0.0);
  side({hu, 0.5 * o.h}, {-hu, 0.5 * o.h}, c.nu);
  arc(-hu, hv, 0.5 * M_PI);
  side({-0.5 * o.w, hv}, {-0.5 * o.w, -hv}, c.nv);
  arc(-hu, -hv, M_PI);
  side({-hu, -0.5 * o.h}, {hu, -0.5 * o.h}, c.nu);
  arc(hu, -hv, 1.5 * M_PI);
  return pts;
}

SkinChart SkinChart::AtZ(const FuselageShape* shape, double x0, double z, bool port) {
  return SkinChart(shape, x0, shape->PhiAtZ(x0, z, port));
}

Eigen::Vector2d SkinChart::Param(double u, double v) const {
  const double x = x0_ + u;
  return Eigen::Vector2d(x, shape_->ArcToPhi(x, phi0_, v));
}

Eigen::Vector3d SkinChart::Point(double u, double v, double lift) const {
  const Eigen::Vector2d q = Param(u, v);
  const FuselageSection s = shape_->Section(q.x());
  Eigen::Vector3d p = FuselageShape::PointOn(s, q.x(), q.y());
  if (lift != 0.0) p += lift * FuselageShape::NormalOn(s, q.y());
  return p;
}

Eigen::Vector3d SkinChart::Normal(double u, double v) const {
  const Eigen::Vector2d q = Param(u, v);
  return shape_->Normal(q.x(), q.y());
}

void SkinChart::Frame(double u, double v, Eigen::Vector3d* eu, Eigen::Vector3d* ev, Eigen::Vector3d* n) const {
  const Eigen::Vector2d q = Param(u, v);
  Eigen::Vector3d px, pp;
  shape_->Tangents(q.x(), q.y(), &px, &pp);
  const Eigen::Vector3d nn = shape_->Normal(q.x(), q.y());
  const Eigen::Vector3d vv = (pp - pp.dot(nn) * nn).normalized();
  if (ev) *ev = vv;
  if (n) *n = nn;
  if (eu) *eu = vv.cross(nn);
}

Eigen::Isometry3d SkinChart::Pose(double u, double v, double lift) const {
  Eigen::Vector3d eu, ev, n;
  Frame(u, v, &eu, &ev, &n);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = eu;
  X.linear().col(1) = ev;
  X.linear().col(2) = n;
  X.translation() = Point(u, v, lift);
  return X;
}

CutOut MakeCutOut(const std::string& name, const SkinChart& chart, const std::vector<Eigen::Vector2d>& rim_uv) {
  CutOut c;
  c.name = name;
  c.chart = chart;
  c.rim_uv = rim_uv;
  for (const auto& q : rim_uv) {
    const Eigen::Vector2d xp = chart.Param(q.x(), q.y());
    const FuselageSection s = chart.shape().Section(xp.x());
    c.rim_xphi.push_back(xp);
    c.rim_p.push_back(FuselageShape::PointOn(s, xp.x(), xp.y()));
    c.rim_n.push_back(FuselageShape::NormalOn(s, xp.y()));
  }
  return c;
}

void OrientByNormals(TriangleMesh* m, size_t first) {
  for (size_t t = first; t < m->triangles.size(); ++t) {
    auto& tri = m->triangles[t];
    const Eigen::Vector3f a = m->positions[tri[0]], b = m->positions[tri[1]], c = m->positions[tri[2]];
    const Eigen::Vector3f fn = (b - a).cross(c - a);
    const Eigen::Vector3f vn = m->normals[tri[0]] + m->normals[tri[1]] + m->normals[tri[2]];
    if (fn.dot(vn) < 0) std::swap(tri[1], tri[2]);
  }
}

void RotateAbout(TriangleMesh* m, const Eigen::Vector3d& p0, const Eigen::Vector3d& axis, double angle,
                 size_t first_vertex) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  const Eigen::Matrix3f Rf = R.cast<float>();
  for (size_t i = first_vertex; i < m->positions.size(); ++i) {
    const Eigen::Vector3d p = m->positions[i].cast<double>();
    m->positions[i] = (p0 + R * (p - p0)).cast<float>();
    m->normals[i] = (Rf * m->normals[i]).normalized();
  }
}

void AddDoubleSided(TriangleMesh* mesh, const TriangleMesh& sheet, double half_thickness) {
  TriangleMesh front = sheet, back = sheet;
  for (size_t i = 0; i < sheet.positions.size(); ++i) {
    front.positions[i] += (half_thickness * sheet.normals[i].cast<double>()).cast<float>();
    back.positions[i] -= (half_thickness * sheet.normals[i].cast<double>()).cast<float>();
  }
  back.Flip();
  mesh->Append(front);
  mesh->Append(back);
}

namespace {
// 2D outward normal of a CCW polygon at vertex i.
Eigen::Vector2d OutwardNormal2(const std::vector<Eigen::Vector2d>& o, size_t i) {
  const size_t n = o.size();
  const Eigen::Vector2d t = o[(i + 1) % n] - o[(i + n - 1) % n];
  return Eigen::Vector2d(t.y(), -t.x()).normalized();
}
}  // namespace

TriangleMesh SurfacePanel(const SkinChart& chart, const std::vector<Eigen::Vector2d>& outline, double lift,
                          double thickness, int rings, bool back) {
  TriangleMesh m;
  const int n = static_cast<int>(outline.size());
  rings = std::max(1, rings);
  auto build_face = [&](TriangleMesh* f, double lft) {
    f->AddVertex(chart.Point(0, 0, lft), chart.Normal(0, 0));
    for (int k = 1; k <= rings; ++k) {
      const double s = static_cast<double>(k) / rings;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d q = s * outline[i];
        const Eigen::Vector2d xp = chart.Param(q.x(), q.y());
        const FuselageSection sec = chart.shape().Section(xp.x());
        const Eigen::Vector3d nn = FuselageShape::NormalOn(sec, xp.y());
        f->AddVertex(FuselageShape::PointOn(sec, xp.x(), xp.y()) + lft * nn, nn);
      }
    }
    auto id = [&](int k, int i) { return 1 + (k - 1) * n + ((i % n + n) % n); };
    for (int i = 0; i < n; ++i) f->AddTriangle(0, id(1, i), id(1, i + 1));
    for (int k = 1; k < rings; ++k)
      for (int i = 0; i < n; ++i) {
        f->AddTriangle(id(k, i), id(k + 1, i), id(k + 1, i + 1));
        f->AddTriangle(id(k, i), id(k + 1, i + 1), id(k, i + 1));
      }
    OrientByNormals(f);
  };
  build_face(&m, lift);
  if (thickness > 0) {
    // Edge wall: outline at lift and lift - thickness, normals outward in the tangent plane.
    TriangleMesh e;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d q = outline[i];
      Eigen::Vector3d eu, ev, nn;
      chart.Frame(q.x(), q.y(), &eu, &ev, &nn);
      const Eigen::Vector2d o2 = OutwardNormal2(outline, i);
      const Eigen::Vector3d wn = (o2.x() * eu + o2.y() * ev).normalized();
      const Eigen::Vector3d p = chart.Point(q.x(), q.y());
      e.AddVertex(p + lift * nn, wn);
      e.AddVertex(p + (lift - thickness) * nn, wn);
    }
    for (int i = 0; i < n; ++i) {
      const int a = 2 * i, b = 2 * ((i + 1) % n);
      e.AddTriangle(a, a + 1, b + 1);
      e.AddTriangle(a, b + 1, b);
    }
    OrientByNormals(&e);
    m.Append(e);
    if (back) {
      TriangleMesh b;
      build_face(&b, lift - thickness);
      b.Flip();
      m.Append(b);
    }
  }
  return m;
}

TriangleMesh SurfaceAnnulus(const SkinChart& chart, const std::vector<Eigen::Vector2d>& outer,
                            const std::vector<Eigen::Vector2d>& inner, double lift) {
  TriangleMesh m;
  const int n = static_cast<int>(outer.size());
  for (int i = 0; i < n; ++i) {
    for (const auto* o : {&outer, &inner}) {
      const Eigen::Vector2d q = (*o)[i];
      const Eigen::Vector2d xp = chart.Param(q.x(), q.y());
      const FuselageSection sec = chart.shape().Section(xp.x());
      const Eigen::Vector3d nn = FuselageShape::NormalOn(sec, xp.y());
      m.AddVertex(FuselageShape::PointOn(sec, xp.x(), xp.y()) + lift * nn, nn);
    }
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * ((i + 1) % n);
    m.AddTriangle(a, b, b + 1);
    m.AddTriangle(a, b + 1, a + 1);
  }
  OrientByNormals(&m);
  return m;
}

TriangleMesh CavityMesh(const CutOut& c, double depth, int rings, double back_inset, double max_seg) {
  TriangleMesh m;
  const int n = static_cast<int>(c.rim_uv.size());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d q = c.rim_uv[i];
    Eigen::Vector3d eu, ev, nn;
    c.chart.Frame(q.x(), q.y(), &eu, &ev, &nn);
    const Eigen::Vector2d o2 = OutwardNormal2(c.rim_uv, i);
    const Eigen::Vector3d wn = -(o2.x() * eu + o2.y() * ev).normalized();  // faces into the hole
    m.AddVertex(c.rim_p[i], wn);
    m.AddVertex(c.rim_p[i] - depth * c.rim_n[i], wn);
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i, b = 2 * ((i + 1) % n);
    m.AddTriangle(a, a + 1, b + 1);
    m.AddTriangle(a, b + 1, b);
  }
  OrientByNormals(&m);
  if (back_inset == 0) {
    m.Append(SurfacePanel(c.chart, c.rim_uv, -depth, 0.0, rings, false));
  } else if (back_inset > 0) {
    std::vector<Eigen::Vector2d> inner;
    for (int i = 0; i < n; ++i) inner.push_back(c.rim_uv[i] - back_inset * OutwardNormal2(c.rim_uv, i));
    m.Append(SurfaceAnnulus(c.chart, c.rim_uv, inner, -depth));
  }
  (void)max_seg;
  return m;
}

// ---------------------------------------------------------------------------------------------
// Structure features: cockpit/cabin windows, doors, exits, cargo doors.

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kBellyPhiLo = 128.0 * kDeg;  // grey belly below z ~ 2.57 m (nominal)
constexpr double kBellyPhiHi = 232.0 * kDeg;
constexpr double kJointHalfWidth = 0.003;     // radome joint groove: 6 mm wide
constexpr double kJointDepth = 0.0015;

bool InBelly(double phi) { return phi > kBellyPhiLo && phi < kBellyPhiHi; }

enum class FeatureKind { kGlass, kPanel };

struct Feature {
  FeatureKind kind;
  std::string part;         // glass or panel part name
  std::string cavity_part;  // reveal/cavity part name (shared)
  std::string material;     // glass_dark / paint
  SkinChart chart;
  Outline outline;
  double max_seg;
  double depth;             // glass recess or cavity depth
  double gap;               // panel seam gap
  double thickness;         // panel edge thickness
};

std::vector<Feature> StructureFeatures(const FuselageShape& shape, const BuildContext& ctx) {
  const A320Params& p = ctx.p;
  const double dz = ctx.dz;
  const double t = ctx.tess;
  std::vector<Feature> f;
  auto chart_z = [&](double x, double z, bool port) { return SkinChart::AtZ(&shape, x, z + dz, port); };
  // Cockpit windows (X 2.5-4.3, Z 4.6-5.4): windshield, captain's/F.O.'s sliding window, rear
  // side window. The captain's sliding window is the dark uniform landmark of §3.6.2.1.
  for (int side = 0; side < 2; ++side) {
    const bool port = side == 0;
    const std::string s = port ? "left" : "right";
    const double sgn = port ? -1.0 : 1.0;
    // Windshield: arc from the top centreline post (5 cm half post) downward.
    {
      const double x0 = 2.80, h = 0.78;
      const double phi0 = shape.ArcToPhi(x0, port ? 2 * M_PI : 0.0, sgn * (0.05 + 0.5 * h));
      f.push_back({FeatureKind::kGlass, "cockpit/windshield_" + s, "cockpit/window_reveals", "glass_dark",
                   SkinChart(&shape, x0, phi0), Outline{Outline::kRoundedRect, 0.62, h, 0.08}, 0.012 / t, 0.008,
                   0, 0});
    }
    f.push_back({FeatureKind::kGlass, "cockpit/side_window_" + s, "cockpit/window_reveals", "glass_dark",
                 chart_z(3.55, 4.88, port), Outline{Outline::kRoundedRect, 0.52, 0.44, 0.06}, 0.012 / t, 0.008, 0,
                 0});
    f.push_back({FeatureKind::kGlass, "cockpit/rear_window_" + s, "cockpit/window_reveals", "glass_dark",
                 chart_z(4.12, 4.90, port), Outline{Outline::kRoundedRect, 0.36, 0.40, 0.06}, 0.012 / t, 0.008, 0,
                 0});
  }
  // Passenger doors (door 1 at X 5.04, 0.81 x 1.85 m, sill ~3.43 m; door 2 at X 30.9).
  const Outline door{Outline::kRoundedRect, p.door1_width, 1.85, 0.16};
  const double door_z = 3.43 + 0.5 * 1.85;
  const double door2_x = p.length - 6.67;
  for (int side = 0; side < 2; ++side) {
    const bool port = side == 0;
    const std::string s = port ? "l" : "r";
    f.push_back({FeatureKind::kPanel, "door_1" + s + "/panel", "doors/cavities", "paint_white",
                 chart_z(p.door1_x, door_z, port), door, 0.03 / t, 0.06, 0.004, 0.02});
    f.push_back({FeatureKind::kPanel, "door_2" + s + "/panel", "doors/cavities", "paint_white",
                 chart_z(door2_x, door_z, port), door, 0.03 / t, 0.06, 0.004, 0.02});
  }
  // Overwing emergency exits (2 a side, 0.51 x 1.01 m) above the wing root.
  const Outline exit{Outline::kRoundedRect, 0.51, 1.01, 0.12};
  const double exit_x[2] = {p.wing_root_le_x + 2.95, p.wing_root_le_x + 3.85};
  for (int side = 0; side < 2; ++side) {
    const bool port = side == 0;
    for (int k = 0; k < 2; ++k)
      f.push_back({FeatureKind::kPanel, std::string("exit_") + (port ? "l" : "r") + std::to_string(k + 1) + "/panel",
                   "doors/cavities", "paint_white", chart_z(exit_x[k], 4.30, port), exit, 0.03 / t, 0.05, 0.004,
                   0.02});
  }
  // Cargo doors, right lower fuselage: fwd X 8.5-10.3, aft X 22.1-23.9.
  const Outline cargo{Outline::kRoundedRect, 1.80, 1.24, 0.12};
  for (int k = 0; k < 2; ++k) {
    const SkinChart c = chart_z(k == 0 ? 9.4 : 23.0, 2.60, false);
    f.push_back({FeatureKind::kPanel, k == 0 ? "cargo_fwd/panel" : "cargo_aft/panel", "doors/cavities",
                 InBelly(c.phi0()) ? "paint_grey_belly" : "paint_white", c, cargo, 0.03 / t, 0.06, 0.004, 0.02});
  }
  // Cabin windows 0.235 x 0.335 m, pitch 0.53 m, centre Z 4.45, from aft of door 1 to
  // ahead of door 2, skipping the overwing exits.
  const Outline win{Outline::kRoundedRect, p.cabin_window_width, p.cabin_window_height, 0.085};
  for (int side = 0; side < 2; ++side) {
    const bool port = side == 0;
    int idx = 0;
    for (double x = 6.40; x < door2_x - 0.75; x += 0.53) {
      if (std::abs(x - exit_x[0]) < 0.60 || std::abs(x - exit_x[1]) < 0.60) continue;
      (void)idx;
      f.push_back({FeatureKind::kGlass, port ? "cabin/windows_left" : "cabin/windows_right", "cabin/window_reveals",
                   "glass_dark", chart_z(x, 4.45, port), win, 0.012 / t, 0.012, 0, 0});
      ++idx;
    }
  }
  return f;
}

std::string FeatureCutOutName(const Feature& ft, size_t i) { return ft.part + "#" + std::to_string(i); }

}  // namespace

std::vector<CutOut> StructureCutOuts(const FuselageShape& shape, const BuildContext& ctx) {
  std::vector<CutOut> out;
  const auto feats = StructureFeatures(shape, ctx);
  for (size_t i = 0; i < feats.size(); ++i)
    out.push_back(MakeCutOut(FeatureCutOutName(feats[i], i), feats[i].chart,
                             SampleOutline(feats[i].outline, feats[i].max_seg)));
  return out;
}

namespace {

// ---------------------------------------------------------------------------------------------
// The skin grid.

// Skin part tags.
enum Tag { kRadome = 0, kJoint = 1, kSkin = 2, kBelly = 3, kNumTags = 4 };

std::vector<double> SkinRows(const FuselageShape& shape, double radome_x, int tess) {
  // Row spacing measured along the meridians (max over top, side, belly): dense on the
  // radome where curvature is high, coarser on the straight constant section.
  auto target = [&](double x) {
    double t;
    if (x < radome_x) t = 0.015 + 0.015 * (x / radome_x);
    else if (x < shape.nose_end_x()) t = 0.035;
    else if (x < shape.tail_start_x()) t = 0.10;  // straight along X: only the cut-outs need rows
    else t = 0.08;
    return t / tess;
  };
  auto meridian = [&](double x0, double x1) {
    double m = 0;
    for (double phi : {0.0, 0.5 * M_PI, M_PI}) m = std::max(m, (shape.Point(x1, phi) - shape.Point(x0, phi)).norm());
    return m;
  };
  std::vector<double> xs{0.0};
  auto march = [&](double x_end) {
    double x = xs.back();
    double dx = 0.5 * target(x);
    while (x < x_end - 1e-9) {
      for (int it = 0; it < 6; ++it) {
        const double m = meridian(x, std::min(x + dx, x_end));
        if (m <= 0) break;
        dx *= std::clamp(target(x + 0.5 * dx) / m, 0.25, 4.0);
      }
      dx = std::max(dx, 1e-4);
      if (x + 1.5 * dx > x_end) {
        // Spread the remainder over one or two rows.
        const double rem = x_end - x;
        if (rem > 1.2 * dx) xs.push_back(x + 0.5 * rem);
        xs.push_back(x_end);
        break;
      }
      x += dx;
      xs.push_back(x);
    }
  };
  march(radome_x - kJointHalfWidth);
  xs.push_back(radome_x);
  xs.push_back(radome_x + kJointHalfWidth);
  march(shape.length());
  return xs;
}

struct SkinPool {
  std::vector<Eigen::Vector3d> p, n;
  int Add(const Eigen::Vector3d& pp, const Eigen::Vector3d& nn) {
    p.push_back(pp);
    n.push_back(nn);
    return static_cast<int>(p.size()) - 1;
  }
};

void BuildSkin(BuildContext& ctx, const FuselageShape& shape, const std::vector<CutOut>& cutouts) {
  const double radome_x = ctx.p.radome_length;
  const std::vector<double> xs = SkinRows(shape, radome_x, ctx.tess);
  const int R = static_cast<int>(xs.size()) - 1;  // rows 1..R (row 0 = tip)
  const int NP = static_cast<int>(std::lround(2 * M_PI * 0.5 * ctx.p.fuselage_width / kCellAround / 8.0)) * 8 * ctx.tess;
  const double dphi = 2 * M_PI / NP;
  SkinPool pool;
  pool.p.reserve(static_cast<size_t>(R) * NP + 20000);
  pool.n.reserve(static_cast<size_t>(R) * NP + 20000);
  pool.Add(shape.Point(0, 0), Eigen::Vector3d(-1, 0, 0));  // tip = 0
  for (int r = 1; r <= R; ++r) {
    const FuselageSection s = shape.Section(xs[r]);
    const bool groove = std::abs(xs[r] - radome_x) < 1e-9;
    for (int j = 0; j < NP; ++j) {
      const double phi = j * dphi;
      const Eigen::Vector3d nn = FuselageShape::NormalOn(s, phi);
      Eigen::Vector3d pp = FuselageShape::PointOn(s, xs[r], phi);
      if (groove) pp -= kJointDepth * nn;
      pool.Add(pp, nn);
    }
  }
  auto vid = [&](int r, int j) { return r == 0 ? 0 : 1 + (r - 1) * NP + ((j % NP) + NP) % NP; };
  auto cell_tag = [&](int r, double phi) {
    if (xs[r + 1] <= radome_x - kJointHalfWidth + 1e-9) return kRadome;
    if (xs[r + 1] <= radome_x + kJointHalfWidth + 1e-9) return kJoint;
    return InBelly(phi) ? kBelly : kSkin;
  };
  std::vector<int> owner(static_cast<size_t>(R) * NP, -1);
  std::vector<Eigen::Vector3i> tris[kNumTags];

  // Cut-out blocks and their ring triangulations.
  for (size_t ci = 0; ci < cutouts.size(); ++ci) {
    const CutOut& c = cutouts[ci];
    double xa = 1e9, xb = -1e9, pa = 1e9, pb = -1e9;
    for (const auto& q : c.rim_xphi) {
      xa = std::min(xa, q.x()), xb = std::max(xb, q.x());
      pa = std::min(pa, q.y()), pb = std::max(pb, q.y());
    }
    const int ia = static_cast<int>(std::upper_bound(xs.begin(), xs.end(), xa) - xs.begin()) - 1;
    const double mx = 0.35 * (xs[std::min(ia + 1, R)] - xs[std::max(ia, 0)]);
    int r0 = static_cast<int>(std::upper_bound(xs.begin(), xs.end(), xa - mx) - xs.begin()) - 1;
    int r1 = static_cast<int>(std::lower_bound(xs.begin(), xs.end(), xb + mx) - xs.begin());
    const int j0 = static_cast<int>(std::floor((pa - 0.35 * dphi) / dphi));
    const int j1 = static_cast<int>(std::ceil((pb + 0.35 * dphi) / dphi));
    if (r0 < 1 || r1 > R || j0 < 0 || j1 > NP)
      throw std::logic_error("fuselage cut-out '" + c.name + "' outside the skin grid");
    for (int r = r0; r < r1; ++r)
      for (int j = j0; j < j1; ++j) {
        int& o = owner[static_cast<size_t>(r) * NP + (j % NP)];
        if (o >= 0) throw std::logic_error("fuselage cut-outs overlap: '" + c.name + "' and '" + cutouts[o].name + "'");
        o = static_cast<int>(ci);
      }
    // Outer loop (CCW in x, phi) with its (x, phi) coordinates.
    std::vector<int> outer;
    std::vector<Eigen::Vector2d> outer_q;
    auto push = [&](int r, int j) {
      outer.push_back(vid(r, j));
      outer_q.emplace_back(xs[r], j * dphi);
    };
    for (int r = r0; r < r1; ++r) push(r, j0);
    for (int j = j0; j < j1; ++j) push(r1, j);
    for (int r = r1; r > r0; --r) push(r, j1);
    for (int j = j1; j > j0; --j) push(r0, j);
    std::vector<int> inner;
    for (size_t i = 0; i < c.rim_p.size(); ++i) inner.push_back(pool.Add(c.rim_p[i], c.rim_n[i]));
    // Zip by angle about the centre in a metric (x, arc) plane.
    const double xc = c.chart.x0(), pc = c.chart.phi0();
    Eigen::Vector3d dpdphi;
    shape.Tangents(xc, pc, nullptr, &dpdphi);
    const double m = dpdphi.norm();
    auto ang = [&](const Eigen::Vector2d& q) { return std::atan2((q.y() - pc) * m, q.x() - xc); };
    auto start_of = [&](const std::vector<Eigen::Vector2d>& qs) {
      size_t best = 0;
      for (size_t i = 1; i < qs.size(); ++i)
        if (ang(qs[i]) < ang(qs[best])) best = i;
      return best;
    };
    const size_t so = start_of(outer_q), si = start_of(c.rim_xphi);
    const size_t M = outer.size(), N = inner.size();
    auto unwrap = [&](double a, double a0) {
      while (a < a0 - 1e-12) a += 2 * M_PI;
      return a;
    };
    const double ao0 = ang(outer_q[so]), ai0 = ang(c.rim_xphi[si]);
    auto ao = [&](size_t k) { return k == M ? ao0 + 2 * M_PI : unwrap(ang(outer_q[(so + k) % M]), ao0); };
    auto ai = [&](size_t k) { return k == N ? ai0 + 2 * M_PI : unwrap(ang(c.rim_xphi[(si + k) % N]), ai0); };
    size_t i = 0, k = 0;
    while (i < M || k < N) {
      const int oi = outer[(so + i) % M], ii = inner[(si + k) % N];
      bool adv_outer;
      if (i == M) adv_outer = false;
      else if (k == N) adv_outer = true;
      else adv_outer = ao(i + 1) < ai(k + 1);
      Eigen::Vector3i tri;
      double cphi = outer_q[(so + i) % M].y() + c.rim_xphi[(si + k) % N].y();
      if (adv_outer) {
        tri = Eigen::Vector3i(oi, outer[(so + i + 1) % M], ii);
        cphi += outer_q[(so + i + 1) % M].y();
        ++i;
      } else {
        tri = Eigen::Vector3i(oi, inner[(si + k + 1) % N], ii);
        cphi += c.rim_xphi[(si + k + 1) % N].y();
        ++k;
      }
      // Tag by the triangle's centroid phi (the belly line may cross a cargo door ring).
      tris[InBelly(cphi / 3.0) ? kBelly : kSkin].push_back(tri);
    }
  }
  // Remaining grid cells.
  for (int j = 0; j < NP; ++j) tris[kRadome].emplace_back(0, vid(1, j), vid(1, j + 1));
  for (int r = 1; r < R; ++r)
    for (int j = 0; j < NP; ++j) {
      if (owner[static_cast<size_t>(r) * NP + j] >= 0) continue;
      const int tag = cell_tag(r, (j + 0.5) * dphi);
      const int a = vid(r, j), b = vid(r + 1, j), c = vid(r + 1, j + 1), d = vid(r, j + 1);
      tris[tag].emplace_back(a, b, c);
      tris[tag].emplace_back(a, c, d);
    }
  // Emit the parts (each with its own compact vertex set).
  const char* names[kNumTags] = {"radome/skin", "radome/joint", "fuselage/skin", "fuselage/belly"};
  const char* mats[kNumTags] = {"radome_paint", "cavity_dark", "paint_white", "paint_grey_belly"};
  std::vector<int> local(pool.p.size(), -1);
  for (int tag = 0; tag < kNumTags; ++tag) {
    Part& part = ctx.model->AddPart(names[tag], mats[tag]);
    std::fill(local.begin(), local.end(), -1);
    part.mesh.triangles.reserve(tris[tag].size());
    part.mesh.positions.reserve(tris[tag].size() / 2 + 1000);
    part.mesh.normals.reserve(tris[tag].size() / 2 + 1000);
    for (const auto& t : tris[tag]) {
      Eigen::Vector3i lt;
      for (int q = 0; q < 3; ++q) {
        int& l = local[t[q]];
        if (l < 0) l = part.mesh.AddVertex(pool.p[t[q]], pool.n[t[q]]);
        lt[q] = l;
      }
      part.mesh.triangles.push_back(lt);
    }
  }
  // APU exhaust: a dark tube into the tail-cone end ring.
  {
    Part& part = ctx.model->AddPart("fuselage/apu_exhaust", "metal_dark");
    TriangleMesh& m = part.mesh;
    const FuselageSection s = shape.Section(shape.length());
    const double depth = 0.35;
    const Eigen::Vector3d axis_end(shape.length(), 0, s.zc);
    for (int j = 0; j < NP; ++j) {
      const Eigen::Vector3d p0 = pool.p[vid(R, j)];
      Eigen::Vector3d radial = p0 - axis_end;
      radial.x() = 0;
      const Eigen::Vector3d nin = -radial.normalized();
      m.AddVertex(p0, nin);
      m.AddVertex(axis_end + Eigen::Vector3d(-depth, 0, 0) + 0.85 * radial, nin);
    }
    for (int j = 0; j < NP; ++j) {
      const int a = 2 * j, b = 2 * ((j + 1) % NP);
      m.AddTriangle(a, a + 1, b + 1);
      m.AddTriangle(a, b + 1, b);
    }
    const int c = m.AddVertex(axis_end + Eigen::Vector3d(-depth, 0, 0), Eigen::Vector3d(1, 0, 0));
    const int base = static_cast<int>(m.positions.size());
    for (int j = 0; j < NP; ++j) m.AddVertex(m.positions[2 * j + 1].cast<double>(), Eigen::Vector3d(1, 0, 0));
    for (int j = 0; j < NP; ++j) m.AddTriangle(c, base + j, base + (j + 1) % NP);
    OrientByNormals(&m);
  }
}

void BuildStructure(BuildContext& ctx, const FuselageShape& shape, const std::vector<CutOut>& cutouts) {
  const auto feats = StructureFeatures(shape, ctx);
  for (size_t i = 0; i < feats.size(); ++i) {
    const Feature& f = feats[i];
    const CutOut& c = cutouts[i];
    Part* part = ctx.model->FindPart(f.part);
    if (!part) part = &ctx.model->AddPart(f.part, f.material);
    Part* cav = ctx.model->FindPart(f.cavity_part);
    if (!cav) cav = &ctx.model->AddPart(f.cavity_part, "cavity_dark");
    const double size = std::max(f.outline.w, f.outline.h);
    const int rings = std::clamp(static_cast<int>(std::ceil(0.5 * size / 0.1)), 2, 10) * ctx.tess;
    if (f.kind == FeatureKind::kGlass) {
      part->mesh.Append(SurfacePanel(c.chart, c.rim_uv, -f.depth, 0.0, rings, false));
      cav->mesh.Append(CavityMesh(c, f.depth, rings, -1.0, f.max_seg));
    } else {
      const Outline shrunk = f.outline.Offset(-f.gap);
      part->mesh.Append(
          SurfacePanel(c.chart, SampleOutline(shrunk, f.max_seg, &f.outline), 0.0, f.thickness, rings, false));
      cav->mesh.Append(CavityMesh(c, f.depth, rings, 0.03, f.max_seg));
    }
  }
}

}  // namespace
}  // namespace fus

void BuildFuselage(BuildContext& ctx) {
  const FuselageShape shape(ctx.p, ctx.dz);
  std::vector<fus::CutOut> structure = fus::StructureCutOuts(shape, ctx);
  std::vector<fus::CutOut> items = fus::SkinItemCutOuts(shape, ctx);
  std::vector<fus::CutOut> all = structure;
  all.insert(all.end(), items.begin(), items.end());
  fus::BuildSkin(ctx, shape, all);
  fus::BuildStructure(ctx, shape, structure);
  fus::BuildSkinItems(ctx, shape, items);
}

}  // namespace preflight::a320
