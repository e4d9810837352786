// The registry of walk-around image inspectors (item_inspector.h). One line per item type.

#include <opencv2/imgproc.hpp>

#include "inspect/image/image_internal.h"
#include "inspect/image/inspector_internal.h"
#include "inspect/image/item_inspector.h"

namespace preflight {

std::unique_ptr<ItemInspector> MakeImageInspector(ItemType type) {
  switch (type) {
    case ItemType::kOxygenBay: return MakeOxygenBayInspector();
    case ItemType::kStaticPort: return MakeStaticPortInspector();
    case ItemType::kEngine: return MakeEngineInspector();
    case ItemType::kTyre: return MakeTyreInspector();
    case ItemType::kWheelChock: return MakeWheelChockInspector();
    case ItemType::kAirInletVent: return MakeAirInletVentInspector();
    case ItemType::kOxygenIndicator: return MakeOxygenIndicatorInspector();
    case ItemType::kPitotProbe: return MakePitotProbeInspector();
    default: return nullptr;  // §3.6.2–3.7: added by the next issues on this frame
  }
}

namespace image {

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

bool OpenView(const ItemContext& ctx, const ViewInput& view, bool need_rgb, ViewAnalysis* a, OpenedView* out) {
  const CameraIntrinsics& K = ctx.prior->camera->IntrinsicsAt(view.commanded.zoom);
  out->K = &K;
  const Image8* img = view.image;
  if (!img || !img->IsWellFormed() || img->width != K.width || img->height != K.height ||
      (img->channels != 1 && img->channels != 3)) {
    a->detection.reason = "image missing or not of the calibrated size";
    return false;
  }
  if (need_rgb && img->channels != 3) {
    a->detection.reason = "image not RGB";
    return false;
  }
  const auto t = Clock::now();
  if (img->channels == 3) out->rgb = WrapImage(*img);
  out->gray = ToGray(*img);
  a->sharpness = Sharpness(out->gray);
  a->timings_s["grey"] = Seconds(t);
  return true;
}

}  // namespace image

bool HasImageInspector(ItemType type) { return MakeImageInspector(type) != nullptr; }

std::vector<Verdict> ItemInspector::Decide(const ItemContext& ctx, const std::vector<ViewAnalysis>& analyses) const {
  std::vector<Verdict> out;
  for (Verification v : ctx.item->verifications) {
    Verdict best;
    best.item_id = ctx.item->id;
    best.type = v;
    best.outcome = Outcome::kNotFound;
    best.reason = "not detected on any image";
    for (const ViewAnalysis& a : analyses)
      for (const Verdict& e : a.evidence)
        if (e.type == v) best = e;
    out.push_back(best);
  }
  return out;
}

}  // namespace preflight
