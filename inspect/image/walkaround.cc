// The walk-around acquisition loop (thesis §3.1) as a pure step machine (walkaround.h).

#include "inspect/image/walkaround.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "inspect/image/cad_projection.h"
#include "inspect/image/item_inspector.h"
#include "sim/error.h"
#include "sim/frames.h"
#include "sim/pointing.h"

namespace preflight {

const char* OutcomeName(Outcome o) {
  switch (o) {
    case Outcome::kRegular: return "regular";
    case Outcome::kIrregular: return "irregular";
    case Outcome::kNotFound: return "not_found";
  }
  return "?";
}

bool AcquisitionOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(wide_zoom >= 1.0) || !std::isfinite(wide_zoom)) return fail("wide_zoom must be >= 1, got " + std::to_string(wide_zoom));
  if (max_images < 1) return fail("max_images must be >= 1, got " + std::to_string(max_images));
  if (refocus_retries < 0) return fail("refocus_retries must be >= 0, got " + std::to_string(refocus_retries));
  if (!(min_sharpness >= 0)) return fail("min_sharpness must be >= 0, got " + std::to_string(min_sharpness));
  if (!(pose_error_m >= 0)) return fail("pose_error_m must be >= 0, got " + std::to_string(pose_error_m));
  if (!(heading_error_rad >= 0) || heading_error_rad >= M_PI / 2)
    return fail("heading_error_rad must be in [0, pi/2), got " + std::to_string(heading_error_rad));
  if (!(reacquire_pan_rad >= 0) || reacquire_pan_rad > M_PI)
    return fail("reacquire_pan_rad must be in [0, pi], got " + std::to_string(reacquire_pan_rad));
  if (max_reacquisitions < 0) return fail("max_reacquisitions must be >= 0, got " + std::to_string(max_reacquisitions));
  return true;
}

namespace {

// Sharpness (variance of the Laplacian on the 2×-decimated grey, image_internal.h Sharpness)
// below which an image with no detection counts as blurred. Measured on 1080p renders of the
// oxygen bay view at P3: focused 180–3700 (clear day to noisy night), defocused by 4–9 px
// (failure_autofocus_blur.yaml, overcast) 52–69. Sensor noise raises the statistic, so a blurred
// night image may read as sharp: then the loop behaves as the thesis's (not found).
constexpr double kDefaultMinSharpness = 120.0;

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Rotation of the camera (in C) that moves the direction r_from onto r_to.
Eigen::Matrix3d RotationBetween(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
}

}  // namespace

struct ItemAcquisition::Impl {
  WalkaroundPrior prior;
  const CatalogItem* item = nullptr;
  AcquisitionOptions opt;
  Eigen::Isometry3d X_AR_believed;
  std::unique_ptr<ItemInspector> inspector;
  ItemContext ctx;
  ItemInspection result;
  std::vector<ViewAnalysis> analyses;
  bool done = false;

  // The request in flight.
  ImageRequest pending;
  bool pending_zoomed = false;
  Eigen::Isometry3d pending_prior = Eigen::Isometry3d::Identity();
  bool pending_reestimated = false;
  double pending_delta_px = 0;
  bool pending_is_wide_stage = true;

  // State.
  int refocus_left = 0;
  int reacquisitions = 0;
  double inspect_zoom = 1;
  double widest_zoom = 1;
  Eigen::Isometry3d X_AR_current;  ///< best pose so far (believed, pointing-corrected or re-estimated)
  bool current_reestimated = false;
  bool current_corrected = false;

  double Fx(double zoom) const { return prior.camera->IntrinsicsAt(zoom).fx; }
  double Range(const Eigen::Isometry3d& X_AR) const {
    const Eigen::Vector3d p_R = X_AR.inverse() * item->p_AI;
    return std::max(0.5, (p_R - prior.camera->t_RM).norm());
  }
  // δ of Eq. 3.8 for a prior pose: the navigation error bound seen from the item's range,
  // or a small margin for a pose re-estimated on an earlier image.
  double DeltaPx(double zoom, const Eigen::Isometry3d& X_AR, bool reestimated, bool corrected) const {
    const CameraIntrinsics& k = prior.camera->IntrinsicsAt(zoom);
    const double diag = std::hypot(k.width, k.height);
    const double size_px = k.fx * item->size_m / Range(X_AR);
    if (reestimated) return std::min(diag, 0.5 * size_px + 60.0);
    if (corrected) return std::min(diag, 0.5 * size_px + 150.0);
    const double ang = std::min(1.4, std::atan(opt.pose_error_m / Range(X_AR)) + opt.heading_error_rad);
    return std::min(diag, k.fx * std::tan(ang) + 0.5 * size_px);
  }

