#include "render/raster/shaders.h"

#include <algorithm>
#include <cmath>

namespace preflight::raster_internal {

namespace {
bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

int SkinClassOfPart(const std::string& n) {
  if (n == "fuselage/skin" || n == "fuselage/belly") return kSkinFuselage;
  if (n == "wing_left" || n == "wing_right" || n == "htail_left" || n == "htail_right") return kSkinWing;
  if (n == "fin") return kSkinFin;
  if (EndsWith(n, "/nacelle") || EndsWith(n, "/pylon")) return kSkinNacelle;
  if (n == "radome/skin") return kSkinRadome;
  if (n.rfind("engine_", 0) == 0 && (EndsWith(n, "/fan") || EndsWith(n, "/spinner") || EndsWith(n, "/spinner_mark") ||
                                     EndsWith(n, "/inlet_duct") || EndsWith(n, "/foreign_object")))
    return kSkinInlet;
  if (n.rfind("tyre_", 0) == 0 && (EndsWith(n, "/tyre") || EndsWith(n, "/grooves"))) return kSkinTyre;
  return kSkinNone;
}

// Parts of the built-in A320 (assets/a320*.cc) that are outer skins of solids: open,
// zero-thickness surfaces whose openings are filled by other parts (doors, windows, cavities,
// hubs, ducts, the radome joint), seen only from outside by the robot, the sun and the
// coverage pass, and wound counter-clockwise seen from outside (face and vertex normals agree
// on every triangle). Their back faces show only through sub-pixel seams where two parts meet
// (RasterCulling test: at most 7 of 230400 pixels per catalog view). The window panes and
// their reveals (the walls of the skin's window holes, facing into the hole:
// assets/a320_fuselage.cc CavityMesh) close the skin's window openings: from outside, a pane's
// back or a reveal facing away is behind the skin (in the bench view the far side's panes and
// about half of the reveals: some 13k of the 133k triangles sent, estimated from the parts'
// counts; the frame's CPU time -10 ms in interleaved runs). Not listed (owner's rule): things
// seen from both sides (fan blades, door / hatch / cargo panels, flags, covers, decals), the
// door cavities (open at the back), the tyre grooves (culling them changed 356 px of a nose
// tyre view: RasterCulling failed; the cause was not traced).
bool IsOuterSkin(const std::string& name) {
  static const char* const kSkins[] = {"fuselage/skin",          "fuselage/belly",     "radome/skin",
                                       "wing_left",              "wing_right",         "htail_left",
                                       "htail_right",            "fin",                "cabin/window_reveals",
                                       "cockpit/window_reveals", "cabin/windows_left", "cabin/windows_right"};
  if (name.rfind("cockpit/windshield_", 0) == 0 || name.rfind("cockpit/side_window_", 0) == 0 ||
      name.rfind("cockpit/rear_window_", 0) == 0)
    return true;
  static const char* const kSkinTails[] = {"/nacelle", "/pylon", "/tyre", "/inlet_lip", "/spinner"};
  for (const char* n : kSkins)
    if (name == n) return true;
  for (const char* t : kSkinTails)
    if (EndsWith(name, t)) return true;
  return false;
}

SkinLayout ComputeSkinLayout(const Model& model) {
  SkinLayout s;
  // Fuselage: X extent of the skin, axis height and half width from the constant section
  // (the middle third of the skin's X extent).
  const Part* parts[2] = {model.FindPart("fuselage/skin"), model.FindPart("fuselage/belly")};
  Eigen::AlignedBox3d all;
  for (const Part* p : parts)
    if (p) all.extend(p->mesh.Bounds());
  if (!all.isEmpty()) {
    s.x_begin = static_cast<float>(all.min().x());
    s.x_end = static_cast<float>(all.max().x());
    const double a = all.min().x() + all.sizes().x() / 3, b = all.max().x() - all.sizes().x() / 3;
    Eigen::AlignedBox3d mid;
    for (const Part* p : parts)
      if (p)
        for (const auto& v : p->mesh.positions)
          if (v.x() > a && v.x() < b) mid.extend(v.cast<double>());
    if (!mid.isEmpty()) {
      s.axis_z = static_cast<float>(mid.center().z());
      s.radius = static_cast<float>(0.5 * mid.sizes().y());
    }
  }
  if (const Part* apu = model.FindPart("fuselage/apu_exhaust"); apu && !apu->mesh.Empty()) {
    const Eigen::Vector3d c = apu->mesh.Bounds().center();
    for (int i = 0; i < 3; ++i) s.apu[i] = static_cast<float>(c[i]);
  }
  for (const Part& p : model.parts) {
    // Inlet aperture: the duct's front ring (its smallest X) is the throat, the narrowest
    // opening through which the fan sees out.
    if (!EndsWith(p.name, "/inlet_duct") || p.mesh.Empty() || static_cast<int>(s.inlets.size()) >= kMaxSkinInlets)
      continue;
    const Eigen::AlignedBox3d b = p.mesh.Bounds();
    const Eigen::Vector3d c = b.center();
    double radius = 0;
    for (const auto& v : p.mesh.positions)
      if (v.x() < b.min().x() + 0.01) radius = std::max(radius, std::hypot(v.y() - c.y(), v.z() - c.z()));
    s.inlets.push_back({static_cast<float>(b.min().x()), static_cast<float>(c.y()), static_cast<float>(c.z()),
                        static_cast<float>(radius)});
  }
  for (const Part& p : model.parts) {
    if (!EndsWith(p.name, "/panel") || p.mesh.Empty() || static_cast<int>(s.doors.size()) >= kMaxSkinDoors) continue;
    const int kind = p.name.rfind("door_", 0) == 0 ? 0 : p.name.rfind("exit_", 0) == 0 ? 1
                     : p.name.rfind("cargo_", 0) == 0 ? 2 : -1;
    if (kind < 0) continue;
    const Eigen::AlignedBox3d b = p.mesh.Bounds();
    SkinDoor d;
    for (int i = 0; i < 3; ++i) {
      d.lo[i] = static_cast<float>(b.min()[i]);
      d.hi[i] = static_cast<float>(b.max()[i]);
    }
    d.lo[3] = static_cast<float>(kind);
    s.doors.push_back(d);
  }
  return s;
}

int SkinStaticFeatures(const SkinLayout& s, const Eigen::AlignedBox3f& b) {
  constexpr float m = 0.01f;  // margin (m)
  auto overlaps = [&](float lo, float hi, int axis) { return b.max()[axis] > lo - m && b.min()[axis] < hi + m; };
  int f = 0;
  // Doors (FuselageSkin): a pixel takes the weathering of the last door whose reach holds it,
  // and that is zero outside the door's own streak band, drip box and placard box. So a region
  // meeting none of those boxes (on the door's side of the XZ plane) has no door weathering,
  // whichever door its pixels pick.
  for (const SkinDoor& d : s.doors) {
    const float side = d.lo[1] + d.hi[1];
    const bool on_side = side > 0 ? b.max().y() > -m : side < 0 ? b.min().y() < m : false;
    if (!on_side) continue;
    const float lx = d.lo[0], hx = d.hi[0], lz = d.lo[2], hz = d.hi[2];
    // Streaks aft of the sill: u = x - hi.x in (-0.15, 4), z - lo.z + 0.12 max(u, 0) in (-0.35, 0.15).
    const bool aft = overlaps(hx - 0.15f, hx + 4.0f, 0) && overlaps(lz - 0.35f - 0.12f * 4.0f, lz + 0.15f, 2);
    // Drips below the sill: x in (lo.x - 0.1, hi.x + 0.3), lo.z - z in (-0.02, 1.6).
    const bool drip = overlaps(lx - 0.1f, hx + 0.3f, 0) && overlaps(lz - 1.6f, lz + 0.02f, 2);
    // Placards (doors and overwing exits): 0.32 x 0.045 m from (x0, z0).
    bool placard = false;
    if (d.lo[3] < 1.5f) {
      const float x0 = d.lo[3] < 0.5f ? hx + 0.10f : lx - 0.05f, z0 = d.lo[3] < 0.5f ? lz + 0.95f : hz + 0.06f;
      placard = overlaps(x0, x0 + 0.32f, 0) && overlaps(z0, z0 + 0.045f, 2);
    }
    if (aft || drip || placard) f |= kSkinFeatureDoors;
  }
  // Drain plumes: below the axis, within 9 m aft of a drain at 27 % or 63 % of the skin's
  // length; APU soot: x in (apu.x - 4, apu.x + 0.5).
  const float x1 = s.x_begin + 0.27f * (s.x_end - s.x_begin), x2 = s.x_begin + 0.63f * (s.x_end - s.x_begin);
  const bool plume = b.min().z() < s.axis_z + m && (overlaps(x1, x1 + 9.0f, 0) || overlaps(x2, x2 + 9.0f, 0));
  if (plume || overlaps(s.apu[0] - 4.0f, s.apu[0] + 0.5f, 0)) f |= kSkinFeatureGrime;
  return f;
}

// Radiometric convention (all shaders): "irradiance" E and radiance L share one relative unit in
// which a Lambertian surface returns albedo * E * cos(theta) (the 1/pi is folded into E), so a
// uniform sky of radiance L gives E = L. The clear-day exposure (0.5)
// maps white paint in full sun to ~0.9 after the tone curve (osmesa_rasterizer.cc ComputeLighting).

const char* const kMeshVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
uniform mat4 u_mvp;
uniform vec4 u_zrow;
out vec3 v_p;
out vec3 v_n;
out float v_z;
void main() {
  v_p = a_pos;
  v_n = a_nrm;
  v_z = dot(u_zrow, vec4(a_pos, 1.0));
  gl_Position = u_mvp * vec4(a_pos, 1.0);
}
)";

// Integer hash of a lattice cell, shared by the surface shader's procedural noise and the
// ground bake (the baked textures must reproduce the same lattice).
#define PREFLIGHT_HASH_GLSL                          \
  "uint Hash(uvec2 q) {\n"                           \
  "  q = q * uvec2(1597334673u, 3812015801u);\n"     \
  "  uint n = (q.x ^ q.y) * 1597334673u;\n"          \
  "  n ^= n >> 16;\n"                                \
  "  n *= 2246822519u;\n"                            \
  "  n ^= n >> 13;\n"                                \
  "  return n;\n"                                    \
  "}\n"

// Shared sky model. SkyRadiance is the sky pass's; SkyReflection, what surfaces reflect, leaves
// out the sun disc and the sun's narrow aureole: the direct sun's specular lobe (GGX, shadowed)
// is the surfaces' sun highlight, and the unshadowed disc in the reflection drew a second,
// hard-edged ellipse even in shade (a false ellipse for the inspectors' circle detectors).
// `blur` (0 sharp .. 1 fully diffuse) widens the horizon band as the reflection lobe of a rough
// surface would (a rough metal or paint must not mirror a crisp horizon line: it read as chrome).
#define PREFLIGHT_SKY_GLSL                                                                    \
  "uniform vec3 u_sun_dir;\n"                                                                 \
  "uniform vec3 u_sky_zenith;\n"                                                              \
  "uniform vec3 u_sky_horizon;\n"                                                             \
  "uniform vec3 u_sky_below;\n"                                                               \
  "uniform vec3 u_sun_disc;\n"                                                                \
  "uniform vec3 u_sun_glow;\n"                                                                \
  "vec3 SkyRadiance(vec3 d, float blur) {\n"                                                  \
  "  float hw = 0.08 + 0.9 * blur * blur;\n"                                                \
  "  if (d.z < 0.0) return mix(u_sky_horizon, u_sky_below, smoothstep(0.0, hw, -d.z));\n"        \
  "  vec3 c = mix(u_sky_horizon, u_sky_zenith, pow(clamp(d.z, 0.0, 1.0), 0.45));\n"          \
  "  float cs = max(dot(d, u_sun_dir), 0.0);\n"                                               \
  "  float e = mix(12.0, 3.0, blur);\n"                                                       \
  "  c += u_sun_glow * (0.6 * pow(cs, e) + 0.4 * pow(cs, 180.0 * (1.0 - blur) + 2.0));\n"     \
  "  float disc = smoothstep(0.99996 - 0.02 * blur, 0.99998 - 0.02 * blur, cs);\n"             \
  "  c += u_sun_disc * disc * (1.0 - blur);\n"                                                \
  "  return c;\n"                                                                             \
  "}\n"                                                                                       \
  "vec3 SkyReflection(vec3 d, float blur) {\n"                                                \
  "  float hw = 0.08 + 0.9 * blur * blur;\n"                                                \
  "  if (d.z < 0.0) return mix(u_sky_horizon, u_sky_below, smoothstep(0.0, hw, -d.z));\n"        \
  "  vec3 c = mix(u_sky_horizon, u_sky_zenith, sqrt(clamp(d.z, 0.0, 1.0)));\n"              \
  "  float cs = max(dot(d, u_sun_dir), 0.0);\n"                                               \
  "  return c + u_sun_glow * (0.6 * pow(cs, mix(12.0, 3.0, blur)));\n"                         \
  "}\n"

// sRGB encoding: 1.055 c^(1/2.4) - 0.055 approximated by a sqrt chain (max error 0.25/255 on
// [0.0031308, 1]; pow is exp2(log2) in llvmpipe, ~3x the cost of three sqrts).
#define PREFLIGHT_TONEMAP_GLSL                                                     \
  "uniform float u_exposure;\n"                                                    \
  "vec3 Tonemap(vec3 c) {\n"                                                       \
  "  c *= u_exposure;\n"                                                           \
  "  c = clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);\n" \
  "  vec3 lo = c * 12.92;\n"                                                       \
  "  vec3 s1 = sqrt(c), s2 = sqrt(s1), s3 = sqrt(s2);\n"                            \
  "  vec3 hi = 0.662002687 * s1 + 0.684122060 * s2 - 0.323583601 * s3 - 0.0225411470 * c;\n" \
  "  return mix(lo, hi, step(vec3(0.0031308), c));\n"                              \
  "}\n"

// Directions packed in 32 bits for the G-buffer (octahedral map, 2 x 16-bit unorm: angular
// error < 5e-5 rad, finer than RGBA16F's 1e-3). A 32-bit integer target is cheaper for llvmpipe
// to write and fetch than RGBA16F (measured: G-buffer pass -8 %, deferred shading -9 % CPU).
// EncodeNormal takes any non-zero vector (the interpolated vertex normal is not unit length).
#define PREFLIGHT_OCTAHEDRAL_GLSL                                                          \
  "uint EncodeNormal(vec3 n) {\n"                                                          \
  "  vec2 p = n.xy / max(abs(n.x) + abs(n.y) + abs(n.z), 1e-20);\n"                       \
  "  vec2 s = vec2(p.x >= 0.0 ? 1.0 : -1.0, p.y >= 0.0 ? 1.0 : -1.0);\n"                  \
  "  if (n.z < 0.0) p = (1.0 - abs(p.yx)) * s;\n"                                          \
  "  uvec2 q = uvec2(round(clamp(p * 0.5 + 0.5, 0.0, 1.0) * 65535.0));\n"                \
  "  return q.x | (q.y << 16);\n"                                                          \
  "}\n"                                                                                    \
  "vec3 DecodeNormal(uint u) {\n"                                                          \
  "  vec2 p = vec2(float(u & 65535u), float(u >> 16)) * (2.0 / 65535.0) - 1.0;\n"          \
  "  vec3 n = vec3(p, 1.0 - abs(p.x) - abs(p.y));\n"                                       \
  "  float t = max(-n.z, 0.0);\n"                                                          \
  "  n.xy -= t * vec2(n.x >= 0.0 ? 1.0 : -1.0, n.y >= 0.0 ? 1.0 : -1.0);\n"                \
  "  return normalize(n);\n"                                                               \
  "}\n"

// PCF over a footprint of about +-r texels. Every tap is a hardware 2x2 bilinear comparison
// (GL_LINEAR compare), so a crisp footprint (r <= 2) needs only 2x2 taps at +-r/2 (the tents
// overlap: no gap in the kernel); a soft one keeps the 3x3 taps at spacing r.
// The kernel is chosen at compile time (SURF_PCF_SOFT = u_pcf_radius > 2, a per-environment
// constant), so only one of them is evaluated. Shared by the surface shader and the ground
// shadow bake (kGroundShadowBakeFragmentShader), which must give the same visibility.
#define PREFLIGHT_SHADOW_TAP_GLSL                                                                          \
  "float ShadowTap(sampler2DShadow s, vec3 q, float r) {\n"                                               \
  "  vec2 ts = 1.0 / vec2(textureSize(s, 0));\n"                                                          \
  "#if SURF_PCF_SOFT == 0\n"                                                                              \
  "  vec2 d = ts * (0.5 * r);\n"                                                                          \
  "  return 0.25 * (texture(s, vec3(q.xy + vec2(-d.x, -d.y), q.z)) + texture(s, vec3(q.xy + vec2(d.x, -d.y), q.z)) +\n" \
  "                 texture(s, vec3(q.xy + vec2(-d.x, d.y), q.z)) + texture(s, vec3(q.xy + vec2(d.x, d.y), q.z)));\n"  \
  "#else\n"                                                                                               \
  "  float sum = 0.0;\n"                                                                                  \
  "  for (int i = -1; i <= 1; ++i)\n"                                                                     \
  "    for (int j = -1; j <= 1; ++j) sum += texture(s, vec3(q.xy + vec2(i, j) * ts * r, q.z));\n"       \
  "  return sum / 9.0;\n"                                                                                 \
  "#endif\n"                                                                                              \
  "}\n"                                                                                                   \
  "float InsideMap(vec3 q, float margin) {\n"                                                             \
  "  return step(margin, q.x) * step(q.x, 1.0 - margin) * step(margin, q.y) * step(q.y, 1.0 - margin) *\n" \
  "         step(q.z, 1.0);\n"                                                                            \
  "}\n"

const char* const kSurfaceFragmentShader =
    "layout(location = 0) out vec4 o_color;\n"
    "#ifdef DEFERRED\n"
    "uniform usampler2D u_g_normal;\n"
    "uniform sampler2D u_g_z;\n"
    "uniform usampler2D u_g_id;\n"
    "uniform sampler2D u_materials;\n"
    "uniform mat3 u_ray;\n"
    "uniform float u_height;\n"
    "uniform int u_env_row0;\n"
    "#else\n"
    "in vec3 v_p;\n"
    "in vec3 v_n;\n"
    "in float v_z;\n"
    "uniform vec3 u_albedo;\n"
    "uniform float u_rough;\n"
    "uniform float u_metal;\n"
    "uniform float u_spec;\n"
    "uniform vec3 u_box_min;\n"
    "uniform vec3 u_box_max;\n"
    "uniform vec4 u_shade0;\n"
    "uniform vec2 u_shade1;\n"
    "#endif\n"
    "#ifdef WITH_GT\n"
    "layout(location = 1) out uint o_id;\n"
    "layout(location = 2) out float o_depth;\n"
    "uniform uint u_id;\n"
    "#endif\n"
    PREFLIGHT_SKY_GLSL PREFLIGHT_TONEMAP_GLSL PREFLIGHT_OCTAHEDRAL_GLSL R"(
uniform vec3 u_cam;
// Per-pixel surface data shared by the forward and the deferred variant: position derivatives
// per pixel (forward: dFdx/dFdy; deferred: analytic, of the tangent plane) and the part's box.
vec3 g_dpdx, g_dpdy;
vec3 g_box_min, g_box_max;
vec4 g_shade0;  // Part::shading[0..3]
vec2 g_shade1;  // Part::shading[4..5]
// fwidth of a linear function of the position with gradient g.
float Fw(vec3 g) { return abs(dot(g, g_dpdx)) + abs(dot(g, g_dpdy)); }
// Specialization constants (set by the rasterizer as #defines, see shaders.h): llvmpipe runs
// both sides of every branch under a lane mask, so features of other materials, the unused PCF
// kernel and the unused shadow cascade would otherwise be paid by every pixel.
const int u_kind = SURF_KIND;  // 0 surface, 1 tarmac, 2 hangar floor, 3 emissive
uniform vec3 u_sun_e;         // sun irradiance (0 = off)
uniform vec3 u_amb_top;       // hemispherical ambient irradiance, normal up
uniform vec3 u_amb_bottom;    // ... normal down
uniform float u_env_blur;     // extra blur of sky reflections (overcast)
uniform sampler2DShadow u_shadow;  // atlas of both cascades (osmesa_rasterizer.cc ShadowMap)
uniform mat4 u_shadow_mat0;  // A -> cascade 0 region coordinates [0,1]^3
uniform mat4 u_shadow_mat1;
uniform vec4 u_shadow_rect0;  // region -> atlas: xy * rect.xy + rect.zw
uniform vec4 u_shadow_rect1;
uniform vec2 u_shadow_texel;  // world metres per texel (cascade 0, cascade 1)
uniform float u_pcf_radius;   // in texels
uniform int u_num_spots;
uniform vec3 u_spot_pos[20];
uniform vec3 u_spot_dir[20];
uniform vec2 u_spot_cos[20];  // cos(outer), cos(inner)
uniform vec3 u_spot_i[20];    // intensity * colour

)" PREFLIGHT_HASH_GLSL R"(float Hash01(vec2 cell) { return float(Hash(uvec2(ivec2(cell) + 65536))) * (1.0 / 4294967296.0); }
float ValueNoise(vec2 p) {
  vec2 i = floor(p);
  vec2 f = p - i;
  vec2 u = f * f * (3.0 - 2.0 * f);
  float a = Hash01(i), b = Hash01(i + vec2(1, 0)), c = Hash01(i + vec2(0, 1)), d = Hash01(i + vec2(1, 1));
  return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}
// Octaves of value noise from wavelength lambda0 up, each faded out when smaller than the pixel
// footprint fp (metres) so the texture does not alias at distance (a faded-out octave adds
// exactly w * 0.5). (`octaves` is a literal at every call: the loop unrolls. Skipping the
// faded-out octaves in a data-dependent loop, which llvmpipe leaves once no lane needs it, cost
// more than their noise: measured 7 ms of the P3 frame's 270 ms of fuselage shading.)
float Fbm(vec2 p, float lambda0, int octaves, float fp) {
  float s = 0.0, w = 0.5, lambda = lambda0, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    float fade = 1.0 - smoothstep(0.3, 1.2, fp / lambda);
    s += w * mix(0.5, ValueNoise(p / lambda + vec2(17.0 * float(o), 31.0 * float(o))), fade);
    norm += w;
    w *= 0.55;
    lambda *= 2.1;
  }
  return s / norm;
}
// Coverage of a band |x - c| < hw with the pixel footprint fp (box-filtered edge).
float Band(float x, float c, float hw, float fp) {
  return clamp((hw - abs(x - c)) / max(fp, 1e-4) + 0.5, 0.0, 1.0);
}

