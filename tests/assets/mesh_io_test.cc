// Mesh import/export through assimp and external aircraft (mesh + catalog): round trips per
// format, the shipped example model, and every error path's message.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "assets/catalog.h"
#include "assets/external_model.h"
#include "assets/materials.h"
#include "assets/mesh_builder.h"
#include "assets/mesh_io.h"
#include "sim/error.h"
#include "sim/files.h"

namespace preflight {
namespace {
namespace fs = std::filesystem;

// Positions are float in the Model and in every format (text formats are written with 9
// significant digits), so bounds survive exactly up to float rounding of a ~20 m coordinate.
constexpr double kBoundsTolerance = 1e-5;
// Materials go through float (albedo is float in the library too).
constexpr double kColourTolerance = 1e-6;

const fs::path kExamples = fs::path(PREFLIGHT_SOURCE_DIR) / "assets" / "examples";

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("unexpected exception type: ") + e.what();
  }
  return "";
}

// A fresh, empty folder per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (auto& c : name)
      if (c == '/') c = '_';
    path_ = fs::temp_directory_path() / ("preflight_mesh_io_" + std::to_string(::getpid()) + "_" + name);
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::set<std::string> Listing() const {
    std::set<std::string> out;
    for (const auto& e : fs::directory_iterator(path_)) out.insert(e.path().filename().string());
    return out;
  }

 private:
  fs::path path_;
};

Eigen::Isometry3d At(double x, double y, double z) { return Eigen::Isometry3d(Eigen::Translation3d(x, y, z)); }

// A small aircraft-like model from the primitive builders (BuildA320 is not available yet).
Model TestModel() {
  Model m;
  AddCylinder(&m.AddPart("fuselage_skin", "paint_white").mesh, 2.0, 20.0, 32, At(2, 0, 4));
  AddRevolution(&m.AddPart("radome", "radome_paint").mesh, {{0.0, 0.0}, {0.6, 1.3}, {2.0, 2.0}}, 32, At(0, 0, 4));
  AddBox(&m.AddPart("fin/box", "paint_livery_blue").mesh, {1.5, 0.1, 2.0}, At(19, 0, 8));
  Eigen::Isometry3d X_probe = At(3, -2.0, 4.5);
  X_probe.linear() = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();  // along -Y
  AddCylinder(&m.AddPart("pitot_left/probe", "probe_metal", "pitot_left").mesh, 0.02, 0.23, 12, X_probe);
  return m;
}

void ExpectBoxNear(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b, double tol) {
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(a.min()[k], b.min()[k], tol) << "min[" << k << "]";
    EXPECT_NEAR(a.max()[k], b.max()[k], tol) << "max[" << k << "]";
  }
}

std::vector<std::string> PartNames(const Model& m) {
  std::vector<std::string> v;
  for (const auto& p : m.parts) v.push_back(p.name);
  return v;
}

// Fraction of triangles whose vertex normals agree with the face orientation (winding kept).
double FractionConsistentlyWound(const TriangleMesh& mesh) {
  size_t ok = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.positions[t[0]], b = mesh.positions[t[1]], c = mesh.positions[t[2]];
    const Eigen::Vector3f face = (b - a).cross(c - a);
    const Eigen::Vector3f avg = mesh.normals[t[0]] + mesh.normals[t[1]] + mesh.normals[t[2]];
    ok += face.dot(avg) > 0;
  }
  return mesh.triangles.empty() ? 0.0 : double(ok) / double(mesh.triangles.size());
}

std::string ReadAll(const fs::path& p) { return ReadFile(p); }

// ---------------------------------------------------------------------------------------------
// Round trips

struct FormatCase {
  std::string extension;
  bool keeps_names;      // glTF, OBJ: one named mesh per part
  bool keeps_materials;  // glTF, OBJ: material names
};

class MeshIoRoundTrip : public ::testing::TestWithParam<FormatCase> {};

