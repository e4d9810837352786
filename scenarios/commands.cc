#include "scenarios/commands.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "assets/a320.h"
#include "scenarios/skin_patches.h"
#include "scenarios/sweep.h"
#include "sim/error.h"
#include "sim/parallel.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "sim/resume.h"
#include "sim/rng.h"

namespace preflight {
namespace {

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

std::string JoinList(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

template <class L>
std::string Where(const L& l) {
  if (l.center_A) {
    const auto& p = *l.center_A;
    return "A (" + Fmt("%.3f", p[0]) + ", " + Fmt("%.3f", p[1]) + ", " + Fmt("%.3f", p[2]) + ") m";
  }
  if (l.patch) {
    return "patch " + l.patch->name + " (u " + Fmt("%.0f", l.patch->u_mm) + ", v " + Fmt("%.0f", l.patch->v_mm) + " mm)";
  }
  return "?";
}

}  // namespace

std::string CaseFileName(int64_t k) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "case-%06lld.json", static_cast<long long>(k));
  return buf;
}

std::string ValidateFile(const std::string& path) {
  const Sweep sw = LoadSweep(path, std::nullopt, /*keep_specs=*/false);
  const ScenarioSpec& s = sw.specs.front();
  int dists = s.CountDistributions();
  std::string line = "ok: " + path + ": ";
  if (sw.is_sweep) {
    std::string grid;
    for (size_t n : sw.grid_sizes) grid += (grid.empty() ? "" : "x") + std::to_string(n);
    line += "sweep of " + sw.sources[1].path + ", grid " + (grid.empty() ? "none" : grid) + " (" +
            std::to_string(sw.points) + " points), " + std::to_string(sw.random_paths.size()) +
            " random axes, " + std::to_string(sw.samples) + " samples per point; ";
  } else {
    line += "scenario; ";
  }
  line += "sections: " + (s.sections.empty() ? std::string("none") : JoinList(s.sections)) + "; " +
          std::to_string(dists) + (dists == 1 ? " distribution; " : " distributions; ") +
          std::to_string(sw.Count()) + (sw.Count() == 1 ? " sample" : " samples");
  return line;
}