// Ground noise baked once into two tiling, mipmapped textures (kGroundBakeFragmentShader):
// the mip chain does the footprint filtering the per-octave fades did.
#if SURF_KIND == 1 || SURF_KIND == 2
uniform sampler2D u_ground_fine;    // kGroundFineTileM tile: r tarmac grain, g marking wear, b hangar grain
uniform sampler2D u_ground_coarse;  // kGroundCoarseTileM tile: r stains, g oil, b big blotches, a hangar cloud
// Implicit derivatives, per 2x2 quad: llvmpipe (gallivm lp_bld_sample_soa.c) picks the mip
// level per pixel, eight levels per vector, for textureGrad or a shader LOD bias, and per quad
// for texture(): measured 29 -> 23 ms of the bench frame's tarmac shading (image within 2 DN).
// The fine tile's +0.5 LOD (the procedural octaves started fading at a footprint of 0.3
// wavelengths) is the texture's GL_TEXTURE_LOD_BIAS (sampler state, added per quad). The
// deferred ground variant takes p from the ground plane itself (main), so the differences
// across a quad do not jump where a quad straddles an object's edge.
vec4 GroundFine(vec2 p) { return texture(u_ground_fine, p * (1.0 / GROUND_FINE_TILE)); }
vec4 GroundCoarse(vec2 p) { return texture(u_ground_coarse, p * (1.0 / GROUND_COARSE_TILE)); }
#endif