TEST_P(MeshIoRoundTrip, KeepsTrianglesBoundsAndNames) {
  const FormatCase fc = GetParam();
  TempDir dir;
  const Model model = TestModel();
  const fs::path file = dir.path() / ("model" + fc.extension);
  ExportModel(model, file);
  ImportReport report;
  const Model back = ImportModel(file, {}, &report);

  EXPECT_EQ(back.TriangleCount(), model.TriangleCount());
  ExpectBoxNear(back.Bounds(), model.Bounds(), kBoundsTolerance);
  if (fc.keeps_names) {
    EXPECT_EQ(PartNames(back), PartNames(model));
    for (const auto& p : model.parts) {
      const Part* q = back.FindPart(p.name);
      ASSERT_NE(q, nullptr) << p.name;
      EXPECT_EQ(q->mesh.TriangleCount(), p.mesh.TriangleCount()) << p.name;
      ExpectBoxNear(q->mesh.Bounds(), p.mesh.Bounds(), kBoundsTolerance);
      EXPECT_TRUE(q->item_id.empty()) << "item ids are the catalog's business, not the file's";
    }
  } else {
    ASSERT_EQ(back.parts.size(), 1u);
    EXPECT_EQ(back.parts[0].name, "model");  // the file stem
  }
  if (fc.keeps_materials) {
    for (const auto& p : model.parts) EXPECT_EQ(back.FindPart(p.name)->material, p.material) << p.name;
    EXPECT_TRUE(report.unmapped_materials.empty());
  }
  for (const auto& p : back.parts) {
    ASSERT_EQ(p.mesh.normals.size(), p.mesh.positions.size());
    EXPECT_EQ(FractionConsistentlyWound(p.mesh), 1.0) << p.name << ": winding or normals flipped";
  }
}

TEST_P(MeshIoRoundTrip, ExportIsDeterministicAndLeavesNoTempFiles) {
  const FormatCase fc = GetParam();
  TempDir dir;
  const Model model = TestModel();
  ExportModel(model, dir.path() / ("a" + fc.extension));
  ExportModel(model, dir.path() / ("b" + fc.extension));
  std::set<std::string> expected = {"a" + fc.extension, "b" + fc.extension};
  if (fc.extension == ".obj") expected.insert({"a.mtl", "b.mtl"});
  if (fc.extension == ".gltf") expected.insert({"a.bin", "b.bin"});
  EXPECT_EQ(dir.Listing(), expected);
  std::string a = ReadAll(dir.path() / ("a" + fc.extension)), b = ReadAll(dir.path() / ("b" + fc.extension));
  // Text formats name their sidecar after the file: normalize that one reference.
  if (fc.extension == ".obj" || fc.extension == ".gltf") {
    const std::string side = fc.extension == ".obj" ? ".mtl" : ".bin";
    const auto pos = b.find("b" + side);
    ASSERT_NE(pos, std::string::npos);
    b.replace(pos, 1, "a");
  }
  EXPECT_TRUE(a == b) << "two exports of the same model differ";
}

INSTANTIATE_TEST_SUITE_P(Formats, MeshIoRoundTrip,
                         ::testing::Values(FormatCase{".glb", true, true}, FormatCase{".gltf", true, true},
                                           FormatCase{".obj", true, true}, FormatCase{".ply", false, false},
                                           FormatCase{".stl", false, false}),
                         [](const auto& info) { return info.param.extension.substr(1); });

TEST(MeshIo, GltfCarriesLibraryAlbedoAndNodeNames) {
  TempDir dir;
  ExportModel(TestModel(), dir.path() / "m.gltf");
  const auto j = nlohmann::json::parse(ReadAll(dir.path() / "m.gltf"));
  std::set<std::string> node_names;
  for (const auto& n : j.at("nodes")) node_names.insert(n.at("name").get<std::string>());
  EXPECT_TRUE(node_names.count("pitot_left/probe"));
  bool found = false;
  for (const auto& mat : j.at("materials")) {
    if (mat.at("name") != "paint_livery_blue") continue;
    found = true;
    const auto& c = mat.at("pbrMetallicRoughness").at("baseColorFactor");
    const Material* lib = FindMaterial("paint_livery_blue");
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k].get<double>(), lib->albedo[k], kColourTolerance);
    EXPECT_NEAR(mat.at("pbrMetallicRoughness").at("roughnessFactor").get<double>(), lib->roughness, kColourTolerance);
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(j.at("buffers").at(0).at("uri"), "m.bin");  // the final name, not the temp name
}

