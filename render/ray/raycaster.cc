#include "render/ray/raycaster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>

#include "assets/materials.h"
#include "sim/parallel.h"
#include "sim/error.h"

namespace preflight {
namespace {

constexpr size_t kBatchChunk = 1024;  // rays per work item (a multiple of every packet width)

// Calls fn(begin, count) for fixed kBatchChunk-ray chunks of [0, total) on `threads` threads.
// The chunking does not depend on the thread count, so batch results never do either.
template <class Fn>
void ForEachBatchChunk(size_t total, int threads, const Fn& fn) {
  const size_t chunks = (total + kBatchChunk - 1) / kBatchChunk;
  ParallelChunks(chunks, threads, [&](size_t c) {
    const size_t b = c * kBatchChunk;
    fn(b, std::min(kBatchChunk, total - b));
  });
}

float F(double v) { return static_cast<float>(v); }

}  // namespace

// The mesh scene: device, triangle geometries, per-part data. Shared (shared_ptr) by every
// caster made from it with WithPatches.
struct RayCaster::Mesh {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<int> geom_part;                 // geomID -> part index (kGroundPart for ground)
  std::vector<std::string> part_material;
  std::vector<double> part_reflectance;
  std::string ground_material;
  double ground_reflectance = 0.4;
  uint16_t ground_id = 0;
  int threads = 1;
  size_t triangles = 0;
  int packet = 8;                             // native packet width (8 or 16)
  std::mutex error_mu;
  std::string error;
  std::atomic<bool> has_error{false};

  ~Mesh() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  static void OnError(void* user, RTCError code, const char* str) {
    auto* self = static_cast<Mesh*>(user);
    std::lock_guard<std::mutex> lock(self->error_mu);
    if (self->error.empty())
      self->error = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (str ? str : "(no message)");
    self->has_error = true;
  }

  void CheckError(const char* what) const {
    if (!has_error) return;
    auto* self = const_cast<Mesh*>(this);
    std::lock_guard<std::mutex> lock(self->error_mu);
    throw RuntimeFailure(std::string("ray-caster: ") + what + ": " + error);
  }

  void AddTriangles(unsigned geom_id, const float* v, size_t nv, const int* t, size_t nt) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree-owned buffers (one memcpy each): Embree pads them for its SIMD loads, and the
    // caster stays valid after the Model is gone.
    void* vb = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv);
    void* ib = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt);
    CheckError("geometry buffers");
    std::memcpy(vb, v, nv * 3 * sizeof(float));
    std::memcpy(ib, t, nt * 3 * sizeof(int));
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(scene, g, geom_id);
    rtcReleaseGeometry(g);
    CheckError("attach geometry");
    triangles += nt;
  }
};

// Per-call extended context (the documented Embree idiom for per-ray user data): the
// callbacks find the caster, the original double-precision rays (indexed by ray id) and the
// per-ray patch hit records.
struct TraceContext {
  RTCIntersectContext ctx;
  const void* impl;
  const Ray* rays;
  PatchHit* patch_hits;  // may be null (occlusion)
};

struct RayCaster::Impl {
  std::shared_ptr<Mesh> mesh;
  RTCScene top = nullptr;       // instance(mesh) + patches; null when there are no patches
  unsigned patch_geom = RTC_INVALID_GEOMETRY_ID;
  std::vector<DefectPatch> patches;
  std::vector<std::vector<int>> part_patches;  // part index -> patches replacing it

  ~Impl() {
    if (top) rtcReleaseScene(top);
  }

  RTCScene scene() const { return top ? top : mesh->scene; }

  // --- callbacks -------------------------------------------------------------------------