SampleReport SampleToDir(const SampleOptions& o) {
  if (o.out_dir.empty()) throw InputError("--out: an output folder is required");
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs " + std::to_string(o.jobs) + ": expected 1 .. 256");
  const Shard shard = Shard::Parse(o.shard);
  const Sweep sw = LoadSweep(o.file, o.count);
  const int64_t total = sw.Count();
  // Sample i of this shard is k = index + i·count (no list of 10^8 indices up front).
  const int64_t n = total > shard.index ? (total - shard.index + shard.count - 1) / shard.count : 0;
  auto k_of = [&](int64_t i) { return shard.index + i * shard.count; };
  const std::string shard_text = std::to_string(shard.index) + "/" + std::to_string(shard.count);

  nlohmann::ordered_json id;
  id["file"] = sw.file;
  id["source_hash"] = CombinedSourceHash(sw.sources);
  id["seed"] = sw.seed;
  id["samples"] = total;
  id["shard"] = shard_text;
  ResumableDir dir(o.out_dir, CommandIdentity{"sample", id.dump()}, o.overwrite);
  // The disk check before the per-case arrays (25 bytes a case: 10^8 cases took 2.6 GB and 39 s
  // before the check after the first case); case 0's size stands for every case's.
  if (dir.finished().empty() && n > 1 && !o.force)
    ProgressMeter::DiskCheck("sample", static_cast<double>(CaseToJson(SampleCase(sw, k_of(0))).size()), n - 1,
                             dir.out(), ProgressMeter::FreeBytes(dir.out()), false, nullptr);
  // Finished cases of a killed run: payload "seed hash".
  std::vector<char> done(static_cast<size_t>(n), 0);
  std::vector<uint64_t> seeds(static_cast<size_t>(n));
  std::vector<uint64_t> hashes(static_cast<size_t>(n));
  int64_t resumed = 0;
  for (int64_t i = 0; i < n && !dir.finished().empty(); ++i) {  // (10^8 lookups cost 30 s)
    const auto it = dir.finished().find(CaseFileName(k_of(i)));
    if (it == dir.finished().end()) continue;
    unsigned long long seed = 0, hash = 0;
    if (std::sscanf(it->second.c_str(), "%llu %llx", &seed, &hash) != 2) continue;
    done[i] = 1, seeds[i] = seed, hashes[i] = hash, ++resumed;
  }
  std::vector<int64_t> todo;
  todo.reserve(static_cast<size_t>(n - resumed));
  for (int64_t i = 0; i < n; ++i)
    if (!done[i]) todo.push_back(i);
  ProgressMeter progress("sample", n, resumed, dir.out(), o.force);
  // Each worker materializes whole cases; the bytes of case k depend only on k (its seed is
  // DeriveSeed(sweep seed, k)), so the thread count cannot change them. Files go straight into
  // the staging folder (not yet visible); Commit moves them into place at the end.
  auto one = [&](size_t t) {
    const int64_t i = todo[t];
    const CaseRecord c = SampleCase(sw, k_of(i));
    const std::string text = CaseToJson(c);
    const uint64_t h = HashBytes(text);
    const std::string name = CaseFileName(k_of(i));
    const auto p = dir.dir().Path(name);
    {
      std::ofstream out(p, std::ios::binary | std::ios::trunc);
      out.write(text.data(), static_cast<std::streamsize>(text.size()));
      out.close();
      if (!out) throw RuntimeFailure("cannot write '" + p.string() + "'");
    }
    hashes[i] = h;
    seeds[i] = c.seed;
    dir.FinishCase(name, {{name, Hex64(h)}}, std::to_string(c.seed) + " " + Hex64(h));
    progress.Done(text.size());
  };
  // The first case alone: the estimate and the disk check come before the rest is started.
  if (!todo.empty()) one(0);
  if (todo.size() > 1)
    ParallelChunks(todo.size() - 1, static_cast<int>(o.jobs), [&](size_t t) { one(t + 1); });

  std::string index;
  index.reserve(static_cast<size_t>(n) * 120 + 512);
  {
    nlohmann::ordered_json head = nlohmann::ordered_json::object();
    head["format"] = "preflight-index/1";
    head["file"] = sw.file;
    head["source_hash"] = CombinedSourceHash(sw.sources);
    head["sweep_seed"] = sw.seed;
    head["total_samples"] = total;
    head["shard"] = shard_text;
    nlohmann::ordered_json cases = nlohmann::ordered_json::array();
    for (int64_t i = 0; i < n; ++i) {
      nlohmann::ordered_json e = nlohmann::ordered_json::object();
      e["file"] = CaseFileName(k_of(i));
      e["sample_index"] = k_of(i);
      e["seed"] = seeds[i];
      e["hash"] = Hex64(hashes[i]);
      cases.push_back(std::move(e));
    }
    head["cases"] = std::move(cases);
    index = head.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
  }
  dir.dir().Write("index.json", index);
  dir.Commit();

  SampleReport r;
  r.total = total;
  r.written = n;
  r.summary = "wrote " + std::to_string(r.written) + " of " + std::to_string(r.total) + " cases (shard " + shard_text +
              ") to " + o.out_dir;
  return r;
}