TEST(MeshIo, ObjWritesMaterialLibrary) {
  TempDir dir;
  ExportModel(TestModel(), dir.path() / "m.obj");
  EXPECT_NE(ReadAll(dir.path() / "m.obj").find("mtllib m.mtl"), std::string::npos);
  const std::string mtl = ReadAll(dir.path() / "m.mtl");
  EXPECT_NE(mtl.find("newmtl probe_metal"), std::string::npos);
  EXPECT_NE(mtl.find("Kd 0.5"), std::string::npos);  // probe_metal albedo 0.50 0.50 0.52
}

TEST(MeshIo, UpAxisConversionRoundTripsAndRotates) {
  TempDir dir;
  const Model model = TestModel();
  ExportOptions y_up;
  y_up.up_axis = UpAxis::kY;
  ExportModel(model, dir.path() / "y_up.glb", y_up);
  // Read as Z-up, the file's coordinates are (x, z, -y)_A.
  const Eigen::AlignedBox3d raw = ImportModel(dir.path() / "y_up.glb").Bounds();
  const Eigen::AlignedBox3d a = model.Bounds();
  EXPECT_NEAR(raw.max().y(), a.max().z(), kBoundsTolerance);
  EXPECT_NEAR(raw.min().z(), -a.max().y(), kBoundsTolerance);
  ImportOptions from_y;
  from_y.up_axis = UpAxis::kY;
  const Model back = ImportModel(dir.path() / "y_up.glb", from_y);
  ExpectBoxNear(back.Bounds(), a, kBoundsTolerance);
  for (const auto& p : back.parts) EXPECT_EQ(FractionConsistentlyWound(p.mesh), 1.0) << p.name;
}

TEST(MeshIo, ScaleConvertsMillimetres) {
  TempDir dir;
  Model mm = TestModel();
  const Eigen::AlignedBox3d a = mm.Bounds();
  for (auto& p : mm.parts)
    for (auto& v : p.mesh.positions) v *= 1000.0f;  // a CAD in millimetres
  ExportModel(mm, dir.path() / "mm.stl");
  ImportOptions opt;
  opt.scale = 0.001;
  // 1000x larger floats carry 1000x larger absolute rounding before the scale is applied.
  ExpectBoxNear(ImportModel(dir.path() / "mm.stl", opt).Bounds(), a, kBoundsTolerance);
}

TEST(MeshIo, NodeTransformsAreApplied) {
  // A hand-written glTF: one triangle in a node translated by (10, 0, 0) and scaled by 2.
  TempDir dir;
  const fs::path file = dir.path() / "node.gltf";
  // Buffer: 3 float3 positions (0,0,0) (1,0,0) (0,1,0) and 3 uint16 indices (+2 bytes pad).
  const std::string b64 = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=";
  std::ofstream(file) << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
    "nodes":[{"name":"moved","mesh":0,"translation":[10,0,0],"scale":[2,2,2]}],
    "meshes":[{"name":"tri","primitives":[{"attributes":{"POSITION":0},"indices":1}]}],
    "buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" +
                            b64 + R"("}],
    "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
                 {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
  const Model m = ImportModel(file);
  ASSERT_EQ(m.parts.size(), 1u);
  EXPECT_EQ(m.parts[0].name, "moved");
  EXPECT_EQ(m.TriangleCount(), 1u);
  ExpectBoxNear(m.Bounds(), Eigen::AlignedBox3d(Eigen::Vector3d(10, 0, 0), Eigen::Vector3d(12, 2, 0)),
                kBoundsTolerance);
  // No normals in the file: generated, and facing +Z for the CCW triangle.
  EXPECT_NEAR(m.parts[0].mesh.normals[0].z(), 1.0, 1e-6);
}

