#include "assets/mesh_builder.h"

#include <cmath>

namespace preflight {

void AddGrid(TriangleMesh* mesh, int nu, int nv, const std::function<Eigen::Vector3d(double, double)>& f,
             bool closed_u, bool closed_v, bool flip) {
  TriangleMesh local;
  const int cols_u = closed_u ? nu : nu + 1;
  const int cols_v = closed_v ? nv : nv + 1;
  for (int i = 0; i < cols_u; ++i)
    for (int j = 0; j < cols_v; ++j)
      local.AddVertex(f(static_cast<double>(i) / nu, static_cast<double>(j) / nv), Eigen::Vector3d::UnitZ());
  auto idx = [&](int i, int j) { return (i % cols_u) * cols_v + (j % cols_v); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int a = idx(i, j), b = idx(i + 1, j), c = idx(i + 1, j + 1), d = idx(i, j + 1);
      if (!flip) {
        local.AddTriangle(a, b, c);
        local.AddTriangle(a, c, d);
      } else {
        local.AddTriangle(a, c, b);
        local.AddTriangle(a, d, c);
      }
    }
  local.ComputeNormals();
  mesh->Append(local);
}

void AddRevolution(TriangleMesh* mesh, const std::vector<Eigen::Vector2d>& profile, int segments,
                   const Eigen::Isometry3d& X, double crease_deg) {
  // Split the profile at creases into smooth runs.
  const double cos_crease = std::cos(crease_deg * M_PI / 180.0);
  std::vector<std::vector<Eigen::Vector2d>> runs(1);
  runs[0].push_back(profile[0]);
  for (size_t k = 1; k < profile.size(); ++k) {
    runs.back().push_back(profile[k]);
    if (k + 1 < profile.size()) {
      const Eigen::Vector2d d0 = (profile[k] - profile[k - 1]).normalized();
      const Eigen::Vector2d d1 = (profile[k + 1] - profile[k]).normalized();
      if (d0.dot(d1) < cos_crease) runs.push_back({profile[k]});
    }
  }
  for (const auto& run : runs) {
    if (run.size() < 2) continue;
    TriangleMesh local;
    const int n = static_cast<int>(run.size());
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < segments; ++j) {
        const double a = 2.0 * M_PI * j / segments;
        local.AddVertex(Eigen::Vector3d(run[i].x(), run[i].y() * std::cos(a), run[i].y() * std::sin(a)),
                        Eigen::Vector3d::UnitX());
      }
    for (int i = 0; i + 1 < n; ++i)
      for (int j = 0; j < segments; ++j) {
        const int a = i * segments + j, b = i * segments + (j + 1) % segments;
        const int c = (i + 1) * segments + (j + 1) % segments, d = (i + 1) * segments + j;
        // Outward for a profile going +x with positive radius.
        if (run[i].y() > 1e-12) local.AddTriangle(a, b, c);
        if (run[i + 1].y() > 1e-12) local.AddTriangle(a, c, d);
      }
    local.ComputeNormals();
    // Axis points: give them the axial normal so caps shade flat.
    for (size_t v = 0; v < local.positions.size(); ++v) {
      if (local.normals[v].squaredNorm() < 0.5) local.normals[v] = Eigen::Vector3f::UnitX();
    }
    mesh->Append(local, X);
  }
}

void AddCylinder(TriangleMesh* mesh, double radius, double length, int segments, const Eigen::Isometry3d& X,
                 bool caps) {
  std::vector<Eigen::Vector2d> prof;
  if (caps) prof.emplace_back(0.0, 0.0);
  prof.emplace_back(0.0, radius);
  prof.emplace_back(length, radius);
  if (caps) prof.emplace_back(length, 0.0);
  AddRevolution(mesh, prof, segments, X, 45.0);
}