  // Context filter: rejects mesh hits that a patch replaces (inside its footprint, near its
  // base). Only installed when there are patches.
  static void ReplaceFilter(const RTCFilterFunctionNArguments* args) {
    const auto* tc = reinterpret_cast<const TraceContext*>(args->context);
    const auto* self = static_cast<const Impl*>(tc->impl);
    for (unsigned i = 0; i < args->N; ++i) {
      if (args->valid[i] != -1) continue;
      const unsigned geom = RTCHitN_geomID(args->hit, args->N, i);
      if (RTCHitN_instID(args->hit, args->N, i, 0) == RTC_INVALID_GEOMETRY_ID) continue;  // patch hits
      if (geom >= self->mesh->geom_part.size()) continue;
      const int part = self->mesh->geom_part[geom];
      if (part < 0 || static_cast<size_t>(part) >= self->part_patches.size() || self->part_patches[part].empty())
        continue;
      const Ray& r = tc->rays[RTCRayN_id(args->ray, args->N, i)];
      const Eigen::Vector3d p = r.origin_A + static_cast<double>(RTCRayN_tfar(args->ray, args->N, i)) * r.dir_A;
      for (int k : self->part_patches[part])
        if (self->patches[k].Replaces(p)) {
          args->valid[i] = 0;
          break;
        }
    }
  }

  static void PatchBounds(const RTCBoundsFunctionArguments* args) {
    const auto* self = static_cast<const Impl*>(args->geometryUserPtr);
    const Eigen::AlignedBox3d box = self->patches[args->primID].BoundsA();
    RTCBounds* b = args->bounds_o;
    // Round outward so the float box contains the double one.
    b->lower_x = std::nextafter(F(box.min().x()), -INFINITY);
    b->lower_y = std::nextafter(F(box.min().y()), -INFINITY);
    b->lower_z = std::nextafter(F(box.min().z()), -INFINITY);
    b->upper_x = std::nextafter(F(box.max().x()), INFINITY);
    b->upper_y = std::nextafter(F(box.max().y()), INFINITY);
    b->upper_z = std::nextafter(F(box.max().z()), INFINITY);
  }

