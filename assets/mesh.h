#pragma once
/// @file Triangle meshes, named parts and the aircraft model (frame A, metres).

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

namespace preflight {

/// An indexed triangle mesh with per-vertex shading normals. Positions in the frame of the
/// owner (frame A for parts of a Model). Triangles are counter-clockwise seen from outside.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  ///< unit, same size as positions
  std::vector<Eigen::Vector3i> triangles;

  int AddVertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n);
  void AddTriangle(int a, int b, int c) { triangles.emplace_back(a, b, c); }
  /// Appends `other` transformed by X (normals rotated).
  void Append(const TriangleMesh& other, const Eigen::Isometry3d& X = Eigen::Isometry3d::Identity());
  void Transform(const Eigen::Isometry3d& X);
  /// Recomputes vertex normals as area-weighted averages of face normals.
  void ComputeNormals();
  /// Flips triangle orientation and normals.
  void Flip();
  Eigen::AlignedBox3d Bounds() const;
  /// Area-weighted centroid of the surface.
  Eigen::Vector3d SurfaceCentroid() const;
  double SurfaceArea() const;
  size_t TriangleCount() const { return triangles.size(); }
  bool Empty() const { return triangles.empty(); }
};

/// A named piece of the aircraft or environment with one material. Item parts carry the id of
/// the catalog item they belong to; an item may own several parts (door panel, handle, cavity).
struct Part {
  std::string name;      ///< unique in the model, e.g. "fuselage_skin", "oxygen_bay/door"
  std::string material;  ///< a name from MaterialLibrary(), e.g. "paint_white"
  std::string item_id;   ///< catalog item id, or "" for structure
  TriangleMesh mesh;     ///< in frame A
  /// Parameters of the part's procedural shading in the rasterizer (render/raster SkinClass),
  /// in frame A and metres; zero when the class needs none. Tyres (tread and grooves): axle
  /// height z, section half width, crown superellipse centre radius rho_m and height b_up
  /// (TyreCrownRadius), new groove half width, spare.
  std::array<float, 6> shading{};
};

/// A whole model: every part in frame A. Part index + 1 is the part's instance id in
/// ground-truth images (0 = background).
struct Model {
  std::vector<Part> parts;

  /// Part by name, or nullptr.
  const Part* FindPart(const std::string& name) const;
  Part* FindPart(const std::string& name);
  /// Index of a part by name, or -1.
  int PartIndex(const std::string& name) const;
  /// Adds a part; @throws std::logic_error if the name already exists.
  Part& AddPart(const std::string& name, const std::string& material, const std::string& item_id = "");
  /// Every part of an item.
  std::vector<const Part*> PartsOfItem(const std::string& item_id) const;
  Eigen::AlignedBox3d Bounds() const;
  size_t TriangleCount() const;
};

}  // namespace preflight