#if SURF_KIND == 1
void Tarmac(vec2 p, float fp, inout vec3 albedo, inout float rough) {
  vec4 fine = GroundFine(p);
  vec4 coarse = GroundCoarse(p);
  float grain = fine.r;
  float stains = coarse.r;
  float big = coarse.b;
  albedo *= (0.55 + 0.9 * grain) * (0.75 + 0.5 * stains) * (0.85 + 0.3 * big);
  // Oil/rubber stains: dark blobs.
  // (Weathered oil and rubber soak into the asphalt: a little less rough, not wet-glossy; at
  // 0.55 they mirrored the sky as bright patches.)
  float oil = smoothstep(0.68, 0.78, coarse.g);
  albedo *= 1.0 - 0.55 * oil;
  rough = mix(rough, 0.78, oil);
  // Painted markings (frame A): yellow lead-in centre line along Y = 0, stop bar ahead of the
  // nose, white stand boundaries. Worn by noise.
  float yellow = Band(p.y, 0.0, 0.075, fp) * step(-80.0, p.x) * step(p.x, 48.0);
  yellow = max(yellow, Band(p.x, -4.0, 0.15, fp) * step(abs(p.y), 2.5));
  float white = Band(abs(p.y), 24.0, 0.08, fp) * step(-25.0, p.x) * step(p.x, 55.0);
  white = max(white, Band(p.x, -25.0, 0.08, fp) * step(abs(p.y), 24.0));
  // (wear only scales the markings: where there are none its value does not matter)
  float wear = 0.55 + 0.45 * smoothstep(0.25, 0.6, fine.g);
  albedo = mix(albedo, vec3(0.62, 0.47, 0.05), yellow * wear);
  albedo = mix(albedo, vec3(0.70, 0.70, 0.68), white * wear);
  rough = mix(rough, 0.6, max(yellow, white) * wear);
}
#endif

#if SURF_KIND == 2
void HangarFloor(vec2 p, float fp, inout vec3 albedo, inout float rough) {
  float grain = GroundFine(p).b;
  float cloud = GroundCoarse(p).a;
  albedo *= (0.8 + 0.35 * grain) * (0.8 + 0.4 * cloud);
  vec2 j = abs(fract(p / 6.0 + 0.5) - 0.5) * 6.0;  // distance to the slab joints (m)
  float joint = max(Band(j.x, 0.0, 0.006, fp), Band(j.y, 0.0, 0.006, fp));
  albedo *= 1.0 - 0.6 * joint;
  float yellow = Band(p.y, 0.0, 0.05, fp);
  albedo = mix(albedo, vec3(0.65, 0.50, 0.04), yellow);
  rough = mix(0.35, 0.6, cloud);
}
#endif

