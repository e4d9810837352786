// `preflight demo`: the main job on the built-in A320, written to an output folder with a
// report.html a person opens. Today: the generated model (nominal and all-irregular exports),
// the catalog, checkpoints, measured dimensions vs the published figures, and the blind
// pointing table for every item and checkpoint. Later issues add renders, scans and verdicts.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "assets/a320.h"
#include "render/raster/rasterizer.h"
#include "sim/pointing.h"
#include "assets/mesh_io.h"
#include "assets/model_measure.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "sim/ptz_camera.h"
#include "sim/rng.h"
#include "sim/version.h"
#include "tools/cli_util.h"
#include "tools/command.h"
#include "scenarios/html.h"
#include "tools/model_report.h"
#include "scenarios/run_report.h"
#include "preflight_demo_scenarios.h"
#include "scenarios/case_record.h"
#include "scenarios/runner.h"

namespace preflight::cli {
namespace {
using nlohmann::ordered_json;
using Clock = std::chrono::steady_clock;

std::string Fx(double v, int prec) {
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}

// Every item in its first irregular state: the world the report contrasts with the nominal one.
ItemStates AllIrregular() {
  ItemStates s;
  for (const auto& id : BuiltinItemIds()) {
    const ItemType t = BuiltinItemType(id);
    for (const auto& spec : StatesOf(t))
      if (!spec.regular) {
        s[id] = MakeItemState(t, spec.name, {});
        break;
      }
  }
  return s;
}

int RunDemo(const std::string& out_dir, bool timings) {
  std::vector<std::pair<std::string, double>> stage_s;
  auto t = Clock::now();
  auto lap = [&](const std::string& name) {
    const auto now = Clock::now();
    stage_s.emplace_back(name, std::chrono::duration<double>(now - t).count());
    t = now;
  };

  StagedDir out(out_dir);
  const Aircraft ac = BuildA320();
  lap("build nominal model");
  const Aircraft irregular = BuildA320({}, AllIrregular());
  lap("build irregular model");
  ExportModel(ac.model, out.Path("a320_nominal.glb"));
  ExportModel(irregular.model, out.Path("a320_irregular.glb"));
  lap("export glb");
  out.Write("catalog.json", CatalogToJson(ac.catalog));
  out.Write("model_info.json", ModelInfoJson(ac, stage_s.front().second).dump(2) + "\n");

  const PtzCameraConfig cam = BuiltinPtzCamera();
  ordered_json pointing = ordered_json::array();
  std::vector<std::vector<std::string>> point_rows;
  for (const auto& it : ac.catalog.items)
    for (const auto& cpid : it.checkpoints) {
      const ordered_json j = PointingJson(cam, ac.catalog.GetCheckpoint(cpid), it, it.zoom);
      const auto& px = j["pixel"];
      const double du = px.empty() ? NAN : px[0].get<double>() - j["principal_point"][0].get<double>();
      const double dv = px.empty() ? NAN : px[1].get<double>() - j["principal_point"][1].get<double>();
      point_rows.push_back({it.id, cpid, Fx(j["distance_m"], 2), Fx(j["pan_deg"], 3), Fx(j["tilt_deg"], 3),
                            Fx(j["zoom"], 1), px.empty() ? "behind" : Fx(px[0], 1) + ", " + Fx(px[1], 1),
                            Fx(std::hypot(du, dv), 2), j["reachable"].get<bool>() ? "yes" : "NO"});
      pointing.push_back(j);
    }
  out.Write("pointing.json", pointing.dump(2) + "\n");
  lap("pointing table");

  // PTZ views (issue 4): every item from its first checkpoint, blind-pointed from the believed
  // pose (= the checkpoint, no pose error here), nominal and irregular side by side.
  std::vector<const CatalogItem*> picks;
  for (const auto& it : ac.catalog.items)
    if (!it.checkpoints.empty()) picks.push_back(&it);
  {
    RasterOptions ro;
    ro.msaa_samples = 1;  // the default: surface detail is filtered to the pixel footprint
    ro.compute_occlusion = false;
    auto raster = MakeRasterizer(ro);
    raster->SetEnvironment(RasterEnvironment{});
    for (const Aircraft* world : {&ac, &irregular}) {
      raster->SetModel(world->model);
      const std::string tag = world == &ac ? "nominal" : "irregular";
      for (const CatalogItem* it : picks) {
        const Checkpoint& cp = ac.catalog.GetCheckpoint(it->checkpoints.front());
        const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
        const PtzCommandResult cmd = Command(cam, BlindPoint(cam, X_AR, it->p_AI, it->zoom), nullptr);
        const RasterFrame f = raster->Render(cam.IntrinsicsAt(cmd.state.zoom), X_AC(cam, X_AR, cmd.state));
        cv::Mat rgb(f.height, f.width, CV_8UC3, const_cast<uint8_t*>(f.rgb.data())), bgr, small;
        cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
        cv::resize(bgr, small, cv::Size(f.width / 2, f.height / 2), 0, 0, cv::INTER_AREA);
        std::vector<uchar> jpg;
        cv::imencode(".jpg", small, jpg, {cv::IMWRITE_JPEG_QUALITY, 90});
        out.Write("views/" + it->id + "_" + tag + ".jpg", std::string(jpg.begin(), jpg.end()));
      }
    }
  }
  lap("render PTZ views");

  // Hangar (issue 6): the shipped hangar scenario in closed loop — scan simulation from the
  // true pose, the fuselage inspector from the believed pose, scores — into hangar/.
  RunCollector::Summary hangar;
  std::vector<std::string> hangar_pictures;
  {
    const ScenarioSpec spec = LoadScenarioText(kDemoHangarYaml, "hangar_skin_scan.yaml");
    const CaseRecord rec = CaseFromSpec(spec, spec.seed);
    RunOptions ro;
    ro.alpha_study_deg = {0.1, 0.15, 0.25, 0.5, 1.0};
    Runner runner(ro);
    const CaseOutcome outcome = runner.Run(rec, "hangar_skin_scan");
    RunOutputOptions oo;
    oo.prefix = "hangar/";
    oo.title = "preflight demo: hangar skin scan (closed loop)";
    oo.command = "preflight run scenarios/examples/hangar_skin_scan.yaml --out DIR";
    RunCollector col(&out, oo, ro);
    col.Add(0, outcome);
    MetricsProvenance prov;
    prov.preflight_version = VersionString();
    prov.input = "scenarios/examples/hangar_skin_scan.yaml (built in)";
    prov.source_hash = rec.source_hash;
    prov.seed = rec.seed;
    hangar = col.Finish(prov, {});
    for (const auto& sc : outcome.scans) hangar_pictures.push_back("hangar/scans/hangar_skin_scan/" + sc.plan.target.id + "/height.png");
  }
  lap("hangar closed loop");

  // Walk-around (issue 16): the oxygen bay at P3 in each of its states, in closed loop — the
  // robot's acquisition (blind pointing from the believed pose, detect, re-centre, zoom,
  // inspect), every image rendered from the true pose — into walkaround/.
  RunCollector::Summary walk;
  std::vector<std::string> walk_pictures;
  {
    const ScenarioSpec spec = LoadScenarioText(kDemoWalkYaml, "demo_oxygen_bay.yaml");
    const std::vector<std::string> states = {"closed_latched", "closed_unlatched", "open:open_angle_deg=2",
                                             "open:open_angle_deg=30"};
    RunOptions ro;
    RunOutputOptions oo;
    oo.prefix = "walkaround/";
    oo.title = "preflight demo: oxygen bay walk-around (closed loop)";
    oo.command = "preflight run scenarios/examples/demo_oxygen_bay.yaml --out DIR (once per door state)";
    RunCollector col(&out, oo, ro);
    Runner runner(ro);
    CaseRecord first;
    for (size_t k = 0; k < states.size(); ++k) {
      CaseRecord rec = CaseFromSpec(spec, DeriveSeed(spec.seed, k));
      rec.world.items["oxygen_bay"] = ParseItemState(ItemType::kOxygenBay, states[k]);
      if (k == 0) first = rec;
      const std::string id = "oxygen_bay_" + states[k].substr(0, states[k].find(':')) + (k == 2 ? "_barely" : "");
      const CaseOutcome outcome = runner.Run(rec, id);
      for (const ItemOutcome& it : outcome.items)
        walk_pictures.push_back("walkaround/views/" + id + "/" + it.checkpoint_id + "/" + it.item_id + "/overlay_" +
                                std::to_string(it.images.empty() ? 0 : it.images.size() - 1) + ".jpg");
      col.Add(static_cast<int64_t>(k), outcome);
    }
    MetricsProvenance prov;
    prov.preflight_version = VersionString();
    prov.input = "scenarios/examples/demo_oxygen_bay.yaml (built in), door states " + std::to_string(states.size());
    prov.source_hash = first.source_hash;
    prov.seed = spec.seed;
    walk = col.Finish(prov, {});
  }
  lap("walk-around closed loop");

  // --- report ---
  std::ostringstream b;
  b << "<p>preflight <code>" << HtmlEscape(VersionString()) << "</code>; built with";
  for (const auto& [n, v] : DependencyVersions()) b << " " << HtmlEscape(n) << " " << HtmlEscape(v) << ";";
  b << "</p>\n";
  b << "<p>Files: <a href='a320_nominal.glb'>a320_nominal.glb</a> (every item regular), "
       "<a href='a320_irregular.glb'>a320_irregular.glb</a> (every item in its first irregular state), "
       "<a href='catalog.json'>catalog.json</a> (the robot's prior), <a href='pointing.json'>pointing.json</a>, "
       "<a href='model_info.json'>model_info.json</a>. Open the .glb files in any glTF viewer.</p>\n";

  const ModelDimensions d = MeasureAircraft(ac);
  struct Row {
    const char* name;
    double measured, published, tol;
  };
  const Row dims[] = {{"length (m)", d.length_m, 37.57, 0.38},
                      {"wingspan (m)", d.wingspan_m, 34.1, 0.34},
                      {"height (m)", d.height_m, 11.76, 0.12},
                      {"fuselage width (m)", d.fuselage_width_m, 3.95, 0.03},
                      {"fuselage height (m)", d.fuselage_height_m, 4.14, 0.03},
                      {"fuselage axis above ground (m)", d.fuselage_axis_z_m, 3.90, 0.05},
                      {"main gear track (m)", d.main_gear_track_m, 7.59, 0.03},
                      {"wheelbase (m)", d.wheelbase_m, 12.64, 0.03}};
  std::vector<std::vector<std::string>> dim_rows;
  for (const auto& r : dims) {
    dim_rows.push_back({r.name, Fx(r.measured, 3), Fx(r.published, 3), "±" + Fx(r.tol, 2),
                        std::abs(r.measured - r.published) <= r.tol ? "ok" : "OUT"});
  }
  b << "<h2>The built-in A320: measured on the generated mesh vs published figures</h2>\n"
    << HtmlTable({"dimension", "measured", "published", "tolerance", ""}, dim_rows);
  b << "<p>" << ac.model.TriangleCount() << " triangles in " << ac.model.parts.size() << " parts, generated in "
    << Fx(stage_s.front().second, 3) << " s.</p>\n";
  b << "<h2>Plan view: checkpoints (green, arrow = robot heading), items (orange)</h2>\n" << SvgView(ac, true, 1100);
  b << "<h2>Side view</h2>\n" << SvgView(ac, false, 1100);

  b << "<h2>PTZ views: nominal vs irregular</h2>\n<p>Every item, seen from its first checkpoint "
       "with blind pointing (thesis §2.5) at the catalog zoom, tarmac, day, clear sky, no pose error and no camera "
       "effects (half resolution here; `preflight render` writes full 1920×1080 frames with ground truth).</p>\n"
    << "<table><tr><th>item</th><th>nominal</th><th>irregular</th></tr>\n";
  for (const CatalogItem* it : picks) {
    b << "<tr><td>" << HtmlEscape(it->id) << "<br>from " << HtmlEscape(it->checkpoints.front()) << ", zoom "
      << Fx(it->zoom, 1) << "<br><i>" << HtmlEscape(irregular.states.at(it->id).ToString()) << "</i></td>"
      << "<td><img width='480' src='views/" << it->id << "_nominal.jpg'></td><td><img width='480' src='views/"
      << it->id << "_irregular.jpg'></td></tr>\n";
  }
  b << "</table>\n";

  {
    auto v = [&walk](const std::string& k) {
      const auto it = walk.walkaround.find(k);
      return it == walk.walkaround.end() ? std::nan("") : it->second;
    };
    b << "<h2>Walk-around: the oxygen bay in closed loop (thesis §3.1, §3.6.1)</h2>\n<p>The robot stands at P3 "
         "believing it is up to 0.5 m / 5° from where it is. Its acquisition loop points the PTZ camera blind from "
         "the believed pose, detects the door guided by the projected CAD, re-centres, zooms to the catalog's "
         "inspection zoom and decides CLOSED/OPEN and LATCHED/UNLATCHED; the harness renders every image it asks "
         "for from the true pose and scores each verdict against the truth. Overlays: yellow = CAD projected from "
         "the believed pose, cyan = re-projected from the PnP re-estimated pose, green = detected door. Full "
         "report: <a href='walkaround/report.html'>walkaround/report.html</a>.</p>\n"
      << HtmlTable({"items", "detection", "TP", "FP", "TN", "FN", "worst re-estimated camera error"},
                   {{std::to_string(walk.items), Fx(100 * v("walkaround.detection"), 0) + " %",
                     Fx(v("walkaround.tp"), 0), Fx(v("walkaround.fp"), 0), Fx(v("walkaround.tn"), 0),
                     Fx(v("walkaround.fn"), 0),
                     Fx(v("walkaround.pose_translation_err_max_mm"), 0) + " mm / " +
                         Fx(v("walkaround.pose_rotation_err_max_deg"), 2) + "°"}});
    for (const auto& p : walk_pictures) b << "<img width='480' src='" << HtmlEscape(p) << "'> ";
    b << "\n";
  }
  {
    const RunMetrics& m = hangar.metrics;
    b << "<h2>Hangar: 3D skin inspection in closed loop</h2>\n<p>The shipped hangar scenario: dents, a "
         "protrusion and a scratch next to screws, rivets and a riveted repair patch on the forward fuselage. The "
         "robot parks at planned scan stations (with a localization error), aims the pantograph + PTU from its "
         "believed pose, the Embree scanner simulates the Artec Eva cloud from the true pose, and the fuselage "
         "inspector (thesis §4.5) sees only the cloud and the believed pose. Full report: "
         "<a href='hangar/report.html'>hangar/report.html</a> (Table 4.1 analogue with the simulated dial gauge, "
         "plots, failures with replay commands).</p>\n"
      << HtmlTable({"clouds", "true defects", "detected", "false defects", "features as defects", "depth err mean %",
                    "depth err max %", "inspector ms / cloud"},
                   {{std::to_string(m.clouds), std::to_string(m.defects), std::to_string(m.detected),
                     std::to_string(m.false_defects), std::to_string(m.features_as_defects), Fx(m.depth_err_mean_pct, 2),
                     Fx(m.depth_err_max_pct, 2), Fx(m.inspect_mean_s * 1e3, 0)}});
    for (const auto& p : hangar_pictures) b << "<img width='560' src='" << HtmlEscape(p) << "'> ";
    b << "\n";
  }

  std::vector<std::vector<std::string>> item_rows;
  for (const auto& it : ac.catalog.items) {
    std::string ver, cps;
    for (auto v : it.verifications) ver += (ver.empty() ? "" : ", ") + ToString(v);
    for (const auto& c : it.checkpoints) cps += (cps.empty() ? "" : ", ") + c;
    item_rows.push_back({it.id, ToString(it.type), ver, ToString(it.strategy),
                         Fx(it.p_AI.x(), 3) + ", " + Fx(it.p_AI.y(), 3) + ", " + Fx(it.p_AI.z(), 3),
                         Fx(it.size_m, 3), Fx(it.zoom, 1), cps, it.in_cad_prior ? "yes" : "no",
                         irregular.states.at(it.id).ToString()});
  }
  b << "<h2>Item catalog (the robot's prior knowledge)</h2>\n"
    << HtmlTable({"item", "type", "verifications", "strategy", "p_AI (m)", "size (m)", "zoom", "checkpoints",
                  "in CAD prior", "irregular state exported"},
                 item_rows);
  std::vector<std::vector<std::string>> cp_rows;
  for (const auto& cp : ac.catalog.checkpoints) {
    std::string items;
    for (const auto& id : cp.items) items += (items.empty() ? "" : ", ") + id;
    cp_rows.push_back({cp.id, Fx(cp.x, 2), Fx(cp.y, 2), Fx(cp.heading * kRadToDeg, 1), items, cp.note});
  }
  b << "<h2>Walk-around checkpoints</h2>\n"
    << HtmlTable({"id", "x (m)", "y (m)", "heading (deg)", "items", "note"}, cp_rows);
  b << "<h2>Blind pointing (thesis §2.5) from the believed pose = the checkpoint</h2>\n"
    << "<p>Commanded pan/tilt after the camera's quantization; the last columns give where the item's centre "
       "of gravity projects and its distance from the principal point.</p>\n"
    << HtmlTable({"item", "checkpoint", "distance (m)", "pan (deg)", "tilt (deg)", "zoom", "pixel",
                  "off centre (px)", "reachable"},
                 point_rows);
  std::vector<std::vector<std::string>> part_rows;
  for (const auto& p : ac.model.parts)
    part_rows.push_back({p.name, p.material, p.item_id, std::to_string(p.mesh.TriangleCount())});
  b << "<h2>Parts</h2>\n" << HtmlTable({"part", "material", "item", "triangles"}, part_rows);
  lap("report");
  std::vector<std::vector<std::string>> t_rows;
  for (const auto& [n, s] : stage_s) t_rows.push_back({n, Fx(s * 1000.0, 1)});
  b << "<h2>Timings</h2>\n" << HtmlTable({"stage", "ms"}, t_rows);
  out.Write("report.html", HtmlPage("preflight demo — built-in A320", b.str()));
  out.Commit();
  if (timings)
    for (const auto& [n, s] : stage_s) PrintOut("  " + n + ": " + Fx(s * 1000.0, 1) + " ms");
  PrintOut("report: " + (std::filesystem::absolute(out_dir) / "report.html").string());
  return 0;
}

void SetupDemo(CLI::App& root, int* exit_code) {
  auto* demo = root.add_subcommand("demo", "Run the main job on the built-in A320 and write a report");
  auto out = std::make_shared<std::string>("out/demo");
  auto timings = std::make_shared<bool>(false);
  demo->add_option("--out", *out, "Output folder (report.html inside)")->default_val("out/demo");
  demo->add_flag("--timings", *timings, "Print the time of each stage");
  demo->callback([=] { *exit_code = RunDemo(*out, *timings); });
}

}  // namespace

PREFLIGHT_COMMAND(1, "demo", SetupDemo);

}  // namespace preflight::cli