TEST(MeshIo, GeneratedNormalsAreSmoothOnCurvesAndSplitAtCreases) {
  // An OBJ without normals that repeats every vertex per face (as many exporters do): a 32-sided
  // tube (22.5° between faces: smooth) and a cube (90°: creased).
  TempDir dir;
  TriangleMesh tube, cube;
  AddCylinder(&tube, 1.0, 2.0, 32, Eigen::Isometry3d::Identity(), false);
  AddBox(&cube, {0.5, 0.5, 0.5}, At(5, 0, 0));
  std::ostringstream obj;
  obj.precision(9);
  int next = 1;
  for (const auto* m : {&tube, &cube}) {
    obj << "o " << (m == &tube ? "tube" : "cube") << "\n";
    for (const auto& t : m->triangles) {
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3f& p = m->positions[t[k]];
        obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
      }
      obj << "f " << next << " " << next + 1 << " " << next + 2 << "\n";
      next += 3;
    }
  }
  WriteFileAtomic(dir.path() / "no_normals.obj", obj.str());
  const Model m = ImportModel(dir.path() / "no_normals.obj");
  const TriangleMesh& t = m.FindPart("tube")->mesh;
  EXPECT_EQ(t.positions.size(), 2u * 32u);  // welded: one vertex per ring position
  for (size_t i = 0; i < t.positions.size(); ++i) {
    const Eigen::Vector3f radial = Eigen::Vector3f(0, t.positions[i].y(), t.positions[i].z()).normalized();
    // By symmetry the area-weighted average at a ring vertex is exactly radial (float rounding).
    EXPECT_NEAR((t.normals[i] - radial).norm(), 0.0, 1e-5) << i;
  }
  const TriangleMesh& c = m.FindPart("cube")->mesh;
  EXPECT_EQ(c.positions.size(), 8u * 3u);  // each corner split into 3 flat-shaded vertices
  for (const auto& n : c.normals) EXPECT_NEAR(n.cwiseAbs().maxCoeff(), 1.0, 1e-6);
  EXPECT_EQ(FractionConsistentlyWound(c), 1.0);
}

// ---------------------------------------------------------------------------------------------
// The shipped example model

const Eigen::AlignedBox3d kExampleBounds(Eigen::Vector3d(0, -1.3, 1), Eigen::Vector3d(10, 1, 3));

TEST(ExampleModel, ObjImportsPartsMaterialsAndFlatNormals) {
  ImportReport report;
  const Model m = ImportModel(kExamples / "box_fuselage.obj", {}, &report);
  EXPECT_EQ(PartNames(m), (std::vector<std::string>{"fuselage", "probe_left", "probe_left/base"}));
  EXPECT_EQ(m.TriangleCount(), 36u);  // 3 boxes x 6 quads x 2
  ExpectBoxNear(m.Bounds(), kExampleBounds, kBoundsTolerance);
  EXPECT_EQ(m.FindPart("probe_left")->material, "probe_metal");
  EXPECT_EQ(m.FindPart("probe_left/base")->material, "paint_white");
  EXPECT_EQ(report.unmapped_materials, (std::map<std::string, std::string>{{"probe_left/base", "chrome_custom"}}));
  for (const auto& p : m.parts) {
    EXPECT_EQ(FractionConsistentlyWound(p.mesh), 1.0) << p.name;
    for (const auto& n : p.mesh.normals) EXPECT_NEAR(n.cwiseAbs().maxCoeff(), 1.0, 1e-6);  // axis-aligned vn
  }
}

TEST(ExampleModel, PlyImportsAsOneSurface) {
  const Model m = ImportModel(kExamples / "box_fuselage.ply");
  ASSERT_EQ(m.parts.size(), 1u);
  EXPECT_EQ(m.parts[0].name, "box_fuselage");
  EXPECT_EQ(m.TriangleCount(), 36u);
  ExpectBoxNear(m.Bounds(), kExampleBounds, kBoundsTolerance);
  EXPECT_EQ(FractionConsistentlyWound(m.parts[0].mesh), 1.0);
  // No normals in the file: generated with a crease, so every box corner splits into 3 flat ones.
  EXPECT_EQ(m.parts[0].mesh.positions.size(), 3u * 8u * 3u);
  for (const auto& n : m.parts[0].mesh.normals) EXPECT_NEAR(n.cwiseAbs().maxCoeff(), 1.0, 1e-6);
}

TEST(ExampleModel, CatalogIsInCatalogToJsonFormat) {
  const std::string text = ReadAll(kExamples / "box_catalog.json");
  EXPECT_EQ(CatalogToJson(CatalogFromJson(text, "box_catalog.json")), text);
}