// ---- Procedural airframe skin (u_skin, shaders.h SkinClass). World-space detail in frame A:
// painted-over panel joints and rivet rows, per-panel tint, grime, streaks and soot. Every
// feature is box-filtered against the pixel footprint, so it fades out (to its mean) instead of
// aliasing when it gets smaller than a pixel.
const int u_skin = SURF_SKIN;
uniform vec4 u_fus;          // fuselage axis z, skin x begin, x end, half width
uniform vec3 u_apu;          // APU exhaust centre
#ifndef SKIN_DOOR_SLOTS
#define SKIN_DOOR_SLOTS 12
#endif
// Fuselage features that reach only part of the skin (shaders.h SkinFeature): the rasterizer
// tags each chunk of the fuselage with those that can reach it and shades each tag set with
// its own variant, the others compiled out (their contribution there is exactly zero).
#ifndef SKIN_RIVETS
#define SKIN_RIVETS 1
#endif
#ifndef SKIN_GRIME_EXTRA
#define SKIN_GRIME_EXTRA 1
#endif

#ifndef SKIN_RIVET_R
#define SKIN_RIVET_R 0.0026
#endif
// The doors whose weathering can reach into the view (osmesa_rasterizer.cc CullSkinDoors), in
// the model's order; SKIN_DOOR_SLOTS (>= u_num_doors) of them are tested per pixel.
uniform int u_num_doors;
uniform vec4 u_door_lo[12];  // xyz min, w = kind (0 door, 1 overwing exit, 2 cargo)
uniform vec4 u_door_hi[12];  // xyz max, w = the door's index in the model's layout (its placards' seed)
// Where door k acts (osmesa_rasterizer.cc SetSkinUniforms): x in (lo.x - 1, hi.x + 4.5), on
// its side (p.y (lo.y + hi.y) > 0), |z - lo.z| < 2; slots past u_num_doors never match.
uniform vec4 u_door_reach[12];  // lo.x - 1, hi.x + 4.5, lo.y + hi.y, lo.z
uniform int u_num_inlets;
uniform vec4 u_inlet[4];     // engine inlet throats: x, centre y, z, radius (shaders.h SkinLayout)

const float kPitch = 0.53;           // frame pitch (m)
const float kX0 = 6.135;             // a frame station
const float kJointHw = 0.0008;       // joint half width (m)
const float kRivetR = SKIN_RIVET_R;  // flush rivet head radius (m, shaders.h kSkinRivetRadiusM)
const float kRivetPitch = 0.025;     // rivet pitch along a row (m)
const vec3 kGrime = vec3(0.74, 0.70, 0.64);  // multiplicative grime tint (warm grey-brown)

// Exact box-filter coverage of the band |d| < hw by a footprint of width w (metres).
float LineCov(float d, float hw, float w) {
  w = max(w, 1e-5);
  return max(min(hw, d + 0.5 * w) - max(-hw, d - 0.5 * w), 0.0) / w;
}
// Signed offset of x to the nearest multiple of pitch.
float Periodic(float x, float pitch) { return x - pitch * floor(x / pitch + 0.5); }
// Streak noise: value noise stretched along the flow (u, long) and across it (v, short).
float Streaks(float u, float v) { float a = ValueNoise(vec2(u, v)); return a * a; }

// A rivet row: d offset across the row, t along it (m). Adds the head's coverage and dome
// slope (in row coordinates) when it is larger than the current one.
void RivetRow(float d, float t, float fp, inout float cov, inout vec2 slope) {
  vec2 q = vec2(d, Periodic(t, kRivetPitch));
  float r = length(q);
  float c = clamp((kRivetR - r) / max(fp, 1e-5) + 0.5, 0.0, 1.0);
  if (c > cov) {
    cov = c;
    slope = q / kRivetR;
  }
}

// Joint line at signed offset d with footprint w: dark painted-over gap, a sealant/dirt halo a
// few mm wide and, on the overlapped side (d > 0), a small normal kink. Returns the darkening.
float Joint(float d, float w, float depth, inout float kink) {
  float core = LineCov(d, kJointHw, w);
  float halo = LineCov(d, 0.006, w);
  kink += LineCov(d - 0.002, 0.002, w);
  return depth * core + 0.05 * halo;
}

void FuselageSkin(vec3 p, float fp, inout vec3 albedo, inout float rough, inout vec3 n) {
  vec2 yz = vec2(p.y, p.z - u_fus.x);
  float rad = max(length(yz), 0.3);
  float phi = atan(yz.x, yz.y);  // from the crown, + starboard (assets/fuselage_shape.h)
  float s = phi * rad;           // arc length from the crown (m)
  float cphi = yz.y / rad;
  vec3 e_x = vec3(1.0, 0.0, 0.0);
  vec3 e_s = vec3(0.0, yz.y, -yz.x) / rad;  // d/dphi direction
  float wx = max(Fw(vec3(1.0, 0.0, 0.0)), 1e-5);
  float ws = max(length(vec2(Fw(vec3(0.0, 1.0, 0.0)), Fw(vec3(0.0, 0.0, 1.0)))), 1e-5);
  float xf = p.x - kX0;
  float dframe = Periodic(xf, kPitch);
  float dbutt = Periodic(xf, 4.0 * kPitch);
  // Lap joints at constant angle |phi| (rad): crown sides, above/below the window belt, lower
  // side, belly; the sector index names the panel row.
  const float kLap[5] = float[5](0.47, 1.08, 1.66, 2.28, 3.1416);
  float a = abs(phi);
  float dl = 10.0;
  int sector = 0;
  for (int k = 0; k < 5; ++k) {
    float d = (a - kLap[k]) * rad;
    if (abs(d) < abs(dl)) dl = d;
    sector += a > kLap[k] ? 1 : 0;
  }
  if (phi < 0.0) sector = -sector - 1;
  // Panel cell: per-panel tint (+-3 %) and gloss variation; the tail cone and nose keep theirs.
  vec2 cell = vec2(floor(xf / (4.0 * kPitch)), float(sector));
  float h = Hash01(cell + vec2(101.0, 57.0));
  albedo *= 1.0 + 0.06 * (h - 0.5);
  rough *= 0.9 + 0.2 * Hash01(cell + vec2(13.0, 911.0));
  // Joints: circumferential butt joints every 4 frames, lap joints; frames show as faint rows.
  float kink_x = 0.0, kink_s = 0.0;
  float dark = Joint(dbutt, wx, 0.45, kink_x);
  dark += Joint(dl, ws, 0.40, kink_s);
  albedo *= 1.0 - min(dark, 0.6);
  n = normalize(n - 0.12 * (kink_x * e_x + kink_s * sign(phi) * e_s));
  // Rivet rows (only where a rivet head spans a pixel or more): double rows at the joints,
  // single rows on every frame and on the stringers (~0.19 m apart).
#if SKIN_RIVETS
  float rfade = 1.0 - smoothstep(0.5 * kRivetR, 1.2 * kRivetR, fp);
  if (rfade > 0.0) {
    float cov = 0.0;
    vec2 sl = vec2(0.0);
    RivetRow(dframe, s, fp, cov, sl);
    RivetRow(abs(dbutt) - 0.016, s, fp, cov, sl);
    RivetRow(abs(dl) - 0.014, p.x, fp, cov, sl);
    RivetRow(Periodic(s, 0.19), p.x, fp, cov, sl);
    cov *= rfade;
    albedo *= 1.0 - 0.10 * cov;
    n = normalize(n + 0.35 * cov * (sl.x * e_x + sl.y * e_s));
  }
#endif
  // Weathering. Low-frequency grime on everything, heavier and streaked aft on the lower half
  // (belly, behind the gear bays and drains).
  float g = Fbm(vec2(p.x, s), 1.3, 2, fp);
  float lower = smoothstep(-0.15, -0.85, cphi);
  float streak = 1.4 * Streaks(p.x * 0.2, s * 5.0);
  float grime = 0.16 * (g - 0.47) + lower * (0.12 + 0.55 * streak);
  // Drain masts on the belly: plumes streaming aft and spreading (nearest one ahead).
#if SKIN_GRIME_EXTRA
  {
    float x1 = mix(u_fus.y, u_fus.z, 0.27), x2 = mix(u_fus.y, u_fus.z, 0.63);
    float u = p.x - (p.x > x2 ? x2 : x1);
    float sb = abs(abs(phi) - 3.1416) * rad;  // arc distance from the bottom line
    float plume = step(0.0, u) * step(u, 9.0) * exp(-u / 3.5) *
                  (1.0 - smoothstep(0.2 + 0.06 * u, 0.5 + 0.12 * u, sb));
    grime += 0.45 * plume * (0.3 + 0.7 * Streaks(u * 0.25, sb * 9.0)) * lower;
  }
#endif
  // Doors: streaks from the sill corners running aft and down, drips below the sill, and
  // small dark placard bars ("text") beside the passenger doors and above the exits.
  // (The last door reaching the pixel is picked first so only its streaks are evaluated. The
  // slots are unrolled, a compile-time count: the same search as a loop over u_num_doors, the
  // door arrays indexed by the loop counter, cost ~45 ms of the P3 frame's 270 ms of fuselage
  // shading whatever the door count, 2 or 10; an unrolled slot costs ~4 ms.)
  float mark = 0.0;
  int di = -1;
  for (int i = 0; i < SKIN_DOOR_SLOTS; ++i) {
    vec4 r = u_door_reach[i];
    di = p.x > r.x && p.x < r.y && p.y * r.z > 0.0 && abs(p.z - r.w) < 2.0 ? i : di;
  }
  if (di >= 0) {
    vec3 lo = u_door_lo[di].xyz, hi = u_door_hi[di].xyz;
    float kind = u_door_lo[di].w;
    float u = p.x - hi.x;
    float zt = p.z - lo.z + 0.12 * max(u, 0.0);
    float below = lo.z - p.z;
    // (Edges ramp over ~0.1-0.2 m: hard step() edges drew straight-sided grime rectangles, false
    // lines for the inspectors' segment detectors.)
    float aft = smoothstep(-0.15, 0.1, u) * (1.0 - clamp(u / 4.0, 0.0, 1.0)) *
                (1.0 - smoothstep(0.0, 0.25, abs(zt + 0.1)));
    float drip = smoothstep(lo.x - 0.1, lo.x + 0.1, p.x) * (1.0 - smoothstep(hi.x + 0.05, hi.x + 0.3, p.x)) *
                 smoothstep(-0.02, 0.1, below) * max(1.0 - below / 1.6, 0.0);
    // One noise lookup serves both: streaks along the flow aft of the sill, drips below it.
    float nz = Streaks(aft > drip ? u * 0.5 : below * 0.7, aft > drip ? p.z * 16.0 : p.x * 14.0);
    grime += (0.30 * aft + 0.25 * drip) * nz;
    if (kind < 1.5) {
      // Placards: 2 lines of "words" (bars with character gaps), 9 mm high, dark grey.
      float x0 = kind < 0.5 ? hi.x + 0.10 : lo.x - 0.05;
      float z0 = kind < 0.5 ? lo.z + 0.95 : hi.z + 0.06;
      float lx = p.x - x0, lz = p.z - z0;
      float line = floor(lz / 0.022);
      float inline_z = lz - 0.022 * line;
      float ch = floor(lx / 0.011);
      float word = Hash01(vec2(ch * 0.13 + u_door_hi[di].w, line + 31.0));
      float on = step(0.0, lx) * step(lx, 0.32 - 0.1 * line) * step(0.0, lz) * step(lz, 0.045) *
                 step(0.004, inline_z) * step(inline_z, 0.013) * step(0.18, word) * step(0.002, lx - 0.011 * ch);
      mark = on * (0.25 + 0.65 * (1.0 - smoothstep(0.002, 0.008, fp)));
    }
  }
  // APU soot on the tail cone ahead of and around the exhaust.
#if SKIN_GRIME_EXTRA
  float ua = u_apu.x - p.x;
  float soot = ua > -0.5 && ua < 4.0 ? exp(-max(ua, 0.0) / 0.9) * (0.45 + 0.55 * Streaks(ua * 0.6, s * 5.0)) : 0.0;
#else
  const float soot = 0.0;
#endif
  grime = clamp(grime, -0.1, 0.8);
  albedo *= mix(vec3(1.0), kGrime, grime);
  albedo = mix(albedo, vec3(0.045, 0.042, 0.040), clamp(0.85 * soot, 0.0, 0.9));
  albedo = mix(albedo, vec3(0.06), clamp(mark, 0.0, 0.9));
  rough = clamp(rough + 0.25 * max(grime, 0.0) + 0.4 * soot, 0.05, 1.0);
}

