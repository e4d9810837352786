#pragma once
/// @file Mesh import/export through assimp (glTF 2, OBJ, PLY, STL, AC3D, ...). assimp stays
/// inside mesh_io.cc: nothing of it leaks into this header. Every assimp error is converted to
/// InputError / RuntimeFailure here.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "assets/mesh.h"

namespace preflight {

/// Axis convention of a model file.
enum class UpAxis {
  kZ,  ///< the file is already Z-up (frame A, or any Z-up CAD): coordinates are taken as they are
  kY,  ///< the file is Y-up (glTF convention): (x, y, z)_file -> (x, -z, y)_A, i.e. +90° about X
};

/// How to read a model file into frame A.
struct ImportOptions {
  /// File units to metres, applied after the node transforms (0.001 for a CAD in millimetres).
  double scale = 1.0;
  /// Up axis of the file; kY rotates +90° about X so that the file's +Y becomes +Z_A.
  UpAxis up_axis = UpAxis::kZ;
  /// Merge vertices that are identical in position, normal and UV (aiProcess_JoinIdenticalVertices):
  /// less memory for formats that repeat vertices per face (STL, OBJ), but slow (≈ +3 s per
  /// million triangles here, for glTF/PLY that are already indexed too). Never changes the
  /// triangle count; normal generation welds coincident vertices either way.
  bool join_identical_vertices = false;

  /// @return false and a message naming the option and value when invalid (scale must be finite
  /// and > 0).
  bool IsValid(std::string* error) const;
};

/// What ImportModel did that the Model cannot say by itself.
struct ImportReport {
  /// Part name -> the file's material name, for every part whose material is not in
  /// MaterialLibrary() (those parts get "paint_white").
  std::map<std::string, std::string> unmapped_materials;
  /// Point and line primitives dropped (only triangles, after triangulation, are kept).
  size_t dropped_primitives = 0;
  /// Meshes dropped because nothing but points/lines was left.
  size_t dropped_meshes = 0;
};

/// How to write a model file.
struct ExportOptions {
  /// kY writes Y-up coordinates ((x, y, z)_A -> (x, z, -y)_file), the inverse of
  /// ImportOptions::up_axis = kY; kZ writes frame A as it is (the default, exact round trip).
  UpAxis up_axis = UpAxis::kZ;
};

/// The file extensions ExportModel accepts: ".glb", ".gltf", ".obj", ".ply", ".stl".
std::vector<std::string> ExportExtensions();

/// Writes `model` (frame A, metres) to `path`; the format comes from the extension
/// (case-insensitive):
///   - `.glb`  glTF 2 binary; `.gltf` glTF 2 JSON + `<stem>.bin` buffer;
///   - `.obj`  Wavefront OBJ + `<stem>.mtl`;
///   - `.ply`  binary little-endian PLY;
///   - `.stl`  binary STL.
/// Every non-empty Part becomes one node + mesh named after the part, with normals. glTF and OBJ
/// also keep the materials: one material per distinct Part::material name, with the library's
/// linear albedo as base/diffuse colour (glTF: also roughness and metallic). PLY and STL keep
/// neither part names nor materials (all parts are written as one surface). Parts without
/// triangles are skipped. Item ids are not written.
/// Atomic: every file is written under a temporary name in the target folder and renamed into
/// place only when the whole export succeeded (sidecars .bin/.mtl first, the main file last);
/// on failure no new file (nor temp file) is left. Missing parent folders are created.
/// Deterministic: the same model gives the same bytes.
/// @throws InputError for an unknown extension (naming it and the valid ones), an unwritable
///   path (naming it), or a model without triangles.
/// @throws RuntimeFailure when assimp fails for another reason (its message included).
void ExportModel(const Model& model, const std::filesystem::path& path, const ExportOptions& options = {});

/// Reads a model file with assimp (glTF/GLB, OBJ, STL, PLY, AC3D and whatever else assimp
/// reads). The result is in frame A (metres), after node transforms, `options.up_axis` and
/// `options.scale`:
///   - one Part per mesh instance (a node referencing a mesh); name = the node name when the node
///     has one mesh, else "<node>/<mesh name or index>"; the mesh name when the node is unnamed;
///     the file stem when neither has a name (STL, PLY); made unique with a "_2", "_3", ...
///     suffix, in scene-graph order (depth first);
///   - polygons triangulated; point/line primitives dropped (counted in `report`); winding kept
///     counter-clockwise for mirroring transforms; missing normals generated (smooth across
///     edges under 45°, split at sharper ones);
///   - material = the file's material name when MaterialLibrary() has it, else "paint_white"
///     (the original name is kept in report->unmapped_materials);
///   - item_id is left empty (see LoadExternalAircraft in assets/external_model.h).
/// @param report optional, filled in when non-null.
/// @throws InputError naming the file for invalid options, a missing file, a file assimp cannot
///   read (its message included) or a scene without triangles.
Model ImportModel(const std::filesystem::path& path, const ImportOptions& options = {},
                  ImportReport* report = nullptr);

}  // namespace preflight
