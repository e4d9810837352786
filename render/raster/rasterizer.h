#pragma once
/// @file The PTZ-camera rasterizer: RGB photo stand-in plus exact ground truth (SPEC §5,
/// issue 4). Backend-neutral interface; the OSMesa (llvmpipe) backend lives in
/// osmesa_rasterizer.cc and no GL/OSMesa/OpenCV header leaks from here.
///
/// Frames: A aircraft (= world; X aft, Y starboard, Z up), C camera optical frame (OpenCV: +z
/// forward, +x image right, +y image down). Units: metres, radians. Images are row-major with
/// pixel (0,0) at the top-left and pixel centres at integer coordinates (SPEC §2).

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "assets/mesh.h"
#include "sim/camera.h"

namespace preflight {

/// Where the aircraft stands.
enum class RasterSite { kTarmac, kHangar };
/// Sky condition: clear (strong sun, crisp shadows) or overcast (soft bright sky, weak sun).
enum class RasterSky { kClear, kOvercast };
/// Time of day: day, dusk (low warm sun, dark), night (artificial lights only).
enum class RasterTime { kDay, kDusk, kNight };

/// An artificial spot light (flood light, robot lamp). Does not cast shadows.
struct SpotLight {
  Eigen::Vector3d p_A{0, 0, 10};           ///< position in A (m)
  Eigen::Vector3d direction_A{0, 0, -1};   ///< cone axis in A (normalized internally)
  double cone_half_angle_rad = 0.5;        ///< outer half angle; intensity 0 beyond it
  double softness_rad = 0.15;              ///< width of the fall-off band inside the edge
  double intensity = 400.0;                ///< radiant intensity scale (rel. units · m²); the
                                           ///< irradiance at distance d on-axis is intensity/d²
  Eigen::Vector3d color{1.0, 0.93, 0.80};  ///< linear RGB tint
};

/// Lighting and environment of a scene. Defaults: tarmac, clear day, sun 45° up from the
/// south-west of the nose.
struct RasterEnvironment {
  RasterSite site = RasterSite::kTarmac;
  RasterSky sky = RasterSky::kClear;
  RasterTime time = RasterTime::kDay;
  double sun_elevation_rad = 0.785;  ///< above the horizon; <= 0 disables the sun
  double sun_azimuth_rad = 2.4;      ///< from +X_A towards +Y_A (about +Z_A)
  std::vector<SpotLight> spots;      ///< user lights (at most 8 are used)
  /// Background clutter per unit area relative to a busy apron (0 = none). Tarmac: service
  /// vehicles, staff, cones, buildings; hangar: walls always, equipment scaled by density.
  double clutter_density = 1.0;
  uint64_t seed = 1;          ///< clutter layout seed
  double exposure = 1.0;      ///< multiplies the automatic exposure of the condition
  bool draw_ground = true;    ///< tarmac / hangar floor plane at Z_A = 0
  bool draw_sky = true;       ///< sky dome (tarmac only; a hangar has walls and a roof)
};

/// Options of a rasterizer instance.
struct RasterOptions {
  /// MSAA sample count for the RGB image (1 = off). Instance ids and depth always come from a
  /// separate single-sample pass at pixel centres, so they are exact (never blended).
  /// Default 1 (owner's decision, issue 4 performance): llvmpipe runs the fragment shader once
  /// per *sample*, so 4 samples cost ~3.8x the single-sample frame (measured 3657 vs 960 ms)
  /// and needs a second geometry pass for the ground truth; with 1 sample the GT comes from the
  /// G-buffer pass of the deferred shading (osmesa_rasterizer.cc). Surface detail is already footprint-filtered in the shader (no
  /// texture aliasing); only geometric edges lose anti-aliasing, and the camera's effects chain
  /// (defocus, JPEG) softens those. Ask for 4 when edge quality matters more than time.
  int msaa_samples = 1;
  int shadow_map_size = 4096;         ///< global (cached) sun shadow map, texels per side
  int detail_shadow_map_size = 2048;  ///< view-fitted cascade, texels per side (0 = off)
  double near_m = 0.05;               ///< near clip plane (m along +z_C)
  double far_m = 3000.0;              ///< far clip plane (m along +z_C)
  /// Shade the ground and the fuselage skin from per-environment bakes of the sun's visibility
  /// on them (the ground: one texel per texel of the global shadow map; the skin: over its
  /// (x, angle) chart) where the global map is the only cascade (wide views), instead of the
  /// PCF lookups per pixel. Their pixels change by the bakes' bilinear filtering only
  /// (tests/render/raster_ground_shadow_test.cc). Costs two bake passes when the sun or the
  /// model changes.
  bool bake_sun_shadows = true;
  /// Shade each chunk of the fuselage skin (and of the wings, tails and fin) with a shader
  /// variant holding only the skin features that can reach it (doors' weathering, rivet rows at
  /// this view's footprint, drain plumes and APU soot; shaders.h SkinFeature). The image is the
  /// same bytes either way with bake_sun_shadows off (tests/render/raster_skin_noise_test.cc);
  /// off, every fuselage pixel runs the whole skin, and the fuselage does not read its baked
  /// shadow (the chunks tell where the skin's chart is regular).
  bool skin_feature_variants = true;
  /// Render each visible item alone to measure its unoccluded pixel count (occlusion GT).
  bool compute_occlusion = true;
  /// Cull the back faces of closed parts and of the aircraft's outer skins (osmesa_rasterizer.cc
  /// MayCullBackFaces): a handful of pixels change per view (tests/render/raster_culling_test.cc).
  bool cull_back_faces = true;
  /// Levels of detail: each chunk of a part is drawn at the coarsest simplified version
  /// (meshoptimizer, borders locked) whose geometric error bound, projected at the chunk's
  /// nearest depth, is at most this many pixels; shadow casters within half a shadow texel.
  /// Ids, depth and colour all come from the same geometry, so the ground truth describes the
  /// image exactly; against the full mesh (the ray-caster's) a surface moves by about this
  /// much (the simplifier's error is an estimate: 99th percentile 0.57 px at 0.5, measured by
  /// tests/render/raster_lod_test.cc). 0 = full detail everywhere. Default 0.5 (owner's
  /// decision, issue 4 performance: at 0.25 the bench frame drew 171k triangles, at 0.5 133k,
  /// -7 ms of G-buffer and occlusion; half a pixel is below the lens' and the effects chain's
  /// blur, and the ground truth follows the drawn geometry either way).
  double lod_max_error_px = 0.5;
  /// If > 0, sets LP_NUM_THREADS before the first GL context of the process is created.
  /// llvmpipe reads it once per process; the output does not depend on it (tested).
  int lp_num_threads = 0;
};

/// Ground truth of one visible part or item.
struct VisibleObject {
  std::string name;      ///< part name, or item id for items
  std::string item_id;   ///< owning catalog item ("" for structure / environment)
  uint16_t instance_id = 0;  ///< part's id (items: the smallest id among its parts)
  int pixel_count = 0;       ///< visible pixels in the final (distorted) image
  std::array<int, 4> bbox{{0, 0, -1, -1}};  ///< x_min, y_min, x_max, y_max (inclusive, px)
  /// External contours of the visible mask (cv::findContours RETR_EXTERNAL, CHAIN_APPROX_SIMPLE),
  /// largest first; each point (x, y) in pixels.
  std::vector<std::vector<std::array<int, 2>>> contours;
  bool cut_by_border = false;  ///< the (unoccluded) mask touches the image border
  /// Pixels the object would cover if nothing else were drawn (items with compute_occlusion;
  /// -1 when not computed). occluded_fraction = 1 - pixel_count / unoccluded_pixel_count.
  int unoccluded_pixel_count = -1;
  double occluded_fraction = 0.0;
};

/// One rendered frame.
struct RasterFrame {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;        ///< width*height*3, sRGB 8-bit, row-major, top-left origin
  std::vector<uint16_t> instance;  ///< width*height; 0 = sky/nothing, see k*InstanceId
  std::vector<float> depth;        ///< width*height, metres along +z_C; +inf where nothing
  std::vector<VisibleObject> parts;  ///< every part (model and environment) with pixels
  std::vector<VisibleObject> items;  ///< every catalog item with visible pixels
  double render_ms = 0, ground_truth_ms = 0;  ///< wall times of this frame
  /// Triangles the main pass submitted: the chunks in view, at their level of detail (back
  /// faces culled by GL later are included).
  size_t triangles = 0;
};

/// Instance id of the ground plane (tarmac, hangar floor).
constexpr uint16_t kGroundInstanceId = 65535;
/// Environment clutter part k (RasterFrame parts list names them) has id kClutterInstanceIdBase + k.
/// Model parts use part index + 1 and must stay below this.
constexpr uint16_t kClutterInstanceIdBase = 60000;

/// A rasterizer. Usage: SetModel once (meshes are uploaded once), SetEnvironment, then Render
/// many views. Not thread-safe; used from the creating thread. The OSMesa implementation holds
/// two GL contexts sharing their objects: the second draws the occlusion coverage on a worker
/// thread during Render (joined before Render returns).
class Rasterizer {
 public:
  virtual ~Rasterizer();

