#include "assets/mesh_io.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <memory>
#include <set>
#include <utility>

#include "assets/materials.h"
#include "sim/error.h"

namespace preflight {
namespace fs = std::filesystem;

namespace {

struct ExportFormat {
  const char* extension;
  const char* assimp_id;  // Assimp::Exporter format id (see Exporter::GetExportFormatDescription)
};

// .ply and .stl are written binary: exact floats, a quarter of the size of text.
constexpr ExportFormat kExportFormats[] = {
    {".glb", "glb2"}, {".gltf", "gltf2"}, {".obj", "obj"}, {".ply", "plyb"}, {".stl", "stlb"},
};

std::string Lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string JoinStrings(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Unique per process and call: concurrent exports to the same folder never share a temp name.
std::string TempSuffix() {
  static std::atomic<unsigned long> counter{0};
  return std::to_string(static_cast<long>(::getpid())) + "-" + std::to_string(counter++);
}

// An IOSystem that redirects every file opened for writing to a hidden temporary name beside it.
// The exporter still sees (and writes into the files it references, e.g. the OBJ's `mtllib`
// and the glTF buffer uri) the final names; ExportModel renames the temps only on success.
class StagingIOSystem : public Assimp::DefaultIOSystem {
 public:
  using Assimp::DefaultIOSystem::Open;

  Assimp::IOStream* Open(const char* file, const char* mode) override {
    const std::string m = mode ? mode : "rb";
    if (m.find('w') == std::string::npos && m.find('a') == std::string::npos)
      return Assimp::DefaultIOSystem::Open(file, mode);
    const fs::path final_path(file);
    const fs::path tmp = final_path.parent_path() / ("." + final_path.filename().string() + ".tmp-" + TempSuffix());
    errno = 0;
    Assimp::IOStream* stream = Assimp::DefaultIOSystem::Open(tmp.string().c_str(), mode);
    if (!stream) {
      failures_.push_back("cannot write '" + final_path.string() + "': " +
                          (errno ? std::strerror(errno) : "cannot open for writing"));
      return nullptr;
    }
    staged_->emplace_back(tmp, final_path);
    return stream;
  }

  // Owned by ExportModel: the Exporter deletes this object, the record must outlive it.
  std::vector<std::pair<fs::path, fs::path>>* staged_ = nullptr;
  std::vector<std::string> failures_;
};

void RemoveQuietly(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

aiMaterial* MakeMaterial(const std::string& name) {
  const Material* lib = FindMaterial(name);
  const Material& m = lib ? *lib : MaterialLibrary().front();
  auto* mat = new aiMaterial();
  const aiString ai_name(name);
  mat->AddProperty(&ai_name, AI_MATKEY_NAME);
  // Linear albedo (MaterialLibrary is linear RGB, as glTF's baseColorFactor is).
  const aiColor4D colour(m.albedo[0], m.albedo[1], m.albedo[2], 1.0f);
  mat->AddProperty(&colour, 1, AI_MATKEY_COLOR_DIFFUSE);
  mat->AddProperty(&colour, 1, AI_MATKEY_BASE_COLOR);
  const float roughness = m.roughness, metallic = m.metallic;
  mat->AddProperty(&roughness, 1, AI_MATKEY_ROUGHNESS_FACTOR);
  mat->AddProperty(&metallic, 1, AI_MATKEY_METALLIC_FACTOR);
  return mat;
}

// (x, y, z)_A -> (x, z, -y)_file: the inverse of the import's Y-up conversion.
Eigen::Vector3f ToFile(const Eigen::Vector3f& v, UpAxis up) {
  return up == UpAxis::kY ? Eigen::Vector3f(v.x(), v.z(), -v.y()) : v;
}

std::unique_ptr<aiScene> BuildScene(const Model& model, const ExportOptions& options) {
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("preflight_model");

  std::vector<const Part*> parts;
  for (const auto& p : model.parts)
    if (!p.mesh.Empty()) parts.push_back(&p);

  std::vector<std::string> material_names;
  for (const Part* p : parts)
    if (std::find(material_names.begin(), material_names.end(), p->material) == material_names.end())
      material_names.push_back(p->material);
  scene->mNumMaterials = static_cast<unsigned>(material_names.size());
  scene->mMaterials = new aiMaterial*[material_names.size()];
  for (size_t i = 0; i < material_names.size(); ++i) scene->mMaterials[i] = MakeMaterial(material_names[i]);

  scene->mNumMeshes = static_cast<unsigned>(parts.size());
  scene->mMeshes = new aiMesh*[parts.size()];
  std::fill(scene->mMeshes, scene->mMeshes + parts.size(), nullptr);
  std::vector<aiNode*> nodes;
  for (size_t i = 0; i < parts.size(); ++i) {
    const Part& part = *parts[i];
    const TriangleMesh& src = part.mesh;
    TriangleMesh with_normals;
    const TriangleMesh* mesh = &src;
    if (src.normals.size() != src.positions.size()) {
      with_normals = src;
      with_normals.ComputeNormals();
      mesh = &with_normals;
    }
    const int nv = static_cast<int>(mesh->positions.size());
    for (const auto& t : mesh->triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] < 0 || t[k] >= nv)
          throw InputError("cannot export part '" + part.name + "': triangle index " + std::to_string(t[k]) +
                           " out of range (" + std::to_string(nv) + " vertices)");

    auto* m = new aiMesh();
    scene->mMeshes[i] = m;
    m->mName = aiString(part.name);
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    m->mMaterialIndex = static_cast<unsigned>(
        std::find(material_names.begin(), material_names.end(), part.material) - material_names.begin());
    m->mNumVertices = static_cast<unsigned>(nv);
    m->mVertices = new aiVector3D[nv];
    m->mNormals = new aiVector3D[nv];
    for (int v = 0; v < nv; ++v) {
      const Eigen::Vector3f p = ToFile(mesh->positions[v], options.up_axis);
      const Eigen::Vector3f n = ToFile(mesh->normals[v], options.up_axis);
      m->mVertices[v] = aiVector3D(p.x(), p.y(), p.z());
      m->mNormals[v] = aiVector3D(n.x(), n.y(), n.z());
    }
    m->mNumFaces = static_cast<unsigned>(mesh->triangles.size());
    m->mFaces = new aiFace[mesh->triangles.size()];
    for (size_t f = 0; f < mesh->triangles.size(); ++f) {
      aiFace& face = m->mFaces[f];
      face.mNumIndices = 3;
      face.mIndices = new unsigned[3];
      for (int k = 0; k < 3; ++k) face.mIndices[k] = static_cast<unsigned>(mesh->triangles[f][k]);
    }

    auto* node = new aiNode(part.name);
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1]{static_cast<unsigned>(i)};
    nodes.push_back(node);
  }
  if (!nodes.empty()) scene->mRootNode->addChildren(static_cast<unsigned>(nodes.size()), nodes.data());
  return scene;
}

Eigen::Matrix4d ToEigen(const aiMatrix4x4& a) {
  Eigen::Matrix4d m;
  m << a.a1, a.a2, a.a3, a.a4, a.b1, a.b2, a.b3, a.b4, a.c1, a.c2, a.c3, a.c4, a.d1, a.d2, a.d3, a.d4;
  return m;
}

// Normals for a mesh that has none (OBJ without vn, PLY, glTF without NORMAL): angle-weighted
// face normals, smooth across edges flatter than kCreaseDeg, split at sharper ones, so a box stays a box and a cylinder stays
// round. (assimp's aiProcess_GenSmoothNormals is wrong on indexed meshes: a shared vertex
// takes the normal of the last face written, so it is not used.)
constexpr double kCreaseDeg = 45.0;  // same default as AddRevolution's crease

// Angle of triangle f at its corner whose welded vertex is v (angle weighting keeps the normal of
// a vertex independent of how the surface around it is split into triangles).
double CornerAngle(const TriangleMesh& mesh, const std::vector<int>& canonical, int f, int v) {
  const auto& t = mesh.triangles[f];
  int k = 0;
  while (k < 2 && canonical[t[k]] != v) ++k;
  const Eigen::Vector3d p = mesh.positions[t[k]].cast<double>();
  const Eigen::Vector3d a = mesh.positions[t[(k + 1) % 3]].cast<double>() - p;
  const Eigen::Vector3d b = mesh.positions[t[(k + 2) % 3]].cast<double>() - p;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

void GenerateCreasedNormals(TriangleMesh* mesh) {
  const size_t nt = mesh->triangles.size(), nv = mesh->positions.size();
  std::vector<Eigen::Vector3d> face(nt);
  for (size_t f = 0; f < nt; ++f) {
    const auto& t = mesh->triangles[f];
    const Eigen::Vector3d a = mesh->positions[t[0]].cast<double>(), b = mesh->positions[t[1]].cast<double>(),
                          c = mesh->positions[t[2]].cast<double>();
    face[f] = (b - a).cross(c - a).normalized();  // unit (zero for a degenerate triangle)
  }
  // Weld vertices at exactly the same position (formats without normals often repeat them per
  // face, e.g. OBJ): canonical[v] = the lowest index at v's position.
  std::vector<int> order(nv), canonical(nv);
  for (size_t v = 0; v < nv; ++v) order[v] = static_cast<int>(v);
  auto less = [mesh](int a, int b) {
    const Eigen::Vector3f &p = mesh->positions[a], &q = mesh->positions[b];
    if (p.x() != q.x()) return p.x() < q.x();
    if (p.y() != q.y()) return p.y() < q.y();
    if (p.z() != q.z()) return p.z() < q.z();
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  for (size_t i = 0; i < nv; ++i)
    canonical[order[i]] = (i > 0 && mesh->positions[order[i]] == mesh->positions[order[i - 1]])
                              ? canonical[order[i - 1]]
                              : order[i];
  std::vector<std::vector<int>> faces_of(nv);
  for (size_t f = 0; f < nt; ++f)
    for (int k = 0; k < 3; ++k) faces_of[canonical[mesh->triangles[f][k]]].push_back(static_cast<int>(f));
  const double cos_crease = std::cos(kCreaseDeg * M_PI / 180.0);
  TriangleMesh out;
  out.triangles = mesh->triangles;
  // One output vertex per (input vertex, normal); corners whose normals agree share it.
  std::vector<std::vector<std::pair<Eigen::Vector3f, int>>> made(nv);
  for (size_t f = 0; f < nt; ++f) {
    const Eigen::Vector3d& nf = face[f];
    for (int k = 0; k < 3; ++k) {
      const int v = canonical[mesh->triangles[f][k]];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int g : faces_of[v])
        if (face[g].dot(nf) >= cos_crease) sum += CornerAngle(*mesh, canonical, g, v) * face[g];
      const double len = sum.norm();
      const Eigen::Vector3f n = len > 1e-30 ? Eigen::Vector3f((sum / len).cast<float>()) : Eigen::Vector3f::Zero();
      int index = -1;
      for (const auto& [m, i] : made[v])
        if (m == n) index = i;
      if (index < 0) {
        index = static_cast<int>(out.positions.size());
        out.positions.push_back(mesh->positions[v]);
        out.normals.push_back(n);
        made[v].emplace_back(n, index);
      }
      out.triangles[f][k] = index;
    }
  }
  *mesh = std::move(out);
}

class SceneReader {
 public:
  SceneReader(const aiScene& scene, const ImportOptions& options, std::string default_name, ImportReport* report)
      : scene_(scene), default_name_(std::move(default_name)), report_(report) {
    // File -> A: up-axis rotation then unit scale.
    Eigen::Matrix4d up = Eigen::Matrix4d::Identity();
    if (options.up_axis == UpAxis::kY) {
      up.block<3, 3>(0, 0) << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // +90° about X: y_file -> z_A
    }
    Eigen::Matrix4d s = Eigen::Matrix4d::Identity();
    s.block<3, 3>(0, 0) *= options.scale;
    X_A_file_ = s * up;
  }

  void Visit(const aiNode& node, const Eigen::Matrix4d& X_file_parent) {
    const Eigen::Matrix4d X_file_node = X_file_parent * ToEigen(node.mTransformation);
    const std::string node_name(node.mName.C_Str());
    for (unsigned k = 0; k < node.mNumMeshes; ++k) {
      const aiMesh& mesh = *scene_.mMeshes[node.mMeshes[k]];
      const std::string mesh_name(mesh.mName.C_Str());
      std::string name;
      if (node_name.empty()) {
        name = mesh_name.empty() ? default_name_ : mesh_name;
      } else if (node.mNumMeshes == 1) {
        name = node_name;
      } else {
        name = node_name + "/" + (!mesh_name.empty() && mesh_name != node_name ? mesh_name : std::to_string(k));
      }
      AddMesh(mesh, UniqueName(name), X_A_file_ * X_file_node);
    }
    for (unsigned c = 0; c < node.mNumChildren; ++c) Visit(*node.mChildren[c], X_file_node);
  }

  Model TakeModel() { return std::move(model_); }

 private:
  std::string UniqueName(const std::string& base) {
    std::string name = base;
    for (int i = 2; used_.count(name); ++i) name = base + "_" + std::to_string(i);
    used_.insert(name);
    return name;
  }

  void AddMesh(const aiMesh& mesh, const std::string& name, const Eigen::Matrix4d& X) {
    TriangleMesh out;
    const Eigen::Matrix3d L = X.block<3, 3>(0, 0);
    const Eigen::Vector3d t = X.block<3, 1>(0, 3);
    const Eigen::Matrix3d N = L.inverse().transpose();  // normals: inverse transpose
    const bool mirrored = L.determinant() < 0;           // keep CCW-from-outside winding
    out.positions.reserve(mesh.mNumVertices);
    out.normals.reserve(mesh.mNumVertices);
    for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
      const aiVector3D& p = mesh.mVertices[v];
      out.positions.push_back((L * Eigen::Vector3d(p.x, p.y, p.z) + t).cast<float>());
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      if (mesh.mNormals) {
        const aiVector3D& a = mesh.mNormals[v];
        n = N * Eigen::Vector3d(a.x, a.y, a.z);
        const double len = n.norm();
        n = (len > 0 && std::isfinite(len)) ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
      }
      out.normals.push_back(n.cast<float>());
    }
    out.triangles.reserve(mesh.mNumFaces);
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) {
        if (report_) ++report_->dropped_primitives;
        continue;
      }
      const int a = static_cast<int>(face.mIndices[0]), b = static_cast<int>(face.mIndices[1]),
                c = static_cast<int>(face.mIndices[2]);
      if (mirrored)
        out.AddTriangle(a, c, b);
      else
        out.AddTriangle(a, b, c);
    }
    if (out.triangles.empty()) {
      if (report_) ++report_->dropped_meshes;
      return;
    }
    if (!mesh.mNormals) GenerateCreasedNormals(&out);

