#pragma once
/// @file GLSL 3.30 core sources of the OSMesa rasterizer (internal to render/raster).

namespace preflight::raster_internal {

/// Vertex shader of every mesh pass: a_pos/a_nrm in frame A; outputs position, normal and the
/// linear depth z_C (metres along the optical axis).
extern const char* const kMeshVertexShader;
/// Lit surface shader (materials, sun + shadow cascades, sky ambient, spots, tonemapping).
/// Compiled with "#define WITH_GT" to also write instance id (location 1) and z_C (location 2).
extern const char* const kSurfaceFragmentShader;
/// Ground-truth only: instance id (location 1, uint) and z_C (location 2, float); location 0 unused.
extern const char* const kGroundTruthFragmentShader;
/// Coverage bit mask: writes u_bit (location 0, uint) and is drawn with glLogicOp(GL_OR) and no
/// depth test, so each bit of the R32UI target marks the pixels one item covers when drawn alone.
extern const char* const kCoverageMaskFragmentShader;
/// Depth-only shadow caster pass.
extern const char* const kShadowVertexShader;
extern const char* const kShadowFragmentShader;
/// Full-screen sky: gradient, sun disc and glow.
extern const char* const kSkyVertexShader;
extern const char* const kSkyFragmentShader;

}  // namespace preflight::raster_internal