// Wings, tails and fin: span coordinate sp and chord coordinate q (m); rib joints every 1.9 m of
// span, spanwise joints along the spars, rivet rows, panel tint and flow-wise grime.
void LiftingSkin(float sp, float q, vec3 e_sp, vec3 e_q, float fp, float wsp, float wq,
                 inout vec3 albedo, inout float rough, inout vec3 n) {
  float dsp = Periodic(sp, 1.9);
  float dq = Periodic(q, 0.85);
  vec2 cell = vec2(floor(sp / 1.9 + 0.5), floor(q / 0.85 + 0.5));
  albedo *= 1.0 + 0.05 * (Hash01(cell + vec2(77.0, 5.0)) - 0.5);
  rough *= 0.9 + 0.2 * Hash01(cell + vec2(3.0, 313.0));
  float kink_a = 0.0, kink_b = 0.0;
  float dark = Joint(dsp, wsp, 0.35, kink_a) + Joint(dq, wq, 0.35, kink_b);
  albedo *= 1.0 - min(dark, 0.6);
  n = normalize(n - 0.10 * (kink_a * e_sp + kink_b * e_q));
#if SKIN_RIVETS
  float rfade = 1.0 - smoothstep(0.5 * kRivetR, 1.2 * kRivetR, fp);
  if (rfade > 0.0) {
    float cov = 0.0;
    vec2 sl = vec2(0.0);
    RivetRow(abs(dsp) - 0.014, q, fp, cov, sl);
    RivetRow(abs(dq) - 0.014, sp, fp, cov, sl);
    RivetRow(Periodic(sp, 0.6), q, fp, cov, sl);
    cov *= rfade;
    albedo *= 1.0 - 0.10 * cov;
    n = normalize(n + 0.35 * cov * (sl.x * e_sp + sl.y * e_q));
  }
#endif
  float grime = 0.10 * (Fbm(vec2(sp, q), 1.1, 2, fp) - 0.45) + 0.16 * Streaks(q * 0.5, sp * 5.0);
  albedo *= mix(vec3(1.0), kGrime, grime);
  rough = clamp(rough + 0.2 * grime, 0.05, 1.0);
}

void NacelleSkin(vec3 p, float fp, inout vec3 albedo, inout float rough, inout vec3 n) {
  float len = max(g_box_max.x - g_box_min.x, 0.1);
  float t = (p.x - g_box_min.x) / len;
  vec2 yz = p.yz - 0.5 * (g_box_min.yz + g_box_max.yz);
  float ang = atan(yz.x, yz.y);
  float wx = max(Fw(vec3(1.0, 0.0, 0.0)), 1e-5);
  // Cowl split lines (inlet / fan cowl / thrust reverser), slightly wider gaps than the fuselage.
  float kink = 0.0;
  float dark = 0.0;
  for (int k = 0; k < 2; ++k) dark += Joint(t * len - (k == 0 ? 0.22 : 0.58) * len, wx, 0.55, kink);
  albedo *= 1.0 - min(dark, 0.6);
  n = normalize(n - 0.12 * kink * vec3(1.0, 0.0, 0.0));
  float lowr = smoothstep(0.3, -0.8, yz.y / max(length(yz), 0.1));
  float g = Fbm(vec2(p.x, ang * 0.8), 0.7, 2, fp);
  float grime = 0.12 * (g - 0.45) + lowr * 0.15 * Streaks(p.x * 0.8, ang * 6.0);
  float soot = smoothstep(0.62, 1.0, t) * (0.25 + 0.45 * Streaks(p.x * 1.5, ang * 9.0)) * (0.6 + 0.4 * lowr);
  albedo *= mix(vec3(1.0), kGrime, grime);
  albedo = mix(albedo, vec3(0.05, 0.047, 0.044), clamp(soot, 0.0, 0.8));
  rough = clamp(rough + 0.2 * max(grime, 0.0) + 0.35 * soot, 0.05, 1.0);
}

