#pragma once
/// @file Fine local skin geometry for the structured-light scanner (SPEC §3, §5; thesis §4.5).
///
/// The aircraft mesh is far too coarse for a 0.3 mm dent, so where the scanner looks the skin is
/// replaced by an analytic displaced surface: a height field z_P(x, y) = base(x, y) + Σ defect
/// displacements over a smooth base surface, expressed in a patch frame P (origin on the base
/// surface, +z_P the outward normal, x_P/y_P tangents). The ray-caster intersects it exactly
/// (Lipschitz-bounded marching, double precision) as Embree user geometry, and reports per hit
/// the defect id, the signed displacement (true depth) and the undisplaced surface point.
///
/// Frames: A aircraft (metres), P patch (metres). Displacements are along z_P (for patches
/// ≤ 0.3 m on radii ≥ 1 m the difference to the local normal is below 5 µm).

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "assets/mesh.h"

namespace preflight {

class FuselageShape;

/// What a skin feature is. Dents, protrusions, scratches and holes are defects; rivet rows and
/// repair patches are the non-defects that fool the thesis method (§4.5.4: false 3D defects on
/// screws and textured areas).
enum class SkinFeatureType { kDent, kProtrusion, kScratch, kHole, kRivetRow, kRepairPatch };

/// Radial profile of a dent, protrusion or round head, as a function of the normalized radius
/// ρ = r / a (a = semi-axis, ρ ≥ 1 outside): Gaussian (σ = a/3, shifted to reach 0 at ρ = 1),
/// spherical cap (sagitta = depth), cosine 0.5(1 + cos πρ).
enum class DefectProfile { kGaussian, kSphericalCap, kCosine };

/// "dent", "protrusion", "scratch", "hole", "rivet_row", "repair_patch".
const char* SkinFeatureTypeName(SkinFeatureType type);
/// "gaussian", "spherical_cap", "cosine".
const char* DefectProfileName(DefectProfile profile);

/// One defect or feature on the skin. Sizes in metres, angles in radians.
struct SkinDefect {
  uint32_t id = 1;  ///< per-point label of the points it covers; must be > 0 (0 = sound skin)
  SkinFeatureType type = SkinFeatureType::kDent;
  DefectProfile profile = DefectProfile::kSphericalCap;
  /// Centre in A. Only its projection on the patch tangent plane matters (x_P, y_P).
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();
  /// Rotation of the feature's local +x (major axis, scratch frame, rivet-row direction) from
  /// x_P about z_P.
  double orientation_rad = 0;
  /// Footprint: dent/protrusion/hole ellipse diameters; repair patch rectangle size (including
  /// the bevel); rivet head diameter (size_x_m). size_y_m = 0 means equal to size_x_m.
  double size_x_m = 0.02;
  double size_y_m = 0;
  /// Magnitude ≥ 0 (sign from the type): dent/scratch/countersunk recess go inward, protrusion,
  /// domed rivet head and repair patch go outward. Holes ignore it.
  double depth_m = 0.5e-3;
  /// Scratch: polyline in the feature's local tangent frame (metres, ≥ 2 points) and groove
  /// width (parabolic cross-section, depth_m at the centre line).
  std::vector<Eigen::Vector2d> polyline_m;
  double width_m = 0.5e-3;
  /// Rivet row: number of heads along local +x starting at the centre, spacing, head shape
  /// (domed = spherical cap of height depth_m; countersunk = cosine recess of depth_m).
  int count = 1;
  double pitch_m = 0.025;
  bool countersunk = false;
  /// Repair patch: bevel width at the rectangle edge (smoothstep from 0 to depth_m).
  double bevel_m = 0.004;