  // Patch intersection in double precision with the original ray, bounded by the packet's
  // current closest hit; the full record goes to the per-ray side array.
  static void PatchIntersect(const RTCIntersectFunctionNArguments* args) {
    const auto* self = static_cast<const Impl*>(args->geometryUserPtr);
    const auto* tc = reinterpret_cast<const TraceContext*>(args->context);
    RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, args->N);
    RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, args->N);
    const DefectPatch& patch = self->patches[args->primID];
    for (unsigned i = 0; i < args->N; ++i) {
      if (args->valid[i] != -1) continue;
      const unsigned id = RTCRayN_id(ray, args->N, i);
      const Ray& r = tc->rays[id];
      const double tfar = std::min(r.tfar, static_cast<double>(RTCRayN_tfar(ray, args->N, i)));
      PatchHit ph;
      if (!patch.Intersect(r.origin_A, r.dir_A, r.tnear, tfar, &ph)) continue;
      const float tf = F(ph.t);
      if (!(tf <= RTCRayN_tfar(ray, args->N, i))) continue;
      if (tc->patch_hits) tc->patch_hits[id] = ph;
      RTCRayN_tfar(ray, args->N, i) = tf;
      RTCHitN_Ng_x(hit, args->N, i) = F(ph.n_A.x());
      RTCHitN_Ng_y(hit, args->N, i) = F(ph.n_A.y());
      RTCHitN_Ng_z(hit, args->N, i) = F(ph.n_A.z());
      RTCHitN_u(hit, args->N, i) = 0;
      RTCHitN_v(hit, args->N, i) = 0;
      RTCHitN_primID(hit, args->N, i) = args->primID;
      RTCHitN_geomID(hit, args->N, i) = args->geomID;
      RTCHitN_instID(hit, args->N, i, 0) = RTC_INVALID_GEOMETRY_ID;
    }
  }

  static void PatchOccluded(const RTCOccludedFunctionNArguments* args) {
    const auto* self = static_cast<const Impl*>(args->geometryUserPtr);
    const auto* tc = reinterpret_cast<const TraceContext*>(args->context);
    const DefectPatch& patch = self->patches[args->primID];
    for (unsigned i = 0; i < args->N; ++i) {
      if (args->valid[i] != -1) continue;
      const Ray& r = tc->rays[RTCRayN_id(args->ray, args->N, i)];
      const double tfar = std::min(r.tfar, static_cast<double>(RTCRayN_tfar(args->ray, args->N, i)));
      if (patch.Intersect(r.origin_A, r.dir_A, r.tnear, tfar, nullptr)) RTCRayN_tfar(args->ray, args->N, i) = -INFINITY;
    }
  }

  // --- tracing ---------------------------------------------------------------------------

  void InitContext(TraceContext* tc, const Ray* rays, PatchHit* patch_hits, bool coherent) const {
    rtcInitIntersectContext(&tc->ctx);
    tc->ctx.flags = coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    if (!patches.empty()) tc->ctx.filter = &Impl::ReplaceFilter;
    tc->impl = this;
    tc->rays = rays;
    tc->patch_hits = patch_hits;
  }

  template <int K, typename RayT>
  static void LoadRay(RayT& rr, int i, const Ray& r, unsigned id) {
    rr.org_x[i] = F(r.origin_A.x());
    rr.org_y[i] = F(r.origin_A.y());
    rr.org_z[i] = F(r.origin_A.z());
    rr.dir_x[i] = F(r.dir_A.x());
    rr.dir_y[i] = F(r.dir_A.y());
    rr.dir_z[i] = F(r.dir_A.z());
    rr.tnear[i] = F(r.tnear);
    rr.tfar[i] = F(r.tfar);
    rr.time[i] = 0;
    rr.mask[i] = 0xFFFFFFFFu;
    rr.id[i] = id;
    rr.flags[i] = 0;
  }

  // Packet tracing of rays[0..n) (n ≤ kBatchChunk): out(k, geomID, instID, primID, t, Ng).
  template <int K, typename Out>
  void TracePacketsK(const Ray* rays, size_t n, PatchHit* patch_hits, bool coherent, Out&& out) const {
    TraceContext tc;
    InitContext(&tc, rays, patch_hits, coherent);
    RTCScene sc = scene();
    for (size_t base = 0; base < n; base += K) {
      alignas(64) int valid[K];
      alignas(64) RTCRayHitNt<K> rh;
      for (int i = 0; i < K; ++i) {
        const size_t k = base + i;
        valid[i] = k < n ? -1 : 0;
        LoadRay<K>(rh.ray, i, rays[k < n ? k : base], static_cast<unsigned>(k < n ? k : base));
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      }
      if constexpr (K == 16)
        rtcIntersect16(valid, sc, &tc.ctx, reinterpret_cast<RTCRayHit16*>(&rh));
      else
        rtcIntersect8(valid, sc, &tc.ctx, reinterpret_cast<RTCRayHit8*>(&rh));
      for (int i = 0; i < K && base + i < n; ++i)
        out(base + i, rh.hit.geomID[i], rh.hit.instID[0][i], rh.hit.primID[i], rh.ray.tfar[i],
            Eigen::Vector3f(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]));
    }
  }

  template <typename Out>
  void TracePackets(const Ray* rays, size_t n, PatchHit* patch_hits, bool coherent, Out&& out) const {
    if (mesh->packet == 16)
      TracePacketsK<16>(rays, n, patch_hits, coherent, out);
    else
      TracePacketsK<8>(rays, n, patch_hits, coherent, out);
  }

  template <int K>
  void OccludePacketsK(const Ray* rays, size_t n, uint8_t* occluded) const {
    TraceContext tc;
    InitContext(&tc, rays, nullptr, true);
    RTCScene sc = scene();
    for (size_t base = 0; base < n; base += K) {
      alignas(64) int valid[K];
      alignas(64) RTCRayNt<K> r;
      for (int i = 0; i < K; ++i) {
        const size_t k = base + i;
        valid[i] = k < n ? -1 : 0;
        LoadRay<K>(r, i, rays[k < n ? k : base], static_cast<unsigned>(k < n ? k : base));
      }
      if constexpr (K == 16)
        rtcOccluded16(valid, sc, &tc.ctx, reinterpret_cast<RTCRay16*>(&r));
      else
        rtcOccluded8(valid, sc, &tc.ctx, reinterpret_cast<RTCRay8*>(&r));
      for (int i = 0; i < K && base + i < n; ++i) occluded[base + i] = r.tfar[i] < 0 ? 1 : 0;
    }
  }

  // Fills a RayHit from an Embree hit of `ray`. `ph` is the ray's patch record.
  void FillHit(const Ray& ray, unsigned geom, unsigned inst, unsigned prim, float t, const Eigen::Vector3f& ng,
               const PatchHit* ph, RayHit* h) const {
    if (geom == RTC_INVALID_GEOMETRY_ID) {
      *h = RayHit();
      return;
    }
    h->hit = true;
    const bool on_patch = top && inst == RTC_INVALID_GEOMETRY_ID && geom == patch_geom;
    if (on_patch) {
      const DefectPatch& patch = patches[prim];
      h->t = ph->t;
      h->p_A = ph->p_A;
      h->n_A = ph->n_A;
      h->part_index = patch.base_part();
      h->instance_id = patch.base_part() >= 0 ? static_cast<uint16_t>(patch.base_part() + 1) : 0;
      h->primitive = -1;
      h->patch = static_cast<int>(prim);
      h->feature_id = ph->feature_id;
      h->true_depth_m = ph->true_depth_m;
      h->p_base_A = ph->p_base_A;
    } else {
      h->t = t;
      h->p_A = ray.origin_A + static_cast<double>(t) * ray.dir_A;
      h->p_base_A = h->p_A;
      // Embree's Ng = (v0 − v1) × (v2 − v0) = (v1 − v0) × (v2 − v0)·(−1)·(−1): the CCW normal.
      const Eigen::Vector3d n = ng.cast<double>();
      const double len = n.norm();
      h->n_A = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitZ();
      h->part_index = mesh->geom_part[geom];
      h->instance_id = h->part_index == kGroundPart ? mesh->ground_id : static_cast<uint16_t>(h->part_index + 1);
      h->primitive = h->part_index == kGroundPart ? -1 : static_cast<int>(prim);
      h->patch = -1;
      h->feature_id = 0;
      h->true_depth_m = 0;
    }
    h->front_face = h->n_A.dot(ray.dir_A) <= 0;
  }

  void SetPatches(std::vector<DefectPatch> ps) {
    patches = std::move(ps);
    const int nparts = static_cast<int>(mesh->part_material.size());
    part_patches.assign(nparts, {});
    for (size_t i = 0; i < patches.size(); ++i) {
      if (patches[i].base_part() >= nparts)
        throw InputError("ray-caster: patch " + std::to_string(i) + " base_part " +
                         std::to_string(patches[i].base_part()) + " is not a part index (model has " +
                         std::to_string(nparts) + " parts)");
      for (int p : patches[i].replaced_parts()) {
        if (p < 0 || p >= nparts)
          throw InputError("ray-caster: patch " + std::to_string(i) + " replaced part " + std::to_string(p) +
                           " is not a part index (model has " + std::to_string(nparts) + " parts)");
        part_patches[p].push_back(static_cast<int>(i));
      }
    }
    if (patches.empty()) return;
    top = rtcNewScene(mesh->device);
    rtcSetSceneFlags(top, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
    RTCGeometry inst = rtcNewGeometry(mesh->device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, mesh->scene);
    const float identity[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, identity);
    rtcCommitGeometry(inst);
    rtcAttachGeometryByID(top, inst, 0);
    rtcReleaseGeometry(inst);
    RTCGeometry g = rtcNewGeometry(mesh->device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(patches.size()));
    rtcSetGeometryUserData(g, this);
    rtcSetGeometryBoundsFunction(g, &Impl::PatchBounds, nullptr);
    rtcSetGeometryIntersectFunction(g, &Impl::PatchIntersect);
    rtcSetGeometryOccludedFunction(g, &Impl::PatchOccluded);
    rtcCommitGeometry(g);
    patch_geom = 1;
    rtcAttachGeometryByID(top, g, patch_geom);
    rtcReleaseGeometry(g);
    rtcCommitScene(top);
    mesh->CheckError("patch scene build");
  }
};