    std::string material = MaterialLibrary().front().name;
    if (mesh.mMaterialIndex < scene_.mNumMaterials) {
      aiString ai_name;
      if (scene_.mMaterials[mesh.mMaterialIndex]->Get(AI_MATKEY_NAME, ai_name) == AI_SUCCESS) {
        const std::string file_material(ai_name.C_Str());
        if (FindMaterial(file_material))
          material = file_material;
        else if (report_)
          report_->unmapped_materials[name] = file_material;
      }
    }
    Part& part = model_.AddPart(name, material);
    part.mesh = std::move(out);
  }

  const aiScene& scene_;
  std::string default_name_;  // for meshes of unnamed nodes without a name (STL, PLY): the file stem
  ImportReport* report_;
  Eigen::Matrix4d X_A_file_;
  std::set<std::string> used_;
  Model model_;
};

}  // namespace

bool ImportOptions::IsValid(std::string* error) const {
  if (!(std::isfinite(scale) && scale > 0)) {
    if (error) *error = "scale = " + std::to_string(scale) + " is invalid (valid: a finite number > 0)";
    return false;
  }
  return true;
}

std::vector<std::string> ExportExtensions() {
  std::vector<std::string> v;
  for (const auto& f : kExportFormats) v.push_back(f.extension);
  return v;
}

