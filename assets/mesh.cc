#include "assets/mesh.h"

#include <stdexcept>

namespace preflight {

int TriangleMesh::AddVertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n) {
  positions.push_back(p.cast<float>());
  normals.push_back(n.cast<float>());
  return static_cast<int>(positions.size()) - 1;
}

void TriangleMesh::Append(const TriangleMesh& other, const Eigen::Isometry3d& X) {
  const int base = static_cast<int>(positions.size());
  const Eigen::Matrix3f R = X.linear().cast<float>();
  const Eigen::Vector3f t = X.translation().cast<float>();
  positions.reserve(positions.size() + other.positions.size());
  normals.reserve(normals.size() + other.normals.size());
  for (size_t i = 0; i < other.positions.size(); ++i) {
    positions.push_back(R * other.positions[i] + t);
    normals.push_back((R * other.normals[i]).normalized());
  }
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& tri : other.triangles) triangles.push_back(tri + Eigen::Vector3i::Constant(base));
}

void TriangleMesh::Transform(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3f R = X.linear().cast<float>();
  const Eigen::Vector3f t = X.translation().cast<float>();
  for (auto& p : positions) p = R * p + t;
  for (auto& n : normals) n = (R * n).normalized();
}

void TriangleMesh::ComputeNormals() {
  std::vector<Eigen::Vector3d> acc(positions.size(), Eigen::Vector3d::Zero());
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = positions[t[0]].cast<double>(), b = positions[t[1]].cast<double>(),
                          c = positions[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);  // length = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) acc[t[k]] += n;
  }
  normals.resize(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    const double len = acc[i].norm();
    normals[i] = len > 1e-30 ? Eigen::Vector3f((acc[i] / len).cast<float>()) : Eigen::Vector3f::Zero();
  }
}

void TriangleMesh::Flip() {
  for (auto& t : triangles) std::swap(t[1], t[2]);
  for (auto& n : normals) n = -n;
}

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const auto& p : positions) box.extend(p.cast<double>());
  return box;
}

double TriangleMesh::SurfaceArea() const {
  double area = 0;
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = positions[t[0]].cast<double>(), b = positions[t[1]].cast<double>(),
                          c = positions[t[2]].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

Eigen::Vector3d TriangleMesh::SurfaceCentroid() const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double area = 0;
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = positions[t[0]].cast<double>(), b = positions[t[1]].cast<double>(),
                          c = positions[t[2]].cast<double>();
    const double w = 0.5 * (b - a).cross(c - a).norm();
    sum += w * (a + b + c) / 3.0;
    area += w;
  }
  return area > 0 ? Eigen::Vector3d(sum / area) : Bounds().center();
}

const Part* Model::FindPart(const std::string& name) const {
  for (const auto& p : parts)
    if (p.name == name) return &p;
  return nullptr;
}

Part* Model::FindPart(const std::string& name) {
  for (auto& p : parts)
    if (p.name == name) return &p;
  return nullptr;
}

int Model::PartIndex(const std::string& name) const {
  for (size_t i = 0; i < parts.size(); ++i)
    if (parts[i].name == name) return static_cast<int>(i);
  return -1;
}

Part& Model::AddPart(const std::string& name, const std::string& material, const std::string& item_id) {
  if (FindPart(name)) throw std::logic_error("duplicate part name '" + name + "'");
  parts.push_back(Part{name, material, item_id, {}});
  return parts.back();
}

std::vector<const Part*> Model::PartsOfItem(const std::string& item_id) const {
  std::vector<const Part*> out;
  for (const auto& p : parts)
    if (p.item_id == item_id) out.push_back(&p);
  return out;
}

Eigen::AlignedBox3d Model::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const auto& p : parts)
    if (!p.mesh.Empty()) box.extend(p.mesh.Bounds());
  return box;
}

size_t Model::TriangleCount() const {
  size_t n = 0;
  for (const auto& p : parts) n += p.mesh.TriangleCount();
  return n;
}

}  // namespace preflight