RayCaster::RayCaster() : impl_(std::make_unique<Impl>()) {}

RayCaster::RayCaster(const Model& model, const RayCasterOptions& options, std::vector<DefectPatch> patches)
    : impl_(std::make_unique<Impl>()) {
  impl_->mesh = std::make_shared<Mesh>();
  Mesh& m = *impl_->mesh;
  m.threads = ResolveThreads(options.num_threads);
  const std::string config = "threads=" + std::to_string(m.threads);
  m.device = rtcNewDevice(config.c_str());
  if (!m.device)
    throw RuntimeFailure("ray-caster: rtcNewDevice failed (Embree error " +
                         std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
  rtcSetDeviceErrorFunction(m.device, &Mesh::OnError, &m);
  m.packet = rtcGetDeviceProperty(m.device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) ? 16 : 8;
  m.scene = rtcNewScene(m.device);
  rtcSetSceneFlags(m.scene, static_cast<RTCSceneFlags>((options.robust ? RTC_SCENE_FLAG_ROBUST : RTC_SCENE_FLAG_NONE) |
                                                       RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION));
  const RTCBuildQuality q = options.build_quality == BuildQuality::kLow    ? RTC_BUILD_QUALITY_LOW
                            : options.build_quality == BuildQuality::kHigh ? RTC_BUILD_QUALITY_HIGH
                                                                           : RTC_BUILD_QUALITY_MEDIUM;
  rtcSetSceneBuildQuality(m.scene, q);
  m.geom_part.assign(model.parts.size() + 1, kGroundPart);
  for (size_t p = 0; p < model.parts.size(); ++p) {
    const Part& part = model.parts[p];
    m.part_material.push_back(part.material);
    const Material* mat = FindMaterial(part.material);
    m.part_reflectance.push_back((mat ? *mat : MaterialLibrary().front()).scanner_reflectance);
    m.geom_part[p] = static_cast<int>(p);
    if (part.mesh.triangles.empty()) continue;
    const int nv = static_cast<int>(part.mesh.positions.size());
    for (const auto& t : part.mesh.triangles)
      if (t.minCoeff() < 0 || t.maxCoeff() >= nv)
        throw InputError("ray-caster: part '" + part.name + "' has a triangle index out of range (" +
                         std::to_string(nv) + " vertices)");
    static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float) && sizeof(Eigen::Vector3i) == 3 * sizeof(int),
                  "packed Eigen vectors");
    m.AddTriangles(static_cast<unsigned>(p), part.mesh.positions.front().data(), part.mesh.positions.size(),
                   part.mesh.triangles.front().data(), part.mesh.triangles.size());
  }
  m.ground_material = options.ground_material;
  {
    const Material* mat = FindMaterial(options.ground_material);
    m.ground_reflectance = (mat ? *mat : MaterialLibrary().front()).scanner_reflectance;
  }
  m.ground_id = options.ground_instance_id;
  if (options.ground_plane) {
    const float e = F(options.ground_half_extent_m);
    const float z = F(options.ground_z_m);
    const float v[12] = {-e, -e, z, e, -e, z, e, e, z, -e, e, z};
    const int t[6] = {0, 1, 2, 0, 2, 3};
    m.AddTriangles(static_cast<unsigned>(model.parts.size()), v, 4, t, 2);
  }
  rtcCommitScene(m.scene);
  m.CheckError("scene build");
  impl_->SetPatches(std::move(patches));
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

