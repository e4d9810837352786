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
#include <iomanip>
#include <optional>
#include <sstream>

#include "render/effects.h"
#include "render/raster/rasterizer.h"
#include "scenarios/case_record.h"
#include "scenarios/scenario.h"
#include "scenarios/view.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"
#include "scenarios/case_record.h"
#include "tools/cli_util.h"
#include "tools/command.h"

namespace preflight::cli {
namespace {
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
  // Angles beyond a turn are typing errors, not directions (issue 24: --tilt 1e308 was accepted).
  if (!by_item && !(std::abs(a.pan_deg) <= 360))
    throw InputError("--pan " + Shown(a.pan_deg) + " is out of range (valid: -360 .. 360 degrees)");
  if (!by_item && !(std::abs(a.tilt_deg) <= 180))
    throw InputError("--tilt " + Shown(a.tilt_deg) + " is out of range (valid: -180 .. 180 degrees)");
  CheckOutFolder(a.out, a.file);
  if (!(a.msaa >= 1 && a.msaa <= 16))
    throw InputError("--msaa " + std::to_string(a.msaa) + " is out of range (valid: 1 .. 16)");

  const CaseRecord rec = LoadCaseOrScenario(a.file, a.has_seed ? std::optional<uint64_t>(a.seed) : std::nullopt);
  const ResolvedWorld& world = rec.world;
  const Station& station = FindStation(world, a.checkpoint);
  // The robot points with its prior (assumed airframe height, perturbed catalog); the ground
  // truth uses the true catalog.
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
  PtzState desired;
  std::string view;
  if (item) {
    desired = BlindPoint(cam, BelievedPoseOf(station), item->p_AI, zoom);
    view = item->id;
  } else {
    desired.pan = a.pan_deg * kDeg;
    desired.tilt = a.tilt_deg * kDeg;
    desired.zoom = zoom;
    view = "pan=" + Fixed(a.pan_deg, 6) + ",tilt=" + Fixed(a.tilt_deg, 6);
  }
  const ViewPlan plan = PlanView(rec, cam, station.id, view, desired);

  // --- build, render, effects ----------------------------------------------------------------
  RasterOptions ro;
  ro.msaa_samples = a.msaa;
  ViewRenderer renderer(ro);
  renderer.SetCase(rec);
  const double build_ms = renderer.build_ms();
  const RenderedView rv = renderer.Render(plan, a.timings);
  const RasterFrame& frame = rv.frame;
  const Image8& photo = rv.photo;
  const EffectsTimings& et = rv.effects_timings;
  const double effects_ms = rv.effects_ms;
  const std::string frame_json = FrameJson(rec, a.file, plan, rv, renderer.aircraft(),
                                           renderer.rasterizer().EnvironmentModel(), item ? item->id : "");
  const PtzCommandResult& cmd = plan.command;

  bool item_visible = false;
  for (const VisibleObject& o : frame.items) item_visible |= item && (o.item_id.empty() ? o.name : o.item_id) == item->id;

  // --- encode and commit -----------------------------------------------------------------------
  auto t0 = Clock::now();
  {
    StagedDir dir(a.out);
    WriteRasterPng(dir.Path("image.png").string(), photo.width, photo.height, photo.data.data(), 3);
    WriteRasterPng16(dir.Path("instance.png").string(), frame.width, frame.height, frame.instance.data());
    dir.Write("depth.tiff", EncodeFloatTiff(frame.width, frame.height, frame.depth));
    dir.Write("frame.json", frame_json);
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
  auto* seed = cmd->add_option("--seed", a->seed, "Seed for resolving a scenario (default: the scenario's seed)")
                   ->check(SeedValidator());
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
