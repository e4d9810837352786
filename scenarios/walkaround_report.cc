#include "scenarios/walkaround_report.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "scenarios/html.h"
#include "scenarios/json_util.h"
#include "sim/files.h"
#include "sim/frames.h"
#include "sim/rng.h"

namespace preflight {
namespace {

using Json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Json Num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

std::string F(double v, int prec) {
  if (!std::isfinite(v)) return "–";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}

std::string Pct(double v) { return std::isfinite(v) ? F(100.0 * v, 1) + " %" : "–"; }

struct Counts {
  int items = 0, success = 0, false_det = 0, not_found = 0, images = 0;
  int tp = 0, fp = 0, tn = 0, fn = 0;
  double pose_t_max = kNaN, pose_r_max = kNaN;
  std::map<std::string, std::array<int, 4>> by_verif;  // tp fp tn fn
};

double Rate(int num, int den) { return den > 0 ? static_cast<double>(num) / den : kNaN; }

// The item's detection class: that of its first verification's decision image.
std::string ItemDetection(const ItemOutcome& it) { return it.scores.empty() ? "not_found" : it.scores.front().detection; }

void AddItem(Counts* c, const ItemOutcome& it) {
  ++c->items;
  c->images += static_cast<int>(it.images.size());
  const std::string d = ItemDetection(it);
  c->success += d == "success";
  c->false_det += d == "false";
  c->not_found += d == "not_found";
  for (const VerdictScore& s : it.scores) {
    c->tp += s.tp, c->fp += s.fp, c->tn += s.tn, c->fn += s.fn;
    auto& v = c->by_verif[s.verification];
    v[0] += s.tp, v[1] += s.fp, v[2] += s.tn, v[3] += s.fn;
    if (std::isfinite(s.pose_translation_err_mm)) {
      c->pose_t_max = std::isfinite(c->pose_t_max) ? std::max(c->pose_t_max, s.pose_translation_err_mm)
                                                   : s.pose_translation_err_mm;
      c->pose_r_max = std::isfinite(c->pose_r_max) ? std::max(c->pose_r_max, s.pose_rotation_err_deg)
                                                   : s.pose_rotation_err_deg;
    }
  }
}

void Emit(const std::string& sec, const Counts& c, std::map<std::string, double>* out) {
  auto& o = *out;
  o[sec + ".items"] = c.items;
  o[sec + ".detection"] = Rate(c.success, c.items);
  o[sec + ".false_detection"] = Rate(c.false_det, c.items);
  o[sec + ".not_found"] = Rate(c.not_found, c.items);
  o[sec + ".tp"] = c.tp, o[sec + ".fp"] = c.fp, o[sec + ".tn"] = c.tn, o[sec + ".fn"] = c.fn;
  o[sec + ".fpr"] = Rate(c.fp, c.fp + c.tn);
  o[sec + ".fnr"] = Rate(c.fn, c.fn + c.tp);
  o[sec + ".pose_translation_err_max_mm"] = c.pose_t_max;
  o[sec + ".pose_rotation_err_max_deg"] = c.pose_r_max;
  o[sec + ".images_mean"] = Rate(c.images, c.items);
  for (const auto& [v, n] : c.by_verif) {
    const std::string p = sec + "." + v + ".";
    o[p + "tp"] = n[0], o[p + "fp"] = n[1], o[p + "tn"] = n[2], o[p + "fn"] = n[3];
    o[p + "fpr"] = Rate(n[1], n[1] + n[2]);
    o[p + "fnr"] = Rate(n[3], n[3] + n[0]);
  }
}

Json ScoreJson(const VerdictScore& s) {
  return {{"case_id", s.case_id},
          {"checkpoint", s.checkpoint_id},
          {"item_id", s.item_id},
          {"item_type", s.item_type},
          {"verification", s.verification},
          {"true_state", s.true_state},
          {"truth_irregular", s.truth_irregular},
          {"outcome", s.outcome},
          {"detection", s.detection},
          {"detection_iou", Num(s.detection_iou)},
          {"tp", s.tp},
          {"fp", s.fp},
          {"tn", s.tn},
          {"fn", s.fn},
          {"score", Num(s.score)},
          {"threshold", Num(s.threshold)},
          {"images", s.images},
          {"believed_translation_err_mm", Num(s.believed_translation_err_mm)},
          {"believed_rotation_err_deg", Num(s.believed_rotation_err_deg)},
          {"pose_translation_err_mm", Num(s.pose_translation_err_mm)},
          {"pose_rotation_err_deg", Num(s.pose_rotation_err_deg)},
          {"reason", s.reason}};
}

// Thesis figures per item type (SPEC §6 "results to beat"; thesis Tables 3.2–3.8).
struct ThesisRow {
  std::string detection;
  std::map<std::string, std::pair<std::string, std::string>> fpr_fnr;  // by verification slug
};
const std::map<std::string, ThesisRow>& ThesisTable() {
  static const std::map<std::string, ThesisRow> t = {
      {"oxygen_bay", {"95 % (60/63)", {{"closed_open", {"0 %", "0 %"}}, {"latched_unlatched", {"4.6 %", "0 %"}}}}},
      {"radome_latch", {"100 %", {{"latched_unlatched", {"0 %", "0 %"}}}}},
      {"air_inlet_vent", {"100 %", {{"closed_open", {"0 %", "0 %"}}}}},
      {"engine", {"100 %", {{"clear_unclear", {"16 %", "0 %"}}}}},
      {"pitot_probe", {"100 % (cover)", {}}},
      {"static_port", {"92 % (7.2 % not found, 0.8 % false)", {{"uncovered_covered", {"4 %", "0 %"}}}}},
      {"tyre", {"98.3 %", {{"usable_used", {"7 %", "0 %"}}}}},
  };
  return t;
}

cv::Scalar Bgr(int r, int g, int b) { return cv::Scalar(b, g, r); }

void DrawPoly(cv::Mat* m, const std::vector<Eigen::Vector2d>& pts, const cv::Scalar& c, int thick, double scale) {
  if (pts.size() < 2) return;
  std::vector<cv::Point> p;
  for (const auto& q : pts)
    if (std::isfinite(q.x()) && std::isfinite(q.y()))
      p.emplace_back(static_cast<int>(std::lround(q.x() * scale)), static_cast<int>(std::lround(q.y() * scale)));
  if (p.size() >= 2) cv::polylines(*m, std::vector<std::vector<cv::Point>>{p}, true, c, thick, cv::LINE_AA);
}

}  // namespace

std::map<std::string, double> WalkaroundValues(const std::vector<const ItemOutcome*>& items) {
  std::map<std::string, Counts> by_type;
  Counts all;
  for (const ItemOutcome* it : items) {
    AddItem(&all, *it);
    AddItem(&by_type[ToString(it->type)], *it);
  }
  std::map<std::string, double> out;
  Emit("walkaround", all, &out);
  for (const auto& [t, c] : by_type) Emit(t, c, &out);
  return out;
}

std::string WalkaroundJson(const std::map<std::string, double>& values, const std::vector<const ItemOutcome*>& items,
                           const std::vector<std::string>& not_inspected) {
  Json j;
  Json totals = Json::object();
  for (const auto& [k, v] : values) totals[k] = Num(v);
  j["totals"] = std::move(totals);
  Json rows = Json::array();
  Json timings = Json::array();
  for (const ItemOutcome* it : items) {
    for (const VerdictScore& s : it->scores) rows.push_back(ScoreJson(s));
    Json t = {{"case_id", it->scores.empty() ? "" : it->scores.front().case_id},
              {"checkpoint", it->checkpoint_id},
              {"item_id", it->item_id},
              {"render_s", it->render_s},
              {"inspect_s", it->inspect_s}};
    Json stages = Json::object();
    for (const ImageRecord& r : it->result.images)
      for (const auto& [k, v] : r.timings_s) stages[k] = stages.contains(k) ? stages[k].get<double>() + v : v;
    t["stages_s"] = std::move(stages);
    timings.push_back(std::move(t));
  }
  j["verdicts"] = std::move(rows);
  j["not_inspected"] = not_inspected;
  j["timings"] = std::move(timings);
  return j.dump();
}

std::vector<JUnitCase> WalkaroundJUnit(const std::vector<std::pair<std::string, const ItemOutcome*>>& items) {
  std::vector<JUnitCase> out;
  for (const auto& [case_id, it] : items) {
    JUnitCase c;
    c.classname = case_id;
    c.name = it->checkpoint_id + "/" + it->item_id;
    c.time_s = it->inspect_s;
    c.failures = it->failures;
    std::string so;
    for (const VerdictScore& s : it->scores)
      so += s.verification + ": " + s.outcome + " (truth " + (s.truth_irregular ? "irregular" : "regular") +
            ", state " + s.true_state + ", detection " + s.detection + ", IoU " + F(s.detection_iou, 2) + "); ";
    c.system_out = so + std::to_string(it->images.size()) + " images";
    out.push_back(std::move(c));
  }
  return out;
}

ViewHashes HashesOf(const ItemOutcome& item) {
  ViewHashes h;
  for (const WalkImage& w : item.images) h.images.push_back(w.image_hash);
  h.verdict = Hex64(HashBytes(ItemVerdictJson(item.result)));
  return h;
}

std::string ItemOverlayJpeg(const ItemOutcome& item, size_t k) {
  const WalkImage& w = item.images.at(k);
  if (w.photo.data.empty()) return "";
  const cv::Mat rgb(w.photo.height, w.photo.width, CV_8UC3, const_cast<uint8_t*>(w.photo.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  const double s = 0.5;
  cv::Mat small;
  cv::resize(bgr, small, cv::Size(), s, s, cv::INTER_AREA);
  const ImageRecord* r = k < item.result.images.size() ? &item.result.images[k] : nullptr;
  if (r) {
    DrawPoly(&small, r->projected_outline_px, Bgr(255, 220, 0), 1, s);
    DrawPoly(&small, r->reprojected_outline_px, Bgr(0, 220, 255), 1, s);
    const bool false_det = std::isfinite(w.detection_iou) && w.detection_iou < kDetectionIou;
    DrawPoly(&small, r->detection.contour_px, false_det ? Bgr(255, 40, 40) : Bgr(40, 230, 40), 2, s);
  }
  if (w.item_bbox[2] >= w.item_bbox[0])
    cv::rectangle(small, cv::Point(static_cast<int>(w.item_bbox[0] * s), static_cast<int>(w.item_bbox[1] * s)),
                  cv::Point(static_cast<int>(w.item_bbox[2] * s), static_cast<int>(w.item_bbox[3] * s)),
                  Bgr(255, 255, 255), 1);
  int y = 22;
  auto text = [&](const std::string& t, const cv::Scalar& c) {
    cv::putText(small, t, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, 0.55, Bgr(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(small, t, cv::Point(10, y), cv::FONT_HERSHEY_SIMPLEX, 0.55, c, 1, cv::LINE_AA);
    y += 22;
  };
  text(item.checkpoint_id + " " + item.item_id + " image " + std::to_string(k) + " (" + w.purpose + "), zoom " +
           F(w.plan.command.state.zoom, 0) + ", IoU " +
           (std::isfinite(w.detection_iou) ? F(w.detection_iou, 2) : std::string("n/a (nothing detected)")),
       Bgr(255, 255, 255));
  for (const VerdictScore& v : item.scores) {
    const bool bad = v.fn || v.fp;
    text(v.verification + ": " + v.outcome + " (truth " + (v.truth_irregular ? "irregular" : "regular") + ")",
         bad ? Bgr(255, 60, 60) : Bgr(120, 255, 120));
  }
  text("yellow: CAD from believed pose, cyan: re-estimated, green/red: detection, white: true bbox",
       Bgr(230, 230, 230));
  std::vector<uint8_t> buf;
  cv::imencode(".jpg", small, buf, {cv::IMWRITE_JPEG_QUALITY, 85});
  return std::string(buf.begin(), buf.end());
}

std::string WriteItemFolder(StagedDir* dir, const std::string& prefix, const std::string& case_id,
                            const ItemOutcome& item) {
  const std::string rel =
      "views/" + SafePathComponent(case_id) + "/" + SafePathComponent(item.checkpoint_id) + "/" + SafePathComponent(item.item_id);
  Json images = Json::array();
  for (size_t k = 0; k < item.images.size(); ++k) {
    const WalkImage& w = item.images[k];
    if (!w.photo.data.empty()) {
      std::vector<uint8_t> png;
      const cv::Mat rgb(w.photo.height, w.photo.width, CV_8UC3, const_cast<uint8_t*>(w.photo.data.data()));
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      cv::imencode(".png", bgr, png);
      dir->Write(prefix + rel + "/image_" + std::to_string(k) + ".png", std::string(png.begin(), png.end()));
      dir->Write(prefix + rel + "/overlay_" + std::to_string(k) + ".jpg", ItemOverlayJpeg(item, k));
    }
    const ViewPlan& p = w.plan;
    images.push_back({{"purpose", w.purpose},
                      {"view", p.view},
                      {"commanded", {{"pan_deg", p.desired.pan / kDegToRad}, {"tilt_deg", p.desired.tilt / kDegToRad}, {"zoom", p.desired.zoom}}},
                      {"achieved", {{"pan_deg", p.command.state.pan / kDegToRad}, {"tilt_deg", p.command.state.tilt / kDegToRad}, {"zoom", p.command.state.zoom}}},
                      {"reachable", p.command.reachable},
                      {"focus_settled", p.focus_settled},
                      {"X_AC_true", Matrix4RowMajor(p.X_AC_true)},
                      {"effects_seed", p.effects_seed},
                      {"exposure_ev", w.exposure_ev},
                      {"auto_exposure", {{"enabled", w.auto_exposure.enabled}, {"meter", w.auto_exposure.meter},
                                         {"error_ev", w.auto_exposure.error_ev}, {"correction_ev", w.auto_exposure.correction_ev},
                                         {"clipped_fraction", w.auto_exposure.clipped_fraction}}},
                      {"veiling_glare", {{"sun_angle_deg", w.sun_angle_deg}, {"sun_visible_fraction", w.sun_visible_fraction},
                                         {"veil_rgb", {w.veil_rgb[0], w.veil_rgb[1], w.veil_rgb[2]}}}},
                      {"image_hash", w.image_hash},
                      {"item_pixels", w.item_pixels},
                      {"item_bbox", {w.item_bbox[0], w.item_bbox[1], w.item_bbox[2], w.item_bbox[3]}},
                      {"detection_iou", Num(w.detection_iou)}});
  }
  Json j;
  j["format"] = "preflight-item/1";
  j["case_id"] = case_id;
  j["checkpoint"] = item.checkpoint_id;
  j["item_id"] = item.item_id;
  j["images"] = std::move(images);
  Json sc = Json::array();
  for (const VerdictScore& s : item.scores) sc.push_back(ScoreJson(s));
  j["scores"] = std::move(sc);
  j["failures"] = item.failures;
  j["verdict"] = Json::parse(ItemVerdictJson(item.result));
  dir->Write(prefix + rel + "/item.json", j.dump(2) + "\n");
  return rel;
}

std::string WalkaroundHtml(const std::map<std::string, double>& values,
                           const std::vector<std::pair<std::string, const ItemOutcome*>>& items,
                           const std::vector<std::vector<std::string>>& pictures,
                           const std::vector<std::string>& failure_records,
                           const std::vector<std::string>& not_inspected) {
  auto V = [&values](const std::string& k) {
    const auto it = values.find(k);
    return it == values.end() ? kNaN : it->second;
  };
  std::ostringstream b;
  b << "<h2>Walk-around (thesis chapter 3)</h2>";
  b << "<p>For every item, the robot's acquisition loop (inspect/image) points blind from its <em>believed</em> "
       "pose, detects, re-centres, zooms and inspects; every image is rendered from the TRUE pose with the PTZ "
       "state the camera really reached, through the effects chain. Scores as thesis §3.2: a detection is a "
       "success when its region overlaps the item's true visible mask with IoU ≥ "
    << F(kDetectionIou, 1)
    << ", false otherwise; FPR = FP/(FP+TN) (false alarms), FNR = FN/(FN+TP) (missed irregular items, "
       "critical). Pose: the camera pose the robot re-estimated (PnP) against the TRUE camera pose.</p>";
  std::set<std::string> types;
  for (const auto& [c, it] : items) types.insert(ToString(it->type));
  for (const std::string& t : types) {
    const auto th = ThesisTable().find(t);
    b << "<h3>" << HtmlEscape(t) << " (cf. thesis Tables 3.2–3.8)</h3>";
    std::vector<std::vector<std::string>> rows;
    rows.push_back({"detection success", Pct(V(t + ".detection")),
                    th == ThesisTable().end() ? "–" : th->second.detection,
                    F(V(t + ".items"), 0) + " items; false " + Pct(V(t + ".false_detection")) + ", not found " +
                        Pct(V(t + ".not_found"))});
    std::set<std::string> verifs;
    for (const auto& [c, it] : items)
      if (ToString(it->type) == t)
        for (const VerdictScore& s : it->scores) verifs.insert(s.verification);
    for (const std::string& v : verifs) {
      const std::string p = t + "." + v + ".";
      std::string thesis = "–";
      if (th != ThesisTable().end()) {
        const auto f = th->second.fpr_fnr.find(v);
        if (f != th->second.fpr_fnr.end()) thesis = "FPR " + f->second.first + ", FNR " + f->second.second;
      }
      rows.push_back({v + " FPR / FNR", Pct(V(p + "fpr")) + " / " + Pct(V(p + "fnr")), thesis,
                      "TP " + F(V(p + "tp"), 0) + ", FP " + F(V(p + "fp"), 0) + ", TN " + F(V(p + "tn"), 0) +
                          ", FN " + F(V(p + "fn"), 0)});
    }
    rows.push_back({"re-estimated camera pose, worst", F(V(t + ".pose_translation_err_max_mm"), 1) + " mm / " +
                                                          F(V(t + ".pose_rotation_err_max_deg"), 2) + "°",
                    "– (no ground truth on a tarmac)", "images per item " + F(V(t + ".images_mean"), 2)});
    b << HtmlTable({"", "preflight", "thesis (real images)", "counts"}, rows);
  }
  {
    // By true state (e.g. the opening angle): how often each verification was called irregular,
    // among the items whose decision image was a successful detection — the curve "smallest
    // opening the robot can be trusted to see".
    struct Row {
      int items = 0, detected = 0;
      std::map<std::string, std::pair<int, int>> irregular_of;  // verification -> (said irregular, decided)
    };
    std::map<std::pair<std::string, std::string>, Row> by_state;
    for (const auto& [c, it] : items) {
      if (it->scores.empty()) continue;
      Row& r = by_state[{ToString(it->type), it->scores.front().true_state}];
      ++r.items;
      const bool det = it->scores.front().detection == "success";
      r.detected += det;
      if (!det) continue;
      for (const VerdictScore& s : it->scores) {
        auto& p = r.irregular_of[s.verification];
        p.first += s.outcome == "irregular";
        p.second += s.outcome != "not_found";
      }
    }
    std::vector<std::vector<std::string>> rows;
    for (const auto& [key, r] : by_state) {
      std::string calls;
      for (const auto& [v, p] : r.irregular_of)
        calls += (calls.empty() ? "" : "; ") + v + " irregular " + std::to_string(p.first) + "/" + std::to_string(p.second);
      rows.push_back({key.first, key.second, std::to_string(r.items),
                      std::to_string(r.detected) + " (" + Pct(Rate(r.detected, r.items)) + ")", calls});
    }
    b << "<h3>By true state</h3>";
    b << HtmlTable({"type", "true state", "items", "detected", "verdicts among the detected"}, rows);
  }
  {
    std::vector<std::vector<std::string>> rows;
    for (const auto& [c, it] : items)
      for (const VerdictScore& s : it->scores)
        rows.push_back({c, s.checkpoint_id, s.item_id, s.verification, s.true_state, s.outcome, s.detection,
                        F(s.detection_iou, 2), F(s.score, 2) + " / " + F(s.threshold, 2), std::to_string(s.images),
                        F(s.believed_translation_err_mm, 0) + " → " + F(s.pose_translation_err_mm, 0),
                        s.fn ? "MISSED" : s.fp ? "FALSE ALARM" : s.detection == "success" ? "ok" : s.detection});
    b << "<h3>Items</h3>";
    b << HtmlTable({"case", "checkpoint", "item", "verification", "true state", "verdict", "detection", "IoU",
                    "score / threshold", "images", "camera error mm (believed → re-estimated)", ""},
                   rows);
  }
  if (!not_inspected.empty()) {
    b << "<p>Not inspected (no image inspector yet): ";
    for (size_t i = 0; i < not_inspected.size(); ++i) b << (i ? ", " : "") << HtmlEscape(not_inspected[i]);
    b << ".</p>";
  }
  for (size_t i = 0; i < items.size() && i < pictures.size(); ++i) {
    if (pictures[i].empty()) continue;
    const ItemOutcome& it = *items[i].second;
    b << "<div style='margin:8px 0'><b>" << HtmlEscape(items[i].first + " / " + it.checkpoint_id + " / " + it.item_id)
      << "</b>";
    for (const auto& f : it.failures) b << "<br><span style='color:#c00'>" << HtmlEscape(f) << "</span>";
    if (i < failure_records.size() && !failure_records[i].empty())
      b << "<br>replay: <code>preflight reproduce " << HtmlEscape(failure_records[i]) << " --out DIR</code>";
    b << "<br>";
    for (const std::string& p : pictures[i]) b << "<img src='" << HtmlEscape(p) << "' width='480' style='margin:2px'>";
    b << "</div>";
  }
  return b.str();
}

}  // namespace preflight
