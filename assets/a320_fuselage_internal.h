#pragma once
/// @file Internal helpers shared by a320_fuselage.cc (skin, windows, doors) and
/// a320_skin_items.cc (the inspectable skin items), and by their test. Not for other modules.
///
/// Skin charts: a cut-out or a surface-mounted feature is described in a local parameter plane
/// (u, v) at a centre (x0, phi0) of the FuselageShape: u = x - x0 (metres along +X_A) and v =
/// arc length (metres) along the section curve at x, positive toward increasing phi (downward
/// on the starboard side, upward on the port side; see SkinChart::up()).

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "assets/a320_internal.h"
#include "assets/fuselage_shape.h"
#include "assets/mesh.h"

namespace preflight::a320::fus {

/// A closed outline in a chart's (u, v) plane: a rounded rectangle (w along u, h along v,
/// corner radius r) or an ellipse (w, h full axes).
struct Outline {
  enum Kind { kRoundedRect, kEllipse } kind = kRoundedRect;
  double w = 0, h = 0, r = 0;
  /// The outline grown by d (shrunk for d < 0): same centre, parallel sides.
  Outline Offset(double d) const;
};

/// CCW points of the outline, at most `max_seg` apart. With `ref`, the point counts of `ref`
/// are used so that offsets of one outline correspond vertex by vertex.
std::vector<Eigen::Vector2d> SampleOutline(const Outline& o, double max_seg, const Outline* ref = nullptr);

/// A local chart on the skin around (x0, phi0).
class SkinChart {
 public:
  SkinChart() = default;
  SkinChart(const FuselageShape* shape, double x0, double phi0) : shape_(shape), x0_(x0), phi0_(phi0) {}
  /// Chart at station x0, height z on the given side (port = -Y).
  static SkinChart AtZ(const FuselageShape* shape, double x0, double z, bool port);

  /// (x, phi) of chart point (u, v).
  Eigen::Vector2d Param(double u, double v) const;
  /// Surface point of (u, v), lifted by `lift` metres along the normal.
  Eigen::Vector3d Point(double u, double v, double lift = 0.0) const;
  Eigen::Vector3d Normal(double u, double v) const;
  /// Orthonormal frame at (u, v): e_u (~ +X_A), e_v (direction of +v), n (outward).
  void Frame(double u, double v, Eigen::Vector3d* eu, Eigen::Vector3d* ev, Eigen::Vector3d* n) const;
  /// Pose whose x = e_u, y = e_v, z = n at (u, v) (origin lifted by `lift`).
  Eigen::Isometry3d Pose(double u, double v, double lift = 0.0) const;
  /// +1 if +v points up (port side), -1 if it points down (starboard).
  double up() const { return phi0_ > M_PI ? 1.0 : -1.0; }
  double x0() const { return x0_; }
  double phi0() const { return phi0_; }
  const FuselageShape& shape() const { return *shape_; }

 private:
  const FuselageShape* shape_ = nullptr;
  double x0_ = 0, phi0_ = 0;
};

/// A real hole in the skin: the rim outline in its chart, sampled once; the skin and the
/// cavity both use exactly these rim points.
struct CutOut {
  std::string name;
  SkinChart chart;
  std::vector<Eigen::Vector2d> rim_uv;   ///< CCW in (u, v)
  std::vector<Eigen::Vector2d> rim_xphi; ///< the same points in (x, phi)
  std::vector<Eigen::Vector3d> rim_p;    ///< on the surface, frame A
  std::vector<Eigen::Vector3d> rim_n;    ///< outward normals
};
CutOut MakeCutOut(const std::string& name, const SkinChart& chart, const std::vector<Eigen::Vector2d>& rim_uv);

/// Polar (star) mesh of the region inside `outline` (CCW, star-shaped about (0,0)) mapped on
/// the surface, lifted by `lift`: `rings` scaled copies of the outline. With thickness > 0,
/// adds the edge wall down to lift - thickness and, if `back`, the back face (a closed slab).
TriangleMesh SurfacePanel(const SkinChart& chart, const std::vector<Eigen::Vector2d>& outline, double lift,
                          double thickness, int rings, bool back);
/// A band between two corresponding CCW outlines (outer, inner same count), lifted.
TriangleMesh SurfaceAnnulus(const SkinChart& chart, const std::vector<Eigen::Vector2d>& outer,
                            const std::vector<Eigen::Vector2d>& inner, double lift);
/// Cavity behind a cut-out: walls from the rim down `depth` along the local normals (facing
/// into the hole) and a back face parallel to the skin; `back_inset` > 0 makes the back an
/// annulus of that width (enough behind a closed panel), 0 a full back plate.
TriangleMesh CavityMesh(const CutOut& c, double depth, int rings, double back_inset, double max_seg);

/// Makes every triangle face the side of its vertex normals (swaps winding where needed).
void OrientByNormals(TriangleMesh* mesh, size_t first_triangle = 0);
/// Rotates positions and normals about the line through p0 along unit `axis` by `angle`.
void RotateAbout(TriangleMesh* mesh, const Eigen::Vector3d& p0, const Eigen::Vector3d& axis, double angle,
                 size_t first_vertex = 0);
/// Appends a double-sided thin sheet (each side its own vertices).
void AddDoubleSided(TriangleMesh* mesh, const TriangleMesh& sheet, double half_thickness);

/// The item cut-outs (oxygen bay, air inlet vents) — built by a320_skin_items.cc.
std::vector<CutOut> SkinItemCutOuts(const FuselageShape& shape, const BuildContext& ctx);
/// The structure cut-outs (cockpit and cabin windows, doors, exits, cargo doors).
std::vector<CutOut> StructureCutOuts(const FuselageShape& shape, const BuildContext& ctx);
/// Every skin item part and catalog entry (a320_skin_items.cc). `item_cutouts` are the
/// cut-outs returned by SkinItemCutOuts for the same shape.
void BuildSkinItems(BuildContext& ctx, const FuselageShape& shape, const std::vector<CutOut>& item_cutouts);

/// Target grid sizes of the skin (metres), divided by ctx.tess.
constexpr double kCellAround = 0.052;  ///< circumferential cell size at full section
}  // namespace preflight::a320::fus