// ---------------------------------------------------------------------------------------------
// External aircraft

TEST(ExternalAircraft, LoadsExampleAndSetsItemIds) {
  const Aircraft a = LoadExternalAircraft(kExamples / "box_fuselage.obj", kExamples / "box_catalog.json");
  EXPECT_EQ(a.catalog.model_name, "box-fuselage-example");
  EXPECT_EQ(a.model.FindPart("fuselage")->item_id, "");
  EXPECT_EQ(a.model.FindPart("probe_left")->item_id, "probe_left");
  EXPECT_EQ(a.model.FindPart("probe_left/base")->item_id, "probe_left");  // "<item_id>/..." rule
  ASSERT_EQ(a.states.size(), 1u);
  EXPECT_EQ(a.states.at("probe_left"), NominalState(ItemType::kPitotProbe));
  EXPECT_EQ(a.model.PartsOfItem("probe_left").size(), 2u);
}

TEST(ExternalAircraft, CadPartsClaimUnnamedPartsAndLongestIdWins) {
  Model m;
  AddBox(&m.AddPart("Pitot_L_CAD", "probe_metal").mesh, {0.1, 0.1, 0.1}, At(0, 0, 0));
  AddBox(&m.AddPart("door/handle/knob", "metal_bare").mesh, {0.1, 0.1, 0.1}, At(0, 0, 0));
  Catalog c;
  CatalogItem pitot, door, handle;
  pitot.id = "pitot";
  pitot.cad_parts = {"Pitot_L_CAD"};
  door.id = "door";
  handle.id = "door/handle";
  c.items = {pitot, door, handle};
  AssignItemIds(&m, c);
  EXPECT_EQ(m.FindPart("Pitot_L_CAD")->item_id, "pitot");
  EXPECT_EQ(m.FindPart("door/handle/knob")->item_id, "door/handle");
}

// Writes a modified copy of the example catalog (JSON edited by `edit`) and returns its path.
fs::path EditedCatalog(const TempDir& dir, const std::function<void(nlohmann::ordered_json&)>& edit) {
  auto j = nlohmann::ordered_json::parse(ReadAll(kExamples / "box_catalog.json"));
  edit(j);
  const fs::path p = dir.path() / "catalog.json";
  WriteFileAtomic(p, j.dump(2));
  return p;
}

TEST(ExternalAircraft, UnknownCadPartNamesItemIndexAndValidParts) {
  TempDir dir;
  const fs::path cat = EditedCatalog(dir, [](auto& j) {
    auto item = j["items"][0];
    for (const char* id : {"probe_b", "probe_c"}) {
      item["id"] = id;
      item["checkpoints"] = nlohmann::ordered_json::array();
      j["items"].push_back(item);
    }
    j["items"][2]["cad_parts"] = {"x"};
  });
  EXPECT_EQ(ErrorOf([&] { LoadExternalAircraft(kExamples / "box_fuselage.obj", cat); }),
            cat.string() + ": items[2].cad_parts: unknown part 'x' (valid: fuselage, probe_left, probe_left/base)");
}

TEST(ExternalAircraft, UnknownKeyInCatalog) {
  TempDir dir;
  const fs::path cat = EditedCatalog(dir, [](auto& j) { j["items"][0]["colour"] = "red"; });
  const std::string e = ErrorOf([&] { LoadExternalAircraft(kExamples / "box_fuselage.obj", cat); });
  EXPECT_EQ(e.rfind(cat.string() + ": unknown key 'items[0].colour' (valid: id, type,", 0), 0u) << e;
}

