// OSMesa (llvmpipe) backend of the rasterizer: GL 3.3 core, off-screen FBOs, no display.
//
// Pipeline per frame (SPEC §5, issue 4):
//  1. sun shadow maps: a global map fitted to the aircraft bounds (cached while the model, the
//     environment and the sun do not change) and a view-fitted detail cascade covering the near
//     part of the view frustum inside the aircraft bounds, so open doors and vents shadow their
//     cavities at high zoom;
//  2. single-sample (msaa_samples == 1), deferred: a G-buffer pass, front-to-back, writes the
//     ground truth — instance id (R16UI) and z_C (R32F) as attributes (exact, not linearized
//     from the depth buffer) — plus the interpolated vertex normal (octahedral R32UI; the
//     shading pass normalizes it and turns it towards the camera: two-sided) and each pixel's
//     shader variant code (R8UI), copied to an 8-bit stencil; then every variant shades its
//     pixels once over the rectangles of its chunks (stencil test equal to its code), reading
//     the material of the pixel's instance id from a table. llvmpipe shades whole 8-pixel
//     vectors, so forward shading of the small triangles paid for every partly covered vector
//     (and branches are not skipped: the stencil does the branching). Meanwhile a second GL
//     context draws the occlusion coverage of the first 32 items in view (step 5) on its own
//     thread;
//  3. MSAA (msaa_samples > 1): forward RGB pass, then a single-sample ground-truth pass;
//     sky last where nothing was drawn;
//  4. read back, flip GL's bottom-left origin, crop or remap with the lens distortion
//     (RGB bilinear as cv::remap, ids nearest, depth bilinear within one id) in one pass over
//     row stripes, which also records the runs of equal ids of every row;
//  5. per part / item statistics from those runs, contours (cv::findContours on masks filled
//     from the runs) and occlusion: every visible item drawn alone, 32 per pass as coverage bits
//     OR-ed into an R32UI target (no depth test: coverage does not depend on it), one read-back
//     per 32 items of the union of their parts' window rectangles only.
// Every geometry pass (shadows, G-buffer or forward + GT, occlusion) culls the back faces of
// closed parts and of the aircraft's outer skins (MayCullBackFaces, Draw): llvmpipe's
// triangle setup and binning run on the calling thread, and back faces are over a third of
// the triangles in view (bench view: 252k of 670k).
//
// GL entry points: libOSMesa exports the GL 3.3 core functions directly (they dispatch to the
// current context), so they are called through GL/glext.h prototypes; glClipControl (GL 4.5)
// is fetched with OSMesaGetProcAddress and used for a reversed-Z float depth buffer when present.

#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>
#include <GL/glext.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <future>
#include <limits>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <memory>
#include <meshoptimizer.h>
#include <opencv2/imgproc.hpp>
#include <unordered_map>

#include "assets/materials.h"
#include "render/raster/environment.h"
#include "render/raster/rasterizer.h"
#include "render/raster/shaders.h"
#include "sim/error.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace preflight {

Rasterizer::~Rasterizer() = default;

void Rasterizer::SetModel(const Model& model) {
  if (model.parts.size() >= kClutterInstanceIdBase)
    throw InputError("rasterizer model has " + std::to_string(model.parts.size()) + " parts: at most " +
                     std::to_string(kClutterInstanceIdBase - 1) + " fit the 16-bit instance ids");
  DoSetModel(model);
}

void Rasterizer::SetEnvironment(const RasterEnvironment& e) {
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(e.sun_elevation_rad) || !finite(e.sun_azimuth_rad) || !finite(e.exposure) || e.exposure <= 0)
    throw InputError("raster environment: sun_elevation_rad, sun_azimuth_rad must be finite and exposure > 0 (got " +
                     std::to_string(e.sun_elevation_rad) + ", " + std::to_string(e.sun_azimuth_rad) + ", " +
                     std::to_string(e.exposure) + ")");
  if (!finite(e.clutter_density) || e.clutter_density < 0)
    throw InputError("raster environment: clutter_density = " + std::to_string(e.clutter_density) +
                     ", expected a finite value >= 0");
  for (const SpotLight& s : e.spots)
    if (!s.p_A.allFinite() || !s.direction_A.allFinite() || s.direction_A.norm() < 1e-9 || !(s.intensity >= 0) ||
        !(s.cone_half_angle_rad > 0))
      throw InputError("raster environment: spot light needs finite position, non-zero direction, intensity >= 0 "
                       "and cone_half_angle_rad > 0");
  DoSetEnvironment(e);
}

RasterFrame Rasterizer::Render(const CameraIntrinsics& k, const Eigen::Isometry3d& X_AC) {
  if (k.width <= 0 || k.height <= 0 || k.width > 8192 || k.height > 8192 || !(k.fx > 0) || !(k.fy > 0) ||
      !std::isfinite(k.cx) || !std::isfinite(k.cy) || !std::isfinite(k.skew))
    throw InputError("raster camera intrinsics: need 0 < width, height <= 8192 and fx, fy > 0 (got " +
                     std::to_string(k.width) + "x" + std::to_string(k.height) + ", fx " + std::to_string(k.fx) +
                     ", fy " + std::to_string(k.fy) + ")");
  if (!X_AC.matrix().allFinite()) throw InputError("raster camera pose X_AC is not finite");
  return DoRender(k, X_AC);
}

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// CPU time of the whole process (all llvmpipe and OpenCV threads), ms.
double ProcessCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// PREFLIGHT_RASTER_PROFILE=1: per pass "wall/cpu" ms (wall time after a glFinish, CPU time of
// all threads: the robust number when other jobs share the cores) and the number of fragments
// that passed the depth test in the main pass, printed to stderr per frame.
// PREFLIGHT_RASTER_PROFILE=2 also splits the deferred shading per variant (shade_k<kind>s<skin>,
// see VariantCode; the extra glFinish calls make the shading total a little longer), times the
// stencil copy, and runs the resampling and the early occlusion coverage one after the other
// (remap, early_coverage) instead of concurrently.
// Debug aid only: the glFinish calls serialize the passes (the images do not change).

struct PassProfile {
  bool on = false;
  int level = 0;
  Clock::time_point last;
  double last_cpu = 0;
  std::string line;
  void Start() {
    static const int enabled = [] {
      const char* e = std::getenv("PREFLIGHT_RASTER_PROFILE");
      return !e || !*e || std::string(e) == "0" ? 0 : std::string(e) == "2" ? 2 : 1;
    }();
    level = enabled;
    on = enabled > 0;
    line.clear();
    last = Clock::now();
    last_cpu = ProcessCpuMs();
  }
  void Mark(const char* what, bool gl = true, size_t* tris = nullptr) {
    if (!on) return;
    if (gl) glFinish();
    const auto now = Clock::now();
    char buf[96];
    const double cpu = ProcessCpuMs();
    std::snprintf(buf, sizeof(buf), " %s %.1f/%.0f", what, Ms(last, now), cpu - last_cpu);
    last_cpu = cpu;
    line += buf;
    if (tris) {
      std::snprintf(buf, sizeof(buf), " (%zuk tris)", *tris / 3000);
      *tris = 0;
    } else {
      buf[0] = 0;
    }
    line += buf;
    last = Clock::now();
  }
  void Note(const char* what, double v) {
    if (!on) return;
    char buf[96];
    std::snprintf(buf, sizeof(buf), " %s %.3g", what, v);
    line += buf;
  }
  void Flush() {
    if (on) std::fprintf(stderr, "raster profile:%s\n", line.c_str());
  }
};

using Mat4f = Eigen::Matrix<float, 4, 4, Eigen::ColMajor>;

// Smallest and largest n·p + d of plane (n, d) over the corners of box b.
double PlaneMin(const Eigen::Vector4d& p, const Eigen::AlignedBox3f& b) {
  Eigen::Vector3d c;
  for (int a = 0; a < 3; ++a) c[a] = p[a] >= 0 ? b.min()[a] : b.max()[a];
  return p.head<3>().dot(c) + p[3];
}
double PlaneMax(const Eigen::Vector4d& p, const Eigen::AlignedBox3f& b) {
  Eigen::Vector3d c;
  for (int a = 0; a < 3; ++a) c[a] = p[a] >= 0 ? b.max()[a] : b.min()[a];
  return p.head<3>().dot(c) + p[3];
}

// Frustum planes from a clip matrix (Gribb–Hartmann), for culling boxes in frame A.
struct Frustum {
  Eigen::Vector4d planes[6];
  explicit Frustum(const Eigen::Matrix4d& M) {
    for (int i = 0; i < 3; ++i) {
      planes[2 * i] = (M.row(3) + M.row(i)).transpose();
      planes[2 * i + 1] = (M.row(3) - M.row(i)).transpose();
    }
  }
  // 0 outside, 1 intersecting, 2 inside.
  int Classify(const Eigen::AlignedBox3f& b) const {
    int result = 2;
    for (const auto& p : planes) {
      if (PlaneMax(p, b) < 0) return 0;
      if (PlaneMin(p, b) < 0) result = 1;
    }
    return result;
  }
};

// Levels of detail. Each chunk of a part (BuildChunks) carries, besides its full triangles
// (level 0), kLodLevels simplified versions (meshoptimizer's edge-collapse simplifier, borders
// locked: a chunk's boundary with its neighbours and every open edge of the part stay exactly
// where they are, so chunks drawn at different levels meet without cracks), level l simplified
// from the full triangles up to kLodErrorM[l - 1] (the simplifier's quadric estimate of the
// distance to the full surface; raster_lod_test.cc measures the displacement left in the
// image: within the pixel bound). A pass draws each chunk at the coarsest level whose error, seen
// from its camera, is under RasterOptions::lod_max_error_px (LodRule). Simplification keeps
// original vertices and their normals; only triangles are dropped and re-formed.
// (Five levels, 0.5 to 8 mm: at 0.25 px and the PTZ's wide end, f = 1800 px, they serve 3.6 m to
// 58 m; nearer or zoomed views need full detail. Each level costs one simplification of the
// whole model in SetModel.)
constexpr int kLodLevels = 5;
constexpr float kLodErrorM[kLodLevels] = {0.0005f, 0.001f, 0.002f, 0.004f, 0.008f};

struct Chunk {
  GLuint first = 0;  // index offset (in indices) of the full triangles (level 0)
  GLsizei count = 0;
  Eigen::AlignedBox3f box;
  // lod_first/lod_count[l - 1]: level l's indices; lod_error_m: its error bound (m).
  std::array<GLuint, kLodLevels> lod_first{};
  std::array<GLsizei, kLodLevels> lod_count{};
  std::array<float, kLodLevels> lod_error_m = NoLevels();  // +inf: no simplified levels
  static std::array<float, kLodLevels> NoLevels() {
    std::array<float, kLodLevels> e;
    e.fill(std::numeric_limits<float>::infinity());
    return e;
  }
  // Index range and error of the coarsest level within `max_error_m`.
  void Level(double max_error_m, GLuint* f, GLsizei* n) const {
    *f = first;
    *n = count;
    for (int l = 0; l < kLodLevels && lod_error_m[l] <= max_error_m; ++l) {
      *f = lod_first[l];
      *n = lod_count[l];
    }
  }
};

// How much geometric error a pass accepts at a chunk: const_m + per_m * (nearest depth of the
// chunk's box along depth_row, at least near_m). A camera pass: per_m = tau / f (tau pixels at
// depth z are tau z / f metres); a sun shadow map: const_m = tau * texel. Default: no error.
struct LodRule {
  Eigen::Vector4d depth_row = Eigen::Vector4d::Zero();
  double per_m = 0, const_m = 0, near_m = 0;
  double AllowedM(const Eigen::AlignedBox3f& b) const {
    if (per_m <= 0) return const_m;
    return const_m + per_m * std::max(near_m, PlaneMin(depth_row, b));
  }
};

// Where a pass may cull back faces: in the chunks whose box lies on the positive side of
// every plane (n·p + d >= 0, in A), so that no triangle of them is clipped (clipping
// re-computes a shared silhouette edge per triangle, so the front face alone could leave a
// crack where the back face used to cover a pixel).
struct CullPlanes {
  std::vector<Eigen::Vector4d> planes;
  bool Clear(const Eigen::AlignedBox3f& b) const {
    for (const Eigen::Vector4d& p : planes)
      if (PlaneMin(p, b) < 0) return false;
    return true;
  }
};

enum ShadeKind { kSurface = 0, kTarmac = 1, kHangarFloor = 2, kEmissive = 3 };

// Draw's scratch buffers and triangle count (one per GL context drawing concurrently).
struct LodRule;
struct DrawScratch {
  std::vector<GLsizei> counts;
  std::vector<const void*> offsets;
  size_t drawn = 0;
  const LodRule* lod = nullptr;  // the levels of detail to draw with
};

struct GpuPart {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLuint cov_vao = 0;  // the same buffers' vertex array in the coverage context (model parts)
  std::vector<Chunk> chunks;
  bool has_whole = false;  // a compact part: levels of detail of the whole part (ChunkedMesh)
  Chunk whole;
  Eigen::AlignedBox3f box;
  Material material{};
  std::array<float, 6> shading{};  // Part::shading (the skin class's parameters)
  int kind = kSurface;
  int skin = raster_internal::kSkinNone;  // weathering / panel-line class (shaders.h)
  // Fuselage, wing, tail and fin skins (HasSkinFeatures): per chunk, the view-independent skin
  // features that can reach it (raster_internal::SkinStaticFeatures for the fuselage, none for
  // the lifting skins; the rivets are decided per view, RivetsReach).
  std::vector<uint8_t> skin_static;
  uint16_t id = 0;
  bool casts = true;
  // Back faces may be culled (MayCullBackFaces): they are hidden from every viewpoint the
  // camera, the sun or the coverage pass sees the part from.
  bool cull_back = false;
};

// Splits a mesh into spatially coherent chunks (median kd split on triangle centroids) so that
// frustum culling of zoomed views and shadow cascades skips most of a large part.
constexpr size_t kChunkTriangles = 4096;
void BuildChunks(const TriangleMesh& m, std::vector<uint32_t>* indices, std::vector<Chunk>* chunks) {
  std::vector<int> tris(m.triangles.size());
  for (size_t i = 0; i < tris.size(); ++i) tris[i] = static_cast<int>(i);
  std::vector<Eigen::Vector3f> cen(m.triangles.size());
  for (size_t i = 0; i < cen.size(); ++i) {
    const auto& t = m.triangles[i];
    cen[i] = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0f;
  }
  struct Range { size_t a, b; };
  std::vector<Range> stack{{0, tris.size()}};
  while (!stack.empty()) {
    const Range r = stack.back();
    stack.pop_back();
    if (r.b - r.a <= kChunkTriangles) {
      // The mesh's own triangle order inside a chunk (nth_element scrambles it): neighbouring
      // triangles share vertices, so llvmpipe's vertex cache shades each vertex about once.
      std::sort(tris.begin() + r.a, tris.begin() + r.b);
      Chunk c;
      c.first = static_cast<GLuint>(indices->size());
      for (size_t i = r.a; i < r.b; ++i)
        for (int k = 0; k < 3; ++k) {
          const int v = m.triangles[tris[i]][k];
          indices->push_back(static_cast<uint32_t>(v));
          c.box.extend(m.positions[v]);
        }
      c.count = static_cast<GLsizei>(indices->size() - c.first);
      chunks->push_back(c);
      continue;
    }
    Eigen::AlignedBox3f cb;
    for (size_t i = r.a; i < r.b; ++i) cb.extend(cen[tris[i]]);
    int axis;
    cb.sizes().maxCoeff(&axis);
    const size_t mid = (r.a + r.b) / 2;
    std::nth_element(tris.begin() + r.a, tris.begin() + mid, tris.begin() + r.b, [&](int x, int y) {
      return cen[x][axis] < cen[y][axis] || (cen[x][axis] == cen[y][axis] && x < y);
    });
    // Push the far half first so chunks come out in order a..b (deterministic either way).
    stack.push_back({mid, r.b});
    stack.push_back({r.a, mid});
  }
}

// Appends the levels of detail of every chunk (see kLodLevels) to `indices`, level by level
// (level l of chunk c + 1 follows level l of chunk c, so Draw merges runs of one level). Each
// chunk is simplified on its own, in local vertex numbering, every level from the full
// triangles: a level's error is then the simplifier's estimate against the full surface. (A
// cascade, level l from level l - 1 within the budget left, builds faster, but at the same
// triangle count it left twice the displacement: 99th percentile 0.58 px against 0.26 px.)
void BuildLevels(const TriangleMesh& m, std::vector<uint32_t>* indices, std::vector<Chunk>* chunks) {
  std::vector<std::array<std::vector<uint32_t>, kLodLevels>> levels(chunks->size());
  std::vector<int32_t> slot(m.positions.size(), -1);
  std::vector<uint32_t> global, src, dst;
  std::vector<Eigen::Vector3f> pos;
  for (size_t c = 0; c < chunks->size(); ++c) {
    Chunk& ch = (*chunks)[c];
    global.clear();
    pos.clear();
    src.resize(ch.count);
    for (GLsizei i = 0; i < ch.count; ++i) {
      const uint32_t v = (*indices)[ch.first + i];
      if (slot[v] < 0) {
        slot[v] = static_cast<int32_t>(global.size());
        global.push_back(v);
        pos.push_back(m.positions[v]);
      }
      src[i] = static_cast<uint32_t>(slot[v]);
    }
    for (uint32_t v : global) slot[v] = -1;
    const float scale = meshopt_simplifyScale(pos[0].data(), pos.size(), sizeof(Eigen::Vector3f));
    const std::vector<uint32_t>* prev = &src;  // the previous level (or the full triangles)
    float prev_error = 0;
    for (int l = 0; l < kLodLevels; ++l) {
      std::vector<uint32_t>& out = levels[c][l];
      float err = 0;
      if (scale > 0) {
        dst.resize(src.size());
        dst.resize(meshopt_simplify(dst.data(), src.data(), src.size(), pos[0].data(), pos.size(),
                                    sizeof(Eigen::Vector3f), 0, kLodErrorM[l] / scale, meshopt_SimplifyLockBorder,
                                    &err));
        err *= scale;
      }
      if (scale > 0 && dst.size() < prev->size()) {
        for (uint32_t i : dst) out.push_back(global[i]);
        ch.lod_error_m[l] = std::max(err, prev_error);
      } else if (l == 0) {  // no fewer triangles: the full ones
        for (uint32_t i : src) out.push_back(global[i]);
        ch.lod_error_m[l] = 0;
      } else {  // no fewer triangles than the previous level: the same
        out = levels[c][l - 1];
        ch.lod_error_m[l] = prev_error;
      }
      prev_error = ch.lod_error_m[l];
      prev = &out;
    }
  }
  for (int l = 0; l < kLodLevels; ++l)
    for (size_t c = 0; c < chunks->size(); ++c) {
      Chunk& ch = (*chunks)[c];
      ch.lod_first[l] = static_cast<GLuint>(indices->size());
      ch.lod_count[l] = static_cast<GLsizei>(levels[c][l].size());
      indices->insert(indices->end(), levels[c][l].begin(), levels[c][l].end());
    }
}

// A mesh's chunks and levels of detail, cached for the process by the mesh's content (positions
// and triangles): a sweep's cases and a test's rasterizers share most parts, and simplifying the
// A320 takes about a second.
// A compact part (box diagonal <= kCompactPartM: a fan, a tyre, the radome) is simplified as a
// whole instead: its chunks' locked seams would keep triangles that the whole part can lose.
// Draw takes whichever has fewer triangles: the whole part at its level, or its chunks in view
// at full detail (a zoomed view sees a few chunks of it).
constexpr float kCompactPartM = 5.0f;
struct ChunkedMesh {
  std::vector<uint32_t> indices;
  std::vector<Chunk> chunks;
  bool has_whole = false;  // levels of the whole part in `whole` (chunks: full detail only)
  Chunk whole;
};

std::shared_ptr<const ChunkedMesh> ChunkMesh(const TriangleMesh& m) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the bytes of positions and triangles
  auto mix = [&h](const void* data, size_t bytes) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < bytes; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  mix(m.positions.data(), m.positions.size() * sizeof(Eigen::Vector3f));
  mix(m.triangles.data(), m.triangles.size() * sizeof(Eigen::Vector3i));
  const std::array<uint64_t, 3> key{h, m.positions.size(), m.triangles.size()};
  static std::mutex mutex;
  static std::map<std::array<uint64_t, 3>, std::shared_ptr<const ChunkedMesh>> cache;
  {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
  }
  auto r = std::make_shared<ChunkedMesh>();
  BuildChunks(m, &r->indices, &r->chunks);
  Eigen::AlignedBox3f box;
  for (const Chunk& c : r->chunks) box.extend(c.box);
  if (r->chunks.size() > 1 && box.diagonal().norm() <= kCompactPartM) {
    r->has_whole = true;
    r->whole.first = 0;
    r->whole.count = static_cast<GLsizei>(r->indices.size());
    r->whole.box = box;
    std::vector<Chunk> one{r->whole};
    BuildLevels(m, &r->indices, &one);
    r->whole = one[0];
  } else {
    BuildLevels(m, &r->indices, &r->chunks);
  }
  std::lock_guard<std::mutex> lock(mutex);
  if (cache.size() >= 4096) cache.clear();  // bounded: a long-lived process rendering many models
  return cache.emplace(key, std::move(r)).first->second;
}

// Whether every connected piece of the mesh is closed (each edge used once in each direction,
// vertices welded by exact position, degenerate triangles ignored) and encloses a positive
// volume (counter-clockwise seen from outside).
bool IsClosedOutward(const TriangleMesh& m) {
  if (m.triangles.empty()) return false;
  std::unordered_map<uint64_t, int> weld;
  std::vector<int> vid(m.positions.size());
  auto key = [](const Eigen::Vector3f& p) {
    uint32_t b[3];
    std::memcpy(b, p.data(), sizeof(b));
    uint64_t h = 1469598103934665603ull;
    for (uint32_t x : b) h = (h ^ x) * 1099511628211ull;
    return h;
  };
  // (hash collisions only merge distinct points, which can only make a mesh look open)
  for (size_t i = 0; i < m.positions.size(); ++i)
    vid[i] = weld.emplace(key(m.positions[i]), static_cast<int>(weld.size())).first->second;
  std::unordered_map<uint64_t, int> edges;  // directed edge -> use count
  std::vector<std::array<int, 3>> tris;
  for (const auto& t : m.triangles) {
    const int a = vid[t[0]], b = vid[t[1]], c = vid[t[2]];
    if (a == b || b == c || a == c) continue;
    tris.push_back({a, b, c});
    for (int k = 0; k < 3; ++k) {
      const uint64_t u = static_cast<uint32_t>(tris.back()[k]), v = static_cast<uint32_t>(tris.back()[(k + 1) % 3]);
      if (++edges[(u << 32) | v] > 1) return false;
    }
  }
  for (const auto& [e, n] : edges)
    if (!edges.count((e << 32) | (e >> 32))) return false;
  // Signed volume per connected piece (union-find over shared vertices).
  std::vector<int> parent(weld.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  std::function<int(int)> find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : tris) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::vector<Eigen::Vector3d> pos(weld.size());
  for (size_t i = 0; i < m.positions.size(); ++i) pos[vid[i]] = m.positions[i].cast<double>();
  std::unordered_map<int, double> volume;
  for (const auto& t : tris) volume[find(t[0])] += pos[t[0]].dot(pos[t[1]].cross(pos[t[2]]));
  for (const auto& [root, v] : volume)
    if (!(v > 0)) return false;
  return true;
}

