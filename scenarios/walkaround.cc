#include "scenarios/walkaround.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <stdexcept>

#include "assets/a320.h"
#include "scenarios/json_util.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/frames.h"
#include "sim/pointing.h"
#include "sim/rng.h"

namespace preflight {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::ordered_json;
/// The loop is the robot's; the harness stops a runaway one (a bug, not an outcome).
constexpr int kMaxImagesPerItem = 64;

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool SameState(const PtzState& a, const PtzState& b) { return a.pan == b.pan && a.tilt == b.tilt && a.zoom == b.zoom; }

// Rotation angle (deg) and translation distance (mm) between two camera poses.
void PoseError(const Eigen::Isometry3d& X_A, const Eigen::Isometry3d& X_B, double* t_mm, double* r_deg) {
  *t_mm = (X_A.translation() - X_B.translation()).norm() * 1e3;
  const Eigen::AngleAxisd aa(X_A.linear().transpose() * X_B.linear());
  *r_deg = std::abs(aa.angle()) / kDegToRad;
}

// IoU of a polygon (pixels) with the pixels where `mask` is set.
double PolygonIou(const std::vector<Eigen::Vector2d>& polygon, const std::vector<uint8_t>& mask, int w, int h,
                  int mask_pixels) {
  if (polygon.size() < 3) return 0.0;
  cv::Mat poly(h, w, CV_8U, cv::Scalar(0));
  std::vector<cv::Point> pts;
  pts.reserve(polygon.size());
  for (const auto& p : polygon) pts.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  cv::fillPoly(poly, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(1));
  int inter = 0, det = 0;
  for (int i = 0; i < w * h; ++i) {
    const bool d = poly.data[i] != 0;
    det += d;
    inter += d && mask[i];
  }
  const int uni = det + mask_pixels - inter;
  return uni > 0 ? static_cast<double>(inter) / uni : 0.0;
}

// Item types whose true region is everything inside their outline: a static port is its red
// frame and what the frame encloses (the skin between frame and plate is no part, but a detection
// of the frame's square is the item, §3.7.1.1).
bool FillsItsOutline(ItemType type) { return type == ItemType::kStaticPort; }

// A wheel chock is judged on the window the robot searched (thesis §3.7.3: the lower part of the
// tyre and the ground in front of it), and a removed chock has no pixels: its "detection" scores
// 1 when that window holds half of the chock's visible pixels or, with none visible (removed,
// hidden behind the tyre), the true projection of the chock's catalog place; else 0.
bool ChockScored(ItemType type) { return type == ItemType::kWheelChock; }

double ChockWindowScore(const std::vector<Eigen::Vector2d>& polygon, const std::vector<uint8_t>& mask, int w, int h,
                        int mask_pixels, const CatalogItem& item, const ViewPlan& plan) {
  if (polygon.size() < 3) return 0.0;
  std::vector<cv::Point> pts;
  for (const auto& p : polygon) pts.emplace_back(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
  if (mask_pixels > 0) {
    cv::Mat poly(h, w, CV_8U, cv::Scalar(0));
    cv::fillPoly(poly, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(1));
    int inter = 0;
    for (int i = 0; i < w * h; ++i) inter += poly.data[i] && mask[i];
    return 2.0 * inter >= mask_pixels ? 1.0 : 0.0;
  }
  Eigen::Vector2d px;
  if (!plan.K.Project(plan.X_AC_true.inverse() * item.p_AI, &px)) return 0.0;
  return cv::pointPolygonTest(pts, cv::Point2f(static_cast<float>(px.x()), static_cast<float>(px.y())), false) >= 0 ? 1.0 : 0.0;
}

// Fills the holes of a 0/1 mask (every external contour filled); returns the new pixel count.
int FillHoles(std::vector<uint8_t>* mask, int w, int h) {
  cv::Mat m(h, w, CV_8U, mask->data());
  std::vector<std::vector<cv::Point>> cs;
  cv::findContours(m.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::drawContours(m, cs, -1, cv::Scalar(1), cv::FILLED);
  return cv::countNonZero(m);
}

}  // namespace

const char* DetectionClassName(DetectionClass c) {
  switch (c) {
    case DetectionClass::kSuccess: return "success";
    case DetectionClass::kFalse: return "false";
    case DetectionClass::kNotFound: return "not_found";
  }
  return "?";
}

bool TruthIrregular(ItemType type, const ItemState& state, Verification v) {
  switch (type) {
    case ItemType::kOxygenBay:
      if (v == Verification::kClosedOpen) return state.name == "open";
      if (v == Verification::kLatchedUnlatched) return state.name != "closed_latched";  // open ⇒ not latched
      break;
    case ItemType::kPitotProbe:
      if (v == Verification::kIntactBroken) return state.name == "broken";
      if (v == Verification::kRemovedInPlace) return state.name == "covered";
      break;
    default:
      return !IsRegular(type, state);
  }
  throw std::logic_error("TruthIrregular: " + ToString(type) + " has no verification " + ToString(v));
}

bool WalkaroundOptions::IsValid(std::string* error) const { return acquisition.IsValid(error); }

std::string ItemVerdictJson(const ItemInspection& r) {
  ordered_json j;
  j["format"] = "preflight-item-verdict/1";
  j["item_id"] = r.item_id;
  j["type"] = ToString(r.type);
  j["checkpoint"] = r.checkpoint_id;
  j["found"] = r.found;
  j["reason"] = r.reason;
  ordered_json vs = ordered_json::array();
  for (const Verdict& v : r.verdicts) {
    vs.push_back({{"verification", ToString(v.type)},
                  {"outcome", OutcomeName(v.outcome)},
                  {"score", v.score},
                  {"threshold", v.threshold},
                  {"image_index", v.image_index},
                  {"roi", PixelsJson(v.roi)},
                  {"reason", v.reason}});
  }
  j["verdicts"] = vs;
  ordered_json im = ordered_json::array();
  for (const ImageRecord& i : r.images) {
    im.push_back({{"purpose", i.purpose},
                  {"pan_deg", i.commanded.pan / kDegToRad},
                  {"tilt_deg", i.commanded.tilt / kDegToRad},
                  {"zoom", i.commanded.zoom},
                  {"found", i.detection.found},
                  {"score", i.detection.score},
                  {"centre_px", {i.detection.centre_px.x(), i.detection.centre_px.y()}},
                  {"contour_px", PixelsJson(i.detection.contour_px)},
                  {"reason", i.detection.reason}});
  }
  j["images"] = im;
  j["pose"] = {{"ok", r.pose.ok},
               {"image_index", r.pose.image_index},
               {"X_AC", Matrix4RowMajor(r.pose.X_AC)},
               {"X_AR", Matrix4RowMajor(r.pose.X_AR)},
               {"reprojection_rms_px", r.pose.reprojection_rms_px},
               {"points", r.pose.points},
               {"reason", r.pose.reason}};
  return j.dump(2) + "\n";
}

RobotPrior MakeRobotPrior(const CaseRecord& record) {
  const ResolvedWorld& world = record.world;
  RobotPrior p;
  p.camera = WorldPtzCamera(world);
  p.catalog = WorldBelievedCatalog(world, record.seed);
  A320Params assumed = WorldA320Params(world);
  assumed.height_offset = world.aircraft.prior.assumed_height_offset_m;
  Aircraft nominal = BuildA320(assumed, {});
  for (Part& part : nominal.model.parts) {
    if (part.item_id.empty()) {
      p.cad.parts.push_back(std::move(part));
      continue;
    }
    const CatalogItem* believed = p.catalog.FindItem(part.item_id);
    const CatalogItem* cad_item = nominal.catalog.FindItem(part.item_id);
    if (!believed || !cad_item || !believed->in_cad_prior) continue;
    const Eigen::Vector3f shift = (believed->p_AI - cad_item->p_AI).cast<float>();
    for (Eigen::Vector3f& v : part.mesh.positions) v += shift;
    p.cad.parts.push_back(std::move(part));
  }
  return p;
}

std::vector<std::pair<std::string, std::string>> WalkaroundPlan(const CaseRecord& record, const Catalog& catalog,
                                                                std::vector<std::string>* not_inspected) {
  std::vector<std::pair<std::string, std::string>> out;
  std::set<std::string> in_world;
  for (const Station& s : record.world.stations) in_world.insert(s.id);
  for (const Checkpoint& cp : catalog.checkpoints) {
    if (!in_world.count(cp.id)) continue;
    for (const std::string& id : cp.items) {
      const CatalogItem* it = catalog.FindItem(id);
      if (!it || it->strategy == Strategy::kCloud) continue;
      if (HasImageInspector(it->type))
        out.emplace_back(cp.id, id);
      else if (not_inspected)
        not_inspected->push_back(cp.id + "/" + id);
    }
  }
  return out;
}

ItemOutcome RunItem(ViewRenderer& renderer, const CaseRecord& record, const std::string& case_id,
                    const WalkaroundPrior& prior, const PtzCameraConfig& camera, const std::string& station_id,
                    const std::string& item_id, const WalkaroundOptions& options) {
  const ResolvedWorld& world = record.world;
  const Station& station = FindStation(world, station_id);
  const Aircraft& ac = renderer.aircraft();
  const CatalogItem& true_item = ac.catalog.Item(item_id);
  ItemOutcome out;
  out.checkpoint_id = station.id;
  out.item_id = item_id;
  out.type = true_item.type;

  // Instance ids of the item's parts (the truth mask).
  std::vector<uint8_t> is_item(65536, 0);
  for (size_t i = 0; i < ac.model.parts.size(); ++i)
    if (ac.model.parts[i].item_id == item_id) is_item[i + 1] = 1;

  ItemAcquisition acq(prior, BelievedPoseOf(station), station.id, item_id, options.acquisition);
  double inspect_s = 0, render_s = 0;
  auto t0 = Clock::now();
  ItemAcquisition::ImageRequest req = acq.Next(nullptr);
  inspect_s += Seconds(t0);
  std::vector<std::vector<uint8_t>> masks;
  std::vector<int> mask_pixels;
  int capture = 0;
  PtzState last{};
  while (!req.done) {
    const int k = static_cast<int>(out.images.size());
    if (k >= kMaxImagesPerItem)
      throw std::logic_error("walk-around: the robot asked for more than " + std::to_string(kMaxImagesPerItem) +
                             " images of " + item_id);
    capture = (k > 0 && SameState(req.ptz, last)) ? capture + 1 : 0;
    last = req.ptz;
    WalkImage wi;
    wi.purpose = req.purpose;
    wi.plan = PlanView(record, camera, station.id, item_id + "/" + std::to_string(k), req.ptz, capture);
    t0 = Clock::now();
    RenderedView rv = renderer.Render(wi.plan);
    render_s += Seconds(t0);
    wi.image_hash = Hex64(HashBytes(std::string_view(reinterpret_cast<const char*>(rv.photo.data.data()),
                                                     rv.photo.data.size())));
    wi.exposure_ev = rv.effects.exposure_ev;
    wi.auto_exposure = rv.auto_exposure;
    wi.sun_angle_deg = rv.sun_angle_deg;
    wi.sun_visible_fraction = rv.sun_visible_fraction;
    wi.veil_rgb = {rv.effects.veil_rgb[0], rv.effects.veil_rgb[1], rv.effects.veil_rgb[2]};
    std::vector<uint8_t> mask(rv.frame.instance.size());
    int px = 0;
    int x0 = rv.frame.width, y0 = rv.frame.height, x1 = -1, y1 = -1;
    for (size_t i = 0; i < mask.size(); ++i) {
      mask[i] = is_item[rv.frame.instance[i]];
      if (mask[i]) {
        ++px;
        const int x = static_cast<int>(i % rv.frame.width), y = static_cast<int>(i / rv.frame.width);
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
    }
    if (px && FillsItsOutline(true_item.type)) px = FillHoles(&mask, rv.frame.width, rv.frame.height);
    wi.item_pixels = px;
    if (px) wi.item_bbox = {x0, y0, x1, y1};
    t0 = Clock::now();
    req = acq.Next(&rv.photo);
    inspect_s += Seconds(t0);
    if (options.keep_images) {
      wi.photo = std::move(rv.photo);
    }
    masks.push_back(std::move(mask));
    mask_pixels.push_back(px);
    out.images.push_back(std::move(wi));
  }
  out.result = acq.result();
  out.render_s = render_s;
  out.inspect_s = inspect_s;
  const int W = camera.calibration.front().intrinsics.width, H = camera.calibration.front().intrinsics.height;
  for (size_t k = 0; k < out.images.size() && k < out.result.images.size(); ++k) {
    const Detection& d = out.result.images[k].detection;
    if (!d.found) continue;
    out.images[k].detection_iou = ChockScored(true_item.type)
                                      ? ChockWindowScore(d.contour_px, masks[k], W, H, mask_pixels[k], true_item, out.images[k].plan)
                                      : PolygonIou(d.contour_px, masks[k], W, H, mask_pixels[k]);
  }

  // --- scores (§3.2) --------------------------------------------------------------------------
  const ItemState& state = world.items.at(item_id);
  for (Verification v : true_item.verifications) {
    VerdictScore s;
    s.case_id = case_id;
    s.checkpoint_id = station.id;
    s.item_id = item_id;
    s.item_type = ToString(true_item.type);
    s.verification = VerificationSlug(v);
    s.true_state = state.ToString();
    s.truth_irregular = TruthIrregular(true_item.type, state, v);
    s.images = static_cast<int>(out.images.size());
    const Verdict* verdict = nullptr;
    for (const Verdict& x : out.result.verdicts)
      if (x.type == v) verdict = &x;
    Outcome outcome = verdict ? verdict->outcome : Outcome::kNotFound;
    s.outcome = OutcomeName(outcome);
    if (verdict) s.score = verdict->score, s.threshold = verdict->threshold, s.reason = verdict->reason;
    const int k = verdict ? verdict->image_index : -1;
    DetectionClass dc = DetectionClass::kNotFound;
    if (k >= 0 && k < static_cast<int>(out.images.size()) && k < static_cast<int>(out.result.images.size()) &&
        out.result.images[k].detection.found) {
      s.detection_iou = out.images[k].detection_iou;
      dc = s.detection_iou >= kDetectionIou ? DetectionClass::kSuccess : DetectionClass::kFalse;
    }
    if (outcome == Outcome::kNotFound) dc = DetectionClass::kNotFound;
    s.detection = DetectionClassName(dc);
    if (outcome != Outcome::kNotFound) {
      const bool said_irregular = outcome == Outcome::kIrregular;
      s.tp = said_irregular && s.truth_irregular;
      s.fp = said_irregular && !s.truth_irregular;
      s.tn = !said_irregular && !s.truth_irregular;
      s.fn = !said_irregular && s.truth_irregular;
    }
    if (k >= 0 && k < static_cast<int>(out.images.size())) {
      const WalkImage& wi = out.images[k];
      const Eigen::Isometry3d X_AC_robot = X_AC(*prior.camera, BelievedPoseOf(station), wi.plan.desired);
      PoseError(X_AC_robot, wi.plan.X_AC_true, &s.believed_translation_err_mm, &s.believed_rotation_err_deg);
      if (out.result.pose.ok && out.result.pose.image_index == k)
        PoseError(out.result.pose.X_AC, wi.plan.X_AC_true, &s.pose_translation_err_mm, &s.pose_rotation_err_deg);
    }
    const std::string what = ToString(v) + " of " + item_id + " (" + s.true_state + ")";
    if (s.fn) out.failures.push_back("missed irregular " + what + ": reported regular");
    if (s.fp) out.failures.push_back("false alarm on " + what);
    if (dc == DetectionClass::kFalse)
      out.failures.push_back("false detection for " + what + " (IoU " +
                             std::to_string(static_cast<int>(std::lround(100 * s.detection_iou))) + " %)");
    if (dc == DetectionClass::kNotFound) out.failures.push_back("not found: " + what);
    out.scores.push_back(std::move(s));
  }
  return out;
}

}  // namespace preflight