  /// True for dents, protrusions, scratches, holes; false for rivet rows and repair patches.
  bool IsDefect() const;
  /// Checks sizes and ids. @return false and a message naming the field and value when invalid.
  bool IsValid(std::string* error) const;
};

/// A regular grid of base heights z_P(x_i, y_j), x_i = x0 + i·step, y_j = y0 + j·step
/// (nx × ny values, z[j · nx + i]), interpolated by Catmull-Rom bicubics (C1; exact for
/// quadratics). Built by BaseSurface::FromFuselage; immutable, shared between copies.
struct HeightGrid {
  double x0 = 0, y0 = 0, step = 0;
  int nx = 0, ny = 0;
  std::vector<double> z;
  double max_slope = 0;     ///< max |∇z| over the nodes (finite differences)
  /// Height at (x, y) and, if grad is not null, its gradient (x, y clamped to the grid).
  double Eval(double x, double y, Eigen::Vector2d* grad) const;
};

/// The smooth surface under a patch, as a height over the P tangent plane (z_P at (x_P, y_P)).
/// Cylinder: axis parallel to x_P through (0, 0, −R): z = sqrt(R² − y²) − R (convex for R > 0,
/// concave for R < 0). Sphere: z = sqrt(R² − x² − y²) − R. Quadric:
/// z = q0 + qx x + qy y + ½ qxx x² + qxy x y + ½ qyy y² (fitted to a mesh by OverMesh).
/// Height grid: the true analytic skin (FuselageShape) sampled along z_P and interpolated
/// (kHeightGrid, see FromFuselage): the faithful base where the curvature varies (radome).
struct BaseSurface {
  enum class Kind { kPlane, kCylinder, kSphere, kQuadric, kHeightGrid };
  Kind kind = Kind::kPlane;
  double radius_m = 0;  ///< cylinder/sphere signed radius
  double q0 = 0, qx = 0, qy = 0, qxx = 0, qxy = 0, qyy = 0;
  std::shared_ptr<const HeightGrid> grid;  ///< kHeightGrid only

  static BaseSurface Plane() { return {}; }
  static BaseSurface Cylinder(double radius_m) {
    BaseSurface b;
    b.kind = Kind::kCylinder;
    b.radius_m = radius_m;
    return b;
  }
  static BaseSurface Sphere(double radius_m) {
    BaseSurface b;
    b.kind = Kind::kSphere;
    b.radius_m = radius_m;
    return b;
  }
  /// The fuselage skin `shape` as a height field over the P plane of X_AP, sampled every
  /// `step_m` over the footprint |x| ≤ half_x, |y| ≤ half_y plus two cells (the line through
  /// (x, y) along z_P is intersected with the analytic surface by Newton's method on
  /// (x, phi)). Interpolation error ≈ step³ times the third derivative of the height: below
  /// 1 µm at 3 mm, also on the radome.
  /// @throws InputError when the skin is not a single-valued height over the footprint there
  ///         (footprint too large for the curvature, beyond the nose tip or the tail), naming
  ///         the P point.
  static BaseSurface FromFuselage(const FuselageShape& shape, const Eigen::Isometry3d& X_AP, double half_x_m,
                                  double half_y_m, double step_m = 3e-3);
  /// Height z_P of the base at (x, y).
  double Height(double x, double y) const;
  /// Gradient (dz/dx, dz/dy).
  Eigen::Vector2d Gradient(double x, double y) const;
};

/// Result of intersecting a ray with a patch. Everything in A.
struct PatchHit {
  double t = 0;                    ///< distance along the (unit) ray
  Eigen::Vector3d p_A;             ///< point on the displaced surface
  Eigen::Vector3d n_A;             ///< outward unit normal of the displaced surface
  Eigen::Vector3d p_base_A;        ///< undisplaced (base) surface point below p_A along z_P
  double true_depth_m = 0;         ///< displacement along z_P (< 0 dent, > 0 protrusion)
  uint32_t feature_id = 0;         ///< id of the covering feature, 0 = sound skin
};

/// An analytic displaced skin patch over a base surface, footprint |x_P| ≤ half_x, |y_P| ≤ half_y.
class DefectPatch {
 public:
  /// @param X_AP patch frame in A (origin on the base surface, +z outward).
  /// @param base_part index of the Model part this patch replaces (its mesh hits inside the
  ///        footprint and within replace_tolerance_m() of the base are ignored), −1 for none.
  /// @throws InputError when a defect is invalid, the footprint is not positive, or the base
  ///         radius is too small for the footprint (names the value).
  DefectPatch(const Eigen::Isometry3d& X_AP, const BaseSurface& base, double half_x_m, double half_y_m,
              std::vector<SkinDefect> features, int base_part = -1);