  ImageRequest Request(const PtzState& ptz, const std::string& purpose, bool wide_stage, const Eigen::Isometry3d& X_AR_prior,
                       bool reestimated, bool corrected) {
    pending.done = false;
    pending.ptz = ptz;
    pending.ptz.zoom = prior.camera->SnapZoom(ptz.zoom);
    pending.purpose = purpose;
    // The refocus budget is per view: every new PTZ move may need the auto-focus to settle.
    if (purpose != "refocus") refocus_left = opt.refocus_retries;
    pending_is_wide_stage = wide_stage;
    pending_zoomed = pending.ptz.zoom >= inspect_zoom - 1e-9;
    pending_prior = X_AR_prior;
    pending_reestimated = reestimated;
    pending_delta_px = DeltaPx(pending.ptz.zoom, X_AR_prior, reestimated, corrected);
    return pending;
  }

  ImageRequest Finish(const std::string& why) {
    done = true;
    ImageRequest r;
    r.done = true;
    if (inspector) {
      result.verdicts = inspector->Decide(ctx, analyses);
    }
    // Found: the image the CLOSED/OPEN-like first verdict was decided on had a detection.
    result.found = false;
    for (const Verdict& v : result.verdicts)
      if (v.outcome != Outcome::kNotFound && v.image_index >= 0 &&
          v.image_index < static_cast<int>(result.images.size()) && result.images[v.image_index].detection.found)
        result.found = true;
    for (Verdict& v : result.verdicts)
      if (v.outcome == Outcome::kNotFound && v.image_index < 0) v.reason = "not found: " + why;
    // The pose: the last one re-estimated (the zoomed image's when there is one).
    for (const ViewAnalysis& a : analyses)
      if (a.pose.ok) result.pose = a.pose;
    if (!result.pose.ok) {
      for (const ViewAnalysis& a : analyses)
        if (!a.pose.reason.empty()) result.pose = a.pose;
      result.pose.ok = false;
    }
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s after %zu image(s): %s", result.found ? "found" : "not found",
                  result.images.size(), why.c_str());
    result.reason = buf;
    return r;
  }

  // Next re-acquisition request on the wide stage, or a finished result.
  ImageRequest Reacquire(const std::string& why) {
    const int taken = static_cast<int>(result.images.size());
    if (reacquisitions >= opt.max_reacquisitions || taken >= opt.max_images) return Finish(why);
    const int k = reacquisitions++;
    const CameraIntrinsics& kw = prior.camera->IntrinsicsAt(widest_zoom);
    const double dpan = opt.reacquire_pan_rad > 0 ? opt.reacquire_pan_rad : 0.5 * kw.HfovRad();
    // Heading hypotheses: the navigation heading off by −Δ, +Δ, −2Δ … (the item out of view).
    const double sign = (k % 2 == 0) ? -1.0 : 1.0;
    const double dh = sign * dpan * (1 + k / 2);
    Eigen::Isometry3d X = X_AR_believed;
    // Rotate the robot about the vertical through the PTZ mount, so the item's range is kept.
    const Eigen::Vector3d mount_A = X_AR_believed * prior.camera->t_RM;
    X.linear() = RotZ(dh) * X_AR_believed.linear();
    X.translation() = mount_A - X.linear() * prior.camera->t_RM;
    const PtzState ptz = BlindPoint(*prior.camera, X, item->p_AI, widest_zoom);
    return Request(ptz, "reacquire", true, X, false, false);
  }

  ImageRequest Step(const Image8* image) {
    const auto t0 = std::chrono::steady_clock::now();
    ImageRecord rec;
    rec.purpose = pending.purpose;
    rec.commanded = pending.ptz;
    ViewInput view;
    view.image = image;
    view.image_index = static_cast<int>(result.images.size());
    view.commanded = pending.ptz;
    view.X_AR_prior = pending_prior;
    view.prior_reestimated = pending_reestimated;
    view.position_uncertainty_px = pending_delta_px;
    view.zoomed = pending_zoomed;
    ViewAnalysis a = inspector->Analyze(ctx, view);
    rec.detection = a.detection;
    rec.projected_outline_px = a.projected_outline_px;
    rec.reprojected_outline_px = a.reprojected_outline_px;
    rec.timings_s = a.timings_s;
    const bool found = a.detection.found;
    const bool blurred = a.sharpness < (opt.min_sharpness > 0 ? opt.min_sharpness : kDefaultMinSharpness);
    if (found) {
      if (a.pose.ok) {
        X_AR_current = a.pose.X_AR;
        current_reestimated = true;
        current_corrected = false;
      } else if (!current_reestimated) {
        // No PnP: correct the pointing only — rotate the camera so the projected centre's ray
        // goes through the detected centre (the translation error stays).
        const CameraIntrinsics& k = prior.camera->IntrinsicsAt(pending.ptz.zoom);
        const Eigen::Isometry3d X_AC_prior = X_AC(*prior.camera, pending_prior, pending.ptz);
        const Eigen::Vector3d p_C = X_AC_prior.inverse() * item->p_AI;
        if (p_C.z() > 0) {
          const Eigen::Matrix3d Rot = RotationBetween(k.Ray(a.detection.centre_px), p_C.normalized());
          Eigen::Isometry3d X_AC_new = X_AC_prior;
          X_AC_new.linear() = X_AC_prior.linear() * Rot;
          X_AR_current = RobotPoseFromCamera(*prior.camera, X_AC_new, pending.ptz);
          current_corrected = true;
        }
      }
    }
    const bool wide_stage = pending_is_wide_stage;
    const bool was_zoomed = pending_zoomed;
    const PtzState here = pending.ptz;
    analyses.push_back(std::move(a));
    const ViewAnalysis& last = analyses.back();
    rec.timings_s["loop"] = Seconds(t0);
    result.images.push_back(std::move(rec));
    const int taken = static_cast<int>(result.images.size());
    const bool budget = taken < opt.max_images;

    if (!found) {
      if (blurred && refocus_left > 0 && budget) {
        --refocus_left;
        // The improvement over the thesis (§3.6.1.9 "further work"): the same view again once
        // the auto-focus has settled.
        return Request(here, "refocus", wide_stage, pending_prior, pending_reestimated, current_corrected);
      }
      const std::string why = last.detection.reason + (blurred ? " (image blurred)" : "");
      if (wide_stage) return Reacquire(why);
      return Finish("not detected on the zoomed image: " + why);
    }
    if (was_zoomed) {
      // Inspection image: re-centre first only when the item is cut by the frame and the
      // loop may still take an image.
      const auto& c = last.detection.contour_px;
      const CameraIntrinsics& k = prior.camera->IntrinsicsAt(here.zoom);
      bool cut = false;
      for (const auto& p : c)
        if (p.x() <= 1 || p.y() <= 1 || p.x() >= k.width - 2 || p.y() >= k.height - 2) cut = true;
      if (cut && opt.recentre && budget && result.images.back().purpose != "recentre") {
        const PtzState ptz = RecentrePanTilt(*prior.camera, here, last.detection.centre_px, here.zoom);
        return Request(ptz, "recentre", false, X_AR_current, current_reestimated, current_corrected);
      }
      return Finish(last.detection.reason);
    }
    // Wide image with a detection: re-centre on it and zoom (§3.1), one image.
    if (!budget) return Finish("image budget spent before the inspection zoom");
    const PtzState ptz = opt.recentre ? RecentrePanTilt(*prior.camera, here, last.detection.centre_px, inspect_zoom)
                                      : PtzState{here.pan, here.tilt, inspect_zoom};
    return Request(ptz, "zoom", false, X_AR_current, current_reestimated, current_corrected);
  }
};

