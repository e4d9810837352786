#include "render/raster/shaders.h"

namespace preflight::raster_internal {

// Radiometric convention (all shaders): "irradiance" E and radiance L share one relative unit in
// which a Lambertian surface returns albedo * E * cos(theta) (the 1/pi is folded into E), so a
// uniform sky of radiance L gives E = L. Exposure 1 maps white paint in full sun to ~0.8 after the
// tone curve.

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

// Shared sky model (also used for reflections and the sky pass).
#define PREFLIGHT_SKY_GLSL                                                                    \
  "uniform vec3 u_sun_dir;\n"                                                                 \
  "uniform vec3 u_sky_zenith;\n"                                                              \
  "uniform vec3 u_sky_horizon;\n"                                                             \
  "uniform vec3 u_sky_below;\n"                                                               \
  "uniform vec3 u_sun_disc;\n"                                                                \
  "uniform vec3 u_sun_glow;\n"                                                                \
  "vec3 SkyRadiance(vec3 d, float blur) {\n"                                                  \
  "  if (d.z < 0.0) return mix(u_sky_horizon, u_sky_below, smoothstep(0.0, 0.08, -d.z));\n"  \
  "  vec3 c = mix(u_sky_horizon, u_sky_zenith, pow(clamp(d.z, 0.0, 1.0), 0.45));\n"          \
  "  float cs = max(dot(d, u_sun_dir), 0.0);\n"                                               \
  "  float e = mix(12.0, 3.0, blur);\n"                                                       \
  "  c += u_sun_glow * (0.6 * pow(cs, e) + 0.4 * pow(cs, 180.0 * (1.0 - blur) + 2.0));\n"     \
  "  float disc = smoothstep(0.99996 - 0.02 * blur, 0.99998 - 0.02 * blur, cs);\n"             \
  "  c += u_sun_disc * disc * (1.0 - blur);\n"                                                \
  "  return c;\n"                                                                             \
  "}\n"

#define PREFLIGHT_TONEMAP_GLSL                                                     \
  "uniform float u_exposure;\n"                                                    \
  "vec3 Tonemap(vec3 c) {\n"                                                       \
  "  c *= u_exposure;\n"                                                           \
  "  c = clamp((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), 0.0, 1.0);\n" \
  "  vec3 lo = c * 12.92;\n"                                                       \
  "  vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;\n"                         \
  "  return mix(lo, hi, step(vec3(0.0031308), c));\n"                              \
  "}\n"

const char* const kSurfaceFragmentShader =
    "in vec3 v_p;\n"
    "in vec3 v_n;\n"
    "in float v_z;\n"
    "layout(location = 0) out vec4 o_color;\n"
    "#ifdef WITH_GT\n"
    "layout(location = 1) out uint o_id;\n"
    "layout(location = 2) out float o_depth;\n"
    "uniform uint u_id;\n"
    "#endif\n"
    PREFLIGHT_SKY_GLSL PREFLIGHT_TONEMAP_GLSL R"(
uniform vec3 u_cam;
uniform int u_kind;           // 0 surface, 1 tarmac, 2 hangar floor, 3 emissive
uniform vec3 u_albedo;
uniform float u_rough;
uniform float u_metal;
uniform float u_spec;
uniform vec3 u_sun_e;         // sun irradiance (0 = off)
uniform vec3 u_amb_top;       // hemispherical ambient irradiance, normal up
uniform vec3 u_amb_bottom;    // ... normal down
uniform float u_env_blur;     // extra blur of sky reflections (overcast)
uniform sampler2DShadow u_shadow0;
uniform sampler2DShadow u_shadow1;
uniform mat4 u_shadow_mat0;
uniform mat4 u_shadow_mat1;
uniform int u_use_cascade1;
uniform vec2 u_shadow_texel;  // world metres per texel (cascade 0, cascade 1)
uniform float u_pcf_radius;   // in texels
uniform int u_num_spots;
uniform vec3 u_spot_pos[20];
uniform vec3 u_spot_dir[20];
uniform vec2 u_spot_cos[20];  // cos(outer), cos(inner)
uniform vec3 u_spot_i[20];    // intensity * colour

uint Hash(uvec2 q) {
  q = q * uvec2(1597334673u, 3812015801u);
  uint n = (q.x ^ q.y) * 1597334673u;
  n ^= n >> 16;
  n *= 2246822519u;
  n ^= n >> 13;
  return n;
}
float Hash01(vec2 cell) { return float(Hash(uvec2(ivec2(cell) + 65536))) * (1.0 / 4294967296.0); }
float ValueNoise(vec2 p) {
  vec2 i = floor(p);
  vec2 f = p - i;
  vec2 u = f * f * (3.0 - 2.0 * f);
  float a = Hash01(i), b = Hash01(i + vec2(1, 0)), c = Hash01(i + vec2(0, 1)), d = Hash01(i + vec2(1, 1));
  return mix(mix(a, b, u.x), mix(c, d, u.x), u.y);
}
// Octaves of value noise from wavelength lambda0 up, each faded out when smaller than the pixel
// footprint fp (metres) so the texture does not alias at distance.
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

void Tarmac(vec2 p, float fp, inout vec3 albedo, inout float rough) {
  float grain = Fbm(p, 0.012, 4, fp);
  float stains = Fbm(p, 2.5, 3, fp);
  float big = ValueNoise(p / 23.0);
  albedo *= (0.55 + 0.9 * grain) * (0.75 + 0.5 * stains) * (0.85 + 0.3 * big);
  // Oil/rubber stains: dark blobs.
  float oil = smoothstep(0.68, 0.78, Fbm(p + vec2(311.0, 97.0), 0.9, 2, fp));
  albedo *= 1.0 - 0.55 * oil;
  rough = mix(rough, 0.55, oil);
  // Painted markings (frame A): yellow lead-in centre line along Y = 0, stop bar ahead of the
  // nose, white stand boundaries. Worn by noise.
  float yellow = Band(p.y, 0.0, 0.075, fp) * step(-80.0, p.x) * step(p.x, 48.0);
  yellow = max(yellow, Band(p.x, -4.0, 0.15, fp) * step(abs(p.y), 2.5));
  float white = Band(abs(p.y), 24.0, 0.08, fp) * step(-25.0, p.x) * step(p.x, 55.0);
  white = max(white, Band(p.x, -25.0, 0.08, fp) * step(abs(p.y), 24.0));
  float wear = max(yellow, white) > 0.0 ? 0.55 + 0.45 * smoothstep(0.25, 0.6, Fbm(p, 0.05, 3, fp)) : 1.0;
  albedo = mix(albedo, vec3(0.62, 0.47, 0.05), yellow * wear);
  albedo = mix(albedo, vec3(0.70, 0.70, 0.68), white * wear);
  rough = mix(rough, 0.6, max(yellow, white) * wear);
}

void HangarFloor(vec2 p, float fp, inout vec3 albedo, inout float rough) {
  float grain = Fbm(p, 0.02, 4, fp);
  float cloud = Fbm(p, 1.5, 3, fp);
  albedo *= (0.8 + 0.35 * grain) * (0.8 + 0.4 * cloud);
  vec2 j = abs(fract(p / 6.0 + 0.5) - 0.5) * 6.0;  // distance to the slab joints (m)
  float joint = max(Band(j.x, 0.0, 0.006, fp), Band(j.y, 0.0, 0.006, fp));
  albedo *= 1.0 - 0.6 * joint;
  float yellow = Band(p.y, 0.0, 0.05, fp);
  albedo = mix(albedo, vec3(0.65, 0.50, 0.04), yellow);
  rough = mix(0.35, 0.6, cloud);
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

// PCF over a footprint of about +-r texels. Every tap is a hardware 2x2 bilinear comparison
// (GL_LINEAR compare), so a crisp footprint (r <= 2) needs only 2x2 taps at +-r/2 (the tents
// overlap: no gap in the kernel); a soft one keeps the 3x3 taps at spacing r.
float ShadowTap(sampler2DShadow s, vec3 q, float r) {
  vec2 ts = 1.0 / vec2(textureSize(s, 0));
  if (r <= 2.0) {
    vec2 d = ts * (0.5 * r);
    return 0.25 * (texture(s, vec3(q.xy + vec2(-d.x, -d.y), q.z)) + texture(s, vec3(q.xy + vec2(d.x, -d.y), q.z)) +
                   texture(s, vec3(q.xy + vec2(-d.x, d.y), q.z)) + texture(s, vec3(q.xy + vec2(d.x, d.y), q.z)));
  }
  float sum = 0.0;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j) sum += texture(s, vec3(q.xy + vec2(i, j) * ts * r, q.z));
  return sum / 9.0;
}
float InsideMap(vec3 q, float margin) {
  return step(margin, q.x) * step(q.x, 1.0 - margin) * step(margin, q.y) * step(q.y, 1.0 - margin) *
         step(q.z, 1.0);
}
float SunShadow(vec3 p, vec3 n) {
  if (u_use_cascade1 != 0) {
    vec4 q1 = u_shadow_mat1 * vec4(p + n * (1.5 * u_shadow_texel.y), 1.0);
    if (InsideMap(q1.xyz, 0.01) > 0.5) return ShadowTap(u_shadow1, q1.xyz, u_pcf_radius);
  }
  vec4 q0 = u_shadow_mat0 * vec4(p + n * (1.5 * u_shadow_texel.x), 1.0);
  if (InsideMap(q0.xyz, 0.002) < 0.5) return 1.0;
  return ShadowTap(u_shadow0, q0.xyz, u_pcf_radius);
}

void main() {
  vec3 V = normalize(u_cam - v_p);
  vec3 n = normalize(v_n);
  if (dot(n, V) < 0.0) n = -n;  // two-sided: thin panels and open meshes
  vec3 albedo = u_albedo;
  float rough = u_rough;
  float fp = length(fwidth(v_p));
  if (u_kind == 1) Tarmac(v_p.xy, fp, albedo, rough);
  if (u_kind == 2) HangarFloor(v_p.xy, fp, albedo, rough);
  vec3 c;
  if (u_kind == 3) {
    c = vec3(6.0);
  } else {
    float a = max(rough * rough, 0.0025);
    float nv = max(dot(n, V), 1e-3);
    vec3 f0 = mix(vec3(0.08 * u_spec), albedo, u_metal);
    vec3 diff = albedo * (1.0 - u_metal);
    c = vec3(0.0);
    // Sun (or the hangar's overhead key light) with shadows.
    float nl = dot(n, u_sun_dir);
    if (nl > 0.0 && dot(u_sun_e, vec3(1.0)) > 0.0) {
      float sh = SunShadow(v_p, n);
      vec3 h = normalize(u_sun_dir + V);
      vec3 F = f0 + (1.0 - f0) * pow(1.0 - max(dot(h, V), 0.0), 5.0);
      vec3 spec = F * D_GGX(max(dot(n, h), 0.0), a) * V_Smith(nl, nv, a) * 3.14159265;
      c += (diff * (1.0 - F) + spec) * u_sun_e * (nl * sh);
    }
    // Sky / ambient: hemispherical diffuse + filtered sky reflection (split-sum style Fresnel).
    vec3 amb = mix(u_amb_bottom, u_amb_top, 0.5 + 0.5 * n.z);
    vec3 Fa = f0 + (max(vec3(1.0 - rough), f0) - f0) * pow(1.0 - nv, 5.0);
    vec3 r = reflect(-V, n);
    vec3 env = SkyRadiance(r, clamp(rough * 1.3 + u_env_blur, 0.0, 1.0));
    env = mix(env, amb, smoothstep(0.3, 0.9, rough));
    c += diff * (1.0 - Fa) * amb + Fa * env;
    // Spot lights (no shadows).
    for (int i = 0; i < u_num_spots; ++i) {
      vec3 d = u_spot_pos[i] - v_p;
      float d2 = max(dot(d, d), 1e-4);
      vec3 L = d * inversesqrt(d2);
      float nl2 = dot(n, L);
      if (nl2 <= 0.0) continue;
      float ca = dot(-L, u_spot_dir[i]);
      // Soft edge plus a hot spot on the axis (reflector lamps are not flat discs).
      float cone = smoothstep(u_spot_cos[i].x, u_spot_cos[i].y, ca) * (0.3 + 0.7 * smoothstep(u_spot_cos[i].x, 1.0, ca));
      if (cone <= 0.0) continue;
      vec3 h = normalize(L + V);
      vec3 F = f0 + (1.0 - f0) * pow(1.0 - max(dot(h, V), 0.0), 5.0);
      vec3 spec = F * D_GGX(max(dot(n, h), 0.0), a) * V_Smith(nl2, nv, a) * 3.14159265;
      c += (diff * (1.0 - F) + spec) * u_spot_i[i] * (nl2 * cone / d2);
    }
  }
  o_color = vec4(Tonemap(c), 1.0);
#ifdef WITH_GT
  o_id = u_id;
  o_depth = v_z;
#endif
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
