#include "tools/model_report.h"

#include <iomanip>
#include <sstream>

#include "assets/model_measure.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/version.h"

namespace preflight::cli {
using nlohmann::ordered_json;

namespace {
std::string Fixed(double v, int prec) {
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(prec) << v;
  return ss.str();
}
ordered_json Vec(const Eigen::Vector3d& v) { return ordered_json::array({v.x(), v.y(), v.z()}); }
}  // namespace

ordered_json ModelInfoJson(const Aircraft& ac, double build_seconds) {
  const ModelDimensions d = MeasureAircraft(ac);
  ordered_json j;
  j["model"] = ac.catalog.model_name;
  j["version"] = VersionString();
  j["length_m"] = d.length_m;
  j["wingspan_m"] = d.wingspan_m;
  j["height_m"] = d.height_m;
  j["fuselage_width_m"] = d.fuselage_width_m;
  j["fuselage_height_m"] = d.fuselage_height_m;
  j["fuselage_axis_z_m"] = d.fuselage_axis_z_m;
  j["main_gear_track_m"] = d.main_gear_track_m;
  j["wheelbase_m"] = d.wheelbase_m;
  j["height_offset_m"] = ac.params.height_offset;
  j["triangles"] = ac.model.TriangleCount();
  j["build_seconds"] = build_seconds;
  j["parts"] = ordered_json::array();
  for (const auto& p : ac.model.parts) {
    j["parts"].push_back({{"name", p.name},
                          {"material", p.material},
                          {"item", p.item_id},
                          {"triangles", p.mesh.TriangleCount()},
                          {"vertices", p.mesh.positions.size()}});
  }
  j["items"] = ordered_json::array();
  for (const auto& it : ac.catalog.items) {
    j["items"].push_back({{"id", it.id},
                          {"type", ToString(it.type)},
                          {"state", ac.states.at(it.id).ToString()},
                          {"p_AI", Vec(it.p_AI)},
                          {"checkpoints", it.checkpoints}});
  }
  j["checkpoints"] = ordered_json::array();
  for (const auto& cp : ac.catalog.checkpoints) {
    j["checkpoints"].push_back(
        {{"id", cp.id}, {"x_m", cp.x}, {"y_m", cp.y}, {"heading_deg", cp.heading * kRadToDeg}, {"items", cp.items}});
  }
  return j;
}

std::string ModelInfoText(const ordered_json& j) {
  std::ostringstream s;
  s << "model " << j["model"].get<std::string>() << " (" << j["triangles"].get<size_t>() << " triangles, "
    << j["parts"].size() << " parts, built in " << Fixed(j["build_seconds"].get<double>(), 3) << " s)\n";
  s << "  length " << Fixed(j["length_m"], 3) << " m, wingspan " << Fixed(j["wingspan_m"], 3) << " m, height "
    << Fixed(j["height_m"], 3) << " m\n";
  s << "  fuselage " << Fixed(j["fuselage_width_m"], 3) << " x " << Fixed(j["fuselage_height_m"], 3)
    << " m (axis z " << Fixed(j["fuselage_axis_z_m"], 3) << " m), main gear track "
    << Fixed(j["main_gear_track_m"], 3) << " m, wheelbase " << Fixed(j["wheelbase_m"], 3) << " m\n";
  s << "parts:\n";
  for (const auto& p : j["parts"]) {
    s << "  " << std::left << std::setw(40) << p["name"].get<std::string>() << std::setw(18)
      << p["material"].get<std::string>() << std::right << std::setw(9) << p["triangles"].get<size_t>() << " tris"
      << (p["item"].get<std::string>().empty() ? "" : "  [" + p["item"].get<std::string>() + "]") << "\n";
  }
  s << "items: " << j["items"].size() << ", checkpoints: " << j["checkpoints"].size()
    << " (see `preflight catalog`)\n";
  return s.str();
}

std::string CatalogText(const Catalog& c) {
  std::ostringstream s;
  s << "catalog of " << c.model_name << ": " << c.items.size() << " items, " << c.checkpoints.size()
    << " checkpoints\n";
  s << std::left << std::setw(24) << "item" << std::setw(18) << "type" << std::setw(11) << "strategy"
    << std::setw(26) << "p_AI [m]" << std::setw(6) << "zoom"
    << "checkpoints / verifications\n";
  for (const auto& it : c.items) {
    std::string cps, ver;
    for (const auto& cp : it.checkpoints) cps += (cps.empty() ? "" : ",") + cp;
    for (auto v : it.verifications) ver += (ver.empty() ? "" : ", ") + ToString(v);
    s << std::left << std::setw(24) << it.id << std::setw(18) << ToString(it.type) << std::setw(11)
      << ToString(it.strategy) << std::setw(26)
      << ("(" + Fixed(it.p_AI.x(), 2) + ", " + Fixed(it.p_AI.y(), 2) + ", " + Fixed(it.p_AI.z(), 2) + ")")
      << std::setw(6) << Fixed(it.zoom, 1) << cps << "  " << ver << "\n";
  }
  s << "\ncheckpoints:\n";
  for (const auto& cp : c.checkpoints) {
    std::string items;
    for (const auto& id : cp.items) items += (items.empty() ? "" : ", ") + id;
    s << "  " << std::left << std::setw(5) << cp.id << "x " << std::setw(7) << Fixed(cp.x, 2) << " y "
      << std::setw(7) << Fixed(cp.y, 2) << " heading " << std::setw(7) << Fixed(cp.heading * kRadToDeg, 1) << " "
      << items << "\n      " << cp.note << "\n";
  }
  s << "\nstates per item type (first = nominal):\n";
  for (ItemType t : AllItemTypes()) {
    s << "  " << ToString(t) << ":";
    for (const auto& st : StatesOf(t)) {
      s << " " << st.name;
      if (!st.params.empty()) {
        s << "(";
        for (size_t k = 0; k < st.params.size(); ++k) {
          const auto& p = st.params[k];
          s << (k ? "," : "") << p.key;
          if (p.choices.empty()) {
            s << "=" << p.min_value << ".." << p.max_value;
          } else {
            s << "=";
            for (size_t ci = 0; ci < p.choices.size(); ++ci) s << (ci ? "|" : "") << p.choices[ci];
          }
        }
        s << ")";
      }
    }
    s << "\n";
  }
  return s.str();
}

ordered_json PointingJson(const PtzCameraConfig& cam, const Checkpoint& cp, const CatalogItem& item, double zoom) {
  const Eigen::Isometry3d X_AR = PlanarPose(cp.x, cp.y, cp.heading);
  const PtzState ideal = BlindPoint(cam, X_AR, item.p_AI, zoom);
  const PtzCommandResult cmd = Command(cam, ideal, nullptr);
  Eigen::Vector2d px(-1, -1);
  const bool in_front = ProjectPoint(cam, X_AR, cmd.state, item.p_AI, &px);
  const CameraIntrinsics& K = cam.IntrinsicsAt(cmd.state.zoom);
  const Eigen::Vector3d p_R = X_AR.inverse() * item.p_AI;
  ordered_json j;
  j["item"] = item.id;
  j["checkpoint"] = cp.id;
  j["pan_deg"] = cmd.state.pan * kRadToDeg;
  j["tilt_deg"] = cmd.state.tilt * kRadToDeg;
  j["zoom"] = cmd.state.zoom;
  j["ideal_pan_deg"] = ideal.pan * kRadToDeg;
  j["ideal_tilt_deg"] = ideal.tilt * kRadToDeg;
  j["reachable"] = cmd.reachable;
  j["pixel"] = in_front ? ordered_json::array({px.x(), px.y()}) : ordered_json::array();
  j["principal_point"] = ordered_json::array({K.cx, K.cy});
  j["image_size"] = ordered_json::array({K.width, K.height});
  j["distance_m"] = (p_R - cam.t_RM).norm();
  j["believed_X_AR"] = ToRowMajor(X_AR);
  return j;
}

}  // namespace preflight::cli