ItemAcquisition::ItemAcquisition(const WalkaroundPrior& prior, const Eigen::Isometry3d& X_AR_believed,
                                 const std::string& checkpoint_id, const std::string& item_id,
                                 const AcquisitionOptions& options)
    : impl_(std::make_unique<Impl>()) {
  if (!prior.camera || !prior.catalog || !prior.cad)
    throw InputError("ItemAcquisition: the prior needs a camera calibration, a catalog and a CAD model");
  std::string err;
  if (!options.IsValid(&err)) throw InputError("ItemAcquisition: acquisition options: " + err);
  Impl& m = *impl_;
  m.prior = prior;
  m.item = &prior.catalog->Item(item_id);  // throws InputError for an unknown id
  m.opt = options;
  m.X_AR_believed = X_AR_believed;
  m.X_AR_current = X_AR_believed;
  m.inspector = MakeImageInspector(m.item->type);
  m.ctx.prior = &m.prior;
  m.ctx.item = m.item;
  m.result.item_id = item_id;
  m.result.type = m.item->type;
  m.result.checkpoint_id = checkpoint_id;
  m.refocus_left = options.refocus_retries;
  m.inspect_zoom = prior.camera->SnapZoom(m.item->zoom);
  m.widest_zoom = prior.camera->calibration.front().zoom;
}

ItemAcquisition::~ItemAcquisition() = default;

ItemAcquisition::ImageRequest ItemAcquisition::Next(const Image8* image) {
  Impl& m = *impl_;
  if (m.done) return ImageRequest{true, {}, ""};
  if (!m.inspector) {
    m.result.verdicts.clear();
    for (Verification v : m.item->verifications) {
      Verdict x;
      x.item_id = m.item->id;
      x.type = v;
      x.outcome = Outcome::kNotFound;
      x.reason = "no image inspector for item type " + ToString(m.item->type);
      m.result.verdicts.push_back(x);
    }
    m.done = true;
    m.result.reason = "not inspected: no image inspector for item type " + ToString(m.item->type);
    return ImageRequest{true, {}, ""};
  }
  if (m.result.images.empty() && m.pending.purpose.empty()) {
    // §2.5 blind pointing from the believed pose at the wide zoom.
    const PtzState ptz = BlindPoint(*m.prior.camera, m.X_AR_believed, m.item->p_AI, m.opt.wide_zoom);
    return m.Request(ptz, "blind", true, m.X_AR_believed, false, false);
  }
  if (!image) {
    // The harness could not take the image (e.g. unreachable): give up cleanly.
    return m.Finish("no image delivered for the '" + m.pending.purpose + "' request");
  }
  return m.Step(image);
}

const ItemInspection& ItemAcquisition::result() const { return impl_->result; }

}  // namespace preflight