RayCaster RayCaster::WithPatches(std::vector<DefectPatch> patches) const {
  RayCaster rc;
  rc.impl_->mesh = impl_->mesh;
  rc.impl_->SetPatches(std::move(patches));
  return rc;
}

RayHit RayCaster::Intersect(const Ray& ray) const {
  const Impl& m = *impl_;
  TraceContext tc;
  PatchHit ph;
  m.InitContext(&tc, &ray, &ph, false);
  RTCRayHit rh;
  rh.ray.org_x = F(ray.origin_A.x());
  rh.ray.org_y = F(ray.origin_A.y());
  rh.ray.org_z = F(ray.origin_A.z());
  rh.ray.dir_x = F(ray.dir_A.x());
  rh.ray.dir_y = F(ray.dir_A.y());
  rh.ray.dir_z = F(ray.dir_A.z());
  rh.ray.tnear = F(ray.tnear);
  rh.ray.tfar = F(ray.tfar);
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(m.scene(), &tc.ctx, &rh);
  m.mesh->CheckError("intersect");
  RayHit h;
  m.FillHit(ray, rh.hit.geomID, rh.hit.instID[0], rh.hit.primID, rh.ray.tfar,
            Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z), &ph, &h);
  return h;
}

bool RayCaster::Occluded(const Ray& ray) const {
  const Impl& m = *impl_;
  TraceContext tc;
  m.InitContext(&tc, &ray, nullptr, false);
  RTCRay r;
  r.org_x = F(ray.origin_A.x());
  r.org_y = F(ray.origin_A.y());
  r.org_z = F(ray.origin_A.z());
  r.dir_x = F(ray.dir_A.x());
  r.dir_y = F(ray.dir_A.y());
  r.dir_z = F(ray.dir_A.z());
  r.tnear = F(ray.tnear);
  r.tfar = F(ray.tfar);
  r.time = 0;
  r.mask = 0xFFFFFFFFu;
  r.id = 0;
  r.flags = 0;
  rtcOccluded1(m.scene(), &tc.ctx, &r);
  m.mesh->CheckError("occluded");
  return r.tfar < 0;  // Embree sets tfar = −inf on occlusion
}