#if SURF_SKIN == 7
// Tyre tread and grooves (assets/a320_gear.cc AddTyre; Part::shading = axle z, section half
// width a, crown centre radius rho_m and height b_up, groove half width h). The rasterized
// grooves are 9-11 mm slots, a few pixels wide; what makes them dark on a photo is that their
// walls and floor see only the sky through the slot and the sun only when it shines along it.
// Both come from the point's depth d below the crown (TyreCrownRadius) and its offset u from the
// nearest groove's centre line, in the groove's cross-section (lateral e_w = +Y, up = radial):
//  - ambient: the 2D view factor of the opening (crossed strings) from the point with its
//    normal, F = (sin a2 - sin a1) / 2 over the directions to the two top edges: 0.5 on the
//    floor of a new 11 x 9.5 mm groove, 0.17 low on its walls, -> 1 as the groove wears flat;
//  - sun: the ray to the sun leaves through the opening if |u + d L_w / L_up| < h (soft over the
//    pixel footprint), else the groove's own wall shadows the point.
// Rubber age and dust per tyre (a hash of its axle position): new rubber is carbon black, old
// rubber oxidises grey, brake and tarmac dust settles brownish on the sidewall and in patches.
float g_ao = 1.0, g_sun_vis = 1.0;
void TyreSkin(vec3 p, float fp, inout vec3 albedo, inout float rough, vec3 n) {
  float a = g_shade0.y, rho_m = g_shade0.z, b_up = g_shade0.w, h = g_shade1.x;
  if (a <= 0.0 || h <= 0.0) return;  // a tyre-named part without crown parameters: plain rubber
  vec2 axle = vec2(0.5 * (g_box_min.x + g_box_max.x), g_shade0.x);
  float yc = 0.5 * (g_box_min.y + g_box_max.y);
  vec2 r2 = vec2(p.x - axle.x, p.z - axle.y);
  float rho = max(length(r2), 1e-3);
  vec3 e_up = vec3(r2.x, 0.0, r2.y) / rho;
  float w = p.y - yc;
  float uu = min(abs(w) / a, 1.0);
  float u2 = uu * uu;
  float crown = rho_m + b_up * sqrt(sqrt(max(1.0 - u2 * u2, 0.0)));
  float d = crown - rho;
  // Nearest groove centre (offsets +-0.62 and +-0.21 of the tread half width 0.35 a).
  float aw = abs(w);
  float gc = abs(aw - 0.434 * a) < abs(aw - 0.147 * a) ? 0.434 * a : 0.147 * a;
  float u = (aw - gc) * (w < 0.0 ? -1.0 : 1.0);  // lateral offset, sign of +Y
  if (abs(u) < h && d > 2e-4) {
    // The normal's part in the cross-section (walls, floor) sees the slot's opening by the 2D
    // view factor; its part along the groove (the ends of a wear bar) looks down the slot and
    // sees about half what the floor's centre sees. Plus one bounce off the 5 % rubber walls
    // (albedo x their own ~0.3 view factor of the opening).
    vec2 nn = vec2(n.y, dot(n, e_up));
    float l = clamp(length(nn), 0.0, 1.0);
    nn /= max(l, 1e-4);
    vec2 e1 = normalize(vec2(-h - u, d)), e2 = normalize(vec2(h - u, d));
    float s1 = nn.x * e1.y - nn.y * e1.x, s2 = nn.x * e2.y - nn.y * e2.x;
    float f2 = clamp(0.5 * (s1 - s2), 0.0, 1.0);
    float f_along = 0.5 * h * inversesqrt(h * h + d * d);
    float F = mix(f_along, f2, l);
    g_ao = F + 0.017 * (1.0 - F);
#if SURF_SUN != 0
    float lu = dot(u_sun_dir, e_up);
    float lw = u_sun_dir.y;
    float ux = lu > 1e-3 ? u + d * lw / lu : 1e3;
    g_sun_vis = clamp((h - abs(ux)) / max(fp, 1e-4) + 0.5, 0.0, 1.0);
#endif
  }
  // Per-tyre rubber: age (oxidised grey, less sheen) and dust, with slow patches round the
  // circumference and a heavier dust band low on the sidewall.
  vec2 seed = vec2(floor(axle.x * 16.0), floor(yc * 16.0));
  float age = Hash01(seed + vec2(7.0, 311.0));
  float dust = Hash01(seed + vec2(907.0, 53.0));
  float ang = atan(r2.x, -r2.y);
  float patch = ValueNoise(vec2(ang * 5.0, w * 25.0));
  float side = smoothstep(0.7 * a, 0.95 * a, aw);
  albedo *= 0.9 + 0.25 * age;
  albedo = mix(albedo, vec3(0.11, 0.105, 0.10), clamp((0.08 + 0.2 * side) * dust * (0.4 + 0.9 * patch), 0.0, 0.4));
  rough = clamp(rough + 0.08 * age + 0.1 * dust * patch, 0.05, 1.0);
}
#endif

void SkinDetail(vec3 p, float fp, inout vec3 albedo, inout float rough, inout vec3 n) {
  if (u_skin == 1) {
    FuselageSkin(p, fp, albedo, rough, n);
  } else if (u_skin == 2) {
    float sp = abs(p.y), q = p.x - 0.466 * sp;  // 25 deg quarter-chord sweep
    LiftingSkin(sp, q, vec3(0.0, sign(p.y), 0.0), vec3(1.0, 0.0, 0.0), fp, max(Fw(vec3(0.0, 1.0, 0.0)), 1e-5),
                max(Fw(vec3(1.0, -0.466 * sign(p.y), 0.0)), 1e-5), albedo, rough, n);
  } else if (u_skin == 3) {
    float sp = p.z, q = p.x - 0.70 * sp;  // ~35 deg fin sweep
    LiftingSkin(sp, q, vec3(0.0, 0.0, 1.0), vec3(1.0, 0.0, 0.0), fp, max(Fw(vec3(0.0, 0.0, 1.0)), 1e-5),
                max(Fw(vec3(1.0, 0.0, -0.70)), 1e-5), albedo, rough, n);
  } else if (u_skin == 4) {
    NacelleSkin(p, fp, albedo, rough, n);
  } else if (u_skin == 5) {
    float grime = 0.08 * (Fbm(p.yz * vec2(1.0, 1.0) + vec2(p.x, 0.0), 0.6, 3, fp) - 0.45);
    albedo *= mix(vec3(1.0), kGrime, grime);
  }
#if SURF_SKIN == 7
  TyreSkin(p, fp, albedo, rough, n);
#endif
}

