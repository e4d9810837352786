// `preflight render` (issue 4, "CLI contract"): one PTZ image of a case or scenario with its exact
// ground truth. The robot points by blind pointing from its BELIEVED pose (thesis §2.5), the
// camera reaches a quantized, slightly wrong pan/tilt (Command()), and the image is rendered from
// the TRUE pose (believed + the case's localization error), as in the real loop.
//
// Outputs (written atomically through StagedDir; nothing is written when an argument is bad):
//   DIR/image.png     8-bit RGB, after the effects chain of the scenario's `camera:` section
//   DIR/instance.png  16-bit instance ids (table in frame.json)
//   DIR/depth.tiff    float32 metres along +z_C (+inf where nothing was hit)
//   DIR/frame.json    camera, poses, visible items with their ground truth, ids, seed, hashes
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "assets/a320.h"
#include "render/effects.h"
#include "render/raster/rasterizer.h"
#include "scenarios/case_record.h"
#include "scenarios/scenario.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"
#include "sim/rng.h"
#include "sim/version.h"
#include "tools/case_input.h"
#include "tools/cli_util.h"
#include "tools/command.h"

namespace preflight::cli {
namespace {
namespace fs = std::filesystem;
using nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

constexpr double kDeg = M_PI / 180.0;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string Fixed(double v, int prec) {
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}

struct RenderArgs {
  std::string file;
  std::string checkpoint;
  std::string item;
  double pan_deg = 0, tilt_deg = 0, zoom = 0;
  uint64_t seed = 0;
  std::string out;
  bool timings = false;
  int msaa = 1;  // llvmpipe shades once per sample: 4 samples cost ≈ 3.8× (see RasterOptions)
  bool has_pan = false, has_tilt = false, has_zoom = false, has_seed = false;
};

CaseRecord LoadInput(const RenderArgs& a) {
  return LoadCaseOrScenario(a.file, a.has_seed ? std::optional<uint64_t>(a.seed) : std::nullopt);
}

// Baseline little-endian TIFF, one float32 channel (SampleFormat 3 = IEEE float), one strip,
// no compression: readable by libtiff / OpenCV imread(IMREAD_UNCHANGED) as CV_32FC1.
// (Written by hand: the CLI target has no OpenCV include path; see the report.)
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

ordered_json Matrix4RowMajor(const Eigen::Isometry3d& X) {
  ordered_json j = ordered_json::array();
  const Eigen::Matrix4d m = X.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) j.push_back(m(r, c));
  return j;
}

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

int RunRender(const RenderArgs& a) {
  // --- arguments (all checked before anything is built or written) ---------------------------
  const bool by_item = !a.item.empty();
  if (by_item && (a.has_pan || a.has_tilt))
    throw InputError("--item " + a.item + " and --pan/--tilt are exclusive (valid: --item ID or --pan DEG --tilt DEG)");
  if (!by_item && !(a.has_pan && a.has_tilt))
    throw InputError(std::string("missing ") + (a.has_pan ? "--tilt" : a.has_tilt ? "--pan" : "--item or --pan/--tilt") +
                     " (valid: --item ID or --pan DEG --tilt DEG)");
  if (!by_item && !(std::isfinite(a.pan_deg) && std::isfinite(a.tilt_deg)))
    throw InputError("--pan/--tilt must be finite degrees");
  if (!(a.msaa >= 1 && a.msaa <= 16))
    throw InputError("--msaa " + std::to_string(a.msaa) + " is out of range (valid: 1 .. 16)");

  const CaseRecord rec = LoadInput(a);
  const ResolvedWorld& world = rec.world;
  const A320Params params = WorldA320Params(world);
  const Station& station = FindStation(world, a.checkpoint);
  // The robot points with its prior (assumed airframe height, perturbed catalog); the ground
  // truth below uses the true catalog.
  const Catalog believed = WorldBelievedCatalog(world, rec.seed);
  const CatalogItem* item = nullptr;
  if (by_item) item = &believed.Item(a.item);  // throws "unknown item 'x' (valid: ...)"
  const PtzCameraConfig cam = WorldPtzCamera(world);
  const double max_zoom = world.camera.max_zoom;
  double zoom = a.has_zoom ? a.zoom : (item ? item->zoom : 1.0);
  if (a.has_zoom && !(a.zoom >= 1.0 && a.zoom <= max_zoom))
    throw InputError("--zoom " + Fixed(a.zoom, 3) + " is out of range (valid: 1 .. " + Fixed(max_zoom, 0) + ")");
  zoom = WorldZoom(world, cam, zoom);

  // --- pointing: blind pointing from the believed pose, then the camera's own errors ---------
  const Eigen::Isometry3d X_AR_believed = BelievedPoseOf(station);
  const Eigen::Isometry3d X_AR_true = TruePoseOf(station);
  PtzState desired;
  std::string view;
  if (item) {
    desired = BlindPoint(cam, X_AR_believed, item->p_AI, zoom);
    view = item->id;
  } else {
    desired.pan = a.pan_deg * kDeg;
    desired.tilt = a.tilt_deg * kDeg;
    desired.zoom = zoom;
    view = "pan=" + Fixed(a.pan_deg, 6) + ",tilt=" + Fixed(a.tilt_deg, 6);
  }
  Rng ptz_rng(DeriveSeed(rec.seed, "ptz/" + station.id + "/" + view));
  const PtzCommandResult cmd = Command(cam, desired, &ptz_rng);
  const CameraIntrinsics& K = cam.IntrinsicsAt(cmd.state.zoom);
  const Eigen::Isometry3d X_AC_true = X_AC(cam, X_AR_true, cmd.state);
  const Eigen::Isometry3d X_AC_believed = X_AC(cam, X_AR_believed, cmd.state);
  const EffectsParams fx = WorldEffectsParams(world, K.fx);
  const RasterEnvironment env = WorldRasterEnvironment(world, rec.seed);

  // --- build, render, effects ----------------------------------------------------------------
  auto t0 = Clock::now();
  const Aircraft ac = BuildA320(params, world.items);
  RasterOptions ro;
  ro.msaa_samples = a.msaa;
  std::unique_ptr<Rasterizer> raster = MakeRasterizer(ro);
  raster->SetModel(ac.model);
  raster->SetEnvironment(env);
  const double build_ms = MsSince(t0);
  const RasterFrame frame = raster->Render(K, X_AC_true);

  t0 = Clock::now();
  Image8 img;
  img.width = frame.width;
  img.height = frame.height;
  img.channels = 3;
  img.data = frame.rgb;
  EffectsTimings et;
  const Image8 photo = ApplyEffects(img, &frame.depth, fx, DeriveSeed(rec.seed, "camera/" + station.id + "/" + view),
                                    a.timings ? &et : nullptr);
  const double effects_ms = MsSince(t0);

  // --- frame.json ------------------------------------------------------------------------------
  ordered_json j;
  j["format"] = "preflight-frame/1";
  j["preflight_version"] = VersionString();
  j["input"] = a.file;
  j["case_hash"] = CaseHash(rec);
  j["source_hash"] = rec.source_hash;
  j["seed"] = rec.seed;
  j["checkpoint"] = station.id;
  j["item"] = item ? ordered_json(item->id) : ordered_json(nullptr);
  j["image_size"] = {frame.width, frame.height};
  ordered_json kj = ordered_json::array();
  const Eigen::Matrix3d Km = K.K();
  for (int r = 0; r < 3; ++r) kj.push_back({Km(r, 0), Km(r, 1), Km(r, 2)});
  j["K"] = kj;
  j["distortion"] = {{"k1", K.k1}, {"k2", K.k2}, {"p1", K.p1}, {"p2", K.p2}, {"k3", K.k3}};
  j["zoom"] = cmd.state.zoom;
  j["pan_deg"] = desired.pan / kDeg;    // commanded (blind pointing or --pan)
  j["tilt_deg"] = desired.tilt / kDeg;  // commanded (blind pointing or --tilt)
  j["achieved_pan_deg"] = cmd.state.pan / kDeg;  // after limits, quantization, repeatability
  j["achieved_tilt_deg"] = cmd.state.tilt / kDeg;
  j["reachable"] = cmd.reachable;
  j["unreachable_reason"] = cmd.reason;
  j["X_AC_true"] = Matrix4RowMajor(X_AC_true);
  j["X_AC_believed"] = Matrix4RowMajor(X_AC_believed);
  if (item) {
    const CatalogItem& true_item = ac.catalog.Item(item->id);
    Eigen::Vector2d px(std::nan(""), std::nan(""));
    const Eigen::Vector3d p_CI = X_AC_true.inverse() * true_item.p_AI;
    const bool front = K.Project(p_CI, &px);
    j["item_center_px_true"] = front ? ordered_json({px.x(), px.y()}) : ordered_json(nullptr);
    j["item_distance_m"] = p_CI.norm();
  }
  ordered_json vis = ordered_json::array();
  for (const VisibleObject& o : frame.items) vis.push_back(ObjectJson(o, world));
  j["visible_items"] = vis;
  ordered_json ids = ordered_json::array();
  for (size_t i = 0; i < ac.model.parts.size(); ++i)
    ids.push_back({{"id", i + 1}, {"part", ac.model.parts[i].name}, {"item_id", ac.model.parts[i].item_id}});
  const Model& envm = raster->EnvironmentModel();
  for (size_t i = 0; i < envm.parts.size(); ++i)
    ids.push_back({{"id", kClutterInstanceIdBase + i}, {"part", envm.parts[i].name}, {"item_id", ""}});
  ids.push_back({{"id", kGroundInstanceId}, {"part", "ground"}, {"item_id", ""}});
  j["instance_ids"] = ids;
  j["instance_id_nothing"] = 0;
  j["depth_units"] = "metres along +z_C, +inf where nothing was hit";

  bool item_visible = false;
  for (const VisibleObject& o : frame.items) item_visible |= item && (o.item_id.empty() ? o.name : o.item_id) == item->id;

  // --- encode and commit -----------------------------------------------------------------------
  t0 = Clock::now();
  {
    StagedDir dir(a.out);
    WriteRasterPng(dir.Path("image.png").string(), photo.width, photo.height, photo.data.data(), 3);
    WriteRasterPng16(dir.Path("instance.png").string(), frame.width, frame.height, frame.instance.data());
    dir.Write("depth.tiff", EncodeFloatTiff(frame.width, frame.height, frame.depth));
    dir.Write("frame.json", j.dump(2) + "\n");
    dir.Commit();
  }
  const double encode_ms = MsSince(t0);

  std::string msg = "wrote " + a.out + " (" + std::to_string(frame.width) + "x" + std::to_string(frame.height) +
                    ", " + station.id + (item ? " " + item->id : " " + view) + ", zoom " + Fixed(cmd.state.zoom, 0) +
                    ", " + std::to_string(frame.items.size()) + " visible items" +
                    (item && !item_visible ? ", the item is NOT visible" : "") +
                    (cmd.reachable ? "" : ", UNREACHABLE: " + cmd.reason) + ")";
  if (a.timings)
    msg += "\ntimings: build " + Fixed(build_ms, 1) + " ms, render " + Fixed(frame.render_ms, 1) + " ms, ground truth " +
           Fixed(frame.ground_truth_ms, 1) + " ms, effects " + Fixed(effects_ms, 1) + " ms (decode " +
           Fixed(et.decode_ms, 1) + ", defocus " + Fixed(et.defocus_ms, 1) + ", motion " + Fixed(et.motion_ms, 1) +
           ", exposure " + Fixed(et.exposure_ms, 1) + ", noise " + Fixed(et.noise_ms, 1) + ", vignetting " +
           Fixed(et.vignetting_ms, 1) + ", encode " + Fixed(et.encode_ms, 1) + ", bias/gain " +
           Fixed(et.bias_gain_ms, 1) + ", jpeg " + Fixed(et.jpeg_ms, 1) + "), png encode " + Fixed(encode_ms, 1) +
           " ms";
  PrintOut(msg);
  return 0;
}

void SetupRender(CLI::App& root, int* exit_code) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = root.add_subcommand(
      "render",
      "Render one PTZ image of a case or scenario with exact ground truth: DIR/image.png (8-bit RGB), "
      "DIR/instance.png (16-bit ids), DIR/depth.tiff (float32 m), DIR/frame.json");
  cmd->add_option("CASE_OR_SCENARIO", a->file, "Case JSON (used as is) or scenario YAML (resolved with --seed)")
      ->required();
  cmd->add_option("--checkpoint", a->checkpoint, "Station id (checkpoint P1 ... or an explicit pose id)")->required();
  cmd->add_option("--item", a->item, "Point at this item by blind pointing from the believed pose");
  auto* pan = cmd->add_option("--pan", a->pan_deg, "Pan in degrees (positive = right), with --tilt");
  auto* tilt = cmd->add_option("--tilt", a->tilt_deg, "Tilt in degrees (positive = up), with --pan");
  auto* zoom = cmd->add_option("--zoom", a->zoom, "Zoom 1..max_zoom (default: the catalog's zoom for --item, else 1)");
  auto* seed = cmd->add_option("--seed", a->seed, "Seed for resolving a scenario (default: the scenario's seed)");
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_flag("--timings", a->timings, "Print build / render / ground-truth / effects / encode times");
  cmd->add_option("--msaa", a->msaa, "MSAA samples of the RGB pass (1 = off; 4 costs ≈ 3.8x on llvmpipe; default 1)");
  cmd->callback([a, pan, tilt, zoom, seed, exit_code] {
    a->has_pan = pan->count() > 0;
    a->has_tilt = tilt->count() > 0;
    a->has_zoom = zoom->count() > 0;
    a->has_seed = seed->count() > 0;
    *exit_code = RunRender(*a);
  });
}

}  // namespace

PREFLIGHT_COMMAND(40, "render", SetupRender);

}  // namespace preflight::cli
