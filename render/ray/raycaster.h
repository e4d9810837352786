#pragma once
/// @file Embree 3 ray-caster over a Model (SPEC §5). The Embree headers stay in raycaster.cc
/// (pImpl); Embree errors are converted to RuntimeFailure.
///
/// One triangle geometry per part (geomID = part index) and an optional ground quad form the
/// mesh scene, built once. Fine skin patches (DefectPatch, Embree user geometry with
/// intersection and occlusion callbacks) are added by WithPatches(), which shares the mesh
/// scene through an Embree instance, so a new set of patches costs a two-primitive build, not
/// a rebuild of the aircraft. A patch replaces the coarse mesh of its replaced parts inside
/// its footprint: a context filter rejects those mesh hits during traversal, for primary and
/// shadow rays alike, inside the same packet query.
///
/// Determinism: results of every batch call are identical whatever the thread count (work is
/// cut into fixed chunks and fixed packets; each ray's result depends only on that ray).

#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "assets/mesh.h"
#include "render/ray/skin_defects.h"
#include "sim/camera.h"

namespace preflight {

/// Part index reported for hits on the ground quad.
constexpr int kGroundPart = -1;

/// A ray in A: origin, unit direction, parametric interval (metres along the ray).
struct Ray {
  Eigen::Vector3d origin_A = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir_A = Eigen::Vector3d::UnitZ();  ///< must be unit length
  double tnear = 0;
  double tfar = std::numeric_limits<double>::infinity();
};

/// Closest hit of a ray. A miss is a value (hit = false), never an exception.
struct RayHit {
  bool hit = false;
  double t = std::numeric_limits<double>::infinity();  ///< distance along the ray
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();       ///< hit point
  /// Unit geometric normal: the triangle's CCW (outward) normal, or the patch's outward normal.
  Eigen::Vector3d n_A = Eigen::Vector3d::UnitZ();
  bool front_face = true;       ///< ray direction against n_A
  int part_index = kGroundPart; ///< Model part index, kGroundPart for the ground
  uint16_t instance_id = 0;     ///< part index + 1; the ground's configured id; 0 on a miss
  int primitive = -1;           ///< triangle index within the part (−1 for ground/patches)
  int patch = -1;               ///< patch index when the hit is on a DefectPatch, else −1
  uint32_t feature_id = 0;      ///< patch hits: covering SkinDefect id (0 = sound skin)
  double true_depth_m = 0;      ///< patch hits: displacement along the patch normal
  Eigen::Vector3d p_base_A = Eigen::Vector3d::Zero();  ///< undisplaced surface point (= p_A off patches)
};

/// Depth and instance images of a pinhole camera (row-major, width × height).
struct DepthInstanceImage {
  int width = 0, height = 0;
  std::vector<float> depth;         ///< metres along the optical axis z_C, +inf where nothing is hit
  std::vector<uint16_t> instance;   ///< RayHit::instance_id, 0 = background
};

/// Embree BVH build quality of the mesh scene (RTC_BUILD_QUALITY_*): kLow builds ≈ 2× faster
/// and traces a little slower; kMedium is Embree's default; kHigh adds spatial splits.
enum class BuildQuality { kLow, kMedium, kHigh };

/// Scene options.
struct RayCasterOptions {
  int num_threads = 0;            ///< batch/render threads; 0 = hardware concurrency
  bool ground_plane = false;      ///< add a square ground quad at z = ground_z_m
  double ground_z_m = 0;
  double ground_half_extent_m = 200;
  uint16_t ground_instance_id = 0;          ///< instance id of the ground (0 = background)
  std::string ground_material = "tarmac_asphalt";
  bool robust = true;             ///< RTC_SCENE_FLAG_ROBUST (no cracks between triangles)
  BuildQuality build_quality = BuildQuality::kMedium;
};

/// Embree scene over a Model. Immutable after construction; all queries are thread-safe.
class RayCaster {
 public:
  /// Builds the mesh scene (one copy of the vertices and indices, owned by Embree; `model` is
  /// not referenced afterwards). Parts with no triangles are skipped. `patches` as WithPatches.
  /// @throws RuntimeFailure on an Embree error (device creation, build), with Embree's message.
  /// @throws InputError if a triangle index is out of range (names the part) or a patch's
  ///         base or replaced part is out of range.
  explicit RayCaster(const Model& model, const RayCasterOptions& options = {},
                     std::vector<DefectPatch> patches = {});
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// A caster over the same mesh scene (shared, not rebuilt) with `patches` instead of this
  /// caster's patches. Cheap (the patch bounds and a two-primitive top-level BVH).
  /// @throws InputError if a patch's base or replaced part is out of range.
  RayCaster WithPatches(std::vector<DefectPatch> patches) const;

  /// Closest hit in (tnear, tfar).
  RayHit Intersect(const Ray& ray) const;
  /// True when anything is hit in (tnear, tfar) (patch replacement applies).
  bool Occluded(const Ray& ray) const;
  /// Closest hits of many rays: native-width packets (16 with AVX-512, else 8), fixed 1024-ray
  /// chunks on `num_threads` threads (0 = the caster's count). `hits` is resized to rays.size().
  void IntersectBatch(const std::vector<Ray>& rays, std::vector<RayHit>* hits, int num_threads = 0) const;
  /// Distances only (t, +inf on a miss) — the lean path for throughput.
  void IntersectDistances(const std::vector<Ray>& rays, std::vector<float>* t, int num_threads = 0) const;
  /// Occlusion of many rays (1 = occluded), packet queries including patches.
  void OccludedBatch(const std::vector<Ray>& rays, std::vector<uint8_t>* occluded, int num_threads = 0) const;

  /// Renders depth along z_C and instance ids for a camera at X_AC (C: OpenCV optical frame,
  /// +z forward, +x right, +y down). One ray through each pixel centre (u, v) integer, with
  /// lens distortion removed by CameraIntrinsics::Ray.
  /// @throws InputError when the image size is not positive.
  DepthInstanceImage RenderDepthInstance(const CameraIntrinsics& intrinsics, const Eigen::Isometry3d& X_AC) const;

  /// Material name of a part (kGroundPart: the ground material).
  const std::string& PartMaterial(int part_index) const;
  /// Scanner reflectance of a part's material (assets/materials.h); unknown materials use the
  /// library's fallback.
  double ScannerReflectance(int part_index) const;
  const std::vector<DefectPatch>& patches() const;
  int num_threads() const;
  size_t triangle_count() const;
  /// Number of Model parts the scene was built from.
  int part_count() const;

  /// Origin for a secondary ray leaving `hit` toward `dir_A`: the hit point pushed off the
  /// surface along its normal (on the side of dir) by a few float ulps of its coordinates, so
  /// the new ray does not re-hit the surface it starts from.
  static Eigen::Vector3d SpawnOrigin(const RayHit& hit, const Eigen::Vector3d& dir_A);

 private:
  struct Mesh;
  struct Impl;
  RayCaster();
  std::unique_ptr<Impl> impl_;
};

}  // namespace preflight