TEST(ExternalAircraft, ItemOutsideTheModelNamesItemAndValue) {
  TempDir dir;
  // A catalog written in millimetres: 1000x too far.
  const fs::path cat = EditedCatalog(dir, [](auto& j) { j["items"][0]["p_AI"] = {2000.0, -1160.0, 2450.0}; });
  EXPECT_EQ(ErrorOf([&] { LoadExternalAircraft(kExamples / "box_fuselage.obj", cat); }),
            cat.string() +
                ": items[0].p_AI: [2000.000, -1160.000, 2450.000] of item 'probe_left' is outside the model bounds "
                "[0.000, -1.300, 1.000] .. [10.000, 1.000, 3.000] (+ 1 m margin); the catalog must be in frame A, "
                "metres");
  const fs::path cat2 = EditedCatalog(dir, [](auto& j) { j["items"][0]["key_points"][1]["p_A"] = {2.0, -1.0, 4.5}; });
  const std::string e = ErrorOf([&] { LoadExternalAircraft(kExamples / "box_fuselage.obj", cat2); });
  EXPECT_NE(e.find(": items[0].key_points[1].p_A: [2.000, -1.000, 4.500] of item 'probe_left' is outside"),
            std::string::npos)
      << e;
  // Inside the margin is fine: a point 0.9 m above the roof.
  const fs::path cat3 = EditedCatalog(dir, [](auto& j) { j["items"][0]["key_points"][1]["p_A"] = {2.0, -1.0, 3.9}; });
  EXPECT_NO_THROW(LoadExternalAircraft(kExamples / "box_fuselage.obj", cat3));
}

TEST(ExternalAircraft, MissingCatalogAndModelFiles) {
  TempDir dir;
  const fs::path missing = dir.path() / "nope.json";
  EXPECT_EQ(ErrorOf([&] { LoadExternalAircraft(kExamples / "box_fuselage.obj", missing); })
                .rfind("cannot read '" + missing.string() + "'", 0),
            0u);
  const fs::path missing_model = dir.path() / "nope.obj";
  EXPECT_EQ(ErrorOf([&] { LoadExternalAircraft(missing_model, kExamples / "box_catalog.json"); }),
            "cannot read model '" + missing_model.string() + "': no such file");
}

TEST(ExternalAircraft, MillimetreCadWithScale) {
  TempDir dir;
  Model mm = ImportModel(kExamples / "box_fuselage.obj");
  for (auto& p : mm.parts)
    for (auto& v : p.mesh.positions) v *= 1000.0f;
  ExportModel(mm, dir.path() / "box_mm.glb");
  const std::string e = ErrorOf([&] { LoadExternalAircraft(dir.path() / "box_mm.glb", kExamples / "box_catalog.json"); });
  EXPECT_NE(e.find("items[0].p_AI: [2.000, -1.160, 2.450] of item 'probe_left' is outside"), std::string::npos) << e;
  ImportOptions opt;
  opt.scale = 0.001;
  const Aircraft a = LoadExternalAircraft(dir.path() / "box_mm.glb", kExamples / "box_catalog.json", opt);
  ExpectBoxNear(a.model.Bounds(), kExampleBounds, kBoundsTolerance);
  EXPECT_EQ(a.model.FindPart("probe_left/base")->item_id, "probe_left");
}

// ---------------------------------------------------------------------------------------------
// Error paths

TEST(MeshIoErrors, UnknownExtension) {
  TempDir dir;
  const fs::path p = dir.path() / "model.fbx";
  EXPECT_EQ(ErrorOf([&] { ExportModel(TestModel(), p); }),
            "cannot export '" + p.string() + "': unknown extension '.fbx' (valid: .glb, .gltf, .obj, .ply, .stl)");
  const fs::path none = dir.path() / "model";
  EXPECT_EQ(ErrorOf([&] { ExportModel(TestModel(), none); }),
            "cannot export '" + none.string() + "': unknown extension '' (valid: .glb, .gltf, .obj, .ply, .stl)");
  EXPECT_TRUE(dir.Listing().empty());
}

TEST(MeshIoErrors, UppercaseExtensionIsAccepted) {
  TempDir dir;
  ExportModel(TestModel(), dir.path() / "MODEL.GLB");
  EXPECT_EQ(ImportModel(dir.path() / "MODEL.GLB").TriangleCount(), TestModel().TriangleCount());
}

TEST(MeshIoErrors, EmptyModel) {
  TempDir dir;
  Model empty;
  empty.AddPart("nothing", "paint_white");
  const fs::path p = dir.path() / "e.glb";
  EXPECT_EQ(ErrorOf([&] { ExportModel(empty, p); }), "cannot export '" + p.string() + "': the model has no triangles");
  EXPECT_TRUE(dir.Listing().empty());
}

