// `preflight model info|export`, `preflight catalog`, `preflight point`.
#include <chrono>
#include <cstdio>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "assets/a320.h"
#include "assets/mesh_io.h"
#include "assets/model_measure.h"
#include "sim/error.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/ptz_camera.h"
#include "sim/version.h"
#include "tools/cli_util.h"
#include "tools/command.h"
#include "tools/model_report.h"

namespace preflight::cli {
namespace {
using nlohmann::ordered_json;

std::string Fixed(double v, int prec) {
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}

void SetupModel(CLI::App& root, int* exit_code) {
  auto* model = root.add_subcommand("model", "The built-in A320: dimensions, parts, export");
  model->require_subcommand(1);

  {
    auto* info = model->add_subcommand("info", "Dimensions, parts (triangles, materials), items and checkpoints");
    auto opts = std::make_shared<WorldOptions>();
    auto json = std::make_shared<bool>(false);
    opts->Add(info);
    info->add_flag("--json", *json, "Machine-readable JSON");
    info->callback([opts, json, exit_code] {
      const auto t0 = std::chrono::steady_clock::now();
      const Aircraft ac = opts->Load();
      const double build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const ordered_json j = ModelInfoJson(ac, build_s);
      if (*json) {
        PrintOut(j.dump(2));
      } else {
        PrintOut(ModelInfoText(j));
      }
      *exit_code = 0;
    });
  }
  {
    auto* exp = model->add_subcommand("export", "Export the model (format from the extension: glb, gltf, obj, ply, stl)");
    auto opts = std::make_shared<WorldOptions>();
    auto out = std::make_shared<std::string>();
    exp->add_option("--out", *out, "Output file (.glb, .gltf, .obj, .ply, .stl)")->required();
    opts->Add(exp);
    exp->callback([opts, out, exit_code] {
      const Aircraft ac = opts->Load();
      ExportModel(ac.model, *out);
      PrintOut("wrote " + *out + " (" + std::to_string(ac.model.parts.size()) + " parts, " +
               std::to_string(ac.model.TriangleCount()) + " triangles)");
      *exit_code = 0;
    });
  }
}

void SetupCatalog(CLI::App& root, int* exit_code) {
  auto* cat = root.add_subcommand("catalog", "The item catalog (the robot's prior) and the walk-around checkpoints");
  auto json = std::make_shared<bool>(false);
  auto opts = std::make_shared<WorldOptions>();
  cat->add_flag("--json", *json, "Machine-readable JSON (the catalog file format)");
  opts->Add(cat, /*with_states=*/false);
  cat->callback([json, opts, exit_code] {
    const Catalog c = opts->LoadCatalog();
    if (*json) {
      PrintOut(CatalogToJson(c));
    } else {
      PrintOut(CatalogText(c));
    }
    *exit_code = 0;
  });
}

void SetupPoint(CLI::App& root, int* exit_code) {
  auto* pt = root.add_subcommand("point", "Blind pointing (thesis §2.5) of the PTZ camera at an item from a checkpoint");
  auto cp = std::make_shared<std::string>();
  auto item = std::make_shared<std::string>();
  auto zoom = std::make_shared<double>(0.0);
  auto json = std::make_shared<bool>(false);
  auto camera = std::make_shared<std::string>();
  auto catalog = std::make_shared<std::string>();
  pt->add_option("--catalog", *catalog, "Catalog JSON (default: the built-in A320's)");
  pt->add_option("--checkpoint", *cp, "Checkpoint id (P1 ...)")->required();
  pt->add_option("--item", *item, "Item id (see `preflight catalog`)")->required();
  pt->add_option("--zoom", *zoom, "Zoom 1..20 (default: the catalog's zoom for the item)");
  pt->add_option("--camera", *camera, "PTZ calibration YAML (default: the built-in AXIS Q6045-E class camera)");
  pt->add_flag("--json", *json, "Machine-readable JSON");
  pt->callback([=] {
    const Catalog c = catalog->empty() ? BuildA320Catalog() : CatalogFromJson(ReadFile(*catalog), *catalog);
    const Checkpoint& checkpoint = c.GetCheckpoint(*cp);
    const CatalogItem& it = c.Item(*item);
    const PtzCameraConfig cam = camera->empty() ? BuiltinPtzCamera() : LoadPtzCamera(*camera);
    const double z = pt->count("--zoom") ? *zoom : it.zoom;  // --zoom 0 is out of range, not "default"
    if (!(z >= 1.0 && z <= 20.0)) throw InputError("--zoom " + Fixed(z, 3) + " is out of range (valid: 1 .. 20)");
    const ordered_json j = PointingJson(cam, checkpoint, it, z);
    if (*json) {
      PrintOut(j.dump(2));
    } else {
      PrintOut("item " + it.id + " from " + checkpoint.id + ": pan " + Fixed(j["pan_deg"].get<double>(), 3) +
               " deg, tilt " + Fixed(j["tilt_deg"].get<double>(), 3) + " deg, zoom " +
               Fixed(j["zoom"].get<double>(), 1) + ", item centre at pixel (" + Fixed(j["pixel"][0].get<double>(), 2) +
               ", " + Fixed(j["pixel"][1].get<double>(), 2) + "), distance " +
               Fixed(j["distance_m"].get<double>(), 2) + " m" + (j["reachable"].get<bool>() ? "" : " [UNREACHABLE]"));
    }
    *exit_code = 0;
  });
}

}  // namespace

PREFLIGHT_COMMAND(10, "model", SetupModel);
PREFLIGHT_COMMAND(11, "catalog", SetupCatalog);
PREFLIGHT_COMMAND(12, "point", SetupPoint);

}  // namespace preflight::cli