// Whether the back faces of a part may be culled: a closed outward mesh (its own front faces
// hide its back faces from outside) or an outer skin (raster_internal::IsOuterSkin).
bool MayCullBackFaces(const std::string& name, const TriangleMesh& mesh) {
  return raster_internal::IsOuterSkin(name) || IsClosedOutward(mesh);
}

// Lighting constants of one environment (see shaders.cc for the radiometric convention).
struct Lighting {
  Eigen::Vector3f sun_dir{0, 0, 1}, sun_e{0, 0, 0};
  Eigen::Vector3f amb_top, amb_bottom, sky_zenith, sky_horizon, sky_below, sun_disc, sun_glow;
  float exposure = 1, pcf_radius = 1.5f, env_blur = 0;
  std::vector<SpotLight> spots;
};

Eigen::Vector3f Mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) { return a + (b - a) * t; }

Lighting ComputeLighting(const RasterEnvironment& e, const Eigen::AlignedBox3d& bounds) {
  Lighting l;
  const double el = e.sun_elevation_rad, az = e.sun_azimuth_rad;
  l.sun_dir = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)).cast<float>();
  const bool sun_up = el > 0;
  // Warmer, weaker sun near the horizon (longer air path).
  const float t = static_cast<float>(std::clamp(el / 0.6, 0.0, 1.0));
  const Eigen::Vector3f sun_color = Mix({1.0f, 0.55f, 0.28f}, {1.0f, 0.96f, 0.90f}, t);
  const float sun_strength = sun_up ? 0.35f + 0.65f * t : 0.0f;
  const float ground = 0.12f;  // asphalt-ish bounce albedo
  if (e.site == RasterSite::kHangar) {
    // No sun, no sky: an overhead key light standing for the ceiling grid (soft shadows), a
    // uniform ceiling/wall ambient and the ceiling spots.
    l.sun_dir = Eigen::Vector3f(0.12f, 0.08f, 1.0f).normalized();
    l.sun_e = Eigen::Vector3f(0.45f, 0.44f, 0.43f);
    l.amb_top = Eigen::Vector3f(0.42f, 0.42f, 0.41f);
    l.amb_bottom = Eigen::Vector3f(0.16f, 0.16f, 0.15f);
    l.sky_zenith = l.sky_horizon = Eigen::Vector3f(0.45f, 0.45f, 0.44f);
    l.sky_below = Eigen::Vector3f(0.12f, 0.12f, 0.12f);
    l.sun_disc = l.sun_glow = Eigen::Vector3f::Zero();
    l.exposure = 0.75f;
    l.pcf_radius = 6.0f;
    l.env_blur = 0.3f;
  } else if (e.time == RasterTime::kNight) {
    l.sun_e.setZero();
    l.amb_top = Eigen::Vector3f(0.010f, 0.012f, 0.020f);
    l.amb_bottom = Eigen::Vector3f(0.006f, 0.005f, 0.004f);
    l.sky_zenith = Eigen::Vector3f(0.004f, 0.006f, 0.014f);
    l.sky_horizon = Eigen::Vector3f(0.022f, 0.017f, 0.013f);  // light pollution glow
    l.sky_below = l.amb_bottom;
    l.sun_disc = l.sun_glow = Eigen::Vector3f::Zero();
    l.exposure = 2.2f;
  } else {
    const bool overcast = e.sky == RasterSky::kOvercast;
    const bool dusk = e.time == RasterTime::kDusk;
    float sun = (dusk ? 1.1f : 2.3f) * sun_strength * (overcast ? 0.1f : 1.0f);
    l.sun_e = sun_color * sun;
    if (overcast) {
      l.sky_zenith = Eigen::Vector3f(0.78f, 0.80f, 0.84f) * (dusk ? 0.25f : 1.0f);
      l.sky_horizon = Eigen::Vector3f(0.62f, 0.64f, 0.67f) * (dusk ? 0.25f : 1.0f);
      l.sun_glow = sun_color * (0.15f * sun_strength);
      l.sun_disc.setZero();
      l.pcf_radius = 5.0f;
      l.env_blur = 0.35f;
    } else if (dusk) {
      l.sky_zenith = Eigen::Vector3f(0.07f, 0.10f, 0.22f);
      l.sky_horizon = Eigen::Vector3f(0.55f, 0.30f, 0.14f);
      l.sun_glow = sun_color * 0.8f;
      l.sun_disc = sun_color * 40.0f;
    } else {
      l.sky_zenith = Eigen::Vector3f(0.18f, 0.33f, 0.72f);
      l.sky_horizon = Eigen::Vector3f(0.62f, 0.70f, 0.82f);
      l.sun_glow = sun_color * 0.5f;
      l.sun_disc = sun_color * 60.0f;
    }
    // Hemispherical ambient: sky above; below, the sun- and sky-lit ground.
    const Eigen::Vector3f sky_avg = 0.65f * l.sky_zenith + 0.35f * l.sky_horizon;
    // Irradiance from the whole dome is less saturated than the zenith colour.
    const Eigen::Vector3f sky_grey = Eigen::Vector3f::Constant(sky_avg.mean());
    l.amb_top = Mix(sky_avg, sky_grey, 0.45f) * 0.85f + l.sun_glow * 0.2f;
    l.amb_bottom = (l.sun_e * std::max(0.0f, l.sun_dir.z()) + sky_avg) * ground;
    l.sky_below = l.amb_bottom;
    // Clear day: -1 EV, so that white paint in full sun at normal incidence is ~0.9 after the
    // tone curve (not clipped) and its shaded side ~0.6, the contrast of a tarmac photo.
    // (Until the shadow pass's depth convention was fixed the sun never reached the aircraft,
    // and exposure 1 had made the sky-lit paint look right.)
    l.exposure = dusk ? 1.4f : overcast ? 1.0f : 0.5f;
  }
  l.exposure *= static_cast<float>(e.exposure);
  l.spots = SiteLights(e, bounds);
  for (size_t i = 0; i < e.spots.size() && i < 8; ++i) l.spots.push_back(e.spots[i]);
  if (l.spots.size() > 20) l.spots.resize(20);
  return l;
}

}  // namespace

Eigen::Vector3d SunAtNominalExposure(const RasterEnvironment& e) {
  if (e.site == RasterSite::kHangar || e.time == RasterTime::kNight || !(e.sun_elevation_rad > 0)) return Eigen::Vector3d::Zero();
  const Lighting l = ComputeLighting(e, Eigen::AlignedBox3d(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
  // Clear day, high sun: sun_e 2.3 at exposure 0.5.
  return (l.sun_e * l.exposure).cast<double>() / (2.3 * 0.5);
}

namespace {

// One cascade of the sun shadow: a square region [x0, x0 + size) x [0, size) of the shared
// shadow atlas (one depth texture for both cascades, so a pixel samples one texture once,
// whichever cascade it picks: llvmpipe would run the lookups of both branches otherwise).
struct ShadowMap {
  int x0 = 0, size = 0;
  Eigen::Matrix4d clip = Eigen::Matrix4d::Identity();  // A -> light clip
  float texel_m = 0.01f;
  bool valid = false;
};

void CheckGl(const char* where) {
  const GLenum e = glGetError();
  if (e != GL_NO_ERROR) throw RuntimeFailure(std::string("OSMesa/GL error 0x") + std::to_string(e) + " at " + where);
}

GLuint Compile(GLenum type, const std::string& src) {
  const GLuint s = glCreateShader(type);
  const char* p = src.c_str();
  glShaderSource(s, 1, &p, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    throw RuntimeFailure(std::string("rasterizer shader compile failed: ") + log);
  }
  return s;
}

std::string WithHeader(const char* src, bool gt, const std::string& extra_defines = "") {
  std::string s(src);
  if (s.rfind("#version", 0) == 0) return s;
  return std::string("#version 330 core\n") + extra_defines + (gt ? "#define WITH_GT\n" : "") + s;
}

struct Program {
  GLuint id = 0;
  std::unordered_map<std::string, GLint> locs;
  GLint Loc(const std::string& name) {
    auto it = locs.find(name);
    if (it != locs.end()) return it->second;
    const GLint l = glGetUniformLocation(id, name.c_str());
    locs.emplace(name, l);
    return l;
  }
  void Use() const { glUseProgram(id); }
};

bool HasExtension(const char* name) {
  GLint n = 0;
  glGetIntegerv(GL_NUM_EXTENSIONS, &n);
  for (GLint i = 0; i < n; ++i)
    if (std::strcmp(reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, i)), name) == 0) return true;
  return false;
}

Program Link(const std::string& vs, const std::string& fs) {
  Program p;
  p.id = glCreateProgram();
  const GLuint v = Compile(GL_VERTEX_SHADER, vs), f = Compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p.id, v);
  glAttachShader(p.id, f);
  glLinkProgram(p.id);
  GLint ok = 0;
  glGetProgramiv(p.id, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetProgramInfoLog(p.id, sizeof(log), nullptr, log);
    throw RuntimeFailure(std::string("rasterizer shader link failed: ") + log);
  }
  glDeleteShader(v);
  glDeleteShader(f);
  return p;
}

std::mutex& ProcessMutex() {
  static std::mutex m;
  return m;
}

// Lens distortion maps from the final (distorted) image to the pinhole render (top-left origin),
// per output pixel i = v * width + u; all empty without distortion.
struct DistortionMaps {
  bool computed = false;
  CameraIntrinsics key;
  int margin_x = 0, margin_y = 0;
  std::vector<int32_t> nearest;  // source pixel index in the bottom-up GL read-back, -1 outside
  // Depth (bilinear within one id): the 2x2 source block at the floor (x0, y0) of the float map
  // (map_x, map_y). block_base: GL index of (x0, y0), so the block is base, base + 1 (x0 + 1),
  // base - W, base - W + 1 (y0 + 1); -1 when the block is not inside or `nearest` is -1.
  // frac_x = map_x - x0, frac_y = map_y - y0 (float). corner: which block pixel `nearest` is
  // (bit 0: x0 + 1, bit 1: y0 + 1), kSlowTap when none (the scalar path decides then).
  std::vector<int32_t> block_base;
  std::vector<float> frac_x, frac_y;
  std::vector<uint8_t> corner;
  // RGB: (map_x, H - 1 - map_y) in cv::remap's fixed-point form (CV_16SC2 + CV_16UC1), as
  // cv::convertMaps makes it (remap converts float maps to exactly this per call).
  cv::Mat fixed_xy, fixed_frac;
  // Inverse of `nearest` (occlusion statistics over a source rectangle): the output pixels whose
  // nearest source is GL pixel p are inverse_out[inverse_begin[p] .. inverse_begin[p + 1]).
  std::vector<uint32_t> inverse_begin, inverse_out;
};
constexpr uint8_t kSlowTap = 4;

// ---- RGB remap: cv::remap(INTER_LINEAR, BORDER_REPLICATE) of an 8-bit RGBA image with
// fixed-point maps, written as RGB ----
// cv::remap interpolates 8-bit images in fixed point: 5 fraction bits per axis (code
// fy * 32 + fx), 15-bit weights; out = (sum of the 4 pixels x weights + 2^14) >> 15. The weights
// are OpenCV's (initInterTab2D: products of 1D weights, rounded; at code 0 its sum correction
// makes them 32767, 0, 0, 1). Doing it here skips cv::remap's RGBA output and the RGBA -> RGB
// copy, and is ~2x faster per pixel; RemapMatchesOpenCv() checks it against cv::remap once per
// process and the caller falls back to cv::remap if it ever differs (another OpenCV version).
struct RemapWeights {
  int16_t w[1024][4];
#if defined(__SSE2__)
  alignas(16) int16_t pairs[1024][2][8];  // (w0, w1) x 4 channels, (w2, w3) x 4 channels
#endif
};

const RemapWeights& BilinearRemapWeights() {
  static const RemapWeights table = [] {
    RemapWeights t{};
    for (int fy = 0; fy < 32; ++fy)
      for (int fx = 0; fx < 32; ++fx) {
        const float ay = fy * (1.0f / 32), ax = fx * (1.0f / 32);
        const float wy[2] = {1.0f - ay, ay}, wx[2] = {1.0f - ax, ax};
        int16_t* w = t.w[fy * 32 + fx];
        int sum = 0;
        for (int r = 0; r < 2; ++r)
          for (int c = 0; c < 2; ++c) {
            const int iw = std::clamp(static_cast<int>(std::lrint(wy[r] * wx[c] * 32768.0f)), -32768, 32767);
            w[2 * r + c] = static_cast<int16_t>(iw);
            sum += iw;
          }
        if (sum != 32768) w[3] = static_cast<int16_t>(w[3] - (sum - 32768));
      }
#if defined(__SSE2__)
    for (int f = 0; f < 1024; ++f)
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 2; ++r) {
          t.pairs[f][r][2 * c] = t.w[f][2 * r];
          t.pairs[f][r][2 * c + 1] = t.w[f][2 * r + 1];
        }
#endif
    return t;
  }();
  return table;
}

// One output pixel: the 2x2 block at fixed-point source (sx, sy) of `src` (W x H RGBA, rows of
// `step` bytes), fraction code f; outside pixels replicate the border (cv::BORDER_REPLICATE).
inline void RemapRgbPixel(const uint8_t* src, int W, int H, size_t step, int sx, int sy, uint16_t f, uint8_t* out) {
  const int16_t* w = BilinearRemapWeights().w[f];
  const uint8_t *p0, *p1, *p2, *p3;
  if (static_cast<unsigned>(sx) < static_cast<unsigned>(W - 1) && static_cast<unsigned>(sy) < static_cast<unsigned>(H - 1)) {
    p0 = src + sy * step + 4 * static_cast<size_t>(sx);
    p1 = p0 + 4;
    p2 = p0 + step;
    p3 = p2 + 4;
  } else {
    auto clip = [](int x, int n) { return x < 0 ? 0 : x < n ? x : n - 1; };
    const size_t x0 = 4 * static_cast<size_t>(clip(sx, W)), x1 = 4 * static_cast<size_t>(clip(sx + 1, W));
    const uint8_t* r0 = src + clip(sy, H) * step;
    const uint8_t* r1 = src + clip(sy + 1, H) * step;
    p0 = r0 + x0, p1 = r0 + x1, p2 = r1 + x0, p3 = r1 + x1;
  }
  for (int c = 0; c < 3; ++c) {
    const int t = p0[c] * w[0] + p1[c] * w[1] + p2[c] * w[2] + p3[c] * w[3];
    out[c] = static_cast<uint8_t>(std::clamp((t + (1 << 14)) >> 15, 0, 255));
  }
}

// Output pixels [0, width) of one row: xy (sx, sy pairs) and frac from the fixed-point maps.
void RemapRgbRow(const uint8_t* src, int W, int H, const int16_t* xy, const uint16_t* frac, int width, uint8_t* out) {
  const size_t step = static_cast<size_t>(W) * 4;
  int u = 0;
#if defined(__SSE2__)
  const RemapWeights& tab = BilinearRemapWeights();
  const __m128i zero = _mm_setzero_si128(), half = _mm_set1_epi32(1 << 14);
  // Two pixels' 4 channels per step: top-row pairs (p0, p1) and bottom-row pairs (p2, p3)
  // interleaved per channel, times (w0, w1) and (w2, w3) by madd: the same integer sums.
  auto two = [&](int i) {
    __m128i r[2];
    for (int j = 0; j < 2; ++j) {
      const uint8_t* p = src + xy[2 * (i + j) + 1] * step + 4 * static_cast<size_t>(xy[2 * (i + j)]);
      __m128i t = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
      __m128i b = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p + step));
      t = _mm_unpacklo_epi8(_mm_unpacklo_epi8(t, _mm_srli_si128(t, 4)), zero);
      b = _mm_unpacklo_epi8(_mm_unpacklo_epi8(b, _mm_srli_si128(b, 4)), zero);
      const __m128i* w = reinterpret_cast<const __m128i*>(tab.pairs[frac[i + j]]);
      const __m128i sum = _mm_add_epi32(_mm_madd_epi16(t, _mm_load_si128(w)), _mm_madd_epi16(b, _mm_load_si128(w + 1)));
      r[j] = _mm_srai_epi32(_mm_add_epi32(sum, half), 15);
    }
    return static_cast<uint64_t>(_mm_cvtsi128_si64(_mm_packus_epi16(_mm_packs_epi32(r[0], r[1]), zero)));
  };
  for (; u + 4 <= width; u += 4) {
    bool inside = true;
    for (int j = 0; j < 4; ++j)
      inside &= static_cast<unsigned>(xy[2 * (u + j)]) < static_cast<unsigned>(W - 1) &&
                static_cast<unsigned>(xy[2 * (u + j) + 1]) < static_cast<unsigned>(H - 1);
    if (!inside) {
      for (int j = 0; j < 4; ++j) RemapRgbPixel(src, W, H, step, xy[2 * (u + j)], xy[2 * (u + j) + 1], frac[u + j], out + 3 * (u + j));
      continue;
    }
    const uint64_t a = two(u), b = two(u + 2);  // RGBA RGBA each, little-endian
    const uint64_t lo = (a & 0xFFFFFFu) | (((a >> 32) & 0xFFFFFFu) << 24) | ((b & 0xFFFFu) << 48);
    const uint32_t hi = static_cast<uint32_t>(((b >> 16) & 0xFFu) | (((b >> 32) & 0xFFFFFFu) << 8));
    std::memcpy(out + 3 * u, &lo, 8);
    std::memcpy(out + 3 * u + 8, &hi, 4);
  }
#endif
  for (; u < width; ++u) RemapRgbPixel(src, W, H, step, xy[2 * u], xy[2 * u + 1], frac[u], out + 3 * u);
}

// RGBA -> RGB, one row of `width` pixels: two pixels per 8-byte store on little-endian hosts
// (each store's last two bytes are overwritten by the next one).
void RgbaToRgbRow(const uint8_t* in, int width, uint8_t* out) {
  int u = 0;
  constexpr bool kLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
  for (; kLittleEndian && 3 * u + 8 <= 3 * width; u += 2) {
    uint64_t v;
    std::memcpy(&v, in + 4 * u, 8);
    v = (v & 0xFFFFFFull) | ((v >> 8) & 0xFFFFFF000000ull);
    std::memcpy(out + 3 * u, &v, 8);
  }
  for (; u < width; ++u)
    for (int c = 0; c < 3; ++c) out[3 * u + c] = in[4 * u + c];
}

// Whether RemapRgbRow reproduces cv::remap (checked once per process on a probe covering every
// fraction code, the vector and the scalar path and the replicated border).
bool RemapMatchesOpenCv() {
  static const bool same = [] {
    const int W = 23, H = 17, w = 64, h = 40;
    cv::Mat src(H, W, CV_8UC4);
    uint32_t state = 12345;
    for (size_t i = 0; i < src.total() * 4; ++i) {
      state = state * 1664525u + 1013904223u;
      src.data[i] = static_cast<uint8_t>(state >> 24);
    }
    cv::Mat map_x(h, w, CV_32F), map_y(h, w, CV_32F);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const int code = (v * w + u) % 1024;
        state = state * 1664525u + 1013904223u;
        // Mostly inside; every 7th pixel anywhere in [-3, W + 2) x [-3, H + 2) (border).
        const bool border = (v * w + u) % 7 == 0;
        const int ix = border ? static_cast<int>(state >> 8) % (W + 5) - 3 : static_cast<int>(state >> 8) % (W - 1);
        const int iy = border ? static_cast<int>(state >> 20) % (H + 5) - 3 : static_cast<int>(state >> 20) % (H - 1);
        map_x.at<float>(v, u) = ix + (code % 32) / 32.0f;
        map_y.at<float>(v, u) = iy + (code / 32) / 32.0f;
      }
    cv::Mat xy, frac, ref4, ref;
    cv::convertMaps(map_x, map_y, xy, frac, CV_16SC2, false);
    cv::remap(src, ref4, xy, frac, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    cv::cvtColor(ref4, ref, cv::COLOR_RGBA2RGB);
    cv::Mat mine(h, w, CV_8UC3);
    for (int v = 0; v < h; ++v)
      RemapRgbRow(src.data, W, H, xy.ptr<int16_t>(v), frac.ptr<uint16_t>(v), w, mine.ptr<uint8_t>(v));
    return cv::countNonZero(mine.reshape(1) != ref.reshape(1)) == 0;
  }();
  return same;
}

// Pinhole pixel (distortion removed: CameraIntrinsics::Undistort, 20 fixed-point steps of
// Distort) of kUndistortBatch distorted pixels (u[j], v) of one row at once, with the same
// double operations in the same order as sim/camera.cc, so the compiler interleaves and
// vectorizes the independent pixels: ~6x faster than a call per pixel, the same bits (no
// reassociation, no FMA at the baseline ISA). PrepareDistortion checks it against
// CameraIntrinsics::Undistort on a sample grid before using it.
constexpr int kUndistortBatch = 8;
void PinholeOfDistortedBatch(const CameraIntrinsics& k, const double* u, double v, double* qx, double* qy) {
  double xd[kUndistortBatch], yd[kUndistortBatch], x[kUndistortBatch], y[kUndistortBatch];
  for (int j = 0; j < kUndistortBatch; ++j) {
    yd[j] = (v - k.cy) / k.fy;
    xd[j] = (u[j] - k.cx - k.skew * yd[j]) / k.fx;
    x[j] = xd[j];
    y[j] = yd[j];
  }
  const double k1 = k.k1, k2 = k.k2, k3 = k.k3, p1 = k.p1, p2 = k.p2;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < kUndistortBatch; ++j) {
      const double r2 = x[j] * x[j] + y[j] * y[j];
      const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
      const double dx = x[j] * radial + 2 * p1 * x[j] * y[j] + p2 * (r2 + 2 * x[j] * x[j]);
      const double dy = y[j] * radial + p1 * (r2 + 2 * y[j] * y[j]) + 2 * p2 * x[j] * y[j];
      const double ex = dx - xd[j], ey = dy - yd[j];
      x[j] -= ex;
      y[j] -= ey;
    }
  for (int j = 0; j < kUndistortBatch; ++j) {
    qx[j] = k.fx * x[j] + k.skew * y[j] + k.cx;
    qy[j] = k.fy * y[j] + k.cy;
  }
}

bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx && a.cy == b.cy &&
         a.skew == b.skew && a.k1 == b.k1 && a.k2 == b.k2 && a.p1 == b.p1 && a.p2 == b.p2 && a.k3 == b.k3;
}

class OsmesaRasterizer final : public Rasterizer {
 public:
  explicit OsmesaRasterizer(const RasterOptions& o) : options_(o) {
    std::lock_guard<std::mutex> lock(ProcessMutex());
    if (o.lp_num_threads > 0) setenv("LP_NUM_THREADS", std::to_string(o.lp_num_threads).c_str(), 1);
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           0,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION,
                           3,
                           OSMESA_CONTEXT_MINOR_VERSION,
                           3,
                           0};
    ctx_ = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx_) throw RuntimeFailure("OSMesaCreateContextAttribs(GL 3.3 core) failed");
    dummy_.assign(16 * 16 * 4, 0);
    MakeCurrent();
    auto clip_control = reinterpret_cast<void (*)(GLenum, GLenum)>(OSMesaGetProcAddress("glClipControl"));
    GLint major = 0, minor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    if (clip_control && (major > 4 || (major == 4 && minor >= 5))) {
      clip_control_ = clip_control;
      clip_control_(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
      reverse_z_ = true;
    }
    GLint max_samples = 1;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    samples_ = std::clamp(options_.msaa_samples, 1, std::max(1, static_cast<int>(max_samples)));
    gt_ = Link(raster_internal::kMeshVertexShader, raster_internal::kGroundTruthFragmentShader);
    gbuf_ = Link(raster_internal::kMeshVertexShader, raster_internal::kGBufferFragmentShader);
    mask_ = Link(raster_internal::kMeshVertexShader, raster_internal::kCoverageMaskFragmentShader);
    shadow_ = Link(raster_internal::kShadowVertexShader, raster_internal::kShadowFragmentShader);
    sky_ = Link(raster_internal::kSkyVertexShader, WithHeader(raster_internal::kSkyFragmentShader, false));
    sky_gt_ = Link(raster_internal::kSkyVertexShader, WithHeader(raster_internal::kSkyFragmentShader, true));
    // The deferred path's shading passes test the G-buffer's variant codes copied to a stencil
    // buffer (CopyStencil). llvmpipe has had the extension for a decade; a GL without it
    // cannot run this rasterizer.
    if (!HasExtension("GL_ARB_shader_stencil_export"))
      throw RuntimeFailure("OSMesa GL lacks GL_ARB_shader_stencil_export (Mesa llvmpipe provides it)");
    stencil_copy_ = Link(raster_internal::kSkyVertexShader, raster_internal::kStencilCopyFragmentShader);
    gbuf_code_loc_ = gbuf_.Loc("u_code");
    glGenVertexArrays(1, &empty_vao_);
    glGenVertexArrays(1, &rect_vao_);
    glGenBuffers(1, &rect_vbo_);
    glBindVertexArray(rect_vao_);
    glBindBuffer(GL_ARRAY_BUFFER, rect_vbo_);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 2 * sizeof(float), nullptr);
    glBindVertexArray(0);
    // Counter-clockwise seen from outside (IsClosedOutward) stays counter-clockwise in window
    // coordinates: C is right-handed with +y down, and the projection flips y back up.
    // Culling is enabled per draw only.
    glFrontFace(GL_CCW);
    glCullFace(GL_BACK);
    BuildGround();
    CheckGl("context setup");
    // The coverage context (objects shared with ctx_): the deferred path draws the early
    // items' occlusion coverage there, on its own thread, while ctx_ draws the frame
    // (StartEarlyCoverage). Without it, the coverage is drawn in ctx_ after the frame.
    cov_ctx_ = OSMesaCreateContextAttribs(attribs, ctx_);
    if (cov_ctx_) {
      cov_dummy_.assign(16 * 16 * 4, 0);
      MakeCovCurrent();
      if (clip_control_) clip_control_(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
      glFrontFace(GL_CCW);
      glCullFace(GL_BACK);
      CheckGl("coverage context setup");
      MakeCurrent();
    }
  }

  ~OsmesaRasterizer() override {
    FreeCovObjects(true);
    if (cov_ctx_) OSMesaDestroyContext(cov_ctx_);
    MakeCurrent();
    for (auto* list : {&parts_, &env_parts_})
      for (GpuPart& p : *list) Free(&p);
    Free(&ground_);
    FreeShadowAtlas();
    for (GLuint* t : {&ground_fine_tex_, &ground_coarse_tex_})
      if (*t) glDeleteTextures(1, t);
    FreeTargets();
    for (auto& [key, p] : surfaces_) glDeleteProgram(p.id);
    FreeSkinChart();
    for (Program* p : {&gt_, &gbuf_, &mask_, &shadow_, &sky_, &sky_gt_, &stencil_copy_, &ground_shadow_bake_[0], &ground_shadow_bake_[1],
                       &skin_shadow_bake_[0], &skin_shadow_bake_[1], &skin_shadow_dilate_})
      if (p->id) glDeleteProgram(p->id);
    if (materials_tex_) glDeleteTextures(1, &materials_tex_);
    glDeleteVertexArrays(1, &empty_vao_);
    glDeleteVertexArrays(1, &rect_vao_);
    glDeleteBuffers(1, &rect_vbo_);
    OSMesaDestroyContext(ctx_);
  }

  const Model& EnvironmentModel() const override { return env_model_; }

 protected:
  void DoSetModel(const Model& model) override {
    FreeCovObjects(false);
    MakeCurrent();
    for (GpuPart& p : parts_) Free(&p);
    parts_.clear();
    part_names_.clear();
    part_items_.clear();
    item_parts_.clear();
    model_bounds_ = model.Bounds();
    // The parts' chunks and levels of detail on the worker threads (into ChunkMesh's cache;
    // each part's result depends on its mesh only), then uploaded in order on this thread.
    std::vector<std::shared_ptr<const ChunkedMesh>> chunked(model.parts.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(model.parts.size())), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i)
        if (!model.parts[i].mesh.Empty()) chunked[i] = ChunkMesh(model.parts[i].mesh);
    });
    for (size_t i = 0; i < model.parts.size(); ++i) {
      const Part& part = model.parts[i];
      parts_.push_back(Upload(part.name, part.mesh, part.material, static_cast<uint16_t>(i + 1), chunked[i]));
      parts_.back().skin = raster_internal::SkinClassOfPart(part.name);
      parts_.back().shading = part.shading;
      part_names_.push_back(part.name);
      part_items_.push_back(part.item_id);
    }
    CreateCovVaos();
    skin_ = raster_internal::ComputeSkinLayout(model);
    BuildSkinChart(model);
    for (size_t i = 0; i < parts_.size(); ++i) {
      GpuPart& g = parts_[i];
      if (!HasSkinFeatures(g.skin)) continue;
      for (const Chunk& ch : g.chunks) {
        int f = 0;
        if (g.skin == raster_internal::kSkinFuselage) {
          f = raster_internal::SkinStaticFeatures(skin_, ch.box);
          if (OnSkinChart(model.parts[i].mesh, chunked[i]->indices, ch)) f |= raster_internal::kSkinFeatureChart;
        }
        g.skin_static.push_back(static_cast<uint8_t>(f));
      }
    }
    materials_dirty_ = true;
    RebuildEnvironment();
    CheckGl("SetModel");
  }

  void DoSetEnvironment(const RasterEnvironment& e) override {
    MakeCurrent();
    env_ = e;
    env_set_ = true;
    RebuildEnvironment();
    CheckGl("SetEnvironment");
  }

  RasterFrame DoRender(const CameraIntrinsics& k, const Eigen::Isometry3d& X_AC) override {
    MakeCurrent();
    const auto t0 = Clock::now();
    prof_.Start();
    if (!env_set_) {
      env_set_ = true;
      RebuildEnvironment();
    }
    PrepareDistortion(k);
    const int W = k.width + 2 * maps_.margin_x, H = k.height + 2 * maps_.margin_y;
    EnsureTargets(W, H);

    // Camera: pinhole of the render target (principal point shifted by the margins).
    const double cx = k.cx + maps_.margin_x, cy = k.cy + maps_.margin_y;
    const double n = options_.near_m, f = options_.far_m;
    Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
    P(0, 0) = 2 * k.fx / W;
    P(0, 1) = 2 * k.skew / W;
    P(0, 2) = 2 * (cx + 0.5) / W - 1;  // OpenCV pixel centres at integers, GL at +0.5
    P(1, 1) = -2 * k.fy / H;           // +y_C down, GL window y up
    P(1, 2) = 1 - 2 * (cy + 0.5) / H;
    if (reverse_z_) {  // depth = n / z in [0, 1], far plane at infinity, float precision
      P(2, 3) = n;
    } else {
      P(2, 2) = (f + n) / (f - n);
      P(2, 3) = -2 * f * n / (f - n);
    }
    P(3, 2) = 1;
    const Eigen::Isometry3d X_CA = X_AC.inverse();
    const Eigen::Matrix4d mvp = P * X_CA.matrix();
    Eigen::Matrix4d cull_clip = mvp;
    if (reverse_z_) {  // culling needs a finite far plane: use the standard matrix
      Eigen::Matrix4d Pc = P;
      Pc(2, 2) = (f + n) / (f - n);
      Pc(2, 3) = -2 * f * n / (f - n);
      cull_clip = Pc * X_CA.matrix();
    }
    const Frustum view(cull_clip);
    const Eigen::Vector3d cam = X_AC.translation();
    const CullPlanes cam_planes = CameraCull(X_CA);
    const CullPlanes* cam_cull = options_.cull_back_faces ? &cam_planes : nullptr;

    // Levels of detail: a chunk may move by lod_max_error_px pixels at its nearest depth z, i.e.
    // by lod_max_error_px * z / f metres (f the larger focal length).
    camera_lod_ = LodRule{};
    camera_lod_.depth_row = X_CA.matrix().row(2).transpose();
    camera_lod_.per_m = options_.lod_max_error_px / std::max(k.fx, k.fy);
    camera_lod_.near_m = n;
    lod_rule_ = options_.lod_max_error_px > 0 ? &camera_lod_ : nullptr;
    {
      const double xn = (std::max(cx, W - cx) + std::abs(k.skew) * std::max(cy, H - cy) / k.fy) / k.fx;
      rivet_fp_per_m_ = 1.0 / (k.fx * std::sqrt(1.0 + xn * xn));
    }

    // The deferred path's early occlusion coverage starts now, on its own thread, in parallel
    // with the shadow, G-buffer and shading passes (it needs the camera's levels of detail only).
    // (Joins the coverage thread however this frame ends; on a failure its result is dropped.)
    struct JoinEarlyCoverage {
      std::future<void>& job;
      ~JoinEarlyCoverage() {
        if (job.valid()) {
          job.wait();
          job = std::future<void>();
        }
      }
    } join_early_coverage{early_job_};
    if (samples_ <= 1 && cov_ctx_) StartEarlyCoverage(view, cam_cull, mvp, X_CA, W, H);

    prof_.Mark("setup");
    drawn_indices_ = 0;
    UpdateShadows(k, X_AC, view, W, H, cx, cy);
    prof_.Mark("shadows", true, &drawn_indices_);

    // Front-to-back order (early depth test saves shading in llvmpipe).
    std::vector<const GpuPart*> order;
    for (auto* list : {&parts_, &env_parts_})
      for (const GpuPart& p : *list) order.push_back(&p);
    std::vector<std::pair<double, size_t>> dist;
    for (size_t i = 0; i < order.size(); ++i)
      dist.emplace_back((order[i]->box.center().cast<double>() - cam).squaredNorm() -
                            0.25 * order[i]->box.sizes().cast<double>().squaredNorm(),
                        i);
    std::sort(dist.begin(), dist.end());
    std::vector<const GpuPart*> sorted;
    for (const auto& d : dist) sorted.push_back(order[d.second]);
    sorted.push_back(&ground_);

    glViewport(0, 0, W, H);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(reverse_z_ ? GL_GREATER : GL_LESS);
    glDisable(GL_CULL_FACE);
    const float clear_depth = reverse_z_ ? 0.0f : 1.0f;
    const bool single_pass = samples_ <= 1;

    ++frame_counter_;
    CullSkinDoors(mvp);
    const bool sky = env_.site == RasterSite::kTarmac && env_.draw_sky;
    GLuint query = 0;
    if (prof_.on) {
      glGenQueries(1, &query);
      glBeginQuery(GL_SAMPLES_PASSED, query);
    }
    auto end_query = [&](const char* what) {
      if (!prof_.on) return;
      glEndQuery(GL_SAMPLES_PASSED);
      GLuint passed = 0;
      glGetQueryObjectuiv(query, GL_QUERY_RESULT, &passed);
      glDeleteQueries(1, &query);
      prof_.Mark(what, true, &drawn_indices_);
      prof_.Note("overdraw", static_cast<double>(passed) / (double(W) * H));
    };
    size_t main_indices = 0;  // submitted by the main (G-buffer or forward) pass
    if (single_pass) {
      // Deferred: G-buffer pass (id, z_C, normal, shader variant code), then each variant
      // shades its pixels once in a screen-space pass. llvmpipe shades whole 8-pixel vectors, so
      // shading in the geometry pass paid for every partly covered vector of every small
      // triangle; screen-space passes shade dense vectors (and only visible pixels).
      glBindFramebuffer(GL_FRAMEBUFFER, gt_fbo_);
      const GLenum gbufs[5] = {GL_NONE, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2, GL_COLOR_ATTACHMENT3,
                               GL_COLOR_ATTACHMENT4};
      glDrawBuffers(5, gbufs);
      glClearBufferfv(GL_DEPTH, 0, &clear_depth);
      ClearGt(/*first_buffer=*/1);
      const GLuint no_code[4] = {0, 0, 0, 0};
      glClearBufferuiv(GL_COLOR, 4, no_code);
      gbuf_.Use();
      SetViewUniforms(&gbuf_, mvp, X_CA, cam);
      // The variants drawn, by stencil code: VariantCode of the part, or for the fuselage skin
      // per chunk with the skin features that reach it (SkinCode), and the window pixels each
      // may cover.
      std::map<int, Variant> variants;
      Eigen::Matrix3d Kp;
      Kp << k.fx, k.skew, cx, 0, k.fy, cy, 0, 0, 1;
      const Eigen::Matrix3d ray_d = X_AC.linear() * Kp.inverse();  // pinhole pixel (u, v, 1) -> ray in A
      const size_t indices0 = drawn_indices_;
      for (const GpuPart* p : sorted) {
        if (p == &ground_ && !env_.draw_ground) continue;
        if (p->chunks.empty() || view.Classify(p->box) == 0) continue;
        glUniform1ui(gbuf_.Loc("u_id"), p->id);
        if (options_.skin_feature_variants && p->skin_static.size() == p->chunks.size() && !p->chunks.empty()) {
          chunk_codes_.resize(p->chunks.size());
          for (size_t c = 0; c < p->chunks.size(); ++c) {
            const Chunk& ch = p->chunks[c];
            const int features = p->skin_static[c] | (RivetsReach(ch.box) ? raster_internal::kSkinFeatureRivets : 0);
            chunk_codes_[c] = static_cast<uint8_t>(SkinCode(*p, features));
            if (view.Classify(ch.box) == 0) continue;
            Variant& v = variants[chunk_codes_[c]];
            v.kind = VariantKind(*p);
            v.skin = VariantSkin(*p);
            v.features = features;
            v.Add(WindowRect(ch.box, mvp, X_CA, W, H));
          }
          Draw(*p, view, cam_cull, chunk_codes_.data());
          continue;
        }
        const int code = VariantCode(*p);
        Variant& v = variants[code];
        v.kind = VariantKind(*p);
        v.skin = VariantSkin(*p);
        // (The ground is seen only by rays going down, below the horizon.)
        v.Add(p == &ground_ && cam.z() > 0
                  ? WindowRect(p->box, mvp, X_CA, W, H).intersection(RayZRect(ray_d, W, H, true, 1e-9))
                  : WindowRect(p->box, mvp, X_CA, W, H));
        glUniform1ui(gbuf_code_loc_, code);
        Draw(*p, view, cam_cull);
      }
      main_indices = drawn_indices_ - indices0;
      end_query("gbuffer");
      RebuildMaterials();
      glBindFramebuffer(GL_FRAMEBUFFER, shade_fbo_);
      CopyStencil();
      if (prof_.level >= 2) prof_.Mark("stencil_copy");
      const GLenum cbuf = GL_COLOR_ATTACHMENT0;
      glDrawBuffers(1, &cbuf);
      const float black[4] = {0, 0, 0, 1};
      glClearBufferfv(GL_COLOR, 0, black);
      glDisable(GL_DEPTH_TEST);
      BindGBuffer();
      glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
      glStencilMask(0);
      // Each variant shades the disjoint rectangles covering its chunks' window rectangles:
      // llvmpipe pays ~0.9 ns per stencil-rejected pixel (measured: shading the whole target
      // per variant added 20 ms to the bench frame), and one rectangle around a variant's
      // scattered parts (the items, the clutter) was most of the target: -4 ms.
      std::vector<float>& verts = rect_vertices_;
      verts.clear();
      std::map<int, std::pair<GLint, GLsizei>> ranges;  // by code: first vertex, count
      for (const auto& [code, v] : variants) {
        const GLint first = static_cast<GLint>(verts.size() / 2);
        for (const auto& r : DisjointCover(v.rects)) {
          const float x0 = 2.0f * r[0] / W - 1, y0 = 2.0f * r[1] / H - 1, x1 = 2.0f * r[2] / W - 1,
                      y1 = 2.0f * r[3] / H - 1;
          verts.insert(verts.end(), {x0, y0, x1, y0, x1, y1, x0, y0, x1, y1, x0, y1});
        }
        ranges[code] = {first, static_cast<GLsizei>(verts.size() / 2) - first};
      }
      glBindVertexArray(rect_vao_);
      glBindBuffer(GL_ARRAY_BUFFER, rect_vbo_);
      glBufferData(GL_ARRAY_BUFFER, verts.size() * sizeof(float), verts.data(), GL_STREAM_DRAW);
      const Eigen::Matrix3f ray = ray_d.cast<float>();
      for (const auto& [code, v] : variants) {
        const auto [first, count] = ranges[code];
        if (count == 0) continue;
        Program* surf = &Surface(v.kind, v.skin, kDeferred, v.features);
        surf->Use();
        if (SetFrameUniformsOnce(surf, mvp, X_CA, cam)) {
          glUniformMatrix3fv(surf->Loc("u_ray"), 1, GL_FALSE, ray.data());
          glUniform1f(surf->Loc("u_height"), static_cast<float>(H));
          glUniform1i(surf->Loc("u_env_row0"), env_row0_);
          glUniform1i(surf->Loc("u_g_normal"), 4);
          glUniform1i(surf->Loc("u_g_z"), 5);
          glUniform1i(surf->Loc("u_g_id"), 6);
          glUniform1i(surf->Loc("u_materials"), 7);
        }
        if (v.kind == kTarmac || v.kind == kHangarFloor) {  // (the ground's material row 0)
          const Material& m = ground_.material;
          glUniform4f(surf->Loc("u_ground_m0"), m.albedo[0], m.albedo[1], m.albedo[2], m.roughness);
          glUniform4f(surf->Loc("u_ground_m1"), m.metallic, m.specular, 0.0f, 0.0f);
        }
        glStencilFunc(GL_EQUAL, code, 0xFF);
        glDrawArrays(GL_TRIANGLES, first, count);
        if (prof_.level >= 2) {  // per variant: shade_k<kind>s<skin>
          char label[32];
          std::snprintf(label, sizeof(label), "shade_k%ds%df%d", v.kind, v.skin, v.features);
          prof_.Mark(label);
        }
      }
      glStencilMask(0xFF);
      glDisable(GL_STENCIL_TEST);
      glEnable(GL_DEPTH_TEST);
      prof_.Mark("shade");
      // Sky where nothing was drawn (the GT buffers were cleared to id 0, z +inf: the same).
      if (sky) DrawSky(&sky_, X_AC, k, W, H, cx, cy, /*by_stencil=*/true);
    } else {
      // Forward MSAA RGB pass; the GT comes from a single-sample pass below.
      glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
      const float black[4] = {0, 0, 0, 1};
      glClearBufferfv(GL_COLOR, 0, black);
      glClearBufferfv(GL_DEPTH, 0, &clear_depth);
      Program* current = nullptr;
      const size_t indices0 = drawn_indices_;
      for (const GpuPart* p : sorted) {
        if (p == &ground_ && !env_.draw_ground) continue;
        if (p->chunks.empty() || view.Classify(p->box) == 0) continue;
        // One specialized surface program per material class (see SurfaceKey); the per-frame
        // uniforms are set once per variant and frame.
        Program* surf = &Surface(*p, false);
        if (surf != current) {
          surf->Use();
          current = surf;
          SetFrameUniformsOnce(surf, mvp, X_CA, cam);
        }
        SetMaterial(surf, *p, false);
        Draw(*p, view, cam_cull);
      }
      main_indices = drawn_indices_ - indices0;
      end_query("main");
      if (sky) DrawSky(&sky_, X_AC, k, W, H, cx, cy, /*by_stencil=*/false);
    }
    prof_.Mark("sky");
    if (!single_pass) {
      glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa_fbo_);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve_fbo_);
      glBlitFramebuffer(0, 0, W, H, 0, 0, W, H, GL_COLOR_BUFFER_BIT, GL_NEAREST);
      // Exact ground truth at pixel centres, single-sample.
      glBindFramebuffer(GL_FRAMEBUFFER, gt_fbo_);
      GtDrawBuffers(false);
      glClearBufferfv(GL_DEPTH, 0, &clear_depth);
      ClearGt(1);
      gt_.Use();
      glUniformMatrix4fv(gt_.Loc("u_mvp"), 1, GL_FALSE, mvp.cast<float>().eval().data());
      SetZRow(&gt_, X_CA);
      for (const GpuPart* p : sorted) {
        if (p == &ground_ && !env_.draw_ground) continue;
        glUniform1ui(gt_.Loc("u_id"), p->id);
        Draw(*p, view, cam_cull);
      }
    }
    CheckGl("render passes");

    // Read back (GL rows bottom-up).
    // Buffers kept across frames (fresh multi-MB allocations cost page faults every frame).
    std::vector<uint8_t>& rgba = rgba_buf_;
    std::vector<uint16_t>& ids = ids_buf_;
    std::vector<float>& depth = depth_buf_;
    rgba.resize(static_cast<size_t>(W) * H * 4);
    ids.resize(static_cast<size_t>(W) * H);
    depth.resize(static_cast<size_t>(W) * H);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, single_pass ? gt_fbo_ : resolve_fbo_);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glBindFramebuffer(GL_READ_FRAMEBUFFER, gt_fbo_);
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, W, H, GL_RED_INTEGER, GL_UNSIGNED_SHORT, ids.data());
    glReadBuffer(GL_COLOR_ATTACHMENT2);
    glReadPixels(0, 0, W, H, GL_RED, GL_FLOAT, depth.data());
    CheckGl("read back");
    prof_.Mark("readback");

    RasterFrame frame;
    frame.width = k.width;
    frame.height = k.height;
    frame.triangles = main_indices / 3;
    if (early_job_.valid()) {  // (StartEarlyCoverage's thread draws the early coverage)
      Resample(k, W, H, rgba, ids, depth, &frame);
      prof_.Mark("remap", false);
      FinishEarlyCoverage();
      prof_.Mark("early_coverage_wait", false);
    } else if (prof_.level >= 2) {  // serialized, to time each
      Resample(k, W, H, rgba, ids, depth, &frame);
      prof_.Mark("remap", false);
      DrawEarlyCoverage(view, cam_cull, mvp, X_CA, W, H);
      prof_.Mark("early_coverage");
    } else {
      // The frame is resampled on the worker threads while this thread draws the occlusion
      // coverage of the items in view (DrawEarlyCoverage: GL, independent of the image).
      // llvmpipe bins on this thread with its own threads idle, and rasterizes with this one
      // waiting: alone, the coverage pass kept a core idle for most of its time.
      std::future<void> resampled =
          std::async(std::launch::async, [&] { Resample(k, W, H, rgba, ids, depth, &frame); });
      try {
        DrawEarlyCoverage(view, cam_cull, mvp, X_CA, W, H);
        glFlush();
      } catch (...) {
        resampled.wait();
        throw;
      }
      resampled.get();
    }
    prof_.Mark("resample", false);
    const auto t1 = Clock::now();
    GroundTruth(k, W, H, view, cam_cull, mvp, X_CA, &frame);
    const auto t2 = Clock::now();
    prof_.Flush();
    frame.render_ms = Ms(t0, t1);
    frame.ground_truth_ms = Ms(t1, t2);
    return frame;
  }

 private:
  void MakeCurrent() {
    if (!OSMesaMakeCurrent(ctx_, dummy_.data(), GL_UNSIGNED_BYTE, 16, 16))
      throw RuntimeFailure("OSMesaMakeCurrent failed");
  }
  void MakeCovCurrent() {
    if (!OSMesaMakeCurrent(cov_ctx_, cov_dummy_.data(), GL_UNSIGNED_BYTE, 16, 16))
      throw RuntimeFailure("OSMesaMakeCurrent (coverage context) failed");
  }
  // The model parts' vertex arrays in the coverage context (vertex arrays are not shared).
  void CreateCovVaos() {
    if (!cov_ctx_) return;
    MakeCovCurrent();
    for (GpuPart& g : parts_) {
      if (!g.vbo) continue;
      glGenVertexArrays(1, &g.cov_vao);
      glBindVertexArray(g.cov_vao);
      glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
      PartVertexLayout();
      glBindVertexArray(0);
    }
    CheckGl("coverage vertex arrays");
    MakeCurrent();
  }
  void FreeCovObjects(bool fbo) {
    if (!cov_ctx_) return;
    MakeCovCurrent();
    for (GpuPart& g : parts_)
      if (g.cov_vao) glDeleteVertexArrays(1, &g.cov_vao), g.cov_vao = 0;
    if (fbo && cov_fbo_) glDeleteFramebuffers(1, &cov_fbo_), cov_fbo_ = 0;
    MakeCurrent();
  }

  // `chunked`: the mesh's ChunkMesh when the caller has it already.
  GpuPart Upload(const std::string& name, const TriangleMesh& mesh, const std::string& material, uint16_t id,
                 std::shared_ptr<const ChunkedMesh> chunked = nullptr) {
    GpuPart g;
    g.id = id;
    const Material* m = FindMaterial(material);
    if (material == kEmissiveMaterial) {
      g.kind = kEmissive;
      g.casts = false;
      m = FindMaterial("paint_white");
    }
    g.material = m ? *m : MaterialLibrary().front();
    if (mesh.Empty()) return g;
    std::vector<float> verts(mesh.positions.size() * 6);
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        verts[6 * i + a] = mesh.positions[i][a];
        verts[6 * i + 3 + a] = i < mesh.normals.size() ? mesh.normals[i][a] : (a == 2 ? 1.0f : 0.0f);
      }
      g.box.extend(mesh.positions[i]);
    }
    if (!chunked) chunked = ChunkMesh(mesh);
    const std::vector<uint32_t>& indices = chunked->indices;
    g.chunks = chunked->chunks;
    g.has_whole = chunked->has_whole;
    g.whole = chunked->whole;
    g.cull_back = MayCullBackFaces(name, mesh);
    glGenVertexArrays(1, &g.vao);
    glBindVertexArray(g.vao);
    glGenBuffers(1, &g.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
    glBufferData(GL_ARRAY_BUFFER, verts.size() * sizeof(float), verts.data(), GL_STATIC_DRAW);
    glGenBuffers(1, &g.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, indices.size() * sizeof(uint32_t), indices.data(), GL_STATIC_DRAW);
    PartVertexLayout();
    glBindVertexArray(0);
    return g;
  }
  // The bound vertex array reads position (0) and normal (1) interleaved from the bound
  // GL_ARRAY_BUFFER (Upload's layout).
  static void PartVertexLayout() {
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
  }

  void Free(GpuPart* p) {
    if (p->vao) glDeleteVertexArrays(1, &p->vao);
    if (p->vbo) glDeleteBuffers(1, &p->vbo);
    if (p->ibo) glDeleteBuffers(1, &p->ibo);
    *p = GpuPart{};
  }

  void BuildGround() {
    // A 6 km square in 24x24 cells (small triangles keep the interpolated position precise).
    TriangleMesh m;
    const int cells = 24;
    const double half = 3000;
    for (int j = 0; j <= cells; ++j)
      for (int i = 0; i <= cells; ++i)
        m.AddVertex({-half + 2 * half * i / cells, -half + 2 * half * j / cells, 0}, {0, 0, 1});
    for (int j = 0; j < cells; ++j)
      for (int i = 0; i < cells; ++i) {
        const int a = j * (cells + 1) + i;
        m.AddTriangle(a, a + 1, a + cells + 2);
        m.AddTriangle(a, a + cells + 2, a + cells + 1);
      }
    Free(&ground_);
    ground_ = Upload("ground", m, "tarmac_asphalt", kGroundInstanceId);
    ground_.casts = false;
  }

  void RebuildEnvironment() {
    for (GpuPart& p : env_parts_) Free(&p);
    env_parts_.clear();
    env_model_ = BuildEnvironmentClutter(env_, model_bounds_);
    for (size_t i = 0; i < env_model_.parts.size() && i < 65535u - kClutterInstanceIdBase; ++i) {
      const Part& part = env_model_.parts[i];
      GpuPart g = Upload(part.name, part.mesh, part.material, static_cast<uint16_t>(kClutterInstanceIdBase + i));
      // Hangar walls/roof would black out the overhead key light: they do not cast.
      if (part.name.rfind("env/hangar_", 0) == 0) g.casts = false;
      env_parts_.push_back(std::move(g));
    }
    const bool hangar = env_.site == RasterSite::kHangar;
    ground_.material = *FindMaterial(hangar ? "hangar_concrete" : "tarmac_asphalt");
    ground_.kind = hangar ? kHangarFloor : kTarmac;
    lighting_ = ComputeLighting(env_, model_bounds_);
    materials_dirty_ = true;
    global_shadow_.valid = false;
    BakeGround();
  }

  // Ground noise textures (tarmac grain, stains, oil, marking wear; hangar grain and cloud):
  // baked once per rasterizer on the GL side, mipmapped, tiling (shaders.cc).
  void BakeGround() {
    if (ground_fine_tex_) return;
    Program bake = Link(raster_internal::kSkyVertexShader, raster_internal::kGroundBakeFragmentShader);
    GLuint fbo = 0;
    glGenFramebuffers(1, &fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glDisable(GL_DEPTH_TEST);
    bake.Use();
    glBindVertexArray(empty_vao_);
    for (int layer = 0; layer < 2; ++layer) {
      const int size = layer == 0 ? raster_internal::kGroundFineSize : raster_internal::kGroundCoarseSize;
      const float tile = layer == 0 ? raster_internal::kGroundFineTileM : raster_internal::kGroundCoarseTileM;
      GLuint& tex = layer == 0 ? ground_fine_tex_ : ground_coarse_tex_;
      glGenTextures(1, &tex);
      glBindTexture(GL_TEXTURE_2D, tex);
      glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, size, size, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
      // The fine tile is read half a level blurrier (shaders.cc GroundFine: a sampler bias
      // keeps llvmpipe's per-quad level selection).
      if (layer == 0) glTexParameterf(GL_TEXTURE_2D, GL_TEXTURE_LOD_BIAS, 0.5f);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, tex, 0);
      const GLenum buf = GL_COLOR_ATTACHMENT0;
      glDrawBuffers(1, &buf);
      CheckFbo("ground bake");
      glViewport(0, 0, size, size);
      glUniform1i(bake.Loc("u_layer"), layer);
      glUniform1f(bake.Loc("u_tile"), tile);
      glUniform1f(bake.Loc("u_size"), static_cast<float>(size));
      glDrawArrays(GL_TRIANGLES, 0, 3);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, 0, 0);
      glGenerateMipmap(GL_TEXTURE_2D);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDeleteFramebuffers(1, &fbo);
    glDeleteProgram(bake.id);
    glEnable(GL_DEPTH_TEST);
    CheckGl("ground bake");
  }

  // Surface shader variant of a part for the current lighting and shadow state. The variant's
  // compile-time constants select the material code (ground kind, skin class), the PCF kernel
  // and the shadow cascades; the output is the same as one shader branching on uniforms.
  // mode: kForward (RGB only, MSAA pass), kForwardGt (RGB + GT by MRT) or kDeferred (screen-space
  // shading of one variant from the G-buffer).
  enum SurfaceMode { kForward = 0, kForwardGt = 1, kDeferred = 2 };
  static int VariantKind(const GpuPart& p) { return p.kind; }
  static int VariantSkin(const GpuPart& p) { return p.kind == kSurface ? p.skin : 0; }
  // Stencil code of a part's variant in the deferred path (1..31; 0 = nothing drawn).
  static int VariantCode(const GpuPart& p) { return 1 + VariantKind(p) * 8 + VariantSkin(p); }
  // Whether vertex v of a fuselage skin mesh lies on the regular part of the skin chart: at
  // least 0.25 m from the axis, its normal pointing away from it (radial within 60 degrees).
  // Elsewhere (the tail cone's upswept end, whose section no longer holds the axis, end caps)
  // the chart folds: two skin points share a texel.
  bool OnSkinChart(const TriangleMesh& m, uint32_t v) const {
    const Eigen::Vector3f& p = m.positions[v];
    const Eigen::Vector2f r(p.y(), p.z() - skin_.axis_z);
    if (r.norm() < 0.25f || v >= m.normals.size()) return false;
    const Eigen::Vector3f& n = m.normals[v];
    return Eigen::Vector2f(n.y(), n.z()).dot(r.normalized()) > 0.5f * n.norm();
  }
  // Whether a fuselage chunk's full triangles all lie on the regular part of the chart
  // (kSkinFeatureChart).
  bool OnSkinChart(const TriangleMesh& m, const std::vector<uint32_t>& indices, const Chunk& ch) const {
    for (GLsizei i = 0; i < ch.count; ++i)
      if (!OnSkinChart(m, indices[ch.first + i])) return false;
    return true;
  }
  // Skin classes whose chunks are tagged with the skin features reaching them.
  static bool HasSkinFeatures(int skin) {
    return skin == raster_internal::kSkinFuselage || skin == raster_internal::kSkinWing || skin == raster_internal::kSkinFin;
  }
  // The stencil code of a tagged skin chunk (surface kind): 32 + 16 x (skin - 1) + features
  // (with kSkinFeatureChart), 32..79, above every VariantCode.
  static int SkinCode(const GpuPart& p, int features) { return 32 + 16 * (p.skin - 1) + features; }
  struct Variant {
    int kind = kSurface, skin = raster_internal::kSkinNone, features = raster_internal::kSkinFeaturesAll;
    std::vector<std::array<int, 4>> rects;  // window rectangles {x0, y0, x1, y1} of its chunks
    void Add(const Eigen::AlignedBox2d& r) {
      if (r.isEmpty() || r.volume() <= 0) return;
      rects.push_back({static_cast<int>(r.min().x()), static_cast<int>(r.min().y()), static_cast<int>(r.max().x()),
                       static_cast<int>(r.max().y())});
    }
  };
  // Whether the rivet rows can show on a chunk in this view: the footprint of a pixel at depth
  // z is at least z * rivet_fp_per_m_ (the tangent-plane step per pixel, |dp/du| >= z / (fx
  // sqrt(1 + x_n^2)) at normalized image x_n), and the rows fade out completely at
  // kSkinRivetFadeEnd radii (1 % margin).
  bool RivetsReach(const Eigen::AlignedBox3f& b) const {
    const double z = PlaneMin(camera_lod_.depth_row, b);
    return z * rivet_fp_per_m_ < 1.01 * raster_internal::kSkinRivetFadeEnd * raster_internal::kSkinRivetRadiusM;
  }
  Program& Surface(const GpuPart& p, bool with_gt) {
    return Surface(VariantKind(p), VariantSkin(p), with_gt ? kForwardGt : kForward);
  }
  Program& Surface(int kind, int skin, SurfaceMode mode, int features = raster_internal::kSkinFeaturesAll) {
    const bool sun = lighting_.sun_e.maxCoeff() > 0;
    const bool soft = lighting_.pcf_radius > 2.0f;
    const bool cascade1 = sun && detail_shadow_.valid;
    const bool spots = !lighting_.spots.empty();
    // (Only the fuselage has doors, grime extras and placards; the lifting skins have rivets.)
    if (!HasSkinFeatures(skin)) features = raster_internal::kSkinFeaturesAll;
    if (skin != raster_internal::kSkinFuselage) features |= raster_internal::kSkinFeaturesAll & ~raster_internal::kSkinFeatureRivets;
    const int door_slots =
        skin == raster_internal::kSkinFuselage && (features & raster_internal::kSkinFeatureDoors) ? skin_door_slots_ : 0;
    const bool rivets = features & raster_internal::kSkinFeatureRivets, grime = features & raster_internal::kSkinFeatureGrime;
    // The baked ground shadow serves the ground where the global map is the only cascade.
    const bool ground_bake = (kind == kTarmac || kind == kHangarFloor) && sun && !cascade1 && ground_shadow_valid_;
    const bool skin_bake = kind == kSurface && skin == raster_internal::kSkinFuselage && sun && !cascade1 &&
                           skin_shadow_valid_ && (features & raster_internal::kSkinFeatureChart);
    const int key = kind | (skin << 2) | (mode << 6) | (sun << 8) | (soft << 9) | (cascade1 << 10) | (spots << 11) |
                    (door_slots << 12) | (ground_bake << 16) | (rivets << 17) | (grime << 18) | (skin_bake << 19);
    auto it = surfaces_.find(key);
    if (it != surfaces_.end()) return it->second;
    const std::string defs = "#define SURF_KIND " + std::to_string(kind) + "\n#define SURF_SKIN " +
                             std::to_string(skin) + "\n#define SURF_SUN " + std::to_string(int(sun)) +
                             "\n#define SURF_PCF_SOFT " + std::to_string(int(soft)) + "\n#define SURF_CASCADE1 " +
                             std::to_string(int(cascade1)) + "\n#define SURF_GROUND_BAKE " +
                             std::to_string(int(ground_bake)) + "\n#define SURF_SKIN_BAKE " +
                             std::to_string(int(skin_bake)) + "\n#define SURF_SPOTS " + std::to_string(int(spots)) +
                             "\n#define GROUND_FINE_TILE " +
                             std::to_string(raster_internal::kGroundFineTileM) + "\n#define GROUND_COARSE_TILE " +
                             std::to_string(raster_internal::kGroundCoarseTileM) + "\n#define SKIN_DOOR_SLOTS " +
                             std::to_string(door_slots) + "\n#define SKIN_RIVETS " + std::to_string(int(rivets)) +
                             "\n#define SKIN_GRIME_EXTRA " + std::to_string(int(grime)) + "\n#define SKIN_RIVET_R " +
                             std::to_string(raster_internal::kSkinRivetRadiusM) + "\n" +
                             (mode == kDeferred ? "#define DEFERRED\n" : "");
    Program prog = Link(mode == kDeferred ? raster_internal::kRectVertexShader : raster_internal::kMeshVertexShader,
                        WithHeader(raster_internal::kSurfaceFragmentShader, mode == kForwardGt, defs));
    return surfaces_.emplace(key, std::move(prog)).first->second;
  }

  // Back-face culling planes of a camera pass from X_CA: a chunk's box must lie kCullMinDepthM
  // in front of the camera (the camera is then outside it and the near plane clips none of
  // its triangles).
  static constexpr double kCullMinDepthM = 0.5;
  static CullPlanes CameraCull(const Eigen::Isometry3d& X_CA) {
    Eigen::Vector4d z_row = X_CA.matrix().row(2).transpose();
    z_row[3] -= kCullMinDepthM;
    return CullPlanes{{z_row}};
  }

  // Draws the chunks of p inside frustum f in index order. With `cull`, a part whose back faces
  // may be culled (GpuPart::cull_back) is drawn with GL_CULL_FACE in its chunks clear of the
  // planes (per chunk: in a close view most of the fuselage is far enough), so llvmpipe drops
  // its back faces in triangle setup, before binning and rasterization. Consecutive chunks
  // with the same state go to one glMultiDrawElements, in order (the depth test keeps the
  // first of equal depths).
  // (Skipping wholly back-facing chunks on the CPU, by per-chunk normal cones over 256-triangle
  // chunks split by normal as well as position, was measured too: 28 % fewer triangles sent in
  // the bench view, but no less time on the calling thread, llvmpipe's vertex shading being
  // cheap next to its setup; so it is not done.)
  // Each chunk is drawn at the level of detail that the pass's rule (lod_rule_, set by the pass:
  // camera or sun) allows; with no rule, at full detail.
  // codes: per chunk, the G-buffer's variant code to draw it with (u_code), or null to keep
  // the current one. cov: drawing in the coverage context (its vertex arrays and scratch).
  void Draw(const GpuPart& p, const Frustum& f, const CullPlanes* cull = nullptr, const uint8_t* codes = nullptr,
            DrawScratch* cov = nullptr) const {
    if (p.chunks.empty()) return;
    const int c = f.Classify(p.box);
    if (c == 0) return;
    size_t& drawn_indices = cov ? cov->drawn : drawn_indices_;
    const LodRule* const lod_rule = cov ? cov->lod : lod_rule_;
    glBindVertexArray(cov ? p.cov_vao : p.vao);
    if (lod_rule && p.has_whole && !codes) {
      GLuint first;
      GLsizei count;
      p.whole.Level(lod_rule->AllowedM(p.whole.box), &first, &count);
      size_t chunked = 0;  // the chunks in view (full detail: a compact part's chunks have no levels)
      for (const Chunk& ch : p.chunks)
        if (c == 2 || f.Classify(ch.box) != 0) chunked += ch.count;
      if (static_cast<size_t>(count) < chunked) {  // the whole part at its level
        const bool culled = cull && p.cull_back && cull->Clear(p.box);
        if (culled) glEnable(GL_CULL_FACE);
        if (count > 0)
          glDrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT,
                         reinterpret_cast<const void*>(static_cast<uintptr_t>(first) * sizeof(uint32_t)));
        if (culled) glDisable(GL_CULL_FACE);
        drawn_indices += count;
        return;
      }
    }
    if (c == 2 && !(cull && p.cull_back) && !lod_rule && !codes) {
      glDrawElements(GL_TRIANGLES, p.chunks.back().first + p.chunks.back().count, GL_UNSIGNED_INT, nullptr);
      drawn_indices += p.chunks.back().first + p.chunks.back().count;
      return;
    }
    std::vector<GLsizei>& counts = cov ? cov->counts : draw_counts_;
    std::vector<const void*>& offsets = cov ? cov->offsets : draw_offsets_;
    counts.clear();
    offsets.clear();
    bool run_culled = false;
    auto flush = [&] {
      if (counts.empty()) return;
      if (run_culled) glEnable(GL_CULL_FACE);
      glMultiDrawElements(GL_TRIANGLES, counts.data(), GL_UNSIGNED_INT, offsets.data(),
                          static_cast<GLsizei>(counts.size()));
      if (run_culled) glDisable(GL_CULL_FACE);
      counts.clear();
      offsets.clear();
    };
    GLuint run_end = 0;  // index after the last chunk drawn
    int run_code = -1;
    for (size_t ci = 0; ci < p.chunks.size(); ++ci) {
      const Chunk& ch = p.chunks[ci];
      if (c != 2 && f.Classify(ch.box) == 0) continue;
      const bool culled = cull && p.cull_back && cull->Clear(ch.box);
      if (culled != run_culled) {
        flush();
        run_culled = culled;
      }
      if (codes && codes[ci] != run_code) {  // (the G-buffer pass: its variant code)
        flush();
        run_code = codes[ci];
        glUniform1ui(gbuf_code_loc_, run_code);
      }
      GLuint first = ch.first;
      GLsizei count = ch.count;
      if (lod_rule) ch.Level(lod_rule->AllowedM(ch.box), &first, &count);
      if (count == 0) continue;
      if (!counts.empty() && run_end == first) {
        counts.back() += count;
      } else {
        counts.push_back(count);
        offsets.push_back(reinterpret_cast<const void*>(static_cast<uintptr_t>(first) * sizeof(uint32_t)));
      }
      run_end = first + count;
      drawn_indices += count;
    }
    flush();
  }

  // Material rows of the deferred shader (u_materials, 5 RGBA32F texels per row: albedo +
  // roughness, metallic + specular + shading[4..5], part box min, part box max, shading[0..3]):
  // row 0 the ground, row id the model part with instance id `id`, rows env_row0_ + k the
  // clutter parts.
  void RebuildMaterials() {
    if (!materials_dirty_ && materials_tex_) return;
    materials_dirty_ = false;
    const size_t rows = 1 + parts_.size() + env_parts_.size();
    env_row0_ = static_cast<int>(1 + parts_.size());
    const size_t texels = rows * 5;
    const int tw = 1024, th = static_cast<int>((texels + tw - 1) / tw);
    std::vector<float> data(static_cast<size_t>(tw) * th * 4, 0.0f);
    auto put = [&](size_t row, const GpuPart& g) {
      float* t = &data[row * 20];
      const Material& m = g.material;
      t[0] = m.albedo[0], t[1] = m.albedo[1], t[2] = m.albedo[2], t[3] = m.roughness;
      t[4] = m.metallic, t[5] = m.specular, t[6] = g.shading[4], t[7] = g.shading[5];
      for (int a = 0; a < 4; ++a) t[16 + a] = g.shading[a];
      if (!g.box.isEmpty())
        for (int a = 0; a < 3; ++a) t[8 + a] = g.box.min()[a], t[12 + a] = g.box.max()[a];
    };
    put(0, ground_);
    for (size_t i = 0; i < parts_.size(); ++i) put(1 + i, parts_[i]);
    for (size_t i = 0; i < env_parts_.size(); ++i) put(env_row0_ + i, env_parts_[i]);
    if (!materials_tex_) glGenTextures(1, &materials_tex_);
    glActiveTexture(GL_TEXTURE7);
    glBindTexture(GL_TEXTURE_2D, materials_tex_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, tw, th, 0, GL_RGBA, GL_FLOAT, data.data());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glActiveTexture(GL_TEXTURE0);
  }

  // Window-pixel rectangle (integer bounds, GL origin) covering the projection of box b, or
  // the whole target when a corner is not in front of the camera.
  static Eigen::AlignedBox2d WindowRect(const Eigen::AlignedBox3f& b, const Eigen::Matrix4d& mvp,
                                        const Eigen::Isometry3d& X_CA, int W, int H) {
    Eigen::AlignedBox2d r(Eigen::Vector2d(0, 0), Eigen::Vector2d(W, H)), out;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p = b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c)).cast<double>();
      if ((X_CA * p).z() < 1e-3) return r;
      const Eigen::Vector4d q = mvp * p.homogeneous();
      out.extend(Eigen::Vector2d((q.x() / q.w() + 1) * 0.5 * W, (q.y() / q.w() + 1) * 0.5 * H));
    }
    out.min() = (out.min().array() - 2).floor().matrix();
    out.max() = (out.max().array() + 2).ceil().matrix();
    out = out.intersection(r);
    return out.isEmpty() ? Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0)) : out;
  }

  // glScissor to a window rectangle (GL origin, integer bounds).
  static void Scissor(const Eigen::AlignedBox2d& r) {
    glScissor(static_cast<GLint>(r.min().x()), static_cast<GLint>(r.min().y()),
              static_cast<GLsizei>(r.max().x() - r.min().x()), static_cast<GLsizei>(r.max().y() - r.min().y()));
  }

  // Window-pixel rectangle (GL origin, integer bounds, 2 px margin) covering the pixels whose
  // ray (the shaders' u_ray (u, v, 1), frame A) has a z component `below` ? <= tau : >= tau.
  // The ray's z is affine in the window position, so the region is the target clipped by a
  // half-plane. Empty when no pixel qualifies.
  static Eigen::AlignedBox2d RayZRect(const Eigen::Matrix3d& ray, int W, int H, bool below, double tau) {
    // z(x, y) = r . (x - 0.5, H - y - 0.5, 1) for window position (x, y).
    const Eigen::RowVector3d r = ray.row(2);
    auto f = [&](const Eigen::Vector2d& q) {
      const double z = r.dot(Eigen::Vector3d(q.x() - 0.5, H - q.y() - 0.5, 1.0)) - tau;
      return below ? -z : z;  // >= 0 inside
    };
    const Eigen::Vector2d c[4] = {{0, 0}, {double(W), 0}, {double(W), double(H)}, {0, double(H)}};
    Eigen::AlignedBox2d out;
    for (int i = 0; i < 4; ++i) {  // Sutherland-Hodgman on the target's four edges
      const Eigen::Vector2d& a = c[i];
      const Eigen::Vector2d& b = c[(i + 1) % 4];
      const double fa = f(a), fb = f(b);
      if (fa >= 0) out.extend(a);
      if ((fa >= 0) != (fb >= 0)) out.extend(a + (b - a) * (fa / (fa - fb)));
    }
    if (out.isEmpty()) return out;
    out.min() = (out.min().array() - 2).floor().matrix();
    out.max() = (out.max().array() + 2).ceil().matrix();
    return out.intersection(Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(W, H)));
  }

  // G-buffer textures on units 4 (normal), 5 (z_C), 6 (id); materials on 7.
  void BindGBuffer() {
    const GLuint tex[4] = {gt_normal_, gt_z_, gt_id_, materials_tex_};
    for (int i = 0; i < 4; ++i) {
      glActiveTexture(GL_TEXTURE4 + i);
      glBindTexture(GL_TEXTURE_2D, tex[i]);
    }
    glActiveTexture(GL_TEXTURE0);
  }

  // GT target draw buffers: colour + id + z (single-pass MRT) or id + z only.
  void GtDrawBuffers(bool with_color) {
    const GLenum bufs[3] = {with_color ? GLenum(GL_COLOR_ATTACHMENT0) : GLenum(GL_NONE), GL_COLOR_ATTACHMENT1,
                            GL_COLOR_ATTACHMENT2};
    glDrawBuffers(3, bufs);
  }

  void ClearGt(int first_buffer) {
    const GLuint zero[4] = {0, 0, 0, 0};
    const float inf[4] = {std::numeric_limits<float>::infinity(), 0, 0, 0};
    glClearBufferuiv(GL_COLOR, first_buffer, zero);
    glClearBufferfv(GL_COLOR, first_buffer + 1, inf);
  }

  void SetZRow(Program* p, const Eigen::Isometry3d& X_CA) {
    const Eigen::Vector4f zrow = X_CA.matrix().row(2).transpose().cast<float>();
    glUniform4fv(p->Loc("u_zrow"), 1, zrow.data());
  }

  // The view, light and skin uniforms of a surface variant, set once per frame (a variant
  // keeps them between its draws). @return true when they were set now (first use this frame).
  bool SetFrameUniformsOnce(Program* surf, const Eigen::Matrix4d& mvp, const Eigen::Isometry3d& X_CA,
                            const Eigen::Vector3d& cam) {
    uint64_t& stamp = surface_frame_[surf->id];
    if (stamp == frame_counter_) return false;
    stamp = frame_counter_;
    SetViewUniforms(surf, mvp, X_CA, cam);
    SetLightUniforms(surf);
    SetSkinUniforms(surf);
    return true;
  }

  void SetViewUniforms(Program* p, const Eigen::Matrix4d& mvp, const Eigen::Isometry3d& X_CA,
                       const Eigen::Vector3d& cam) {
    glUniformMatrix4fv(p->Loc("u_mvp"), 1, GL_FALSE, mvp.cast<float>().eval().data());
    SetZRow(p, X_CA);
    const Eigen::Vector3f c = cam.cast<float>();
    glUniform3fv(p->Loc("u_cam"), 1, c.data());
  }

  void SetSkyUniforms(Program* p) {
    const Lighting& l = lighting_;
    glUniform3fv(p->Loc("u_sun_dir"), 1, l.sun_dir.data());
    glUniform3fv(p->Loc("u_sky_zenith"), 1, l.sky_zenith.data());
    glUniform3fv(p->Loc("u_sky_horizon"), 1, l.sky_horizon.data());
    glUniform3fv(p->Loc("u_sky_below"), 1, l.sky_below.data());
    glUniform3fv(p->Loc("u_sun_disc"), 1, l.sun_disc.data());
    glUniform3fv(p->Loc("u_sun_glow"), 1, l.sun_glow.data());
    glUniform1f(p->Loc("u_exposure"), l.exposure);
  }

  void SetLightUniforms(Program* p) {
    const Lighting& l = lighting_;
    SetSkyUniforms(p);
    glUniform3fv(p->Loc("u_sun_e"), 1, l.sun_e.data());
    glUniform3fv(p->Loc("u_amb_top"), 1, l.amb_top.data());
    glUniform3fv(p->Loc("u_amb_bottom"), 1, l.amb_bottom.data());
    glUniform1f(p->Loc("u_env_blur"), l.env_blur);
    glUniform1f(p->Loc("u_pcf_radius"), l.pcf_radius);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, atlas_tex_);
    glUniform1i(p->Loc("u_shadow"), 0);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, ground_shadow_tex_);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, ground_fine_tex_);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, ground_coarse_tex_);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(p->Loc("u_ground_fine"), 2);
    glUniform1i(p->Loc("u_ground_coarse"), 3);
    glUniform1i(p->Loc("u_ground_shadow"), 1);
    glActiveTexture(GL_TEXTURE8);
    glBindTexture(GL_TEXTURE_2D, skin_shadow_tex_[0]);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(p->Loc("u_skin_shadow"), 8);
    glUniformMatrix4fv(p->Loc("u_shadow_mat0"), 1, GL_FALSE, ShadowLookup(global_shadow_).data());
    glUniformMatrix4fv(p->Loc("u_shadow_mat1"), 1, GL_FALSE, ShadowLookup(detail_shadow_).data());
    glUniform4fv(p->Loc("u_shadow_rect0"), 1, AtlasRect(global_shadow_).data());
    glUniform4fv(p->Loc("u_shadow_rect1"), 1, AtlasRect(detail_shadow_).data());
    glUniform2f(p->Loc("u_shadow_texel"), global_shadow_.texel_m, detail_shadow_.texel_m);
    const int ns = static_cast<int>(l.spots.size());
    glUniform1i(p->Loc("u_num_spots"), ns);
    for (int i = 0; i < ns; ++i) {
      const SpotLight& s = l.spots[i];
      const std::string idx = "[" + std::to_string(i) + "]";
      const Eigen::Vector3f pos = s.p_A.cast<float>(), dir = s.direction_A.normalized().cast<float>();
      const Eigen::Vector3f in = (s.color * s.intensity).cast<float>();
      glUniform3fv(p->Loc("u_spot_pos" + idx), 1, pos.data());
      glUniform3fv(p->Loc("u_spot_dir" + idx), 1, dir.data());
      const double outer = s.cone_half_angle_rad, inner = std::max(0.0, outer - std::max(1e-3, s.softness_rad));
      glUniform2f(p->Loc("u_spot_cos" + idx), static_cast<float>(std::cos(outer)), static_cast<float>(std::cos(inner)));
      glUniform3fv(p->Loc("u_spot_i" + idx), 1, in.data());
    }
  }

  // The doors whose weathering (shaders.cc FuselageSkin) can reach into the view of clip matrix
  // mvp, in the model's order (skin_doors_in_view_), and the number of door slots the fuselage
  // variant tests per pixel (skin_door_slots_: 0, 2, 4, 8 or 12, one compiled variant each). A
  // pixel picks the same door as from the full list (it can only pick a door that reaches it),
  // but an unrolled slot costs every fuselage pixel ~4 ms a 1920 x 1080 frame, and a loop over
  // the doors cost ~45 ms (measured, P3 oxygen bay: 2 of the A320's 10 doors in view).
  void CullSkinDoors(const Eigen::Matrix4d& mvp) {
    const raster_internal::SkinLayout& s = skin_;
    const Frustum view(mvp);  // conservative: without a far plane when mvp has none (reverse z)
    const int n_all = std::min(static_cast<int>(s.doors.size()), raster_internal::kMaxSkinDoors);
    skin_doors_in_view_.clear();
    for (int i = 0; i < n_all; ++i) {
      const raster_internal::SkinDoor& d = s.doors[i];
      // Where door i acts: x in (lo.x - 1, hi.x + 4.5), |z - lo.z| < 2, on its side of the XZ
      // plane (p.y (lo.y + hi.y) > 0) and on the fuselage (|y| < its half width: a box of the
      // whole half-space would meet nearly every frustum by the box-vs-planes test); 1 cm and
      // 20 % larger.
      const float side = d.lo[1] + d.hi[1];
      if (side == 0) continue;  // reaches no pixel
      const float yw = 1.2f * s.radius + 0.01f;
      const Eigen::AlignedBox3f reach(Eigen::Vector3f(d.lo[0] - 1.01f, side > 0 ? 0.0f : -yw, d.lo[2] - 2.01f),
                                      Eigen::Vector3f(d.hi[0] + 4.51f, side > 0 ? yw : 0.0f, d.lo[2] + 2.01f));
      if (view.Classify(reach) != 0) skin_doors_in_view_.push_back(i);
    }
    const int n = static_cast<int>(skin_doors_in_view_.size());
    skin_door_slots_ = n == 0 ? 0 : n <= 2 ? 2 : n <= 4 ? 4 : n <= 8 ? 8 : raster_internal::kMaxSkinDoors;
  }

  // Per-model weathering layout: fuselage axis, APU exhaust and the doors in view (see shaders.h
  // and CullSkinDoors; u_door_hi[k].w = the door's index in the layout, its placards' seed).
  void SetSkinUniforms(Program* p) {
    const raster_internal::SkinLayout& s = skin_;
    glUniform4f(p->Loc("u_fus"), s.axis_z, s.x_begin, s.x_end, s.radius);
    glUniform3f(p->Loc("u_apu"), s.apu[0], s.apu[1], s.apu[2]);
    const int nd = static_cast<int>(skin_doors_in_view_.size());
    glUniform1i(p->Loc("u_num_doors"), nd);
    // Each slot's box and where its door acts (the unused slots match no pixel), one array each.
    using Slots = std::array<std::array<float, 4>, raster_internal::kMaxSkinDoors>;
    Slots lo{}, hi{}, reach;
    reach.fill({1e30f, -1e30f, 0.0f, 0.0f});
    for (int k = 0; k < nd; ++k) {
      const int i = skin_doors_in_view_[k];
      const raster_internal::SkinDoor& d = s.doors[i];
      lo[k] = {d.lo[0], d.lo[1], d.lo[2], d.lo[3]};
      hi[k] = {d.hi[0], d.hi[1], d.hi[2], static_cast<float>(i)};
      reach[k] = {d.lo[0] - 1.0f, d.hi[0] + 4.5f, d.lo[1] + d.hi[1], d.lo[2]};
    }
    if (nd > 0) {
      glUniform4fv(p->Loc("u_door_lo"), nd, lo[0].data());
      glUniform4fv(p->Loc("u_door_hi"), nd, hi[0].data());
    }
    glUniform4fv(p->Loc("u_door_reach"), raster_internal::kMaxSkinDoors, reach[0].data());
    const int ni = std::min(static_cast<int>(s.inlets.size()), raster_internal::kMaxSkinInlets);
    glUniform1i(p->Loc("u_num_inlets"), ni);
    if (ni > 0) glUniform4fv(p->Loc("u_inlet"), ni, s.inlets[0].data());
  }

  void SetMaterial(Program* p, const GpuPart& g, bool with_id) {
    const Material& m = g.material;
    glUniform3fv(p->Loc("u_albedo"), 1, m.albedo);
    glUniform1f(p->Loc("u_rough"), m.roughness);
    glUniform1f(p->Loc("u_metal"), m.metallic);
    glUniform1f(p->Loc("u_spec"), m.specular);
    glUniform3f(p->Loc("u_box_min"), g.box.min().x(), g.box.min().y(), g.box.min().z());
    glUniform3f(p->Loc("u_box_max"), g.box.max().x(), g.box.max().y(), g.box.max().z());
    glUniform4fv(p->Loc("u_shade0"), 1, g.shading.data());
    glUniform2fv(p->Loc("u_shade1"), 1, g.shading.data() + 4);
    if (with_id) glUniform1ui(p->Loc("u_id"), g.id);
  }

  static Mat4f ShadowLookup(const ShadowMap& s) {
    Eigen::Matrix4d B = Eigen::Matrix4d::Identity() * 0.5;
    B(3, 3) = 1;
    B.block<3, 1>(0, 3) = Eigen::Vector3d::Constant(0.5);
    return (B * s.clip).cast<float>();
  }
  // Region of a cascade in atlas texture coordinates: (scale x, scale y, offset x, offset y).
  Eigen::Vector4f AtlasRect(const ShadowMap& s) const {
    if (atlas_w_ <= 0 || s.size <= 0) return Eigen::Vector4f(1, 1, 0, 0);
    return Eigen::Vector4f(float(s.size) / atlas_w_, float(s.size) / atlas_h_, float(s.x0) / atlas_w_, 0.0f);
  }

  // The G-buffer's variant codes (gt_code_) into the bound shading target's stencil, every
  // pixel. (Leaves the stencil test on.)
  void CopyStencil() {
    glDisable(GL_DEPTH_TEST);
    glDrawBuffer(GL_NONE);
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_ALWAYS, 0, 0xFF);
    glStencilOp(GL_REPLACE, GL_REPLACE, GL_REPLACE);
    glStencilMask(0xFF);
    stencil_copy_.Use();
    glActiveTexture(GL_TEXTURE9);
    glBindTexture(GL_TEXTURE_2D, gt_code_);
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(stencil_copy_.Loc("u_code"), 9);
    glBindVertexArray(empty_vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEnable(GL_DEPTH_TEST);
  }

  // by_stencil: the deferred path, whose shading target holds the G-buffer's stencil codes
  // (nonzero wherever something was drawn) and no depth; else the depth test.
  void DrawSky(Program* p, const Eigen::Isometry3d& X_AC, const CameraIntrinsics& k, int W, int H, double cx,
               double cy, bool by_stencil) {
    p->Use();
    SetSkyUniforms(p);
    Eigen::Matrix3d Kp;
    Kp << k.fx, k.skew, cx, 0, k.fy, cy, 0, 0, 1;
    const Eigen::Matrix3f ray = (X_AC.linear() * Kp.inverse()).cast<float>();
    glUniformMatrix3fv(p->Loc("u_ray"), 1, GL_FALSE, ray.data());
    glUniform1f(p->Loc("u_height"), static_cast<float>(H));
    glUniform1f(p->Loc("u_inf"), std::numeric_limits<float>::infinity());
    // The sky shows above the horizon and, with the ground drawn, just below it only beyond the
    // ground's edge (the 3 km square or the far plane): rays whose ground hit lies beyond
    // min(1.5 km, far / 2) along z_C are kept (a margin for the camera's offset and the ray's
    // horizontal stretch at the corners).
    const Eigen::Vector3d cam = X_AC.translation();
    Eigen::AlignedBox2d rect(Eigen::Vector2d(0, 0), Eigen::Vector2d(W, H));
    if (env_.draw_ground && cam.z() > 0)
      rect = RayZRect(X_AC.linear() * Kp.inverse(), W, H, false, -cam.z() / std::min(1500.0, 0.5 * options_.far_m));
    if (rect.isEmpty()) return;
    glEnable(GL_SCISSOR_TEST);
    Scissor(rect);
    glBindVertexArray(empty_vao_);
    if (by_stencil) {
      glDisable(GL_DEPTH_TEST);
      glEnable(GL_STENCIL_TEST);
      glStencilFunc(GL_EQUAL, 0, 0xFF);
      glStencilOp(GL_KEEP, GL_KEEP, GL_KEEP);
      glStencilMask(0);
      glDrawArrays(GL_TRIANGLES, 0, 3);
      glStencilMask(0xFF);
      glDisable(GL_STENCIL_TEST);
      glEnable(GL_DEPTH_TEST);
      glDisable(GL_SCISSOR_TEST);
      return;
    }
    // The triangle sits on the far plane; the depth test keeps it where nothing was drawn.
    glDepthFunc(reverse_z_ ? GL_GEQUAL : GL_LEQUAL);
    glDepthMask(GL_FALSE);
    if (reverse_z_) {
      // gl_Position.z = w maps to depth 1 with ZERO_TO_ONE; the far plane is depth 0 here, so
      // draw the sky with a depth range that puts it at 0.
      glDepthRange(0.0, 0.0);
    }
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glDisable(GL_SCISSOR_TEST);
    glDepthRange(0.0, 1.0);
    glDepthMask(GL_TRUE);
    glDepthFunc(reverse_z_ ? GL_GREATER : GL_LESS);
  }

  // ---- render targets ----
  void FreeTargets() {
    for (GLuint* f : {&msaa_fbo_, &resolve_fbo_, &gt_fbo_, &shade_fbo_, &mask_fbo_}) {
      if (*f) glDeleteFramebuffers(1, f);
      *f = 0;
    }
    for (GLuint* r : {&msaa_color_, &msaa_depth_, &gt_depth_, &shade_stencil_}) {
      if (*r) glDeleteRenderbuffers(1, r);
      *r = 0;
    }
    for (GLuint* t : {&resolve_color_, &gt_color_, &gt_id_, &gt_z_, &gt_normal_, &gt_code_, &mask_tex_}) {
      if (*t) glDeleteTextures(1, t);
      *t = 0;
    }
    target_w_ = target_h_ = 0;
  }

  static GLuint Tex(GLenum internal, GLenum format, GLenum type, int w, int h) {
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexImage2D(GL_TEXTURE_2D, 0, internal, w, h, 0, format, type, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
  }

  static void CheckFbo(const char* what) {
    const GLenum s = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (s != GL_FRAMEBUFFER_COMPLETE)
      throw RuntimeFailure(std::string("rasterizer framebuffer incomplete (") + what + "): 0x" + std::to_string(s));
  }

  void EnsureTargets(int W, int H) {
    if (W == target_w_ && H == target_h_) return;
    FreeTargets();
    ++targets_generation_;
    const GLenum depth_format = reverse_z_ ? GL_DEPTH_COMPONENT32F : GL_DEPTH_COMPONENT24;
    // GT (and single-sample RGB) target: colour, id, z_C, depth; and the deferred path's variant
    // codes.
    glGenFramebuffers(1, &gt_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, gt_fbo_);
    gt_color_ = Tex(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, W, H);
    gt_id_ = Tex(GL_R16UI, GL_RED_INTEGER, GL_UNSIGNED_SHORT, W, H);
    gt_z_ = Tex(GL_R32F, GL_RED, GL_FLOAT, W, H);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gt_color_, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, gt_id_, 0);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT2, GL_TEXTURE_2D, gt_z_, 0);
    gt_normal_ = Tex(GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, W, H);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT3, GL_TEXTURE_2D, gt_normal_, 0);
    gt_code_ = Tex(GL_R8UI, GL_RED_INTEGER, GL_UNSIGNED_BYTE, W, H);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT4, GL_TEXTURE_2D, gt_code_, 0);
    glGenRenderbuffers(1, &gt_depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, gt_depth_);
    glRenderbufferStorage(GL_RENDERBUFFER, depth_format, W, H);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, gt_depth_);
    CheckFbo("ground truth");
    glGenFramebuffers(1, &shade_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, shade_fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, gt_color_, 0);
    // The shading passes test the variant codes as a stencil-only buffer (CopyStencil). The
    // G-buffer pass used to write them as the stencil of its depth-stencil target, whose
    // reversed-Z format (Z32F_S8X24, 64 bits a pixel) llvmpipe tests several times more slowly
    // than an 8-bit stencil; and reading that stencil back as a texture for the copy cost 6 ms.
    // Measured on the bench frame: the whole frame -4 ms wall, -8 ms CPU (interleaved A/B);
    // per pass (PREFLIGHT_RASTER_PROFILE=2, passes serialized) shading and sky -12 ms, the
    // copy +4.7 ms.
    glGenRenderbuffers(1, &shade_stencil_);
    glBindRenderbuffer(GL_RENDERBUFFER, shade_stencil_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_STENCIL_INDEX8, W, H);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_STENCIL_ATTACHMENT, GL_RENDERBUFFER, shade_stencil_);
    CheckFbo("deferred shading");
    // Occlusion GT: 32 items' coverage bits per pass.
    glGenFramebuffers(1, &mask_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, mask_fbo_);
    mask_tex_ = Tex(GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, W, H);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, mask_tex_, 0);
    CheckFbo("coverage mask");
    if (samples_ > 1) {
      glGenFramebuffers(1, &msaa_fbo_);
      glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo_);
      glGenRenderbuffers(1, &msaa_color_);
      glBindRenderbuffer(GL_RENDERBUFFER, msaa_color_);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, GL_RGBA8, W, H);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color_);
      glGenRenderbuffers(1, &msaa_depth_);
      glBindRenderbuffer(GL_RENDERBUFFER, msaa_depth_);
      glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_, depth_format, W, H);
      glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth_);
      CheckFbo("msaa");
      glGenFramebuffers(1, &resolve_fbo_);
      glBindFramebuffer(GL_FRAMEBUFFER, resolve_fbo_);
      resolve_color_ = Tex(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, W, H);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, resolve_color_, 0);
      CheckFbo("resolve");
    }
    target_w_ = W;
    target_h_ = H;
    CheckGl("render targets");
  }

  // ---- shadows ----
  void FreeShadowAtlas() {
    if (atlas_fbo_) glDeleteFramebuffers(1, &atlas_fbo_);
    if (atlas_tex_) glDeleteTextures(1, &atlas_tex_);
    atlas_fbo_ = atlas_tex_ = 0;
    if (ground_shadow_fbo_) glDeleteFramebuffers(1, &ground_shadow_fbo_);
    if (ground_shadow_tex_) glDeleteTextures(1, &ground_shadow_tex_);
    ground_shadow_fbo_ = ground_shadow_tex_ = 0;
    ground_shadow_valid_ = false;
    for (int i = 0; i < 2; ++i) {
      if (skin_shadow_fbo_[i]) glDeleteFramebuffers(1, &skin_shadow_fbo_[i]);
      if (skin_shadow_tex_[i]) glDeleteTextures(1, &skin_shadow_tex_[i]);
      skin_shadow_fbo_[i] = skin_shadow_tex_[i] = 0;
    }
    skin_shadow_valid_ = false;
    atlas_w_ = atlas_h_ = 0;
  }

  // The shadow atlas: the global map at x in [0, G), the detail cascade at [G, G + D), both
  // from row 0 (D is reduced to fit GL_MAX_TEXTURE_SIZE). Sets the cascades' regions.
  void EnsureShadowAtlas() {
    if (atlas_tex_) return;
    GLint max_size = 8192;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    const int g = std::min<int>(options_.shadow_map_size, max_size);
    const int d = std::max(0, std::min<int>(options_.detail_shadow_map_size, max_size - g));
    atlas_w_ = g + d;
    atlas_h_ = std::max(g, d);
    global_shadow_.x0 = 0;
    global_shadow_.size = g;
    detail_shadow_.x0 = g;
    detail_shadow_.size = d;
    glGenTextures(1, &atlas_tex_);
    glBindTexture(GL_TEXTURE_2D, atlas_tex_);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_DEPTH_COMPONENT24, atlas_w_, atlas_h_, 0, GL_DEPTH_COMPONENT, GL_UNSIGNED_INT,
                 nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glGenFramebuffers(1, &atlas_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, atlas_fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, atlas_tex_, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    CheckFbo("shadow");
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);  // unused corner: lit
  }

  // Light frame: rows are the light's x, y axes and the direction towards the sun.
  Eigen::Matrix3d LightRotation() const {
    const Eigen::Vector3d z = lighting_.sun_dir.cast<double>().normalized();
    const Eigen::Vector3d ref = std::abs(z.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d x = ref.cross(z).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Eigen::Matrix3d R;
    R.row(0) = x.transpose();
    R.row(1) = y.transpose();
    R.row(2) = z.transpose();
    return R;
  }

  // Ortho light clip matrix covering the light-space xy box of `pts` and depths [d0, d1].
  Eigen::Matrix4d LightClip(const std::vector<Eigen::Vector3d>& pts, double d0, double d1, float* texel, int size) const {
    const Eigen::Matrix3d R = LightRotation();
    Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
    for (const auto& p : pts) {
      const Eigen::Vector3d q = R * p;
      lo = lo.cwiseMin(q.head<2>());
      hi = hi.cwiseMax(q.head<2>());
    }
    Eigen::Matrix4d V = Eigen::Matrix4d::Identity();
    V.block<3, 3>(0, 0) = R;
    Eigen::Matrix4d O = Eigen::Matrix4d::Identity();
    O(0, 0) = 2 / (hi.x() - lo.x());
    O(0, 3) = -(hi.x() + lo.x()) / (hi.x() - lo.x());
    O(1, 1) = 2 / (hi.y() - lo.y());
    O(1, 3) = -(hi.y() + lo.y()) / (hi.y() - lo.y());
    // light-space z points to the sun; depth d = -z grows along the light's travel.
    O(2, 2) = -2 / (d1 - d0);
    O(2, 3) = -(d1 + d0) / (d1 - d0);
    *texel = static_cast<float>(std::max(hi.x() - lo.x(), hi.y() - lo.y()) / size);
    return O * V;
  }

  Eigen::AlignedBox3d ShadowBounds() const {
    Eigen::AlignedBox3d b = model_bounds_;
    if (b.isEmpty()) b = Eigen::AlignedBox3d(Eigen::Vector3d(-5, -5, 0), Eigen::Vector3d(5, 5, 3));
    b.min().z() = std::min(b.min().z(), 0.0);
    b.min() -= Eigen::Vector3d(1, 1, 0);
    b.max() += Eigen::Vector3d(1, 1, 0.5);
    return b;
  }

  void DepthRange(const Eigen::AlignedBox3d& b, double* d0, double* d1) const {
    const Eigen::Matrix3d R = LightRotation();
    *d0 = 1e30;
    *d1 = -1e30;
    for (int c = 0; c < 8; ++c) {
      const double d = -(R * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c))).z();
      *d0 = std::min(*d0, d);
      *d1 = std::max(*d1, d);
    }
    *d0 -= 60;  // casters towards the sun outside the box (tall clutter)
    *d1 += 1;
  }

  void RenderShadow(ShadowMap* s) {
    // The light's clip matrix (LightClip) and its lookup (ShadowLookup) use the GL default
    // depth convention, z_ndc in [-1, 1] -> depth 0.5 z + 0.5; the camera's reverse-z
    // convention (ZERO_TO_ONE) would clip the half towards the sun and store z_ndc itself.
    if (clip_control_) clip_control_(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glBindFramebuffer(GL_FRAMEBUFFER, atlas_fbo_);
    glViewport(s->x0, 0, s->size, s->size);
    glEnable(GL_SCISSOR_TEST);
    glScissor(s->x0, 0, s->size, s->size);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.5f, 3.0f);
    shadow_.Use();
    glUniformMatrix4fv(shadow_.Loc("u_mvp"), 1, GL_FALSE, s->clip.cast<float>().eval().data());
    const Frustum f(s->clip);
    // Casters at the level of detail that moves them by half a texel at most: less than the
    // lookup's normal offset (1.5 texels, shaders.cc), so a simplified concave surface does not
    // shadow its full-detail self.
    const LodRule* camera_rule = lod_rule_;
    shadow_lod_ = LodRule{};
    shadow_lod_.const_m = 0.5 * s->texel_m;
    lod_rule_ = options_.lod_max_error_px > 0 ? &shadow_lod_ : nullptr;
    // The sun sees a solid from outside too: the map keeps the depth of the faces towards it,
    // which are nearer to it than the back faces of the same solid anyway. Culled chunks lie
    // between the light's near and far planes (unclipped). glFrontFace(GL_CCW) holds here as
    // well: the light frame is right-handed with +z towards the sun.
    const CullPlanes depth_range{{f.planes[4], f.planes[5]}};
    for (auto* list : {&parts_, &env_parts_})
      for (const GpuPart& p : *list)
        if (p.casts) Draw(p, f, options_.cull_back_faces ? &depth_range : nullptr);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDisable(GL_SCISSOR_TEST);
    if (clip_control_) clip_control_(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    lod_rule_ = camera_rule;
    s->valid = true;
  }

  // A w x h 8-bit bake target, bilinearly filtered (s clamped, t wrapped as `wrap_t`), and its FBO.
  static void BakeTarget(GLenum internal, GLenum format, int w, int h, GLenum wrap_t, GLuint* tex, GLuint* fbo,
                         const char* what) {
    glGenTextures(1, tex);
    glBindTexture(GL_TEXTURE_2D, *tex);
    glTexImage2D(GL_TEXTURE_2D, 0, internal, w, h, 0, format, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, wrap_t);
    glGenFramebuffers(1, fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, *fbo);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, *tex, 0);
    CheckFbo(what);
  }
  // A shadow bake program for the environment's PCF kernel (programs[0] crisp, [1] soft).
  Program& BakeProgram(Program* programs, const char* vs, const char* fs) {
    const bool soft = lighting_.pcf_radius > 2.0f;
    Program& p = programs[soft];
    if (!p.id) p = Link(vs, WithHeader(fs, false, "#define SURF_PCF_SOFT " + std::to_string(int(soft)) + "\n"));
    return p;
  }

  // The sun's visibility on the ground plane z = 0 per texel of the global map (shaders.cc
  // kGroundShadowBakeFragmentShader), baked with the map: the ground shades from one bilinear
  // fetch of it instead of the PCF taps when the global map is the only cascade (wide views;
  // measured on the bench frame: tarmac shading -8 ms of 38). The texel (u, v) holds the
  // lookup of the ground point whose biased map coordinates (SunShadow: the point raised by
  // 1.5 texels along its normal +Z) are (u, v); their map depth is affine in (u, v):
  // q_z = dot((u, v, 1), u_bake_depth). Not baked for a sun within 3 degrees of the horizon
  // (the ground's map coordinates degenerate) or with RasterOptions::bake_sun_shadows off.
  void BakeGroundShadow() {
    ground_shadow_valid_ = false;
    if (!options_.bake_sun_shadows || lighting_.sun_dir.z() < 0.05f) return;
    const int n = global_shadow_.size;
    if (!ground_shadow_tex_) {
      BakeTarget(GL_R8, GL_RED, n, n, GL_CLAMP_TO_EDGE, &ground_shadow_tex_, &ground_shadow_fbo_, "ground shadow");
    }
    Program& bake = BakeProgram(ground_shadow_bake_, raster_internal::kSkyVertexShader,
                                raster_internal::kGroundShadowBakeFragmentShader);
    // Map coordinates of the raised ground point (x, y, b): q = L (x, y, b, 1), L affine.
    const Eigen::Matrix4d L = ShadowLookup(global_shadow_).cast<double>();
    const double b = 1.5 * static_cast<double>(global_shadow_.texel_m);
    const Eigen::Matrix2d A = L.block<2, 2>(0, 0);
    const Eigen::Vector2d t = L.block<2, 1>(0, 2) * b + L.block<2, 1>(0, 3);
    if (std::abs(A.determinant()) < 1e-12) return;
    const Eigen::RowVector2d g = L.block<1, 2>(2, 0) * A.inverse();
    const double c = L(2, 2) * b + L(2, 3) - g * t;
    glBindFramebuffer(GL_FRAMEBUFFER, ground_shadow_fbo_);
    const GLenum buf = GL_COLOR_ATTACHMENT0;
    glDrawBuffers(1, &buf);
    glViewport(0, 0, n, n);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_STENCIL_TEST);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_CULL_FACE);
    bake.Use();
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, atlas_tex_);
    glUniform1i(bake.Loc("u_shadow"), 0);
    glUniform4fv(bake.Loc("u_shadow_rect0"), 1, AtlasRect(global_shadow_).data());
    glUniform1f(bake.Loc("u_pcf_radius"), lighting_.pcf_radius);
    glUniform3f(bake.Loc("u_bake_depth"), static_cast<float>(g.x()), static_cast<float>(g.y()), static_cast<float>(c));
    glUniform1f(bake.Loc("u_bake_size"), static_cast<float>(n));
    glBindVertexArray(empty_vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEnable(GL_DEPTH_TEST);
    CheckGl("ground shadow bake");
    ground_shadow_valid_ = true;
  }

  // The fuselage skin's chart (shaders.h kSkinShadowBakeFragmentShader): u along X over the
  // skin's extent, v the angle about the axis; a triangle across the angle's seam (below the
  // belly line) is drawn twice, unwrapped to either side (the chart's v wraps).
  void FreeSkinChart() {
    for (SkinChartMesh& m : skin_chart_) {
      if (m.vao) glDeleteVertexArrays(1, &m.vao);
      if (m.vbo) glDeleteBuffers(1, &m.vbo);
    }
    skin_chart_.clear();
  }
  void BuildSkinChart(const Model& model) {
    FreeSkinChart();
    const raster_internal::SkinLayout& s = skin_;
    if (!(s.x_end > s.x_begin)) return;
    for (const Part& part : model.parts) {
      if (raster_internal::SkinClassOfPart(part.name) != raster_internal::kSkinFuselage || part.mesh.Empty()) continue;
      const TriangleMesh& m = part.mesh;
      std::vector<float> v;
      auto uv = [&](int i) {
        const Eigen::Vector3f& p = m.positions[i];
        return Eigen::Vector2f((p.x() - s.x_begin) / (s.x_end - s.x_begin),
                               std::atan2(p.y(), p.z() - s.axis_z) * static_cast<float>(0.5 / M_PI) + 0.5f);
      };
      auto emit = [&](const Eigen::Vector3i& t, const std::array<Eigen::Vector2f, 3>& q) {
        for (int c = 0; c < 3; ++c) {
          const Eigen::Vector3f& p = m.positions[t[c]];
          const Eigen::Vector3f n = t[c] < static_cast<int>(m.normals.size()) ? m.normals[t[c]] : Eigen::Vector3f::UnitZ();
          v.insert(v.end(), {p.x(), p.y(), p.z(), n.x(), n.y(), n.z(), q[c].x(), q[c].y()});
        }
      };
      for (const Eigen::Vector3i& t : m.triangles) {
        // (Only the chart's regular part is baked, where it does not fold; OnSkinChart.)
        if (!OnSkinChart(m, t[0]) || !OnSkinChart(m, t[1]) || !OnSkinChart(m, t[2])) continue;
        std::array<Eigen::Vector2f, 3> q = {uv(t[0]), uv(t[1]), uv(t[2])};
        const float lo = std::min({q[0].y(), q[1].y(), q[2].y()}), hi = std::max({q[0].y(), q[1].y(), q[2].y()});
        if (hi - lo <= 0.5f) {
          emit(t, q);
          continue;
        }
        std::array<Eigen::Vector2f, 3> a = q, b = q;  // unwrapped upwards / downwards
        for (int c = 0; c < 3; ++c) {
          if (q[c].y() < 0.5f) a[c].y() += 1.0f;
          if (q[c].y() >= 0.5f) b[c].y() -= 1.0f;
        }
        // (A triangle still spanning a quarter turn winds around the axis: left out, its texels
        // are filled by the dilation.)
        if (std::max({a[0].y(), a[1].y(), a[2].y()}) - std::min({a[0].y(), a[1].y(), a[2].y()}) > 0.25f) continue;
        emit(t, a);
        emit(t, b);
      }
      SkinChartMesh cm;
      cm.vertices = static_cast<GLsizei>(v.size() / 8);
      glGenVertexArrays(1, &cm.vao);
      glBindVertexArray(cm.vao);
      glGenBuffers(1, &cm.vbo);
      glBindBuffer(GL_ARRAY_BUFFER, cm.vbo);
      glBufferData(GL_ARRAY_BUFFER, v.size() * sizeof(float), v.data(), GL_STATIC_DRAW);
      for (int a = 0; a < 3; ++a) glEnableVertexAttribArray(a);
      glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), nullptr);
      glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(3 * sizeof(float)));
      glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 8 * sizeof(float), reinterpret_cast<void*>(6 * sizeof(float)));
      glBindVertexArray(0);
      skin_chart_.push_back(cm);
    }
  }

  // The sun's visibility on the fuselage skin over its chart (kSkinShadowBake*), baked with the
  // global map like the ground's (BakeGroundShadow) and read by the fuselage variants where the
  // global map is the only cascade: one bilinear fetch instead of the PCF taps (measured on the
  // bench frame: fuselage shading -5 ms). 4096 x 1024 texels over the skin: 9 mm along X, 12 mm
  // around a 2 m section (the global map's texels are 13 mm there); two dilation steps fill the
  // texels next to the skin's edges and holes (door cut-outs).
  static constexpr int kSkinShadowW = 4096, kSkinShadowH = 1024;
  void BakeSkinShadow() {
    skin_shadow_valid_ = false;
    if (!options_.bake_sun_shadows || skin_chart_.empty() || lighting_.sun_e.maxCoeff() <= 0) return;
    if (!skin_shadow_tex_[0]) {
      for (int i = 0; i < 2; ++i)
        BakeTarget(GL_RG8, GL_RG, kSkinShadowW, kSkinShadowH, GL_REPEAT, &skin_shadow_tex_[i], &skin_shadow_fbo_[i],
                   "skin shadow");
    }
    Program& bake = BakeProgram(skin_shadow_bake_, raster_internal::kSkinShadowBakeVertexShader,
                                raster_internal::kSkinShadowBakeFragmentShader);
    if (!skin_shadow_dilate_.id)
      skin_shadow_dilate_ = Link(raster_internal::kSkyVertexShader, raster_internal::kSkinShadowDilateFragmentShader);
    const GLenum buf = GL_COLOR_ATTACHMENT0;
    glViewport(0, 0, kSkinShadowW, kSkinShadowH);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_STENCIL_TEST);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_CULL_FACE);
    glBindFramebuffer(GL_FRAMEBUFFER, skin_shadow_fbo_[0]);
    glDrawBuffers(1, &buf);
    const float empty[4] = {1, 0, 0, 0};
    glClearBufferfv(GL_COLOR, 0, empty);
    bake.Use();
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, atlas_tex_);
    glUniform1i(bake.Loc("u_shadow"), 0);
    glUniformMatrix4fv(bake.Loc("u_shadow_mat0"), 1, GL_FALSE, ShadowLookup(global_shadow_).data());
    glUniform4fv(bake.Loc("u_shadow_rect0"), 1, AtlasRect(global_shadow_).data());
    glUniform2f(bake.Loc("u_shadow_texel"), global_shadow_.texel_m, detail_shadow_.texel_m);
    glUniform1f(bake.Loc("u_pcf_radius"), lighting_.pcf_radius);
    for (const SkinChartMesh& m : skin_chart_) {
      glBindVertexArray(m.vao);
      glDrawArrays(GL_TRIANGLES, 0, m.vertices);
    }
    skin_shadow_dilate_.Use();
    glUniform1i(skin_shadow_dilate_.Loc("u_src"), 0);
    glBindVertexArray(empty_vao_);
    for (int step = 0; step < 2; ++step) {  // 0 -> 1 -> 0
      glBindFramebuffer(GL_FRAMEBUFFER, skin_shadow_fbo_[1 - step]);
      glDrawBuffers(1, &buf);
      glBindTexture(GL_TEXTURE_2D, skin_shadow_tex_[step]);
      glDrawArrays(GL_TRIANGLES, 0, 3);
    }
    glBindTexture(GL_TEXTURE_2D, 0);
    glEnable(GL_DEPTH_TEST);
    CheckGl("skin shadow bake");
    skin_shadow_valid_ = true;
  }

  void UpdateShadows(const CameraIntrinsics& k, const Eigen::Isometry3d& X_AC, const Frustum& view, int W, int H,
                     double cx, double cy) {
    if (lighting_.sun_e.maxCoeff() <= 0) {
      // No sun: the shader variants without sun do not sample the atlas.
      detail_shadow_.valid = false;
      return;
    }
    const Eigen::AlignedBox3d b = ShadowBounds();
    double d0, d1;
    DepthRange(b, &d0, &d1);
    EnsureShadowAtlas();
    if (!global_shadow_.valid) {
      std::vector<Eigen::Vector3d> corners;
      for (int c = 0; c < 8; ++c) corners.push_back(b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
      global_shadow_.clip = LightClip(corners, d0, d1, &global_shadow_.texel_m, global_shadow_.size);
      RenderShadow(&global_shadow_);
      BakeGroundShadow();
      BakeSkinShadow();
    }
    detail_shadow_.valid = false;
    if (detail_shadow_.size <= 0) return;
    // Detail cascade: the frustum slice [z_a, z_b] from the nearest aircraft geometry in view.
    // (The robot stands inside the aircraft's bounding box at most checkpoints, so the box
    // itself would put z_a at the near plane and the cascade metres short of the items.)
    // z_a is the smallest depth of the aircraft chunk boxes inside the frustum: conservative.
    const Eigen::Isometry3d X_CA = X_AC.inverse();
    double zmax = -1e30;
    for (int c = 0; c < 8; ++c)
      zmax = std::max(zmax, (X_CA * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c))).z());
    double za = 1e30;
    for (const GpuPart& p : parts_) {
      if (view.Classify(p.box) == 0) continue;
      for (const Chunk& ch : p.chunks) {
        if (view.Classify(ch.box) == 0) continue;
        double lo = 1e30;
        for (int c = 0; c < 8; ++c)
          lo = std::min(lo, (X_CA * ch.box.corner(static_cast<Eigen::AlignedBox3f::CornerType>(c)).cast<double>()).z());
        za = std::min(za, lo);
      }
    }
    za = std::max(options_.near_m, za);
    const double zb = std::min(zmax, 2.0 * za + 2.0);
    if (zb <= za) return;
    std::vector<Eigen::Vector3d> pts;
    for (double z : {za, zb})
      for (double u : {0.0, double(W)})
        for (double v : {0.0, double(H)}) {
          const double y = (v - cy) / k.fy, x = (u - cx - k.skew * y) / k.fx;
          pts.push_back(X_AC * Eigen::Vector3d(x * z, y * z, z));
        }
    float texel;
    const Eigen::Matrix4d clip = LightClip(pts, d0, d1, &texel, detail_shadow_.size);
    if (texel > 0.5f * global_shadow_.texel_m) return;  // the global map is as good
    detail_shadow_.clip = clip;
    detail_shadow_.texel_m = texel;
    RenderShadow(&detail_shadow_);
  }

  // ---- distortion / resampling ----
  void PrepareDistortion(const CameraIntrinsics& k) {
    if (maps_.computed && SameIntrinsics(maps_.key, k)) return;
    // The walk-around alternates between the wide and the zoomed camera: the maps of the last
    // few intrinsics are kept instead of being recomputed on every switch (same maps either way).
    for (auto it = map_cache_.begin(); it != map_cache_.end(); ++it) {
      if (!SameIntrinsics(it->key, k)) continue;
      DistortionMaps found = std::move(*it);
      map_cache_.erase(it);
      if (maps_.computed) map_cache_.push_back(std::move(maps_));
      maps_ = std::move(found);
      return;
    }
    if (maps_.computed) {
      map_cache_.push_back(std::move(maps_));
      if (map_cache_.size() > kDistortionMapCache) map_cache_.erase(map_cache_.begin());
    }
    maps_ = DistortionMaps{};
    maps_.computed = true;
    maps_.key = k;
    if (!k.HasDistortion()) return;
    // Pinhole extent needed by the distorted frame: undistort the border.
    double umin = 0, umax = k.width - 1, vmin = 0, vmax = k.height - 1;
    auto pinhole = [&](double u, double v) {
      const double yd = (v - k.cy) / k.fy, xd = (u - k.cx - k.skew * yd) / k.fx;
      const Eigen::Vector2d xn = k.Undistort(Eigen::Vector2d(xd, yd));
      return Eigen::Vector2d(k.fx * xn.x() + k.skew * xn.y() + k.cx, k.fy * xn.y() + k.cy);
    };
    for (int i = 0; i <= 64; ++i) {
      const double s = i / 64.0;
      for (const Eigen::Vector2d& q : {pinhole(s * (k.width - 1), 0), pinhole(s * (k.width - 1), k.height - 1),
                                        pinhole(0, s * (k.height - 1)), pinhole(k.width - 1, s * (k.height - 1))}) {
        umin = std::min(umin, q.x());
        umax = std::max(umax, q.x());
        vmin = std::min(vmin, q.y());
        vmax = std::max(vmax, q.y());
      }
    }
    maps_.margin_x = std::min(k.width / 2, static_cast<int>(std::ceil(std::max(-umin, umax - (k.width - 1)))) + 2);
    maps_.margin_y = std::min(k.height / 2, static_cast<int>(std::ceil(std::max(-vmin, vmax - (k.height - 1)))) + 2);
    const int W = k.width + 2 * maps_.margin_x, H = k.height + 2 * maps_.margin_y;
    const size_t n = static_cast<size_t>(k.width) * k.height;
    // The batched pinhole map when it reproduces the camera's own on a 33 x 33 sample grid.
    bool batched = true;
    for (int gy = 0; gy <= 32 && batched; ++gy)
      for (int gx = 0; gx <= 32 && batched; ++gx) {
        const double u = std::round(gx * (k.width - 1) / 32.0), v = std::round(gy * (k.height - 1) / 32.0);
        double us[kUndistortBatch], qx[kUndistortBatch], qy[kUndistortBatch];
        std::fill(us, us + kUndistortBatch, u);
        PinholeOfDistortedBatch(k, us, v, qx, qy);
        const Eigen::Vector2d q = pinhole(u, v);
        batched = qx[0] == q.x() && qy[0] == q.y();
      }
    cv::Mat map_x(k.height, k.width, CV_32F), map_y_gl(k.height, k.width, CV_32F);
    maps_.nearest.assign(n, -1);
    maps_.block_base.assign(n, -1);
    maps_.frac_x.assign(n, 0.0f);
    maps_.frac_y.assign(n, 0.0f);
    maps_.corner.assign(n, kSlowTap);
    // Every pixel's map entry is independent: rows in parallel (same values for any split).
    cv::parallel_for_(cv::Range(0, k.height), [&](const cv::Range& rows) {
      std::vector<double> row_x(k.width + kUndistortBatch), row_y(k.width + kUndistortBatch);
      for (int v = rows.start; v < rows.end; ++v) {
        for (int u0 = 0; u0 < k.width; u0 += batched ? kUndistortBatch : 1) {
          if (!batched) {
            const Eigen::Vector2d q = pinhole(u0, v);
            row_x[u0] = q.x();
            row_y[u0] = q.y();
            continue;
          }
          double us[kUndistortBatch];
          for (int j = 0; j < kUndistortBatch; ++j) us[j] = u0 + j;  // past the row end: unused
          PinholeOfDistortedBatch(k, us, v, &row_x[u0], &row_y[u0]);
        }
        for (int u = 0; u < k.width; ++u) {
          const size_t i = static_cast<size_t>(v) * k.width + u;
          const Eigen::Vector2d q = Eigen::Vector2d(row_x[u], row_y[u]) + Eigen::Vector2d(maps_.margin_x, maps_.margin_y);
          const float sx = static_cast<float>(q.x()), sy = static_cast<float>(q.y());
          map_x.at<float>(v, u) = sx;
          map_y_gl.at<float>(v, u) = static_cast<float>(H - 1 - q.y());
          const long su = std::lround(q.x()), sv = std::lround(q.y());
          if (su < 0 || su >= W || sv < 0 || sv >= H) continue;
          maps_.nearest[i] = static_cast<int32_t>((H - 1 - sv) * W + su);
          // Floor done inline (std::floor is a libm call without SSE4.1).
          int x0 = static_cast<int>(sx), y0 = static_cast<int>(sy);
          x0 -= sx < static_cast<float>(x0);
          y0 -= sy < static_cast<float>(y0);
          maps_.frac_x[i] = sx - x0;
          maps_.frac_y[i] = sy - y0;
          if (x0 < 0 || y0 < 0 || x0 + 1 >= W || y0 + 1 >= H) continue;
          maps_.block_base[i] = static_cast<int32_t>((H - 1 - y0) * W + x0);
          if ((su == x0 || su == x0 + 1) && (sv == y0 || sv == y0 + 1))
            maps_.corner[i] = static_cast<uint8_t>((su - x0) | ((sv - y0) << 1));
        }
      }
    });
    cv::convertMaps(map_x, map_y_gl, maps_.fixed_xy, maps_.fixed_frac, CV_16SC2, false);
    // Inverse of `nearest`, output pixels in increasing order per source pixel.
    maps_.inverse_begin.assign(static_cast<size_t>(W) * H + 1, 0);
    for (int32_t s : maps_.nearest)
      if (s >= 0) ++maps_.inverse_begin[s + 1];
    for (size_t p = 1; p < maps_.inverse_begin.size(); ++p) maps_.inverse_begin[p] += maps_.inverse_begin[p - 1];
    maps_.inverse_out.resize(maps_.inverse_begin.back());
    std::vector<uint32_t> cursor(maps_.inverse_begin.begin(), maps_.inverse_begin.end() - 1);
    for (size_t i = 0; i < n; ++i)
      if (maps_.nearest[i] >= 0) maps_.inverse_out[cursor[maps_.nearest[i]]++] = static_cast<uint32_t>(i);
  }

  // Output row v of the instance ids (nearest source) and depth: bilinear where the 2x2 source
  // block is one surface (same id), so the value belongs to the output pixel's own ray; nearest
  // at id edges (never blended). The vector path computes 4 pixels with the same float
  // operations in the same order as the scalar one (no FMA): the same bits.
  void ResampleGtRow(int v, int width, int W, const uint16_t* ids, const float* depth, uint16_t* out_id,
                     float* out_z) const {
    const size_t row = static_cast<size_t>(v) * width;
    const int32_t* nearest = &maps_.nearest[row];
    const int32_t* base = &maps_.block_base[row];
    const float* fx = &maps_.frac_x[row];
    const float* fy = &maps_.frac_y[row];
    const uint8_t* corner = &maps_.corner[row];
    const float inf = std::numeric_limits<float>::infinity();
    auto scalar = [&](int u) {
      const int32_t s = nearest[u];
      if (s < 0) {
        out_id[u] = 0;
        out_z[u] = inf;
        return;
      }
      const uint16_t id = ids[s];
      out_id[u] = id;
      out_z[u] = depth[s];
      if (id == 0 || base[u] < 0) return;
      const size_t q0 = base[u], q2 = q0 - W;
      if (ids[q0] != id || ids[q0 + 1] != id || ids[q2] != id || ids[q2 + 1] != id) return;
      const float ax = fx[u], ay = fy[u];
      out_z[u] = (1 - ay) * ((1 - ax) * depth[q0] + ax * depth[q0 + 1]) + ay * ((1 - ax) * depth[q2] + ax * depth[q2 + 1]);
    };
    int u = 0;
#if defined(__SSE2__)
    const __m128i low16 = _mm_set1_epi32(0xFFFF), zero = _mm_setzero_si128();
    const __m128i one_i = _mm_set1_epi32(1), two_i = _mm_set1_epi32(2);
    const __m128 one = _mm_set1_ps(1.0f);
    for (; u + 4 <= width; u += 4) {
      uint32_t codes;
      std::memcpy(&codes, corner + u, 4);
      if (codes & 0x04040404u) {  // kSlowTap in a lane
        for (int j = 0; j < 4; ++j) scalar(u + j);
        continue;
      }
      // Per lane: the block's ids as two 32-bit pairs (rows y0 and y0 + 1) and its 4 depths.
      alignas(16) uint32_t pair0[4], pair1[4];
      alignas(16) float d[4][4];
      for (int j = 0; j < 4; ++j) {
        const size_t q = base[u + j];
        std::memcpy(&pair0[j], ids + q, 4);
        std::memcpy(&pair1[j], ids + q - W, 4);
        std::memcpy(&d[j][0], depth + q, 8);
        std::memcpy(&d[j][2], depth + q - W, 8);
      }
      const __m128i r0 = _mm_load_si128(reinterpret_cast<const __m128i*>(pair0));  // ids (x0, y0), (x0 + 1, y0)
      const __m128i r1 = _mm_load_si128(reinterpret_cast<const __m128i*>(pair1));  // ids (x0, y0 + 1), (x0 + 1, y0 + 1)
      const __m128i c = _mm_set_epi32(corner[u + 3], corner[u + 2], corner[u + 1], corner[u]);
      const __m128i at_x1 = _mm_cmpeq_epi32(_mm_and_si128(c, one_i), one_i);
      const __m128i at_y1 = _mm_cmpeq_epi32(_mm_and_si128(c, two_i), two_i);
      const __m128i pair = _mm_or_si128(_mm_and_si128(at_y1, r1), _mm_andnot_si128(at_y1, r0));
      const __m128i id = _mm_or_si128(_mm_and_si128(at_x1, _mm_srli_epi32(pair, 16)),
                                      _mm_andnot_si128(at_x1, _mm_and_si128(pair, low16)));
      // One id in the block (and not sky): both pairs equal and both halves of a pair equal.
      const __m128i same = _mm_andnot_si128(
          _mm_cmpeq_epi32(id, zero),
          _mm_and_si128(_mm_cmpeq_epi32(r0, r1), _mm_cmpeq_epi32(_mm_srli_epi32(r0, 16), _mm_and_si128(r0, low16))));
      __m128 d0 = _mm_load_ps(d[0]), d1 = _mm_load_ps(d[1]), d2 = _mm_load_ps(d[2]), d3 = _mm_load_ps(d[3]);
      _MM_TRANSPOSE4_PS(d0, d1, d2, d3);  // d0..d3: the block's (x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1)
      const __m128 ax = _mm_loadu_ps(fx + u), ay = _mm_loadu_ps(fy + u);
      const __m128 bx = _mm_sub_ps(one, ax), by = _mm_sub_ps(one, ay);
      const __m128 bilinear = _mm_add_ps(_mm_mul_ps(by, _mm_add_ps(_mm_mul_ps(bx, d0), _mm_mul_ps(ax, d1))),
                                         _mm_mul_ps(ay, _mm_add_ps(_mm_mul_ps(bx, d2), _mm_mul_ps(ax, d3))));
      const __m128 at_x1_f = _mm_castsi128_ps(at_x1), at_y1_f = _mm_castsi128_ps(at_y1);
      const __m128 near_y0 = _mm_or_ps(_mm_and_ps(at_x1_f, d1), _mm_andnot_ps(at_x1_f, d0));
      const __m128 near_y1 = _mm_or_ps(_mm_and_ps(at_x1_f, d3), _mm_andnot_ps(at_x1_f, d2));
      const __m128 nearest_z = _mm_or_ps(_mm_and_ps(at_y1_f, near_y1), _mm_andnot_ps(at_y1_f, near_y0));
      const __m128 same_f = _mm_castsi128_ps(same);
      _mm_storeu_ps(out_z + u, _mm_or_ps(_mm_and_ps(same_f, bilinear), _mm_andnot_ps(same_f, nearest_z)));
      __m128i packed = _mm_shufflelo_epi16(id, _MM_SHUFFLE(3, 3, 2, 0));  // 16-bit ids (no unsigned pack in SSE2)
      packed = _mm_shufflehi_epi16(packed, _MM_SHUFFLE(3, 3, 2, 0));
      packed = _mm_shuffle_epi32(packed, _MM_SHUFFLE(3, 3, 2, 0));
      _mm_storel_epi64(reinterpret_cast<__m128i*>(out_id + u), packed);
    }
#endif
    for (; u < width; ++u) scalar(u);
  }

  // Resamples the W x H bottom-up read-back to the k.width x k.height frame: crop, or the lens
  // distortion (RGB bilinear as cv::remap, ids nearest, depth bilinear within one id). Also
  // records the id runs of every row (stripe_runs_) for GroundTruth.
  void Resample(const CameraIntrinsics& k, int W, int H, const std::vector<uint8_t>& rgba,
                const std::vector<uint16_t>& ids, const std::vector<float>& depth, RasterFrame* fr) {
    const size_t n = static_cast<size_t>(k.width) * k.height;
    fr->rgb.resize(n * 3);
    fr->instance.resize(n);
    fr->depth.resize(n);
    const bool distorted = !maps_.nearest.empty();
    const bool own_remap = distorted && RemapMatchesOpenCv();
    // Every output pixel depends on the sources only: kResampleStripes fixed row stripes run in
    // parallel, the result does not depend on the split. Each stripe also records the runs of
    // equal ids of its rows (GroundTruth's statistics and contour masks), in row order.
    stripe_runs_.resize(kResampleStripes);
    cv::parallel_for_(cv::Range(0, kResampleStripes), [&](const cv::Range& stripes) {
      for (int si = stripes.start; si < stripes.end; ++si) {
        std::vector<IdRun>& runs = stripe_runs_[si];
        runs.clear();
        for (int v = k.height * si / kResampleStripes; v < k.height * (si + 1) / kResampleStripes; ++v) {
          uint16_t* out_id = &fr->instance[static_cast<size_t>(v) * k.width];
          float* out_z = &fr->depth[static_cast<size_t>(v) * k.width];
          uint8_t* out_rgb = &fr->rgb[static_cast<size_t>(v) * k.width * 3];
          if (!distorted) {
            const size_t src = static_cast<size_t>(H - 1 - (v + maps_.margin_y)) * W + maps_.margin_x;
            std::memcpy(out_id, &ids[src], k.width * sizeof(uint16_t));
            std::memcpy(out_z, &depth[src], k.width * sizeof(float));
            RgbaToRgbRow(&rgba[src * 4], k.width, out_rgb);
          } else {
            ResampleGtRow(v, k.width, W, ids.data(), depth.data(), out_id, out_z);
            if (own_remap)
              RemapRgbRow(rgba.data(), W, H, maps_.fixed_xy.ptr<int16_t>(v), maps_.fixed_frac.ptr<uint16_t>(v),
                          k.width, out_rgb);
          }
          AppendRuns(out_id, k.width, v, &runs);
        }
      }
    });
    if (distorted && !own_remap) {
      // Bilinear remap straight from the bottom-up RGBA read-back (map_y_gl = H - 1 - map_y).
      // (remap_out_ is kept across frames: remap reuses it when the size matches.)
      cv::Mat gl(H, W, CV_8UC4, const_cast<uint8_t*>(rgba.data()));
      cv::Mat& out = remap_out_;
      cv::remap(gl, out, maps_.fixed_xy, maps_.fixed_frac, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
      cv::Mat dst(k.height, k.width, CV_8UC3, fr->rgb.data());
      cv::cvtColor(out, dst, cv::COLOR_RGBA2RGB);
    }
  }

  // ---- ground truth ----
  struct Stats {
    int count = 0;
    int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
    void Add(int x, int y) {
      ++count;
      x0 = std::min(x0, x);
      y0 = std::min(y0, y);
      x1 = std::max(x1, x);
      y1 = std::max(y1, y);
    }
    void Merge(const Stats& o) {
      count += o.count;
      x0 = std::min(x0, o.x0);
      y0 = std::min(y0, o.y0);
      x1 = std::max(x1, o.x1);
      y1 = std::max(y1, o.y1);
    }
  };

  // A run of equal nonzero instance ids in one row of the final image: pixels x0..x1 (inclusive).
  struct IdRun {
    int32_t y, x0, x1;
    uint16_t id;
  };
  static constexpr int kResampleStripes = 8;  // fixed row stripes of Resample (split-independent)
  static void AppendRuns(const uint16_t* row, int width, int y, std::vector<IdRun>* runs) {
    for (int x = 0; x < width;) {
      const uint16_t id = row[x];
      int e = x + 1;
      while (e < width && row[e] == id) ++e;
      if (id) runs->push_back({y, x, e - 1, id});
      x = e;
    }
  }
  // The runs of instance id `id` (row order): [begin, end) of runs_by_id_.
  struct RunSpan {
    const IdRun* begin = nullptr;
    const IdRun* end = nullptr;
  };
  RunSpan RunsOf(uint16_t id) const {
    return {runs_by_id_.data() + run_begin_[id], runs_by_id_.data() + run_begin_[id + 1u]};
  }

  // External contours of the union of the runs in `spans` (bounding box s), largest first.
  static void Contours(const std::vector<RunSpan>& spans, const Stats& s, VisibleObject* o) {
    // ROI with a 1-pixel frame so contours along the ROI edge close properly.
    const int w = s.x1 - s.x0 + 3, h = s.y1 - s.y0 + 3;
    cv::Mat mask = cv::Mat::zeros(h, w, CV_8U);
    for (const RunSpan& span : spans)
      for (const IdRun* r = span.begin; r != span.end; ++r)
        std::memset(mask.ptr<uint8_t>(r->y - s.y0 + 1) + (r->x0 - s.x0 + 1), 255, r->x1 - r->x0 + 1);
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(mask, cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE, cv::Point(s.x0 - 1, s.y0 - 1));
    std::vector<std::pair<double, size_t>> order;
    for (size_t i = 0; i < cs.size(); ++i) order.emplace_back(-cv::contourArea(cs[i]) - 1e-9 * cs[i].size(), i);
    std::stable_sort(order.begin(), order.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (const auto& oi : order) {
      std::vector<std::array<int, 2>> poly;
      for (const cv::Point& p : cs[oi.second]) poly.push_back({p.x, p.y});
      o->contours.push_back(std::move(poly));
    }
  }

  static bool TouchesBorder(const Stats& s, int width, int height) {
    return s.count > 0 && (s.x0 == 0 || s.y0 == 0 || s.x1 == width - 1 || s.y1 == height - 1);
  }

  // Disjoint rectangles {x0, y0, x1, y1} (exclusive ends) covering the union of `rects`: horizontal
  // bands between the rectangles' y bounds, the merged x intervals of each band, bands with the
  // same intervals joined.
  static std::vector<std::array<int, 4>> DisjointCover(const std::vector<std::array<int, 4>>& rects) {
    std::vector<int> ys;
    for (const auto& r : rects) ys.insert(ys.end(), {r[1], r[3]});
    std::sort(ys.begin(), ys.end());
    ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
    std::vector<std::array<int, 4>> out;
    std::vector<std::pair<int, int>> previous;
    for (size_t i = 0; i + 1 < ys.size(); ++i) {
      std::vector<std::pair<int, int>> spans;
      for (const auto& r : rects)
        if (r[1] <= ys[i] && r[3] >= ys[i + 1]) spans.emplace_back(r[0], r[2]);
      std::sort(spans.begin(), spans.end());
      std::vector<std::pair<int, int>> merged;
      for (const auto& sp : spans) {
        if (!merged.empty() && sp.first <= merged.back().second) {
          merged.back().second = std::max(merged.back().second, sp.second);
        } else {
          merged.push_back(sp);
        }
      }
      if (!merged.empty() && merged == previous) {  // the band below has the same intervals
        for (size_t k = out.size() - merged.size(); k < out.size(); ++k) out[k][3] = ys[i + 1];
      } else {
        for (const auto& sp : merged) out.push_back({sp.first, ys[i], sp.second, ys[i + 1]});
      }
      previous = std::move(merged);
    }
    return out;
  }

  std::string NameOf(uint16_t id) const {
    if (id == kGroundInstanceId) return "ground";
    if (id >= kClutterInstanceIdBase) {
      const size_t i = id - kClutterInstanceIdBase;
      return i < env_model_.parts.size() ? env_model_.parts[i].name : "env/?";
    }
    return id >= 1 && id - 1u < part_names_.size() ? part_names_[id - 1] : "?";
  }

  // The parts of each catalog item (by item id; the model's part order), for the occlusion GT.
  const std::map<std::string, std::vector<uint16_t>>& ItemParts() {
    if (item_parts_.empty())
      for (size_t i = 0; i < part_items_.size(); ++i)
        if (!part_items_[i].empty()) item_parts_[part_items_[i]].push_back(static_cast<uint16_t>(i + 1));
    return item_parts_;
  }

  // Occlusion coverage of up to 32 items, each drawn alone: coverage does not depend on the
  // depth test, so they are drawn without one, items[j] OR-ing bit 1 << j into the R32UI mask
  // target (logic op).
  // cov: in the coverage context (StartEarlyCoverage's thread), into cov_fbo_.
  void DrawCoverage(const std::vector<const std::vector<uint16_t>*>& items, const Frustum& view,
                    const CullPlanes* cam_cull, const Eigen::Matrix4d& mvp, const Eigen::Isometry3d& X_CA, int W, int H,
                    DrawScratch* cov = nullptr) {
    glBindFramebuffer(GL_FRAMEBUFFER, cov ? cov_fbo_ : mask_fbo_);
    glViewport(0, 0, W, H);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_STENCIL_TEST);
    // A solid's coverage seen from outside is that of its front faces: the frame's culling.
    mask_.Use();
    glUniformMatrix4fv(mask_.Loc("u_mvp"), 1, GL_FALSE, mvp.cast<float>().eval().data());
    SetZRow(&mask_, X_CA);
    const GLuint zero[4] = {0, 0, 0, 0};
    glClearBufferuiv(GL_COLOR, 0, zero);
    glEnable(GL_COLOR_LOGIC_OP);
    glLogicOp(GL_OR);
    // Each item drawn with a scissor on its parts' projected boxes (its coverage lies inside:
    // exact), so llvmpipe bins only the triangles there.
    glEnable(GL_SCISSOR_TEST);
    for (size_t j = 0; j < items.size(); ++j) {
      glUniform1ui(mask_.Loc("u_bit"), 1u << j);
      Eigen::AlignedBox2d rect;
      // (Parts without triangles, e.g. an absent cover, have an empty box, which WindowRect
      // would widen to the whole target.)
      for (uint16_t id : *items[j])
        if (!parts_[id - 1].chunks.empty()) rect.extend(WindowRect(parts_[id - 1].box, mvp, X_CA, W, H));
      if (rect.isEmpty()) continue;
      Scissor(rect);
      for (uint16_t id : *items[j]) Draw(parts_[id - 1], view, cam_cull, nullptr, cov);
    }
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_COLOR_LOGIC_OP);
    glEnable(GL_DEPTH_TEST);
  }

  // The first 32 catalog items with a part in view (early_items_; item j gets bit j), whose
  // occlusion coverage is drawn before the ground-truth statistics know which items are visible:
  // the visible ones among them need no coverage pass after the statistics. An item's coverage
  // is the same whichever pass draws it.
  std::vector<const std::vector<uint16_t>*> SelectEarlyItems(const Frustum& view) {
    early_items_.clear();
    early_drawn_ = false;
    std::vector<const std::vector<uint16_t>*> items;
    if (!options_.compute_occlusion) return items;
    for (const auto& [item, ids] : ItemParts()) {
      if (items.size() == 32) break;
      const bool in_view = std::any_of(ids.begin(), ids.end(), [&](uint16_t id) {
        const GpuPart& p = parts_[id - 1];
        return !p.chunks.empty() && view.Classify(p.box) != 0;
      });
      if (!in_view) continue;
      early_items_.push_back(item);
      items.push_back(&ids);
    }
    return items;
  }

  // The early items' coverage drawn in ctx_ (the forward path, or without a coverage context),
  // while the frame is resampled.
  void DrawEarlyCoverage(const Frustum& view, const CullPlanes* cam_cull, const Eigen::Matrix4d& mvp,
                         const Eigen::Isometry3d& X_CA, int W, int H) {
    const std::vector<const std::vector<uint16_t>*> items = SelectEarlyItems(view);
    if (items.empty()) return;
    DrawCoverage(items, view, cam_cull, mvp, X_CA, W, H);
    early_drawn_ = true;
  }

  // The early items' coverage drawn in the coverage context on its own thread, concurrently with
  // the frame in ctx_ (llvmpipe bins each context's draws on the thread that makes them, with
  // its rasterizer threads idle: the G-buffer pass alone left a core idle for 12 ms). Measured
  // on the bench frame (PREFLIGHT_RASTER_PROFILE=1): G-buffer 39 -> 45 ms, resampling with the
  // coverage 17.5 -> 9.4 ms; interleaved runs 153-183 -> 148-170 ms on a loaded host. Everything
  // the thread reads (the parts, the view, the culling planes, the camera's levels of detail)
  // stays unchanged until FinishEarlyCoverage; it writes mask_tex_, cov_fbo_ and cov_scratch_
  // only. The coverage is exact either way: the same triangles, the same bits.
  void StartEarlyCoverage(const Frustum& view, const CullPlanes* cam_cull, const Eigen::Matrix4d& mvp,
                          const Eigen::Isometry3d& X_CA, int W, int H) {
    std::vector<const std::vector<uint16_t>*> items = SelectEarlyItems(view);
    if (items.empty()) return;
    glFlush();  // (mask_tex_ and the parts' buffers exist for the other context)
    cov_scratch_.lod = lod_rule_;
    early_job_ = std::async(std::launch::async, [this, items = std::move(items), &view, cam_cull, mvp, X_CA, W, H] {
      MakeCovCurrent();
      try {
        if (cov_fbo_generation_ != targets_generation_) {
          if (cov_fbo_) glDeleteFramebuffers(1, &cov_fbo_);
          glGenFramebuffers(1, &cov_fbo_);
          glBindFramebuffer(GL_FRAMEBUFFER, cov_fbo_);
          glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, mask_tex_, 0);
          CheckFbo("coverage mask (coverage context)");
          cov_fbo_generation_ = targets_generation_;
        }
        DrawCoverage(items, view, cam_cull, mvp, X_CA, W, H, &cov_scratch_);
        glFinish();
        CheckGl("early coverage");
      } catch (...) {
        OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
        throw;
      }
      OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
    });
  }

  // Waits for StartEarlyCoverage's thread (rethrowing its failure); a no-op when none runs.
  void FinishEarlyCoverage() {
    if (!early_job_.valid()) return;
    early_job_.get();
    early_drawn_ = true;
  }

  // The statistics of each item's coverage in the final image: items[j] (its parts) has bit
  // bits[j] of the mask target. Reads back a disjoint cover of the items' parts' window
  // rectangles only (their coverage lies inside); other bits (early items that turned out
  // hidden) are ignored.
  std::vector<Stats> CountCoverage(const std::vector<const std::vector<uint16_t>*>& items, const std::vector<int>& bits,
                                   int W, int H, int w, int h, const Eigen::Matrix4d& mvp, const Eigen::Isometry3d& X_CA) {
    const size_t nb = items.size();
    mask_buf_.resize(static_cast<size_t>(W) * H);
    std::vector<std::array<int, 4>> rects;
    for (size_t j = 0; j < nb; ++j)
      for (uint16_t id : *items[j]) {
        if (parts_[id - 1].chunks.empty()) continue;
        const Eigen::AlignedBox2d r = WindowRect(parts_[id - 1].box, mvp, X_CA, W, H);
        const int x0 = std::clamp(static_cast<int>(r.min().x()), 0, W), y0 = std::clamp(static_cast<int>(r.min().y()), 0, H);
        const int x1 = std::clamp(static_cast<int>(r.max().x()), 0, W), y1 = std::clamp(static_cast<int>(r.max().y()), 0, H);
        if (!r.isEmpty() && x1 > x0 && y1 > y0) rects.push_back({x0, y0, x1, y1});
      }
    const std::vector<std::array<int, 4>> cover = DisjointCover(rects);
    uint32_t* mask = mask_buf_.data();
    glBindFramebuffer(GL_READ_FRAMEBUFFER, mask_fbo_);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glPixelStorei(GL_PACK_ROW_LENGTH, W);
    for (const auto& c : cover)
      glReadPixels(c[0], c[1], c[2] - c[0], c[3] - c[1], GL_RED_INTEGER, GL_UNSIGNED_INT,
                   mask + static_cast<size_t>(c[1]) * W + c[0]);
    glPixelStorei(GL_PACK_ROW_LENGTH, 0);
    uint32_t wanted = 0;
    std::array<int, 32> slot;
    slot.fill(-1);
    for (size_t j = 0; j < nb; ++j) {
      wanted |= 1u << bits[j];
      slot[bits[j]] = static_cast<int>(j);
    }
    // The cover's row segments (y, x0, x1) in fixed blocks, statistics per block merged
    // afterwards (sums and min/max: split-independent). Each output pixel counts the bits of
    // its nearest source (the inverse map lists the output pixels of a source pixel).
    std::vector<std::array<int, 3>> segments;
    for (const auto& c : cover)
      for (int y = c[1]; y < c[3]; ++y) segments.push_back({y, c[0], c[2]});
    constexpr int kBlocks = 16;
    std::vector<std::vector<Stats>> part(kBlocks, std::vector<Stats>(nb));
    const bool distorted = !maps_.nearest.empty();
    const int n_seg = static_cast<int>(segments.size());
    cv::parallel_for_(cv::Range(0, kBlocks), [&](const cv::Range& r) {
      for (int bi = r.start; bi < r.end; ++bi) {
        std::vector<Stats>& a = part[bi];
        auto add = [&](uint32_t m, int x, int y) {
          m &= wanted;
          while (m) {
            const int b = __builtin_ctz(m);
            m &= m - 1;
            a[slot[b]].Add(x, y);
          }
        };
        for (int si = n_seg * bi / kBlocks; si < n_seg * (bi + 1) / kBlocks; ++si) {
          const auto [y, x_begin, x_end] = segments[si];
          const uint32_t* row = mask + static_cast<size_t>(y) * W;
          if (distorted) {
            for (int x = x_begin; x < x_end; ++x) {
              if (!row[x]) continue;
              const size_t p = static_cast<size_t>(y) * W + x;
              for (uint32_t e = maps_.inverse_begin[p]; e < maps_.inverse_begin[p + 1]; ++e) {
                const uint32_t out = maps_.inverse_out[e];
                add(row[x], static_cast<int>(out % w), static_cast<int>(out / w));
              }
            }
          } else {
            const int v = H - 1 - y - maps_.margin_y;
            if (v < 0 || v >= h) continue;
            for (int x = std::max(x_begin, maps_.margin_x); x < std::min(x_end, maps_.margin_x + w); ++x)
              if (row[x]) add(row[x], x - maps_.margin_x, v);
          }
        }
      }
    });
    std::vector<Stats> a(nb);
    for (const auto& pa : part)
      for (size_t j = 0; j < nb; ++j) a[j].Merge(pa[j]);
    return a;
  }

  void GroundTruth(const CameraIntrinsics& k, int W, int H, const Frustum& view, const CullPlanes* cam_cull,
                   const Eigen::Matrix4d& mvp, const Eigen::Isometry3d& X_CA, RasterFrame* fr) {
    const int w = k.width, h = k.height;
    // Per-id statistics from the runs Resample recorded (sums and min/max: the result does not
    // depend on the stripes or the thread count). The runs are bucketed by id (counting sort,
    // row order kept) for the contour masks.
    std::vector<uint32_t>& begin = run_begin_;
    begin.assign(65537, 0);
    for (const auto& runs : stripe_runs_)
      for (const IdRun& r : runs) ++begin[r.id + 1u];
    for (size_t id = 1; id < begin.size(); ++id) begin[id] += begin[id - 1];
    runs_by_id_.resize(begin.back());
    {
      std::vector<uint32_t>& cursor = run_cursor_;
      cursor.assign(begin.begin(), begin.end() - 1);
      for (const auto& runs : stripe_runs_)
        for (const IdRun& r : runs) runs_by_id_[cursor[r.id]++] = r;
    }
    std::map<uint16_t, Stats> per_id;
    for (uint32_t id = 1; id < 65536; ++id) {
      if (begin[id] == begin[id + 1]) continue;
      Stats s;
      const RunSpan span = RunsOf(static_cast<uint16_t>(id));
      s.y0 = span.begin->y;
      s.y1 = (span.end - 1)->y;
      for (const IdRun* r = span.begin; r != span.end; ++r) {
        s.count += r->x1 - r->x0 + 1;
        s.x0 = std::min(s.x0, r->x0);
        s.x1 = std::max(s.x1, r->x1);
      }
      per_id.emplace(static_cast<uint16_t>(id), s);
    }
    std::vector<Stats> part_stats;
    for (const auto& [id, s] : per_id) {
      VisibleObject o;
      o.instance_id = id;
      o.name = NameOf(id);
      if (id >= 1 && id - 1u < part_items_.size()) o.item_id = part_items_[id - 1];
      o.pixel_count = s.count;
      o.bbox = {s.x0, s.y0, s.x1, s.y1};
      o.cut_by_border = TouchesBorder(s, w, h);
      fr->parts.push_back(std::move(o));
      part_stats.push_back(s);
    }
    // Contours per object are independent: in parallel, each into its own slot.
    cv::parallel_for_(cv::Range(0, static_cast<int>(fr->parts.size())), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) {
        Contours({RunsOf(fr->parts[i].instance_id)}, part_stats[i], &fr->parts[i]);
      }
    });
    // Items: union of their parts.
    std::vector<const std::vector<uint16_t>*> visible_ids;  // parallel to fr->items
    std::vector<Stats> item_stats;
    for (const auto& [item, ids] : ItemParts()) {
      Stats s;
      for (uint16_t id : ids) {
        auto it = per_id.find(id);
        if (it != per_id.end()) s.Merge(it->second);
      }
      if (s.count == 0) continue;
      VisibleObject o;
      o.name = item;
      o.item_id = item;
      o.instance_id = ids.front();
      o.pixel_count = s.count;
      o.bbox = {s.x0, s.y0, s.x1, s.y1};
      o.cut_by_border = TouchesBorder(s, w, h);
      fr->items.push_back(std::move(o));
      visible_ids.push_back(&ids);
      item_stats.push_back(s);
    }
    cv::parallel_for_(cv::Range(0, static_cast<int>(fr->items.size())), [&](const cv::Range& r) {
      for (int i = r.start; i < r.end; ++i) {
        std::vector<RunSpan> spans;
        for (uint16_t id : *visible_ids[i]) spans.push_back(RunsOf(id));
        Contours(spans, item_stats[i], &fr->items[i]);
      }
    });
    prof_.Mark("gt_stats", false);
    if (options_.compute_occlusion) {
      // Occlusion GT: each visible item drawn alone (DrawCoverage). The first batch of items in
      // view was drawn during the frame (StartEarlyCoverage, or DrawEarlyCoverage); the visible
      // items not in it are drawn now, 32 per batch.
      std::vector<size_t> late;  // visible items (indices in fr->items) without early coverage
      std::vector<size_t> early;
      std::vector<int> early_bits;
      for (size_t i = 0; i < fr->items.size(); ++i) {
        const auto it = std::find(early_items_.begin(), early_items_.end(), fr->items[i].item_id);
        if (early_drawn_ && it != early_items_.end()) {
          early.push_back(i);
          early_bits.push_back(static_cast<int>(it - early_items_.begin()));
        } else {
          late.push_back(i);
        }
      }
      auto finish = [&](const std::vector<size_t>& items, const std::vector<int>& bits) {
        std::vector<const std::vector<uint16_t>*> parts;
        for (size_t i : items) parts.push_back(visible_ids[i]);
        const std::vector<Stats> a = CountCoverage(parts, bits, W, H, w, h, mvp, X_CA);
        for (size_t j = 0; j < items.size(); ++j) {
          VisibleObject& o = fr->items[items[j]];
          o.unoccluded_pixel_count = std::max(a[j].count, o.pixel_count);
          o.occluded_fraction = 1.0 - static_cast<double>(o.pixel_count) / o.unoccluded_pixel_count;
          o.cut_by_border = o.cut_by_border || TouchesBorder(a[j], w, h);
        }
      };
      if (!early.empty()) finish(early, early_bits);
      for (size_t b0 = 0; b0 < late.size(); b0 += 32) {
        const size_t nb = std::min<size_t>(32, late.size() - b0);
        const std::vector<size_t> items(late.begin() + b0, late.begin() + b0 + nb);
        std::vector<const std::vector<uint16_t>*> parts;
        std::vector<int> bits;
        for (size_t j = 0; j < nb; ++j) {
          parts.push_back(visible_ids[items[j]]);
          bits.push_back(static_cast<int>(j));
        }
        DrawCoverage(parts, view, cam_cull, mvp, X_CA, W, H);
        prof_.Mark("occ_draw", true, &drawn_indices_);
        finish(items, bits);
      }
      early_drawn_ = false;
      prof_.Mark("occlusion");
      prof_.Note("items", static_cast<double>(fr->items.size()));
    }
    CheckGl("ground truth");
  }

  RasterOptions options_;
  PassProfile prof_;
  mutable size_t drawn_indices_ = 0;  // profile: indices drawn since the last Mark
  // Level-of-detail rule of the pass being drawn (Draw); null: full detail.
  const LodRule* lod_rule_ = nullptr;
  LodRule camera_lod_, shadow_lod_;
  mutable std::vector<GLsizei> draw_counts_;  // Draw's scratch (kept: no allocation per draw)
  mutable std::vector<const void*> draw_offsets_;
  DrawScratch cov_scratch_;  // Draw's scratch in the coverage context
  std::future<void> early_job_;  // StartEarlyCoverage's thread
  OSMesaContext cov_ctx_ = nullptr;  // the coverage context (null: coverage drawn in ctx_)
  std::vector<uint8_t> cov_dummy_;   // its (unused) default framebuffer
  GLuint cov_fbo_ = 0;               // mask_tex_ in the coverage context
  int cov_fbo_generation_ = -1;      // targets_generation_ of cov_fbo_'s mask_tex_
  int targets_generation_ = 0;       // EnsureTargets' count of target (re)creations
  OSMesaContext ctx_ = nullptr;
  std::vector<uint8_t> dummy_;
  bool reverse_z_ = false;
  void (*clip_control_)(GLenum, GLenum) = nullptr;  // glClipControl when the context has GL 4.5
  int samples_ = 1;
  Program gt_, gbuf_, mask_, shadow_, sky_, sky_gt_;
  // Deferred path: per-row material texture (RebuildMaterials), rebuilt when parts change.
  GLuint materials_tex_ = 0;
  bool materials_dirty_ = true;
  int env_row0_ = 0;
  // Surface shader variants by SurfaceKey, compiled on first use (llvmpipe JITs each once).
  std::map<int, Program> surfaces_;
  std::map<int, uint64_t> surface_frame_;  // frame whose per-frame uniforms a variant holds
  uint64_t frame_counter_ = 0;
  std::vector<uint8_t> rgba_buf_;
  std::vector<uint16_t> ids_buf_;
  std::vector<float> depth_buf_;
  std::vector<uint32_t> mask_buf_;
  cv::Mat remap_out_;  // the cv::remap fallback's output (Resample)
  std::vector<std::vector<IdRun>> stripe_runs_;  // Resample's id runs per stripe (row order)
  std::vector<IdRun> runs_by_id_;                // the same, bucketed by id (row order kept)
  std::vector<uint32_t> run_begin_, run_cursor_;  // runs of id i: [run_begin_[i], run_begin_[i + 1])
  GLuint empty_vao_ = 0;
  GLuint rect_vao_ = 0, rect_vbo_ = 0;  // the shading passes' rectangles (kRectVertexShader)
  std::vector<float> rect_vertices_;
  std::vector<GpuPart> parts_, env_parts_;
  raster_internal::SkinLayout skin_;
  std::vector<int> skin_doors_in_view_;  // this frame's (CullSkinDoors): indices into skin_.doors
  int skin_door_slots_ = raster_internal::kMaxSkinDoors;
  GpuPart ground_;
  std::vector<std::string> part_names_, part_items_;
  Eigen::AlignedBox3d model_bounds_;
  RasterEnvironment env_;
  bool env_set_ = false;
  Model env_model_;
  Lighting lighting_;
  ShadowMap global_shadow_, detail_shadow_;
  GLuint atlas_tex_ = 0, atlas_fbo_ = 0;
  GLuint ground_shadow_tex_ = 0, ground_shadow_fbo_ = 0;  // BakeGroundShadow
  bool ground_shadow_valid_ = false;
  // BakeSkinShadow: the fuselage skin's triangles in its chart, the bake and its dilation.
  struct SkinChartMesh {
    GLuint vao = 0, vbo = 0;
    GLsizei vertices = 0;
  };
  std::vector<SkinChartMesh> skin_chart_;
  GLuint skin_shadow_tex_[2] = {0, 0}, skin_shadow_fbo_[2] = {0, 0};
  bool skin_shadow_valid_ = false;
  Program skin_shadow_bake_[2], skin_shadow_dilate_;
  std::vector<uint8_t> chunk_codes_;  // scratch: per-chunk stencil codes of a fuselage part
  std::map<std::string, std::vector<uint16_t>> item_parts_;  // ItemParts (cleared by SetModel)
  std::vector<std::string> early_items_;  // SelectEarlyItems' items, bit j = early_items_[j]
  bool early_drawn_ = false;
  double rivet_fp_per_m_ = 0;         // RivetsReach: smallest pixel footprint per metre of depth
  Program ground_shadow_bake_[2];  // by PCF kernel (crisp, soft)
  GLuint ground_fine_tex_ = 0, ground_coarse_tex_ = 0;
  int atlas_w_ = 0, atlas_h_ = 0;
  DistortionMaps maps_;
  /// Maps of other intrinsics computed before, most recent last (PrepareDistortion); ~40 MB each
  /// at 1920×1080.
  static constexpr size_t kDistortionMapCache = 3;
  std::vector<DistortionMaps> map_cache_;
  int target_w_ = 0, target_h_ = 0;
  GLuint msaa_fbo_ = 0, resolve_fbo_ = 0, gt_fbo_ = 0, mask_fbo_ = 0, mask_tex_ = 0;
  GLuint msaa_color_ = 0, msaa_depth_ = 0, gt_depth_ = 0;
  GLuint gt_code_ = 0;        // R8UI: the G-buffer's variant codes (VariantCode / SkinCode, 0 = nothing drawn)
  GLuint shade_stencil_ = 0;  // S8: gt_code_ copied (CopyStencil), shade_fbo_'s stencil
  Program stencil_copy_;      // kStencilCopyFragmentShader
  GLint gbuf_code_loc_ = -1;  // gbuf_'s u_code
  GLuint resolve_color_ = 0, gt_color_ = 0, gt_id_ = 0, gt_z_ = 0, gt_normal_ = 0;
  GLuint shade_fbo_ = 0;  // gt_color_ + the stencil codes: deferred shading target
};

}  // namespace