void RayCaster::IntersectBatch(const std::vector<Ray>& rays, std::vector<RayHit>* hits, int num_threads) const {
  hits->resize(rays.size());
  const Impl& m = *impl_;
  ForEachBatchChunk(rays.size(), num_threads > 0 ? num_threads : m.mesh->threads, [&](size_t b, size_t n) {
    std::vector<PatchHit> ph(m.patches.empty() ? 0 : n);
    m.TracePackets(rays.data() + b, n, ph.empty() ? nullptr : ph.data(), true,
                   [&](size_t k, unsigned geom, unsigned inst, unsigned prim, float t, const Eigen::Vector3f& ng) {
                     m.FillHit(rays[b + k], geom, inst, prim, t, ng, ph.empty() ? nullptr : &ph[k], &(*hits)[b + k]);
                   });
  });
  m.mesh->CheckError("intersect batch");
}

void RayCaster::IntersectDistances(const std::vector<Ray>& rays, std::vector<float>* t, int num_threads) const {
  t->resize(rays.size());
  const Impl& m = *impl_;
  ForEachBatchChunk(rays.size(), num_threads > 0 ? num_threads : m.mesh->threads, [&](size_t b, size_t n) {
    std::vector<PatchHit> ph(m.patches.empty() ? 0 : n);
    m.TracePackets(rays.data() + b, n, ph.empty() ? nullptr : ph.data(), true,
                   [&](size_t k, unsigned geom, unsigned inst, unsigned, float tf, const Eigen::Vector3f&) {
                     float v = geom != RTC_INVALID_GEOMETRY_ID ? tf : INFINITY;
                     if (m.top && geom == m.patch_geom && inst == RTC_INVALID_GEOMETRY_ID) v = F(ph[k].t);
                     (*t)[b + k] = v;
                   });
  });
  m.mesh->CheckError("intersect distances");
}

void RayCaster::OccludedBatch(const std::vector<Ray>& rays, std::vector<uint8_t>* occluded, int num_threads) const {
  occluded->resize(rays.size());
  const Impl& m = *impl_;
  ForEachBatchChunk(rays.size(), num_threads > 0 ? num_threads : m.mesh->threads, [&](size_t b, size_t n) {
    if (m.mesh->packet == 16)
      m.OccludePacketsK<16>(rays.data() + b, n, occluded->data() + b);
    else
      m.OccludePacketsK<8>(rays.data() + b, n, occluded->data() + b);
  });
  m.mesh->CheckError("occluded batch");
}