// (1 - x)^5 without pow (Schlick's Fresnel).
float Pow5(float x) {
  float t = 1.0 - x;
  float t2 = t * t;
  return t2 * t2 * t;
}
float D_GGX(float nh, float a) {
  float a2 = a * a;
  float d = nh * nh * (a2 - 1.0) + 1.0;
  return a2 / (3.14159265 * d * d);
}
float V_Smith(float nl, float nv, float a) {
  float k = a * 0.5;
  return 1.0 / ((nl * (1.0 - k) + k) * (nv * (1.0 - k) + k) * 4.0);
}

)" PREFLIGHT_SHADOW_TAP_GLSL R"(// One cascade per pixel: the detail cascade where the point is inside it, else the global map
// (lit outside both). The choice only selects coordinates, so there is a single PCF lookup.
#if SURF_SKIN_BAKE != 0
// The fuselage skin in the global map only (no detail cascade this frame): the visibility baked
// over the skin's (x, angle about the axis) chart (kSkinShadowBakeFragmentShader: the same
// lookup at the skin point of each texel), filtered bilinearly: one fetch instead of the PCF taps.
uniform sampler2D u_skin_shadow;
float SunShadow(vec3 p, vec3 n) {
  vec2 uv = vec2((p.x - u_fus.y) / (u_fus.z - u_fus.y), atan(p.y, p.z - u_fus.x) * (0.5 / 3.14159265) + 0.5);
  return texture(u_skin_shadow, uv).r;
}
#elif SURF_GROUND_BAKE != 0
// The ground (n = +Z) in the global map only (no detail cascade this frame): the visibility
// baked per texel of the global map (kGroundShadowBakeFragmentShader, the same lookup at each
// texel centre's ground point), filtered bilinearly: one fetch instead of the PCF taps.
uniform sampler2D u_ground_shadow;
float SunShadow(vec3 p, vec3 n) {
  vec3 q = (u_shadow_mat0 * vec4(p + vec3(0.0, 0.0, 1.5 * u_shadow_texel.x), 1.0)).xyz;
  return texture(u_ground_shadow, q.xy).r;
}
#else
float SunShadow(vec3 p, vec3 n) {
  vec3 q = (u_shadow_mat0 * vec4(p + n * (1.5 * u_shadow_texel.x), 1.0)).xyz;
  float inside = InsideMap(q, 0.002);
  vec4 rect = u_shadow_rect0;
#if SURF_CASCADE1 != 0
  vec3 q1 = (u_shadow_mat1 * vec4(p + n * (1.5 * u_shadow_texel.y), 1.0)).xyz;
  bool use1 = InsideMap(q1, 0.01) > 0.5;
  q = use1 ? q1 : q;
  rect = use1 ? u_shadow_rect1 : rect;
  inside = use1 ? 1.0 : inside;
#endif
  float sh = ShadowTap(u_shadow, vec3(q.xy * rect.xy + rect.zw, q.z), u_pcf_radius);
  return inside > 0.5 ? sh : 1.0;
}
#endif

// Inside an engine inlet (u_skin == 6) the surfaces see the outside only through the throat
// disc ahead of them; the rest of their hemisphere is the duct's grey acoustic liner, lit
// itself only through the throat (one bounce: liner albedo ~0.4 x its own visibility ~0.5,
// kInletBounce of the outside radiance). x = ambient visibility (cosine-weighted form factor of
// the disc, R^2 / (R^2 + t^2) on the axis, less when the normal turns away from the disc), y =
// reflection visibility: whether the reflected ray r leaves through the disc (softened over the
// reflection lobe's width `blur`), else it sees the liner.
const float kInletBounce = 0.2;
vec2 InletVisibility(vec3 p, vec3 n, vec3 r, float blur) {
  if (u_num_inlets == 0) return vec2(1.0);  // a model with engine parts but no inlet duct
  int k = 0;
  float best = 1e9;
  for (int i = 0; i < u_num_inlets; ++i) {
    float d = abs(p.y - u_inlet[i].y);
    if (d < best) { best = d; k = i; }
  }
  vec4 a = u_inlet[k];
  float t = max(p.x - a.x, 0.0);  // depth behind the throat
  float R2 = a.w * a.w;
  vec3 to_disc = vec3(a.x, a.y, a.z) - p;
  float facing = clamp(dot(n, normalize(to_disc + vec3(-1e-3, 0.0, 0.0))), 0.0, 1.0);
  float F = R2 / (R2 + t * t);
  float amb = F * (0.4 + 0.6 * facing) + kInletBounce * (1.0 - F);
  float refl = 0.0;
  if (r.x < -1e-3) {
    vec2 hit = p.yz + r.yz * ((a.x - p.x) / r.x) - a.yz;  // where r crosses the throat plane
    refl = 1.0 - smoothstep(0.85, 1.0 + 0.6 * blur, length(hit) / a.w);
  }
  return vec2(amb, t > 0.0 ? refl + kInletBounce * (1.0 - refl) : 1.0);
}

#ifdef DEFERRED
// The ground's material row as uniforms (two texel fetches per pixel less: -1.6 ms of the bench
// frame's tarmac shading).
uniform vec4 u_ground_m0, u_ground_m1;
vec4 MaterialTexel(int row, int k) {
  int i = row * 5 + k;
  return texelFetch(u_materials, ivec2(i & 1023, i >> 10), 0);
}
#endif

void main() {
#ifdef DEFERRED
  // One screen-space pass per variant (stencil = variant): the G-buffer holds z_C, the
  // two-sided shading normal and the instance id, whose row of u_materials has the material.
  ivec2 px = ivec2(gl_FragCoord.xy);
  vec2 uv = vec2(gl_FragCoord.x - 0.5, u_height - gl_FragCoord.y - 0.5);
  vec3 ray = u_ray * vec3(uv, 1.0);  // p = cam + z_C * ray
#if SURF_KIND == 1 || SURF_KIND == 2
  // The ground variant shades only the ground plane z_A = 0 (BuildGround; material row 0,
  // normal +Z): z_C is where the pixel's ray meets it, three fetches fewer per pixel, and
  // continuous across the quads that straddle an object's edge (the ground textures' implicit
  // derivatives). (Pixels above the horizon are only ever stencil-rejected quad neighbours.)
  float z = ray.z < -1e-6 ? -u_cam.z / ray.z : 1e5;
  vec3 n = vec3(0.0, 0.0, 1.0);
  int row = 0;
#else
  float z = texelFetch(u_g_z, px, 0).r;
  vec3 n = DecodeNormal(texelFetch(u_g_normal, px, 0).r);
  uint id = texelFetch(u_g_id, px, 0).r;
  int row = id == 65535u ? 0 : (id >= 60000u ? u_env_row0 + int(id - 60000u) : int(id));
#endif
#if SURF_KIND == 1 || SURF_KIND == 2
  vec4 m0 = u_ground_m0, m1 = u_ground_m1;
#else
  vec4 m0 = MaterialTexel(row, 0), m1 = MaterialTexel(row, 1);
  g_box_min = MaterialTexel(row, 2).xyz;
  g_box_max = MaterialTexel(row, 3).xyz;
#if SURF_SKIN == 7
  g_shade0 = MaterialTexel(row, 4);
  g_shade1 = m1.zw;
#endif
#endif
  vec3 albedo = m0.rgb;
  float rough = m0.a, m_metal = m1.x, m_spec = m1.y;
  vec3 P = u_cam + z * ray;
  // Two-sided (thin panels, open meshes): the G-buffer holds the interpolated vertex normal,
  // turned here towards the camera (V = -z_C ray: one varying less in the geometry pass).
  // (The ground's +Z always faces its pixels, whose rays go down: n stays a constant.)
#if !(SURF_KIND == 1 || SURF_KIND == 2)
  if (dot(n, ray) > 0.0) n = -n;
#endif
  // Derivatives of the point on the tangent plane per pixel step in u and v.
  float nr = dot(n, ray);
  nr = (nr < 0.0 ? -1.0 : 1.0) * max(abs(nr), 1e-3 * length(ray));
  g_dpdx = z * (u_ray[0] - ray * (dot(n, u_ray[0]) / nr));
  g_dpdy = z * (u_ray[1] - ray * (dot(n, u_ray[1]) / nr));
  vec3 V = normalize(u_cam - P);
#else
  vec3 P = v_p;
  vec3 V = normalize(u_cam - v_p);
  vec3 n = normalize(v_n);
  if (dot(n, V) < 0.0) n = -n;  // two-sided: thin panels and open meshes
  vec3 albedo = u_albedo;
  float rough = u_rough, m_metal = u_metal, m_spec = u_spec;
  g_dpdx = dFdx(v_p);
  g_dpdy = dFdy(v_p);
  g_box_min = u_box_min;
  g_box_max = u_box_max;
  g_shade0 = u_shade0;
  g_shade1 = u_shade1;
#endif
  float fp = length(abs(g_dpdx) + abs(g_dpdy));
#if SURF_KIND == 1
  Tarmac(P.xy, fp, albedo, rough);
#elif SURF_KIND == 2
  HangarFloor(P.xy, fp, albedo, rough);
#endif
  if (u_skin != 0) {
    SkinDetail(P, fp, albedo, rough, n);
    if (dot(n, V) < 0.02) n = normalize(n + (0.02 - dot(n, V)) * V);  // kinks never face away
  }
  vec3 c;
  if (u_kind == 3) {
    c = vec3(6.0);
  } else {
    float a = max(rough * rough, 0.0025);
    float nv = max(dot(n, V), 1e-3);
    vec3 f0 = mix(vec3(0.08 * m_spec), albedo, m_metal);
    vec3 diff = albedo * (1.0 - m_metal);
    c = vec3(0.0);
    // Sun (or the hangar's overhead key light) with shadows.
#if SURF_SUN != 0
    float nl = dot(n, u_sun_dir);
    if (nl > 0.0) {
      float sh = SunShadow(P, n);
      vec3 h = normalize(u_sun_dir + V);
      vec3 F = f0 + (1.0 - f0) * Pow5(max(dot(h, V), 0.0));
      vec3 spec = F * D_GGX(max(dot(n, h), 0.0), a) * V_Smith(nl, nv, a) * 3.14159265;
#if SURF_SKIN == 7
      sh *= g_sun_vis;
#endif
      c += (diff * (1.0 - F) + spec) * u_sun_e * (nl * sh);
    }
#endif
    // Sky / ambient: hemispherical diffuse + filtered sky reflection (split-sum style Fresnel).
    vec3 amb = mix(u_amb_bottom, u_amb_top, 0.5 + 0.5 * n.z);
    vec3 Fa = f0 + (max(vec3(1.0 - rough), f0) - f0) * Pow5(nv);
    vec3 r = reflect(-V, n);
    float blur = clamp(rough * 1.3 + u_env_blur, 0.0, 1.0);
    vec3 env = SkyReflection(r, blur);
    env = mix(env, amb, smoothstep(0.3, 0.9, rough));
    if (u_skin == 6) {
      vec2 vis = InletVisibility(P, n, r, blur);
      env *= mix(vis.x, vis.y, 1.0 - smoothstep(0.3, 0.9, rough));
      amb *= vis.x;
    }
#if SURF_SKIN == 7
    amb *= g_ao;
    env *= g_ao;
#endif
    c += diff * (1.0 - Fa) * amb + Fa * env;
    // Spot lights (no shadows). SURF_SPOTS = 0 when the environment has none: llvmpipe runs a
    // loop body once even when no lane enters it.
#if SURF_SPOTS != 0
    for (int i = 0; i < u_num_spots; ++i) {
      vec3 d = u_spot_pos[i] - P;
      float d2 = max(dot(d, d), 1e-4);
      vec3 L = d * inversesqrt(d2);
      float nl2 = dot(n, L);
      if (nl2 <= 0.0) continue;
      float ca = dot(-L, u_spot_dir[i]);
      // Soft edge plus a hot spot on the axis (reflector lamps are not flat discs).
      float cone = smoothstep(u_spot_cos[i].x, u_spot_cos[i].y, ca) * (0.3 + 0.7 * smoothstep(u_spot_cos[i].x, 1.0, ca));
      if (cone <= 0.0) continue;
      vec3 h = normalize(L + V);
      vec3 F = f0 + (1.0 - f0) * Pow5(max(dot(h, V), 0.0));
      vec3 spec = F * D_GGX(max(dot(n, h), 0.0), a) * V_Smith(nl2, nv, a) * 3.14159265;
      c += (diff * (1.0 - F) + spec) * u_spot_i[i] * (nl2 * cone / d2);
    }
#endif
  }
  o_color = vec4(Tonemap(c), 1.0);
#ifdef WITH_GT
  o_id = u_id;
  o_depth = v_z;
#endif
}
)";