void ExportModel(const Model& model, const fs::path& path, const ExportOptions& options) {
  const std::string ext = Lower(path.extension().string());
  const ExportFormat* format = nullptr;
  for (const auto& f : kExportFormats)
    if (ext == f.extension) format = &f;
  if (!format)
    throw InputError("cannot export '" + path.string() + "': unknown extension '" + path.extension().string() +
                     "' (valid: " + JoinStrings(ExportExtensions()) + ")");
  if (model.TriangleCount() == 0) throw InputError("cannot export '" + path.string() + "': the model has no triangles");

  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw InputError("cannot write '" + path.string() + "': " + ec.message());
  }
  if (fs::is_directory(path, ec)) throw InputError("cannot write '" + path.string() + "': it is a folder");

  const std::unique_ptr<aiScene> scene = BuildScene(model, options);

  std::vector<std::pair<fs::path, fs::path>> staged;  // temp -> final
  std::vector<std::string> failures;
  aiReturn result = aiReturn_FAILURE;
  std::string assimp_error;
  {
    Assimp::Exporter exporter;
    auto* io = new StagingIOSystem();
    io->staged_ = &staged;
    exporter.SetIOHandler(io);  // the exporter owns and deletes it
    try {
      result = exporter.Export(scene.get(), format->assimp_id, path.string(), 0u);
      assimp_error = exporter.GetErrorString();
    } catch (const std::exception& e) {
      result = aiReturn_FAILURE;
      assimp_error = e.what();
    }
    failures = io->failures_;
  }  // every stream is closed here

  auto discard = [&staged]() {
    for (const auto& [tmp, final_path] : staged) RemoveQuietly(tmp);
  };
  if (!failures.empty()) {
    discard();
    throw InputError(failures.front());
  }
  if (result != aiReturn_SUCCESS) {
    discard();
    throw RuntimeFailure("assimp could not export '" + path.string() + "' (" + format->assimp_id +
                         "): " + (assimp_error.empty() ? "unknown error" : assimp_error));
  }
  // Sidecars (.bin, .mtl) first, the main file last: a reader never finds a new main file whose
  // sidecar is missing. A target that is a folder fails before anything is renamed.
  std::stable_partition(staged.begin(), staged.end(),
                        [&path](const auto& s) { return s.second != path; });
  for (const auto& [tmp, final_path] : staged)
    if (fs::is_directory(final_path, ec)) {
      discard();
      throw InputError("cannot write '" + final_path.string() + "': it is a folder");
    }
  for (size_t i = 0; i < staged.size(); ++i) {
    fs::rename(staged[i].first, staged[i].second, ec);
    if (ec) {
      for (size_t j = i; j < staged.size(); ++j) RemoveQuietly(staged[j].first);
      throw InputError("cannot write '" + staged[i].second.string() + "': " + ec.message());
    }
  }
}