  /// Uploads `model` (frame A). Part index + 1 becomes its instance id.
  /// @throws InputError if the model has >= kClutterInstanceIdBase parts or an empty mesh
  /// has a material that is unknown (unknown materials otherwise fall back to the first).
  void SetModel(const Model& model);
  /// Sets lighting and regenerates the seeded clutter around the current model's bounds.
  /// @throws InputError on invalid values (negative density, non-finite angles).
  void SetEnvironment(const RasterEnvironment& environment);
  /// Renders one view. X_AC: pose of the camera optical frame C in A.
  /// @throws InputError on invalid intrinsics (size <= 0, fx/fy <= 0) or non-finite pose;
  /// RuntimeFailure if the GL backend fails.
  RasterFrame Render(const CameraIntrinsics& intrinsics, const Eigen::Isometry3d& X_AC);

  /// The environment clutter currently in the scene (frame A), for other renderers.
  virtual const Model& EnvironmentModel() const = 0;

 protected:
  virtual void DoSetModel(const Model& model) = 0;
  virtual void DoSetEnvironment(const RasterEnvironment& environment) = 0;
  virtual RasterFrame DoRender(const CameraIntrinsics& intrinsics, const Eigen::Isometry3d& X_AC) = 0;
};

/// The sun as the camera sees it at the condition's nominal exposure (the shading's own
/// constants): its irradiance on a surface facing it times the exposure, linear RGB, relative to
/// the clear-day sun 34° or more above the horizon (1: white paint facing it reads ≈ 0.9). Warmer
/// and weaker near the horizon, 0.1× under overcast; zero at night, in the hangar (no sun) and
/// with the sun below the horizon. For the camera's veiling glare (scenarios/view.cc).
Eigen::Vector3d SunAtNominalExposure(const RasterEnvironment& environment);

/// Creates the OSMesa (llvmpipe, GL 3.3 core) backend.
/// @throws InputError on invalid options; RuntimeFailure if no context can be created.
std::unique_ptr<Rasterizer> MakeRasterizer(const RasterOptions& options = {});

/// Writes an 8-bit RGB (channels == 3), 8-bit grey (1) or 16-bit grey (`data16`) PNG (debug and
/// tests; the CLI owns the production writers). @throws RuntimeFailure on failure.
void WriteRasterPng(const std::string& path, int width, int height, const uint8_t* rgb, int channels);
void WriteRasterPng16(const std::string& path, int width, int height, const uint16_t* data16);

}  // namespace preflight