std::unique_ptr<Rasterizer> MakeRasterizer(const RasterOptions& options) {
  if (options.msaa_samples < 1 || options.msaa_samples > 16)
    throw InputError("raster option msaa_samples = " + std::to_string(options.msaa_samples) + ": expected 1..16");
  if (options.shadow_map_size < 16 || options.shadow_map_size > 16384 || options.detail_shadow_map_size < 0 ||
      options.detail_shadow_map_size > 16384)
    throw InputError("raster option shadow_map_size must be in 16..16384 and detail_shadow_map_size in 0..16384");
  if (!(options.near_m > 0) || !(options.far_m > options.near_m))
    throw InputError("raster options: need 0 < near_m < far_m (got " + std::to_string(options.near_m) + ", " +
                     std::to_string(options.far_m) + ")");
  if (!(options.lod_max_error_px >= 0 && options.lod_max_error_px <= 16))
    throw InputError("raster option lod_max_error_px = " + std::to_string(options.lod_max_error_px) +
                     ": expected 0 (full detail) .. 16 pixels");
  return std::make_unique<OsmesaRasterizer>(options);
}

void WriteRasterPng(const std::string& path, int width, int height, const uint8_t* data, int channels) {
  if (channels != 1 && channels != 3) throw RuntimeFailure("WriteRasterPng: channels must be 1 or 3");
  cv::Mat m(height, width, channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<uint8_t*>(data)), out;
  if (channels == 3)
    cv::cvtColor(m, out, cv::COLOR_RGB2BGR);
  else
    out = m;
  if (!cv::imwrite(path, out)) throw RuntimeFailure("cannot write PNG " + path);
}

void WriteRasterPng16(const std::string& path, int width, int height, const uint16_t* data) {
  cv::Mat m(height, width, CV_16UC1, const_cast<uint16_t*>(data));
  if (!cv::imwrite(path, m)) throw RuntimeFailure("cannot write PNG " + path);
}

}  // namespace preflight