Model ImportModel(const fs::path& path, const ImportOptions& options, ImportReport* report) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("cannot import '" + path.string() + "': " + error);
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError("cannot read model '" + path.string() + "': no such file");
  if (fs::is_directory(path, ec)) throw InputError("cannot read model '" + path.string() + "': it is a folder");

  if (report) *report = ImportReport{};
  Assimp::Importer importer;
  unsigned flags = aiProcess_Triangulate | aiProcess_ValidateDataStructure;
  if (options.join_identical_vertices) flags |= aiProcess_JoinIdenticalVertices;
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFile(path.string(), flags);
  } catch (const std::exception& e) {
    throw InputError("cannot read model '" + path.string() + "': " + e.what());
  }
  if (!scene) throw InputError("cannot read model '" + path.string() + "': " + importer.GetErrorString());
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !scene->mRootNode)
    throw InputError("cannot read model '" + path.string() + "': incomplete scene (no meshes or no scene graph)");

  const std::string stem = path.stem().string();
  SceneReader reader(*scene, options, stem.empty() ? "mesh" : stem, report);
  reader.Visit(*scene->mRootNode, Eigen::Matrix4d::Identity());
  Model model = reader.TakeModel();
  if (model.TriangleCount() == 0)
    throw InputError("cannot read model '" + path.string() + "': the scene has no triangles");
  return model;
}

}  // namespace preflight
