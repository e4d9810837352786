#pragma once
// Analytic test scenes for the render/ray tests (built with assets/mesh_builder.h only).

#include <cmath>

#include "assets/mesh.h"
#include "assets/mesh_builder.h"

namespace preflight::ray_test {

// Square plane of half size h in the XY plane of X, facing +Z of X, n x n cells.
inline void AddPlane(TriangleMesh* mesh, double h, int n, const Eigen::Isometry3d& X) {
  TriangleMesh local;
  AddGrid(&local, n, n, [&](double u, double v) { return Eigen::Vector3d(h * (2 * u - 1), h * (2 * v - 1), 0.0); },
          false, false);
  local.Transform(X);
  mesh->Append(local);
}

// Open cylinder of radius r along +X of X from x = -len/2 to len/2, normals outward.
inline void AddTube(TriangleMesh* mesh, double r, double len, int segments, const Eigen::Isometry3d& X) {
  TriangleMesh local;
  AddGrid(&local, 4, segments,
          [&](double u, double v) {
            const double a = 2 * M_PI * v;
            return Eigen::Vector3d(len * (u - 0.5), r * std::cos(a), r * std::sin(a));
          },
          false, true, /*flip=*/true);  // (d/du x d/dv) points inward here
  local.Transform(X);
  mesh->Append(local);
}

// UV sphere of radius r centred at c (outward normals).
inline void AddSphere(TriangleMesh* mesh, double r, const Eigen::Vector3d& c, int nu = 64, int nv = 32) {
  TriangleMesh local;
  AddGrid(&local, nu, nv,
          [&](double u, double v) {
            const double th = M_PI * v, ph = 2 * M_PI * u;
            return Eigen::Vector3d(c.x() + r * std::sin(th) * std::cos(ph), c.y() + r * std::sin(th) * std::sin(ph),
                                   c.z() - r * std::cos(th));
          },
          true, false);
  mesh->Append(local);
}

// Pose whose +Z is `normal` at `origin` (x along `tangent`).
inline Eigen::Isometry3d Facing(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal,
                                const Eigen::Vector3d& tangent = Eigen::Vector3d::UnitX()) {
  return FrameFromNormal(origin, normal, tangent);
}

}  // namespace preflight::ray_test