  /// A patch over a real mesh: the base is a quadric least-squares fitted to the vertices of
  /// `mesh` within ~1.5× the footprint of p_A (growing until ≥ 12 vertices), P's z is the
  /// fitted normal (oriented like n_hint_A), x_P is `tangent_A` projected.
  /// @throws InputError when too few vertices are near p_A (names the point).
  static DefectPatch OverMesh(const TriangleMesh& mesh, int base_part, const Eigen::Vector3d& p_A,
                              const Eigen::Vector3d& n_hint_A, const Eigen::Vector3d& tangent_A, double half_x_m,
                              double half_y_m, std::vector<SkinDefect> features);

  /// A patch on the analytic fuselage skin (FuselageShape), the most faithful base: P's origin
  /// is the skin point nearest p_A, z_P the skin's outward normal there, x_P `tangent_A`
  /// projected onto the tangent plane; the base is BaseSurface::FromFuselage. `replaced_parts`
  /// are the mesh parts the patch replaces (e.g. radome, fuselage skin and belly; empty means
  /// {base_part}).
  /// @throws InputError as FromFuselage, or when p_A is farther than 0.5 m from the skin.
  static DefectPatch OverFuselage(const FuselageShape& shape, int base_part, const Eigen::Vector3d& p_A,
                                  const Eigen::Vector3d& tangent_A, double half_x_m, double half_y_m,
                                  std::vector<SkinDefect> features, std::vector<int> replaced_parts = {});

  /// Total height z_P(x, y) = base + displacement (P coordinates, metres).
  double Height(double x, double y) const;
  /// Displacement at (x, y) and the id of the feature covering it (0 = none).
  double Displacement(double x, double y, uint32_t* feature_id) const;
  /// True inside a hole (no surface there).
  bool InHole(double x, double y) const;
  /// Outward unit normal of the displaced surface in P.
  Eigen::Vector3d NormalP(double x, double y) const;

  /// Closest intersection of the ray o + t d (d unit, A) with t in (tnear, tfar).
  /// @return false on a miss (including rays through holes).
  bool Intersect(const Eigen::Vector3d& o_A, const Eigen::Vector3d& d_A, double tnear, double tfar,
                 PatchHit* hit) const;
  /// True when p_A lies over the footprint within replace_tolerance_m() of the base surface:
  /// a mesh hit there is the coarse skin this patch replaces.
  bool Replaces(const Eigen::Vector3d& p_A) const;

  /// Axis-aligned bounds in A of the displaced surface (with a small margin).
  Eigen::AlignedBox3d BoundsA() const;

  const Eigen::Isometry3d& X_AP() const { return X_AP_; }
  const BaseSurface& base() const { return base_; }
  const std::vector<SkinDefect>& features() const { return features_; }
  int base_part() const { return base_part_; }
  /// Mesh parts whose hits inside the footprint this patch replaces ({base_part} by default,
  /// empty when base_part is -1).
  const std::vector<int>& replaced_parts() const { return replaced_parts_; }
  /// Sets the replaced parts (the ray-caster checks the indices).
  void set_replaced_parts(std::vector<int> parts) { replaced_parts_ = std::move(parts); }
  double half_x() const { return half_x_; }
  double half_y() const { return half_y_; }
  double replace_tolerance_m() const { return replace_tol_; }
  /// Upper bound of |grad z| over the footprint (used for marching).
  double lipschitz() const { return lipschitz_; }

 private:
  Eigen::Isometry3d X_AP_, X_PA_;
  BaseSurface base_;
  double half_x_, half_y_;
  std::vector<SkinDefect> features_;
  std::vector<Eigen::Vector2d> centre_P_;  // per feature, tangent-plane centre
  std::vector<double> cos_, sin_, reach_, slope_;  // per feature rotation, bounding radius, slope bound
  double base_slope_ = 0;
  int base_part_;
  std::vector<int> replaced_parts_;
  double z_min_ = 0, z_max_ = 0;
  double lipschitz_ = 0;
  double replace_tol_ = 0.01;
};

}  // namespace preflight