TEST(MeshIoErrors, MissingFile) {
  const fs::path p = fs::path(PREFLIGHT_SOURCE_DIR) / "assets" / "examples" / "does_not_exist.glb";
  EXPECT_EQ(ErrorOf([&] { ImportModel(p); }), "cannot read model '" + p.string() + "': no such file");
}

TEST(MeshIoErrors, MalformedFilesNameFileAndAssimpMessage) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"bad.glb", std::string("glTF\x02\0\0\0garbage", 15)},
      {"bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n1\n2\n"},
      {"bad.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [ {"},
      {"bad.xyz", "this is not a model\n"},
  };
  for (const auto& [name, contents] : cases) {
    const fs::path p = dir.path() / name;
    WriteFileAtomic(p, contents);
    const std::string e = ErrorOf([&] { ImportModel(p); });
    const std::string prefix = "cannot read model '" + p.string() + "': ";
    EXPECT_EQ(e.rfind(prefix, 0), 0u) << name << ": " << e;
    EXPECT_GT(e.size(), prefix.size() + 5) << name << ": no reason given: " << e;
  }
}

TEST(MeshIoErrors, SceneWithoutTriangles) {
  TempDir dir;
  const fs::path p = dir.path() / "lines.obj";
  WriteFileAtomic(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n");  // lines only
  EXPECT_EQ(ErrorOf([&] { ImportModel(p); }), "cannot read model '" + p.string() + "': the scene has no triangles");
}

TEST(MeshIoErrors, InvalidScale) {
  ImportOptions opt;
  opt.scale = 0;
  const fs::path p = kExamples / "box_fuselage.obj";
  EXPECT_EQ(ErrorOf([&] { ImportModel(p, opt); }),
            "cannot import '" + p.string() + "': scale = 0.000000 is invalid (valid: a finite number > 0)");
}

TEST(MeshIoErrors, UnwritablePathNamesItAndLeavesNothing) {
  TempDir dir;
  // The parent "folder" is a regular file: no permission trick, so this fails for root too.
  WriteFileAtomic(dir.path() / "blocker", "x");
  const fs::path p = dir.path() / "blocker" / "model.glb";
  const std::string e = ErrorOf([&] { ExportModel(TestModel(), p); });
  EXPECT_EQ(e.rfind("cannot write '" + p.string() + "': ", 0), 0u) << e;
  EXPECT_EQ(dir.Listing(), (std::set<std::string>{"blocker"}));

  // The target is a folder.
  fs::create_directories(dir.path() / "taken.obj");
  const std::string e2 = ErrorOf([&] { ExportModel(TestModel(), dir.path() / "taken.obj"); });
  EXPECT_EQ(e2, "cannot write '" + (dir.path() / "taken.obj").string() + "': it is a folder");
  EXPECT_EQ(dir.Listing(), (std::set<std::string>{"blocker", "taken.obj"}));
}

TEST(MeshIoErrors, FailedSidecarLeavesNoPartialExport) {
  TempDir dir;
  // The glTF's buffer file cannot be placed (a folder has its name): both files are written
  // to temp names first, then nothing is renamed and the temps are removed.
  fs::create_directories(dir.path() / "m.bin");
  const std::string e = ErrorOf([&] { ExportModel(TestModel(), dir.path() / "m.gltf"); });
  EXPECT_EQ(e, "cannot write '" + (dir.path() / "m.bin").string() + "': it is a folder");
  EXPECT_EQ(dir.Listing(), (std::set<std::string>{"m.bin"}));
  EXPECT_TRUE(fs::is_empty(dir.path() / "m.bin"));
}

TEST(MeshIoErrors, ExportReplacesAnOlderFileWhole) {
  TempDir dir;
  const fs::path p = dir.path() / "m.ply";
  WriteFileAtomic(p, "old contents");
  ExportModel(TestModel(), p);
  EXPECT_EQ(ImportModel(p).TriangleCount(), TestModel().TriangleCount());
  EXPECT_EQ(dir.Listing(), (std::set<std::string>{"m.ply"}));
}

}  // namespace
}  // namespace preflight