void AddBox(TriangleMesh* mesh, const Eigen::Vector3d& h, const Eigen::Isometry3d& X) {
  TriangleMesh local;
  for (int axis = 0; axis < 3; ++axis)
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      int base = static_cast<int>(local.positions.size());
      const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        p[axis] = sign * h[axis];
        p[u] = su[k] * h[u];
        p[v] = sv[k] * h[v];
        local.AddVertex(p, n);
      }
      if (sign > 0) {
        local.AddTriangle(base, base + 1, base + 2);
        local.AddTriangle(base, base + 2, base + 3);
      } else {
        local.AddTriangle(base, base + 2, base + 1);
        local.AddTriangle(base, base + 3, base + 2);
      }
    }
  mesh->Append(local, X);
}

void AddPolygon(TriangleMesh* mesh, const std::vector<Eigen::Vector2d>& outline, const Eigen::Isometry3d& X) {
  TriangleMesh local;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : outline) c += p;
  c /= static_cast<double>(outline.size());
  const int center = local.AddVertex(Eigen::Vector3d(c.x(), c.y(), 0), Eigen::Vector3d::UnitZ());
  for (const auto& p : outline) local.AddVertex(Eigen::Vector3d(p.x(), p.y(), 0), Eigen::Vector3d::UnitZ());
  const int n = static_cast<int>(outline.size());
  for (int i = 0; i < n; ++i) local.AddTriangle(center, 1 + i, 1 + (i + 1) % n);
  mesh->Append(local, X);
}

void AddExtrudedPolygon(TriangleMesh* mesh, const std::vector<Eigen::Vector2d>& outline, double thickness,
                        const Eigen::Isometry3d& X) {
  TriangleMesh local;
  AddPolygon(&local, outline, Eigen::Translation3d(0, 0, thickness) * Eigen::Isometry3d::Identity());
  TriangleMesh bottom;
  AddPolygon(&bottom, outline, Eigen::Isometry3d::Identity());
  bottom.Flip();
  local.Append(bottom);
  const int n = static_cast<int>(outline.size());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d a = outline[i], b = outline[(i + 1) % n];
    const Eigen::Vector2d e = b - a;
    const Eigen::Vector3d nrm = Eigen::Vector3d(e.y(), -e.x(), 0).normalized();
    const int base = static_cast<int>(local.positions.size());
    local.AddVertex(Eigen::Vector3d(a.x(), a.y(), 0), nrm);
    local.AddVertex(Eigen::Vector3d(b.x(), b.y(), 0), nrm);
    local.AddVertex(Eigen::Vector3d(b.x(), b.y(), thickness), nrm);
    local.AddVertex(Eigen::Vector3d(a.x(), a.y(), thickness), nrm);
    local.AddTriangle(base, base + 1, base + 2);
    local.AddTriangle(base, base + 2, base + 3);
  }
  mesh->Append(local, X);
}

std::vector<Eigen::Vector2d> RoundedRect(double w, double h, double r, int per_corner) {
  r = std::min(r, 0.5 * std::min(w, h));
  const double hx = 0.5 * w - r, hy = 0.5 * h - r;
  const double cx[4] = {hx, -hx, -hx, hx}, cy[4] = {hy, hy, -hy, -hy};
  std::vector<Eigen::Vector2d> pts;
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k <= per_corner; ++k) {
      const double a = (c + static_cast<double>(k) / per_corner) * 0.5 * M_PI;
      pts.emplace_back(cx[c] + r * std::cos(a), cy[c] + r * std::sin(a));
    }
  return pts;
}

std::vector<Eigen::Vector2d> Ellipse(double a, double b, int n) {
  std::vector<Eigen::Vector2d> pts;
  for (int i = 0; i < n; ++i) {
    const double t = 2.0 * M_PI * i / n;
    pts.emplace_back(a * std::cos(t), b * std::sin(t));
  }
  return pts;
}

Eigen::Isometry3d FrameFromNormal(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal,
                                  const Eigen::Vector3d& tangent) {
  const Eigen::Vector3d z = normal.normalized();
  Eigen::Vector3d x = tangent - tangent.dot(z) * z;
  if (x.squaredNorm() < 1e-12) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = origin;
  return X;
}

}  // namespace preflight