std::string ExplainCase(const CaseRecord& c) {
  const ResolvedWorld& w = c.world;
  std::ostringstream s;
  s << CaseFileName(c.sample_index).substr(0, CaseFileName(c.sample_index).size() - 5) << ": sample "
    << c.sample_index << ", seed " << c.seed << " (sweep seed " << c.sweep_seed << "), preflight "
    << c.preflight_version << "\n";
  for (const auto& src : c.sources) s << "  " << src.role << ": " << src.path << " [" << src.hash << "]\n";
  if (!w.description.empty()) s << "  " << w.description << "\n";
  for (const auto& v : c.sweep_point)
    s << "  sweep point: " << v.path << " = " << (v.is_text ? v.text : Fmt("%g", v.number)) << "\n";

  s << "\nAircraft: " << w.aircraft.model << ", airframe height offset " << Fmt("%+.3f", w.aircraft.height_offset_m)
    << " m; prior given to inspectors: catalog sigma " << Fmt("%.3f", w.aircraft.prior.catalog_sigma_m)
    << " m, assumed height offset " << Fmt("%+.3f", w.aircraft.prior.assumed_height_offset_m) << " m, Pitot CAD "
    << w.aircraft.prior.pitot_cad << "\n";
  if (w.aircraft.height_offset_m != w.aircraft.prior.assumed_height_offset_m) {
    s << "  the robot's height assumption is off by "
      << Fmt("%+.3f", w.aircraft.height_offset_m - w.aircraft.prior.assumed_height_offset_m) << " m\n";
  }

  std::vector<std::string> irregular;
  for (const auto& [id, st] : w.items) {
    const ItemType t = w.item_types.at(id);
    if (IsRegular(t, st)) continue;
    std::string doc;
    for (const auto& spec : StatesOf(t))
      if (spec.name == st.name) doc = spec.doc;
    irregular.push_back(id + ": " + st.ToString() + " (" + doc + ")");
  }
  s << "\nIrregular items: " << irregular.size() << " of " << w.items.size() << "\n";
  for (const auto& line : irregular) s << "  " << line << "\n";

  const auto& k = w.skin;
  s << "\nSkin: " << k.dents.size() << " dents, " << k.protrusions.size() << " protrusions, " << k.scratches.size()
    << " scratches, " << k.holes.size() << " holes; non-defects: " << k.fasteners.size() << " fastener rows, "
    << k.repair_patches.size() << " repair patches\n";
  for (size_t i = 0; i < k.dents.size(); ++i)
    s << "  dent " << i << ": depth " << Fmt("%.2f", k.dents[i].depth_mm) << " mm, diameter "
      << Fmt("%.1f", k.dents[i].diameter_mm) << " mm, " << k.dents[i].profile << ", at " << Where(k.dents[i]) << "\n";
  for (size_t i = 0; i < k.protrusions.size(); ++i)
    s << "  protrusion " << i << ": height " << Fmt("%.2f", k.protrusions[i].depth_mm) << " mm, diameter "
      << Fmt("%.1f", k.protrusions[i].diameter_mm) << " mm, " << k.protrusions[i].profile << ", at "
      << Where(k.protrusions[i]) << "\n";
  for (size_t i = 0; i < k.scratches.size(); ++i) {
    const auto& sc = k.scratches[i];
    s << "  scratch " << i << ": width " << Fmt("%.2f", sc.width_mm) << " mm, depth " << Fmt("%.2f", sc.depth_mm)
      << " mm, " << (sc.patch.empty() ? std::to_string(sc.polyline_A.size()) + " points in A"
                                       : std::to_string(sc.polyline_uv_mm.size()) + " points on patch " + sc.patch)
      << "\n";
  }
  for (size_t i = 0; i < k.holes.size(); ++i)
    s << "  hole " << i << ": diameter " << Fmt("%.1f", k.holes[i].diameter_mm) << " mm at " << Where(k.holes[i]) << "\n";
  for (size_t i = 0; i < k.fasteners.size(); ++i) {
    const auto& f = k.fasteners[i];
    s << "  (not a defect) " << f.count << " " << f.kind << "s, pitch " << Fmt("%.0f", f.pitch_mm) << " mm, head "
      << Fmt("%.1f", f.head_diameter_mm) << " mm, " << Fmt("%+.2f", f.height_mm) << " mm, from " << Where(f) << "\n";
  }
  for (size_t i = 0; i < k.repair_patches.size(); ++i) {
    const auto& r = k.repair_patches[i];
    s << "  (not a defect) repair patch " << Fmt("%.0f", r.width_mm) << "x" << Fmt("%.0f", r.height_mm) << " mm, "
      << Fmt("%.1f", r.thickness_mm) << " mm thick at " << Where(r) << "\n";
  }

  const auto& pe = w.robot.pose_error;
  s << "\nRobot: camera height " << Fmt("%.2f", w.robot.camera_height_m) << " m; pose error " << pe.shape;
  if (pe.shape == "disk") s << " radius " << Fmt("%.2f", pe.disk_radius_m) << " m";
  if (pe.shape == "box") s << " +-" << Fmt("%.2f", pe.max_dx_m) << " x +-" << Fmt("%.2f", pe.max_dy_m) << " m";
  if (pe.shape == "normal") s << " sigma " << Fmt("%.2f", pe.sigma_x_m) << ", " << Fmt("%.2f", pe.sigma_y_m) << " m";
  s << ", heading +-" << Fmt("%.1f", pe.max_heading_deg) << " deg; pointing sigma pan "
    << Fmt("%.2f", w.robot.pointing_error.pan_sigma_deg) << " / tilt " << Fmt("%.2f", w.robot.pointing_error.tilt_sigma_deg)
    << " deg, quantization " << Fmt("%.2f", w.robot.pointing_error.quantization_deg) << " deg\n";
  s << "  station   believed x, y [m], heading      true x, y [m], heading      error\n";
  for (const auto& st : w.stations) {
    const Eigen::Isometry3d X_true = TruePoseOf(st);
    const double dist = std::hypot(st.error_dx_m, st.error_dy_m);
    char line[256];
    std::snprintf(line, sizeof(line), "  %-8s (%7.3f, %7.3f) %7.2f deg   (%7.3f, %7.3f) %7.2f deg   %.3f m, %+.2f deg\n",
                  st.id.c_str(), st.x_m, st.y_m, st.heading_deg, X_true.translation().x(), X_true.translation().y(),
                  WrapAngle(HeadingOf(X_true)) * kRadToDeg, dist, st.error_heading_deg);
    s << line;
  }

  const auto& e = w.environment;
  s << "\nLighting: " << e.site << ", " << e.time << ", " << e.sky << " sky, sun elevation "
    << Fmt("%.1f", e.sun_elevation_deg) << " deg azimuth " << Fmt("%.1f", e.sun_azimuth_deg) << " deg"
    << (e.sun_elevation_deg < 0 ? " (below the horizon)" : "") << "; " << e.spots.size() << " artificial spots\n";
  for (size_t i = 0; i < e.spots.size(); ++i) {
    const auto& sp = e.spots[i];
    s << "  spot " << i << ": at (" << Fmt("%.1f", sp.position_A[0]) << ", " << Fmt("%.1f", sp.position_A[1]) << ", "
      << Fmt("%.1f", sp.position_A[2]) << ") m aimed at (" << Fmt("%.1f", sp.target_A[0]) << ", "
      << Fmt("%.1f", sp.target_A[1]) << ", " << Fmt("%.1f", sp.target_A[2]) << "), intensity "
      << Fmt("%.2f", sp.intensity) << ", cone " << Fmt("%.0f", sp.cone_deg) << " deg\n";
  }
  s << "  clutter: vehicles " << Fmt("%.2f", e.clutter.vehicles) << ", staff " << Fmt("%.2f", e.clutter.staff)
    << ", buildings " << Fmt("%.2f", e.clutter.buildings) << ", hangar equipment "
    << Fmt("%.2f", e.clutter.hangar_equipment) << "\n";

  const auto& cam = w.camera;
  std::vector<std::string> active;
  if (cam.defocus_blur_px > 0)
    active.push_back("defocus blur " + Fmt("%.1f", cam.defocus_blur_px) + " px" +
                     (cam.defocus_settles_after > 0
                          ? " (the auto-focus settles after " + std::to_string(cam.defocus_settles_after) +
                                " capture(s) at the same PTZ state)"
                          : ""));
  if (cam.motion_blur_px > 0)
    active.push_back("motion blur " + Fmt("%.1f", cam.motion_blur_px) + " px at " + Fmt("%.0f", cam.motion_blur_angle_deg) + " deg");
  if (cam.exposure_ev != 0) active.push_back("exposure " + Fmt("%+.2f", cam.exposure_ev) + " EV");
  if (cam.saturation_level < 1) active.push_back("clips at " + Fmt("%.2f", cam.saturation_level) + " of full scale");
  if (cam.bias != 0.5 || cam.gain != 0.5)
    active.push_back("Schlick bias " + Fmt("%.3f", cam.bias) + " gain " + Fmt("%.3f", cam.gain));
  s << "\nCamera effects: distortion " << (cam.distortion ? "on" : "off") << ", auto exposure "
    << (cam.auto_exposure ? "on" : "off") << ", veiling glare " << Fmt("%.2f", cam.veiling_glare) << "x the eye's, noise shot x" << Fmt("%.2f", cam.noise.shot_scale) << " read "
    << Fmt("%.2f", cam.noise.read_sigma_dn) << " DN, JPEG " << (cam.jpeg_quality ? std::to_string(cam.jpeg_quality) : std::string("off"))
    << ", vignetting " << Fmt("%.2f", cam.vignetting) << "\n";
  s << "  degradations: " << (active.empty() ? std::string("none") : JoinList(active)) << "\n";

  const auto& sc = w.scanner;
  s << "\nScanner: " << sc.mode << (sc.mode == "scanning" ? " (" + std::to_string(sc.frames) + " frames over " + Fmt("%.1f", sc.sweep_pan_deg) + " deg pan)" : "")
    << ", " << sc.points << " points, standoff " << Fmt("%.2f", sc.standoff_m) << " m, noise "
    << Fmt("%.3f", sc.noise_sigma_mm) << " mm, registration " << Fmt("%.3f", sc.registration_error_mm)
    << " mm; dropouts beyond " << Fmt("%.0f", sc.dropouts.grazing_deg) << " deg, albedo < "
    << Fmt("%.2f", sc.dropouts.dark_albedo) << ", random " << Fmt("%.3f", sc.dropouts.random_fraction) << "; "
    << sc.targets.size() << " targets\n";
  for (const auto& t : sc.targets) s << "  target " << t.id << " at " << Where(t) << "\n";

  s << "\nSampled parameters: " << c.sampled.size() << "\n";
  for (const auto& v : c.sampled) s << "  " << v.path << " = " << (v.is_text ? v.text : Fmt("%.6g", v.number)) << "\n";
  return s.str();
}

}  // namespace preflight
