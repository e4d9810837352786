#pragma once
/// @file GLSL 3.30 core sources of the OSMesa rasterizer (internal to render/raster), and the
/// per-model layout of the procedural skin (panel lines, rivets, weathering) they need.

#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "assets/mesh.h"

namespace preflight::raster_internal {

/// Vertex shader of every mesh pass: a_pos/a_nrm in frame A; outputs position, normal and the
/// linear depth z_C (metres along the optical axis).
extern const char* const kMeshVertexShader;
/// Lit surface shader (materials, procedural airframe skin, sun + shadow cascades, sky ambient,
/// spots, tonemapping). Compiled with "#define WITH_GT" to also write instance id (location 1)
/// and z_C (location 2); the skin detail changes colour and shading normal only.
/// Needs the specialization #defines SURF_KIND (0 surface, 1 tarmac, 2 hangar floor, 3
/// emissive), SURF_SKIN (SkinClass), SURF_SUN (0/1: sun or key light on), SURF_PCF_SOFT (0/1:
/// 2x2 or 3x3 PCF taps), SURF_CASCADE1 (0/1: detail shadow cascade valid) and SURF_GROUND_BAKE
/// (0/1: the ground variants read the baked ground shadow, u_ground_shadow), SURF_SKIN_BAKE (0/1:
/// the fuselage variants read the baked skin shadow, u_skin_shadow): llvmpipe executes
/// both sides of a branch under a lane mask, so one shader branching on uniforms made every
/// pixel pay for every material's code, both PCF kernels and both cascades. Also needs
/// GROUND_FINE_TILE / GROUND_COARSE_TILE (kGroundFineTileM / kGroundCoarseTileM), and
/// SKIN_DOOR_SLOTS (0..kMaxSkinDoors, default kMaxSkinDoors): how many of the door uniforms
/// (u_num_doors <= SKIN_DOOR_SLOTS) the fuselage skin tests per pixel, unrolled. Samplers:
/// u_shadow (one depth atlas holding both cascades, so a pixel does one PCF lookup in the
/// cascade it picks), u_ground_fine / u_ground_coarse (baked ground noise).
/// With "#define DEFERRED" it is a screen-space pass (with kRectVertexShader) that shades from the
/// G-buffer (kGBufferFragmentShader) instead of varyings: u_g_normal, u_g_z, u_g_id, the
/// material table u_materials (4 RGBA32F texels per row: albedo + roughness, metallic +
/// specular, part box min, part box max; row 0 ground, row id model part, u_env_row0 + k
/// clutter part k), u_ray (pinhole pixel (u, v, 1) -> ray with z_C = 1, frame A) and u_height.
/// The position derivatives (footprint filtering) are then those of the tangent plane.
extern const char* const kSurfaceFragmentShader;
/// Bakes the ground noise (fragment per texel of a u_size x u_size RGBA8 target, tile u_tile
/// metres, u_layer 0 fine / 1 coarse; see the channel layout in the surface shader). Paired with
/// kSkyVertexShader (full-screen triangle).
extern const char* const kGroundBakeFragmentShader;
/// Tile sizes (m) and resolutions (texels per side) of the baked ground textures. The surface
/// shader gets the tile sizes as GROUND_FINE_TILE / GROUND_COARSE_TILE defines.
constexpr float kGroundFineTileM = 4.0f;
constexpr int kGroundFineSize = 1024;  // 3.9 mm texels: the finest grain octave (12 mm) resolved
constexpr float kGroundCoarseTileM = 184.0f;
constexpr int kGroundCoarseSize = 2048;  // 9 cm texels: the finest oil octave (0.9 m) resolved
/// Bakes the sun's visibility on the ground plane per texel of the global shadow map (R8 target
/// of the map's size, kSkyVertexShader; needs SURF_PCF_SOFT). The surface shader's ground
/// variants read it with SURF_GROUND_BAKE 1 (u_ground_shadow) instead of the PCF taps.
extern const char* const kGroundShadowBakeFragmentShader;
/// Bakes the sun's visibility on the fuselage skin (fuselage/skin, fuselage/belly) over its
/// chart u = (x - x_begin) / (x_end - x_begin), v = atan(y, z - axis_z) / 2 pi + 0.5 (RG8: r
/// visibility, g covered), from the global map; the dilation pass fills the texels next to the
/// skin. The surface shader's fuselage variants read it with SURF_SKIN_BAKE 1 (u_skin_shadow).
extern const char* const kSkinShadowBakeVertexShader;
extern const char* const kSkinShadowBakeFragmentShader;  // needs SURF_PCF_SOFT
extern const char* const kSkinShadowDilateFragmentShader;
/// Ground-truth only: instance id (location 1, uint) and z_C (location 2, float); location 0 unused.
extern const char* const kGroundTruthFragmentShader;
/// G-buffer pass of the deferred (single-sample) path: instance id (location 1, uint), z_C
/// (location 2, float), the shading normal in A (location 3, octahedral R32UI) and the shading
/// variant u_code (location 4, R8UI). The surface shader compiled with "#define DEFERRED" then
/// shades each pixel once from these buffers.
extern const char* const kGBufferFragmentShader;
/// Coverage bit mask: writes u_bit (location 0, uint) and is drawn with glLogicOp(GL_OR) and no
/// depth test, so each bit of the R32UI target marks the pixels one item covers when drawn alone.
extern const char* const kCoverageMaskFragmentShader;
/// Copies the G-buffer's variant codes (u_code, R8UI) to the bound stencil buffer
/// (GL_ARB_shader_stencil_export). Paired with kSkyVertexShader (full-screen triangle): every
/// pixel, 0 where nothing was drawn.
extern const char* const kStencilCopyFragmentShader;
/// Depth-only shadow caster pass.
extern const char* const kShadowVertexShader;
extern const char* const kShadowFragmentShader;
/// Full-screen sky: gradient, sun disc and glow.
extern const char* const kSkyVertexShader;
/// Screen rectangles: a_pos (location 0) in normalized device coordinates, at the far plane.
/// The deferred shading passes draw each variant as the rectangles its chunks may cover.
extern const char* const kRectVertexShader;
extern const char* const kSkyFragmentShader;

/// Procedural skin class of a part (uniform u_skin of the surface shader).
enum SkinClass : int {
  kSkinNone = 0,      ///< plain material (items, gear, environment)
  kSkinFuselage = 1,  ///< fuselage/skin, fuselage/belly: frames, lap joints, rivets, grime, soot
  kSkinWing = 2,      ///< wings and horizontal tails (span along |Y_A|)
  kSkinFin = 3,       ///< vertical fin (span along Z_A)
  kSkinNacelle = 4,   ///< engine cowl and pylon: cowl split lines, exhaust soot
  kSkinRadome = 5,    ///< radome: grime only (composite, no rivets)
  kSkinInlet = 6,     ///< inside an engine inlet (fan, spinner, duct): sky seen through the throat only
  kSkinTyre = 7,      ///< tyre tread and grooves: groove occlusion and sun shadow from depth/width
                      ///< (Part::shading), rubber age and dust
};

/// Skin class from a part name of the built-in A320 (assets/a320_*.cc); kSkinNone otherwise.
int SkinClassOfPart(const std::string& part_name);

/// Whether a part of the built-in A320 is the outer skin of a solid (its back faces may be
/// culled, osmesa_rasterizer.cc MayCullBackFaces).
bool IsOuterSkin(const std::string& part_name);

/// Fuselage frame stations (frame A, metres): frames at kFrameOriginX + k * kFramePitchM
/// (midway between the cabin windows, which start at X 6.40 with the same pitch).
constexpr double kFramePitchM = 0.53;
constexpr double kFrameOriginX = 6.135;
/// Circumferential skin butt joints every kFramesPerPanel frames.
constexpr int kFramesPerPanel = 4;
/// Half width of a painted-over panel joint line (metres).
constexpr double kJointHalfWidthM = 0.0008;
/// Maximum number of door/exit boxes passed to the shader.
constexpr int kMaxSkinDoors = 12;

/// Axis-aligned box of a door or exit panel (frame A); lo[3] = kind (0 passenger door,
/// 1 overwing exit, 2 cargo door), hi[3] unused.
struct SkinDoor {
  float lo[4] = {0, 0, 0, 0};
  float hi[4] = {0, 0, 0, 0};
};

/// Where the weathering goes, measured on the model: fuselage axis height, skin X extent,
/// section half width, APU exhaust centre and the door boxes. All frame A, metres.
struct SkinLayout {
  float axis_z = 3.9f;
  float x_begin = 0, x_end = 0;
  float radius = 2.0f;
  float apu[3] = {1e6f, 0, 0};  ///< far away when the model has no APU exhaust
  std::vector<SkinDoor> doors;
  /// Engine inlet apertures (the throat disc of each */inlet_duct, axis along X_A): x of the
  /// disc, centre y, z, radius. Empty when the model has no inlet ducts.
  std::vector<std::array<float, 4>> inlets;
};

/// Flush rivet head radius of the skin shader (SKIN_RIVET_R, metres); rivets fade out
/// completely once the pixel footprint reaches kSkinRivetFadeEnd radii.
constexpr float kSkinRivetRadiusM = 0.0026f;
constexpr float kSkinRivetFadeEnd = 1.2f;

/// Skin features that reach only part of the skin (a bit set). The rasterizer tags each chunk
/// of the fuselage (all features) and of the wings, tails and fin (rivets only) with the
/// features that can reach it and shades each tag set with a variant compiled without the
/// others (SKIN_DOOR_SLOTS 0, SKIN_RIVETS 0, SKIN_GRIME_EXTRA 0), whose contribution is
/// exactly zero there: the same pixels, less shader code per pixel (llvmpipe runs every
/// branch). (Splitting the placards from the doors' streaks cost more in passes than it saved:
/// measured +0.7 ms on the bench frame.)
enum SkinFeature : int {
  kSkinFeatureDoors = 1,   ///< door / exit streaks, drips and placards
  kSkinFeatureRivets = 2,  ///< rivet rows (view-dependent: a pixel footprint under kSkinRivetFadeEnd radii)
  kSkinFeatureGrime = 4,   ///< drain plumes on the belly, APU soot on the tail cone
  kSkinFeaturesAll = 7,
  /// Not a shading feature: the chunk lies on the regular part of the fuselage's (x, angle)
  /// chart (a section at least 0.25 m in radius, normals across the axis), so its pixels may read
  /// the baked skin shadow (SURF_SKIN_BAKE; the tail cone's end cap and the like may not).
  kSkinFeatureChart = 8,
};

/// The view-independent fuselage features (doors, grime) whose region meets `box`
/// (frame A), from the same region tests as the shader's FuselageSkin.
int SkinStaticFeatures(const SkinLayout& layout, const Eigen::AlignedBox3f& box);

/// Maximum number of engine inlets passed to the shader.
constexpr int kMaxSkinInlets = 4;

/// Measures the layout from the parts named fuselage/skin, fuselage/belly,
/// fuselage/apu_exhaust, */panel (doors, exits, cargo) and */inlet_duct (engine inlets). A model without them gets the
/// default layout (nothing is shaded with kSkinFuselage then anyway). Never throws.
SkinLayout ComputeSkinLayout(const Model& model);

}  // namespace preflight::raster_internal
