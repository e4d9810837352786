#pragma once
/// @file Primitive builders for procedural geometry. Every function appends to a mesh in the
/// frame of `X` (local geometry mapped by X into the mesh frame). Triangles face outward.

#include <Eigen/Geometry>
#include <functional>
#include <vector>

#include "assets/mesh.h"

namespace preflight {

/// A (nu x nv)-cell grid of f(u, v), u, v in [0, 1]. closed_u / closed_v: the last row/column
/// is the first (seamless wrap, smooth normals across). Orientation: (df/du x df/dv) is the
/// outward side; set `flip` to reverse. Normals are area-weighted averages over the grid.
void AddGrid(TriangleMesh* mesh, int nu, int nv, const std::function<Eigen::Vector3d(double, double)>& f,
             bool closed_u, bool closed_v, bool flip = false);

/// Surface of revolution around local +X: profile points (x, r) in order; `segments` around.
/// A profile point with r == 0 closes the surface there. Smooth normals along the profile unless
/// `crease_deg` is exceeded between consecutive profile segments (then vertices are split).
void AddRevolution(TriangleMesh* mesh, const std::vector<Eigen::Vector2d>& profile, int segments,
                   const Eigen::Isometry3d& X, double crease_deg = 45.0);

/// Cylinder of `radius` along local +X from x = 0 to x = length, optional flat caps.
void AddCylinder(TriangleMesh* mesh, double radius, double length, int segments, const Eigen::Isometry3d& X,
                 bool caps = true);

/// Axis-aligned box of half extents centred at local origin, flat-shaded.
void AddBox(TriangleMesh* mesh, const Eigen::Vector3d& half_extents, const Eigen::Isometry3d& X);

/// Flat polygon (local XY plane, CCW seen from +Z, convex or star-shaped around its centroid)
/// extruded from z = 0 to z = thickness, side walls flat-shaded.
void AddExtrudedPolygon(TriangleMesh* mesh, const std::vector<Eigen::Vector2d>& outline, double thickness,
                        const Eigen::Isometry3d& X);

/// Fan-triangulated flat polygon (star-shaped around its centroid) in local XY, facing +Z.
void AddPolygon(TriangleMesh* mesh, const std::vector<Eigen::Vector2d>& outline, const Eigen::Isometry3d& X);

/// A rounded rectangle outline (CCW) of full size w x h with corner radius r, `per_corner`
/// points per corner arc.
std::vector<Eigen::Vector2d> RoundedRect(double w, double h, double r, int per_corner = 8);

/// Ellipse outline (CCW) with semi-axes a (x) and b (y).
std::vector<Eigen::Vector2d> Ellipse(double a, double b, int n = 48);

/// A frame whose +Z is `normal` and +X is `tangent` projected orthogonal to it, at `origin`.
Eigen::Isometry3d FrameFromNormal(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal,
                                  const Eigen::Vector3d& tangent);

}  // namespace preflight