DepthInstanceImage RayCaster::RenderDepthInstance(const CameraIntrinsics& K, const Eigen::Isometry3d& X_AC) const {
  if (K.width <= 0 || K.height <= 0)
    throw InputError("RenderDepthInstance: image size " + std::to_string(K.width) + "x" + std::to_string(K.height) +
                     " must be positive");
  DepthInstanceImage img;
  img.width = K.width;
  img.height = K.height;
  img.depth.assign(static_cast<size_t>(K.width) * K.height, INFINITY);
  img.instance.assign(img.depth.size(), 0);
  constexpr int kRowsPerChunk = 4;
  const size_t chunks = (K.height + kRowsPerChunk - 1) / kRowsPerChunk;
  const Impl& m = *impl_;
  const Eigen::Matrix3d R = X_AC.linear();
  const Eigen::Vector3d o = X_AC.translation();
  ParallelChunks(chunks, m.mesh->threads, [&](size_t c) {
    const int v0 = static_cast<int>(c) * kRowsPerChunk, v1 = std::min(K.height, v0 + kRowsPerChunk);
    std::vector<Ray> rays;
    std::vector<double> dz;  // z_C of each unit ray
    rays.reserve(static_cast<size_t>(v1 - v0) * K.width);
    for (int v = v0; v < v1; ++v)
      for (int u = 0; u < K.width; ++u) {
        Eigen::Vector3d d_C;
        if (K.HasDistortion()) {
          d_C = K.Ray(Eigen::Vector2d(u, v));
        } else {
          const double yn = (v - K.cy) / K.fy;
          d_C = Eigen::Vector3d((u - K.cx - K.skew * yn) / K.fx, yn, 1.0).normalized();
        }
        Ray r;
        r.origin_A = o;
        r.dir_A = R * d_C;
        rays.push_back(r);
        dz.push_back(d_C.z());
      }
    const size_t base_px = static_cast<size_t>(v0) * K.width;
    std::vector<PatchHit> ph(m.patches.empty() ? 0 : kBatchChunk);
    for (size_t b = 0; b < rays.size(); b += kBatchChunk) {
      const size_t n = std::min(kBatchChunk, rays.size() - b);
      m.TracePackets(rays.data() + b, n, ph.empty() ? nullptr : ph.data(), true,
                     [&](size_t k, unsigned geom, unsigned inst, unsigned prim, float t, const Eigen::Vector3f& ng) {
                       if (geom == RTC_INVALID_GEOMETRY_ID) return;
                       RayHit h;
                       m.FillHit(rays[b + k], geom, inst, prim, t, ng, ph.empty() ? nullptr : &ph[k], &h);
                       img.depth[base_px + b + k] = F(h.t * dz[b + k]);
                       img.instance[base_px + b + k] = h.instance_id;
                     });
    }
  });
  m.mesh->CheckError("render depth/instance");
  return img;
}

const std::string& RayCaster::PartMaterial(int part_index) const {
  if (part_index == kGroundPart) return impl_->mesh->ground_material;
  return impl_->mesh->part_material.at(static_cast<size_t>(part_index));
}

double RayCaster::ScannerReflectance(int part_index) const {
  if (part_index == kGroundPart) return impl_->mesh->ground_reflectance;
  return impl_->mesh->part_reflectance.at(static_cast<size_t>(part_index));
}

const std::vector<DefectPatch>& RayCaster::patches() const { return impl_->patches; }
int RayCaster::num_threads() const { return impl_->mesh->threads; }
size_t RayCaster::triangle_count() const { return impl_->mesh->triangles; }
int RayCaster::part_count() const { return static_cast<int>(impl_->mesh->part_material.size()); }

Eigen::Vector3d RayCaster::SpawnOrigin(const RayHit& hit, const Eigen::Vector3d& dir_A) {
  // ≈ 20 float ulps of the largest coordinate (the mesh is stored in float), plus 1 µm.
  const double offset = 1e-6 + 2.4e-6 * hit.p_A.cwiseAbs().maxCoeff();
  const Eigen::Vector3d n = hit.n_A.dot(dir_A) >= 0 ? hit.n_A : Eigen::Vector3d(-hit.n_A);
  return hit.p_A + offset * n;
}

}  // namespace preflight