// Ground noise bake: one texel per fragment at tile position x = uv * tile (metres). Value noise
// whose lattice wraps with the tile (each octave's wavelength rounded so that a whole number of
// cells fits), so the texture tiles seamlessly; octaves, weights and offsets as the procedural
// versions in the surface shader (Fbm) had them.
const char* const kGroundBakeFragmentShader = R"(#version 330 core
layout(location = 0) out vec4 o_noise;
uniform int u_layer;   // 0 fine tile, 1 coarse tile
uniform float u_tile;  // tile size (m)
uniform float u_size;  // texels per side
)" PREFLIGHT_HASH_GLSL R"(float HashCell(vec2 cell, float period) {
  vec2 c = mod(cell, period);
  return float(Hash(uvec2(ivec2(c) + 65536))) * (1.0 / 4294967296.0);
}
// Value noise at p (cell units) with a lattice of `period` cells.
float PNoise(vec2 p, float period) {
  vec2 i = floor(p);
  vec2 f = p - i;
  vec2 u = f * f * (3.0 - 2.0 * f);
  float a = HashCell(i, period), b = HashCell(i + vec2(1, 0), period);
  float c = HashCell(i + vec2(0, 1), period), d = HashCell(i + vec2(1, 1), period);
  return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}
float PFbm(vec2 x, float lambda0, int octaves) {
  float s = 0.0, w = 0.5, lambda = lambda0, norm = 0.0;
  for (int o = 0; o < octaves; ++o) {
    float n = max(1.0, floor(u_tile / lambda + 0.5));
    s += w * PNoise(x * (n / u_tile) + vec2(17.0 * float(o), 31.0 * float(o)), n);
    norm += w;
    w *= 0.55;
    lambda *= 2.1;
  }
  return s / norm;
}
void main() {
  vec2 x = gl_FragCoord.xy / u_size * u_tile;
  if (u_layer == 0) {
    o_noise = vec4(PFbm(x, 0.012, 4), PFbm(x, 0.05, 3), PFbm(x, 0.02, 4), 1.0);
  } else {
    float n = max(1.0, floor(u_tile / 23.0 + 0.5));
    o_noise = vec4(PFbm(x, 2.5, 3), PFbm(x + vec2(311.0, 97.0), 0.9, 2), PNoise(x * (n / u_tile), n),
                   PFbm(x, 1.5, 3));
  }
}
)";

// Ground shadow bake (see SunShadow with SURF_GROUND_BAKE): one fragment per texel of the
// global map region, whose centre (u, v) is the biased lookup of the ground point there; its
// map depth is affine in (u, v) on the plane z = 0 (u_bake_depth, osmesa_rasterizer.cc).
const char* const kGroundShadowBakeFragmentShader =
    "layout(location = 0) out vec4 o_vis;\n"
    "uniform sampler2DShadow u_shadow;\n"
    "uniform vec4 u_shadow_rect0;\n"
    "uniform float u_pcf_radius;\n"
    "uniform vec3 u_bake_depth;\n"
    "uniform float u_bake_size;\n" PREFLIGHT_SHADOW_TAP_GLSL R"(
void main() {
  vec2 uv = gl_FragCoord.xy / u_bake_size;
  vec3 q = vec3(uv, dot(vec3(uv, 1.0), u_bake_depth));
  float sh = ShadowTap(u_shadow, vec3(q.xy * u_shadow_rect0.xy + u_shadow_rect0.zw, q.z), u_pcf_radius);
  o_vis = vec4(InsideMap(q, 0.002) > 0.5 ? sh : 1.0);
}
)";

// Fuselage skin shadow bake (see SunShadow with SURF_SKIN_BAKE): the skin's triangles drawn in
// their (x, angle) chart, each fragment the global map's lookup at its skin point (the normal
// offset along the interpolated vertex normal); g = 1 marks the texels the skin covers.
const char* const kSkinShadowBakeVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec2 a_uv;
out vec3 v_p;
out vec3 v_n;
void main() {
  v_p = a_pos;
  v_n = a_nrm;
  gl_Position = vec4(a_uv * 2.0 - 1.0, 0.0, 1.0);
}
)";
const char* const kSkinShadowBakeFragmentShader =
    "in vec3 v_p;\n"
    "in vec3 v_n;\n"
    "layout(location = 0) out vec4 o_vis;\n"
    "uniform sampler2DShadow u_shadow;\n"
    "uniform mat4 u_shadow_mat0;\n"
    "uniform vec4 u_shadow_rect0;\n"
    "uniform vec2 u_shadow_texel;\n"
    "uniform float u_pcf_radius;\n" PREFLIGHT_SHADOW_TAP_GLSL R"(
void main() {
  vec3 q = (u_shadow_mat0 * vec4(v_p + normalize(v_n) * (1.5 * u_shadow_texel.x), 1.0)).xyz;
  float sh = ShadowTap(u_shadow, vec3(q.xy * u_shadow_rect0.xy + u_shadow_rect0.zw, q.z), u_pcf_radius);
  o_vis = vec4(InsideMap(q, 0.002) > 0.5 ? sh : 1.0, 1.0, 0.0, 1.0);
}
)";
// One dilation step of the skin bake: a texel the skin does not cover (g = 0) takes the mean of
// its covered 8-neighbours (the chart's holes, e.g. door cut-outs, and its edges), so bilinear
// lookups at the skin's edges never mix in empty texels.
const char* const kSkinShadowDilateFragmentShader = R"(#version 330 core
layout(location = 0) out vec4 o_vis;
uniform sampler2D u_src;
void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  ivec2 size = textureSize(u_src, 0);
  vec4 c = texelFetch(u_src, p, 0);
  if (c.g > 0.5) {
    o_vis = c;
    return;
  }
  float sum = 0.0, n = 0.0;
  for (int j = -1; j <= 1; ++j)
    for (int i = -1; i <= 1; ++i) {
      ivec2 q = ivec2(clamp(p.x + i, 0, size.x - 1), (p.y + j + size.y) % size.y);
      vec4 t = texelFetch(u_src, q, 0);
      sum += t.r * t.g;
      n += t.g;
    }
  o_vis = n > 0.0 ? vec4(sum / n, 1.0, 0.0, 1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
)";

const char* const kGroundTruthFragmentShader = R"(#version 330 core
in vec3 v_p;
in vec3 v_n;
in float v_z;
layout(location = 1) out uint o_id;
layout(location = 2) out float o_depth;
uniform uint u_id;
void main() {
  o_id = u_id;
  o_depth = v_z;
}
)";

// (The interpolated normal as it is, not normalized nor turned to the camera: the deferred pass
// does both, so the geometry pass interpolates 4 varyings instead of 7 (less triangle setup).)
const char* const kGBufferFragmentShader = R"(#version 330 core
in vec3 v_n;
in float v_z;
layout(location = 1) out uint o_id;
layout(location = 2) out float o_depth;
layout(location = 3) out uint o_normal;
layout(location = 4) out uint o_code;
uniform uint u_id;
uniform uint u_code;
)" PREFLIGHT_OCTAHEDRAL_GLSL R"(
void main() {
  o_id = u_id;
  o_depth = v_z;
  o_normal = EncodeNormal(v_n);
  o_code = u_code;
}
)";

const char* const kStencilCopyFragmentShader = R"(#version 330 core
#extension GL_ARB_shader_stencil_export : require
uniform usampler2D u_code;
void main() { gl_FragStencilRefARB = int(texelFetch(u_code, ivec2(gl_FragCoord.xy), 0).r); }
)";

const char* const kCoverageMaskFragmentShader = R"(#version 330 core
in vec3 v_p;
in vec3 v_n;
in float v_z;
layout(location = 0) out uint o_mask;
uniform uint u_bit;
void main() { o_mask = u_bit; }
)";

const char* const kShadowVertexShader = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_mvp;
void main() { gl_Position = u_mvp * vec4(a_pos, 1.0); }
)";

const char* const kShadowFragmentShader = R"(#version 330 core
void main() {}
)";

const char* const kSkyVertexShader = R"(#version 330 core
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)) * 2.0 - 1.0;
  gl_Position = vec4(p, 1.0, 1.0);
}
)";

const char* const kRectVertexShader = R"(#version 330 core
layout(location = 0) in vec2 a_pos;
void main() { gl_Position = vec4(a_pos, 1.0, 1.0); }
)";

const char* const kSkyFragmentShader =
    "layout(location = 0) out vec4 o_color;\n"
    "#ifdef WITH_GT\n"
    "layout(location = 1) out uint o_id;\n"
    "layout(location = 2) out float o_depth;\n"
    "uniform float u_inf;\n"
    "#endif\n"
    PREFLIGHT_SKY_GLSL PREFLIGHT_TONEMAP_GLSL R"(
uniform mat3 u_ray;       // (u, v, 1) pinhole pixel -> direction in A
uniform float u_height;   // render height (pixels)
void main() {
  vec2 uv = vec2(gl_FragCoord.x - 0.5, u_height - gl_FragCoord.y - 0.5);
  vec3 d = normalize(u_ray * vec3(uv, 1.0));
  o_color = vec4(Tonemap(SkyRadiance(d, 0.0)), 1.0);
#ifdef WITH_GT
  o_id = 0u;
  o_depth = u_inf;
#endif
}
)";

}  // namespace preflight::raster_internal
