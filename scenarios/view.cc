#include "scenarios/view.h"

#include <algorithm>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#include "assets/a320.h"
#include "render/ray/raycaster.h"
#include "scenarios/json_util.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/pointing.h"
#include "sim/rng.h"
#include "sim/version.h"

namespace preflight {
namespace {

using nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;
constexpr double kDeg = M_PI / 180.0;

// Veiling glare (issue 23): the CIE disability-glare law of the human eye (Stiles–Holladay,
// CIE 146:2002 for young eyes) gives the veil's equivalent luminance L_v = 10·E/θ² (cd/m², E in
// lux at the pupil, θ in degrees from the line of sight, valid ≈ 1°–30° and used to 90°). A
// white diffuser of reflectance ρ facing the same sun has L_w = ρ·E_sun/π, so the veil relative
// to it is 10π·cosθ/(ρ·θ²) (E = E_sun·cosθ at the lens). In the chain's linear light, white
// paint (ρ ≈ 0.8) facing the clear-day sun reads 0.9 (osmesa_rasterizer.cc ComputeLighting),
// so the veil is camera.veiling_glare · 0.9 · 10π·cosθ/(0.8·θ²) · the sun at nominal exposure.
// camera.veiling_glare scales the eye's law to the lens and dome (default 0.25: an owner's
// choice for a clean outdoor dome camera; a dusty dome scatters more); θ is floored at 1°
// (inside the sun's glow) and the veil at the chain's 4.
constexpr double kWhiteInSun = 0.9, kWhiteReflectance = 0.8, kVeilMax = 4.0;
double VeilFactor(double theta_deg) {
  if (!(theta_deg < 90)) return 0;
  const double t = std::max(theta_deg, 1.0);
  return kWhiteInSun * 10.0 * M_PI * std::cos(theta_deg * kDeg) / (kWhiteReflectance * t * t);
}

// Fraction of the sun's disc (0.53° across) seen from p_A past the aircraft: 19 rays (centre and
// two rings) towards points of the disc.
double SunVisibleFraction(const RayCaster& caster, const Eigen::Vector3d& p_A, const Eigen::Vector3d& sun_A) {
  const double r = 0.2665 * kDeg;
  const Eigen::Vector3d u = sun_A.unitOrthogonal(), w = sun_A.cross(u);
  int seen = 0, n = 0;
  auto cast = [&](double a, double rad) {
    Ray ray;
    ray.origin_A = p_A;
    ray.dir_A = (sun_A + std::tan(rad) * (std::cos(a) * u + std::sin(a) * w)).normalized();
    ray.tnear = 0.01;
    ++n;
    if (!caster.Occluded(ray)) ++seen;
  };
  cast(0, 0);
  for (int k = 0; k < 6; ++k) cast(k * M_PI / 3, 0.5 * r);
  for (int k = 0; k < 12; ++k) cast(k * M_PI / 6 + M_PI / 12, 0.95 * r);
  return double(seen) / n;
}

double MsSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

ordered_json StateJson(const ItemState& s) {
  ordered_json j;
  j["name"] = s.name;
  ordered_json p = ordered_json::object();
  for (const auto& [k, v] : s.params) p[k] = v;
  j["params"] = p;
  return j;
}

ordered_json ObjectJson(const VisibleObject& o, const ResolvedWorld& world) {
  ordered_json j;
  j["item_id"] = o.item_id.empty() ? o.name : o.item_id;
  j["instance_id"] = o.instance_id;
  j["pixel_count"] = o.pixel_count;
  j["bbox"] = {o.bbox[0], o.bbox[1], o.bbox[2], o.bbox[3]};
  ordered_json contour = ordered_json::array();
  if (!o.contours.empty())
    for (const auto& pt : o.contours.front()) contour.push_back({pt[0], pt[1]});
  j["contour"] = contour;  // outer contour of the largest visible component
  j["contour_count"] = o.contours.size();
  const auto st = world.items.find(j["item_id"].get<std::string>());
  if (st != world.items.end()) j["state"] = StateJson(st->second);
  j["occluded_fraction"] = o.occluded_fraction;
  j["unoccluded_pixel_count"] = o.unoccluded_pixel_count;
  j["cut_by_border"] = o.cut_by_border;
  return j;
}

const char* DefocusName(DefocusMode m) {
  return m == DefocusMode::kUniform ? "uniform" : m == DefocusMode::kDepth ? "depth" : "off";
}
const char* VignettingName(VignettingMode m) {
  return m == VignettingMode::kCos4 ? "cos4" : m == VignettingMode::kPolynomial ? "polynomial" : "off";
}

// The effects chain as applied (render/effects.h units).
ordered_json EffectsJson(const EffectsParams& e, uint64_t seed) {
  ordered_json j;
  j["defocus_mode"] = DefocusName(e.defocus_mode);
  j["defocus_radius_px"] = e.defocus_radius_px;
  j["focus_distance_m"] = e.focus_distance_m;
  j["aperture_diameter_m"] = e.aperture_diameter_m;
  j["focal_length_px"] = e.focal_length_px;
  j["motion_length_px"] = e.motion_length_px;
  j["motion_angle_deg"] = e.motion_angle_deg;
  j["exposure_ev"] = e.exposure_ev;
  j["veil_rgb"] = {e.veil_rgb[0], e.veil_rgb[1], e.veil_rgb[2]};
  j["bloom_strength"] = e.bloom_strength;
  j["bloom_radius_px"] = e.bloom_radius_px;
  j["full_well_e"] = e.full_well_e;
  j["read_noise_dn12"] = e.read_noise_dn;
  j["black_level_dn12"] = e.black_level_dn;
  j["vignetting_mode"] = VignettingName(e.vignetting_mode);
  j["vignetting_strength"] = e.vignetting_strength;
  j["vignetting_k"] = {e.vignetting_k1, e.vignetting_k2, e.vignetting_k3};
  j["bias"] = e.bias;
  j["gain"] = e.gain;
  j["jpeg_quality"] = e.jpeg_quality;
  j["noise_seed"] = seed;
  return j;
}

}  // namespace

ViewPlan PlanView(const CaseRecord& record, const PtzCameraConfig& camera, const std::string& station_id,
                  const std::string& view, const PtzState& desired, int capture) {
  const ResolvedWorld& world = record.world;
  const Station& station = FindStation(world, station_id);
  ViewPlan p;
  p.station_id = station.id;
  p.view = view;
  p.X_AR_believed = BelievedPoseOf(station);
  p.X_AR_true = TruePoseOf(station);
  p.desired = desired;
  PtzState d = desired;
  d.zoom = WorldZoom(world, camera, desired.zoom);
  Rng ptz_rng(DeriveSeed(record.seed, "ptz/" + station.id + "/" + view));
  p.command = Command(camera, d, &ptz_rng);
  p.K = camera.IntrinsicsAt(p.command.state.zoom);
  p.X_AC_true = X_AC(camera, p.X_AR_true, p.command.state);
  p.X_AC_believed = X_AC(camera, p.X_AR_believed, p.command.state);
  p.effects = WorldEffectsParams(world, p.K.fx);
  const int settle = static_cast<int>(world.camera.defocus_settles_after);
  p.focus_settled = settle > 0 && capture >= settle;
  if (p.focus_settled) {
    p.effects.defocus_mode = DefocusMode::kOff;
    p.effects.defocus_radius_px = 0;
  }
  p.effects_seed = DeriveSeed(record.seed, "camera/" + station.id + "/" + view);
  p.auto_exposure = WorldAutoExposure(world);
  const RasterEnvironment env = WorldRasterEnvironment(world, record.seed);
  const double el = env.sun_elevation_rad, az = env.sun_azimuth_rad;
  p.sun_dir_A = Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  p.sun_glare_rgb = world.camera.veiling_glare * SunAtNominalExposure(env);
  return p;
}

struct ViewRenderer::Impl {
  RasterOptions options;
  A320Params params;
  ItemStates items;
  ResolvedWorld env_world;  // only .environment is set: the clutter and light depend on it and the seed
  uint64_t env_seed = 0;
  bool have_model = false, have_env = false;
  std::unique_ptr<Aircraft> aircraft;
  std::unique_ptr<Rasterizer> raster;
  std::unique_ptr<RayCaster> sun_caster;  // the aircraft, for the sun's visibility (built on first need)
  double build_ms = 0;
};

ViewRenderer::ViewRenderer(RasterOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
ViewRenderer::~ViewRenderer() = default;

void ViewRenderer::SetCase(const CaseRecord& record) {
  Impl& m = *impl_;
  const ResolvedWorld& world = record.world;
  const A320Params params = WorldA320Params(world);
  const auto t0 = Clock::now();
  const bool rebuild = !m.have_model || m.params.height_offset != params.height_offset ||
                       m.params.tessellation != params.tessellation || m.items != world.items;
  if (rebuild) {
    m.aircraft = std::make_unique<Aircraft>(BuildA320(params, world.items));
    if (!m.raster) m.raster = MakeRasterizer(m.options);
    m.raster->SetModel(m.aircraft->model);
    m.sun_caster.reset();
    m.params = params;
    m.items = world.items;
    m.have_model = true;
    m.have_env = false;  // the clutter is laid out around the model's bounds
  }
  ResolvedWorld env_world;
  env_world.environment = world.environment;
  if (!m.have_env || m.env_seed != record.seed || m.env_world != env_world) {
    m.raster->SetEnvironment(WorldRasterEnvironment(world, record.seed));
    m.env_world = std::move(env_world);
    m.env_seed = record.seed;
    m.have_env = true;
  }
  if (rebuild) m.build_ms = MsSince(t0);
}

const Aircraft& ViewRenderer::aircraft() const {
  if (!impl_->aircraft) throw std::logic_error("ViewRenderer::aircraft before SetCase");
  return *impl_->aircraft;
}
const Rasterizer& ViewRenderer::rasterizer() const {
  if (!impl_->raster) throw std::logic_error("ViewRenderer::rasterizer before SetCase");
  return *impl_->raster;
}
double ViewRenderer::build_ms() const { return impl_->build_ms; }

RenderedView ViewRenderer::Render(const ViewPlan& plan, bool timings) {
  if (!impl_->raster) throw std::logic_error("ViewRenderer::Render before SetCase");
  RenderedView v;
  v.frame = impl_->raster->Render(plan.K, plan.X_AC_true);
  const auto t0 = Clock::now();
  Image8 img;
  img.width = v.frame.width;
  img.height = v.frame.height;
  img.channels = 3;
  img.data = v.frame.rgb;
  v.effects = plan.effects;
  v.effects_seed = plan.effects_seed;
  v.sun_angle_deg = std::acos(std::clamp(plan.X_AC_true.rotation().col(2).dot(plan.sun_dir_A), -1.0, 1.0)) / kDeg;
  const double factor = VeilFactor(v.sun_angle_deg);
  if (factor > 0 && plan.sun_glare_rgb.maxCoeff() > 0) {
    Impl& m = *impl_;
    if (!m.sun_caster) {
      RayCasterOptions o;
      o.build_quality = BuildQuality::kLow;
      m.sun_caster = std::make_unique<RayCaster>(m.aircraft->model, o);
    }
    v.sun_visible_fraction = SunVisibleFraction(*m.sun_caster, plan.X_AC_true.translation(), plan.sun_dir_A);
    for (int ch = 0; ch < 3; ++ch)
      v.effects.veil_rgb[ch] = std::min(kVeilMax, plan.sun_glare_rgb[ch] * factor * v.sun_visible_fraction);
  }
  // The meter sees the veil too (it is light on the sensor): meter the frame as the sensor gets it.
  v.auto_exposure = MeterExposure(img, v.effects, plan.auto_exposure);
  // The chain takes [-10, 10] EV; the world's own shift is validated inside it, so only the
  // loop's share is cut at the edge (and the record says what was applied).
  const double ev = std::clamp(v.effects.exposure_ev + v.auto_exposure.correction_ev, -10.0, 10.0);
  v.auto_exposure.correction_ev = ev - v.effects.exposure_ev;
  v.effects.exposure_ev = ev;
  v.photo = ApplyEffects(img, &v.frame.depth, v.effects, v.effects_seed, timings ? &v.effects_timings : nullptr);
  v.effects_ms = MsSince(t0);
  return v;
}

std::string FrameJson(const CaseRecord& rec, const std::string& input, const ViewPlan& plan, const RenderedView& view,
                      const Aircraft& ac, const Model& envm, const std::string& item_id) {
  const RasterFrame& frame = view.frame;
  const CameraIntrinsics& K = plan.K;
  ordered_json j;
  j["format"] = "preflight-frame/1";
  j["preflight_version"] = VersionString();
  j["input"] = input;
  j["case_hash"] = CaseHash(rec);
  j["source_hash"] = rec.source_hash;
  j["seed"] = rec.seed;
  j["checkpoint"] = plan.station_id;
  j["item"] = item_id.empty() ? ordered_json(nullptr) : ordered_json(item_id);
  j["image_size"] = {frame.width, frame.height};
  ordered_json kj = ordered_json::array();
  const Eigen::Matrix3d Km = K.K();
  for (int r = 0; r < 3; ++r) kj.push_back({Km(r, 0), Km(r, 1), Km(r, 2)});
  j["K"] = kj;
  j["distortion"] = {{"k1", K.k1}, {"k2", K.k2}, {"p1", K.p1}, {"p2", K.p2}, {"k3", K.k3}};
  j["zoom"] = plan.command.state.zoom;
  j["pan_deg"] = plan.desired.pan / kDeg;    // commanded (blind pointing or --pan)
  j["tilt_deg"] = plan.desired.tilt / kDeg;  // commanded (blind pointing or --tilt)
  j["achieved_pan_deg"] = plan.command.state.pan / kDeg;  // after limits, quantization, repeatability
  j["achieved_tilt_deg"] = plan.command.state.tilt / kDeg;
  j["reachable"] = plan.command.reachable;
  j["unreachable_reason"] = plan.command.reason;
  j["X_AC_true"] = Matrix4RowMajor(plan.X_AC_true);
  j["X_AC_believed"] = Matrix4RowMajor(plan.X_AC_believed);
  if (!item_id.empty()) {
    const CatalogItem& true_item = ac.catalog.Item(item_id);
    Eigen::Vector2d px(std::nan(""), std::nan(""));
    const Eigen::Vector3d p_CI = plan.X_AC_true.inverse() * true_item.p_AI;
    const bool front = K.Project(p_CI, &px);
    j["item_center_px_true"] = front ? ordered_json({px.x(), px.y()}) : ordered_json(nullptr);
    j["item_distance_m"] = p_CI.norm();
  }
  ordered_json vis = ordered_json::array();
  for (const VisibleObject& o : frame.items) vis.push_back(ObjectJson(o, rec.world));
  j["visible_items"] = vis;
  ordered_json ids = ordered_json::array();
  for (size_t i = 0; i < ac.model.parts.size(); ++i)
    ids.push_back({{"id", i + 1}, {"part", ac.model.parts[i].name}, {"item_id", ac.model.parts[i].item_id}});
  for (size_t i = 0; i < envm.parts.size(); ++i)
    ids.push_back({{"id", kClutterInstanceIdBase + i}, {"part", envm.parts[i].name}, {"item_id", ""}});
  ids.push_back({{"id", kGroundInstanceId}, {"part", "ground"}, {"item_id", ""}});
  j["instance_ids"] = ids;
  j["instance_id_nothing"] = 0;
  j["depth_units"] = "metres along +z_C, +inf where nothing was hit";
  // Every value the frame was made with (issue 23): the case's resolved world and sampled
  // values as in its case record, and the effects chain as applied.
  const ordered_json c = ordered_json::parse(CaseToJson(rec));
  j["sampled"] = c["sampled"];
  j["world"] = c["world"];
  j["camera_effects"] = EffectsJson(view.effects, view.effects_seed);
  const AutoExposureReading& ae = view.auto_exposure;
  j["auto_exposure"] = {{"enabled", ae.enabled}, {"target", plan.auto_exposure.target},
                        {"tolerance_ev", plan.auto_exposure.tolerance_ev},
                        {"max_correction_ev", plan.auto_exposure.max_correction_ev},
                        {"meter", ae.meter}, {"error_ev", ae.error_ev}, {"correction_ev", ae.correction_ev},
                        {"clipped_fraction", ae.clipped_fraction}};
  j["veiling_glare"] = {{"sun_angle_deg", view.sun_angle_deg}, {"sun_visible_fraction", view.sun_visible_fraction},
                        {"veil_rgb", {view.effects.veil_rgb[0], view.effects.veil_rgb[1], view.effects.veil_rgb[2]}}};
  j["focus_settled"] = plan.focus_settled;
  return j.dump(2) + "\n";
}

// Baseline little-endian TIFF, one float32 channel (SampleFormat 3 = IEEE float), one strip,
// no compression.
std::string EncodeFloatTiff(int width, int height, const std::vector<float>& data) {
  const uint32_t data_bytes = static_cast<uint32_t>(width) * static_cast<uint32_t>(height) * 4u;
  std::string out;
  auto u16 = [&out](uint16_t v) { out.append(reinterpret_cast<const char*>(&v), 2); };
  auto u32 = [&out](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  out.append("II", 2);
  u16(42);
  u32(8 + data_bytes);  // IFD after the pixel data
  out.append(reinterpret_cast<const char*>(data.data()), data_bytes);
  struct Entry {
    uint16_t tag, type;
    uint32_t value;
  };
  constexpr uint16_t kShort = 3, kLong = 4;
  const Entry entries[] = {
      {256, kLong, static_cast<uint32_t>(width)},   // ImageWidth
      {257, kLong, static_cast<uint32_t>(height)},  // ImageLength
      {258, kShort, 32},                            // BitsPerSample
      {259, kShort, 1},                             // Compression: none
      {262, kShort, 1},                             // Photometric: BlackIsZero
      {273, kLong, 8},                              // StripOffsets
      {277, kShort, 1},                             // SamplesPerPixel
      {278, kLong, static_cast<uint32_t>(height)},  // RowsPerStrip
      {279, kLong, data_bytes},                     // StripByteCounts
      {284, kShort, 1},                             // PlanarConfiguration: contiguous
      {339, kShort, 3},                             // SampleFormat: IEEE float
  };
  u16(static_cast<uint16_t>(std::size(entries)));
  for (const Entry& e : entries) {
    u16(e.tag);
    u16(e.type);
    u32(1);
    if (e.type == kShort) {
      u16(static_cast<uint16_t>(e.value));
      u16(0);
    } else {
      u32(e.value);
    }
  }
  u32(0);  // no next IFD
  return out;
}

}  // namespace preflight
