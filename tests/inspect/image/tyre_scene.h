#pragma once
// Synthetic views of the built-in A320's tyres and chocks with a known answer (tests of the tyre
// §3.7.2 and wheel chock §3.7.3 inspectors): the world's tyre, groove and chock parts painted
// where the TRUE pose puts them (ground, dark rubber, darker grooves — none over a worn band — a
// coloured chock in front), the robot looking from a believed pose that is off. No renderer.

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "assets/a320.h"
#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/item_inspector.h"
#include "sim/frames.h"
#include "sim/pointing.h"

namespace preflight::tyre_scene {

struct Prior {
  PtzCameraConfig camera = BuiltinPtzCamera();
  Aircraft ac = BuildA320();
  WalkaroundPrior prior{&camera, &ac.catalog, &ac.model};
};

inline const Prior& P() {
  static const Prior p;
  return p;
}

struct Scene {
  std::string checkpoint = "P7";
  std::string chock_state;        ///< "" = removed; else the in_place state text of the chock
  std::string chock_id = "chock_main_left";
  /// Rows of every tyre (fraction of its projected height from the top) where the grooves are worn away.
  double worn_from = 2, worn_to = 2;
  bool all_worn = false;
  cv::Scalar ground{125, 122, 118}, rubber{38, 38, 40}, groove{14, 14, 15};
  bool tyre_shadow = false;       ///< a dark band of ground right under the tyres (a sun shadow)
};

inline cv::Mat Mask(const ProjectedItem& p) { return image::WrapImage(p.mask).clone(); }

/// The world model of a scene (the chock's part when in place).
inline const Aircraft& World(const Scene& sc) {
  static std::map<std::string, Aircraft> cache;
  const std::string key = sc.chock_id + "|" + sc.chock_state;
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  ItemStates s;
  if (!sc.chock_state.empty()) s[sc.chock_id] = ParseItemState(ItemType::kWheelChock, sc.chock_state);
  return cache.emplace(key, BuildA320({}, s)).first->second;
}

inline Image8 Paint(const Eigen::Isometry3d& X_true, const PtzState& s, const Scene& sc) {
  const CameraIntrinsics& k = P().camera.IntrinsicsAt(s.zoom);
  cv::Mat img(k.height, k.width, CV_8UC3, sc.ground);
  const Aircraft& w = World(sc);
  for (const CatalogItem& t : w.catalog.items) {
    if (t.type != ItemType::kTyre) continue;
    const ProjectedItem pt = ProjectItem(P().camera, w.model, t, X_true, s, {t.id + "/tyre"});
    if (!pt.in_view) continue;
    // The tread part has slots where the grooves are: the tyre is tread ∪ grooves, closed.
    cv::Mat tm = Mask(pt) | Mask(ProjectItem(P().camera, w.model, t, X_true, s, {t.id + "/grooves"}));
    cv::morphologyEx(tm, tm, cv::MORPH_CLOSE, cv::getStructuringElement(cv::MORPH_ELLIPSE, {9, 9}));
    const cv::Rect b = cv::boundingRect(tm);
    if (sc.tyre_shadow) {
      const cv::Rect sh = cv::Rect(b.x - b.width / 2, b.y + b.height - b.height / 20, 2 * b.width, b.height / 8) &
                          cv::Rect(0, 0, img.cols, img.rows);
      img(sh).setTo(sc.ground * 0.45);
    }
    img.setTo(sc.rubber, tm);
    cv::Mat gm = Mask(ProjectItem(P().camera, w.model, t, X_true, s, {t.id + "/grooves"})) & tm;
    if (sc.all_worn) gm.setTo(0);
    const int y0 = b.y + static_cast<int>(sc.worn_from * b.height), y1 = b.y + static_cast<int>(sc.worn_to * b.height);
    if (y1 > y0) gm(cv::Rect(0, std::max(0, y0), gm.cols, std::max(0, std::min(gm.rows, y1) - std::max(0, y0)))).setTo(0);
    img.setTo(sc.groove, gm);
  }
  if (!sc.chock_state.empty()) {
    const CatalogItem& c = w.catalog.Item(sc.chock_id);
    const Part* part = w.model.FindPart(sc.chock_id + "/chock");
    if (part) {
      const cv::Scalar col = part->material == "chock_wood" ? cv::Scalar(110, 68, 35) : cv::Scalar(190, 140, 20);
      img.setTo(col, Mask(ProjectItem(P().camera, w.model, c, X_true, s, {sc.chock_id + "/chock"})));
    }
  }
  return image::FromMat(img);
}

struct Result {
  ViewAnalysis analysis;
  Verdict verdict;
  Image8 image;
  PtzState state;
  Eigen::Isometry3d X_true;
};

/// The robot at the scene's checkpoint, believed `dx` m off along X, 0.2 m across and 5° off; the
/// camera pointed from the TRUE pose at `id` (re-centred, as the loop would) at `zoom`
/// (0 = the catalog's inspection zoom).
inline Result Inspect(ItemType type, const std::string& id, const Scene& sc, double zoom = 0, double dx = 0.3,
                      double delta_px = 0) {
  const CatalogItem& item = P().ac.catalog.Item(id);
  const Checkpoint& cp = P().ac.catalog.GetCheckpoint(sc.checkpoint);
  Result r;
  r.X_true = PlanarPose(cp.x, cp.y, cp.heading);
  Eigen::Isometry3d X_believed = r.X_true;
  X_believed.translation() += Eigen::Vector3d(dx, -0.2, 0);
  X_believed.linear() = RotZ(5 * kDegToRad) * r.X_true.linear();
  const double z = P().camera.SnapZoom(zoom > 0 ? zoom : item.zoom);
  r.state = BlindPoint(P().camera, r.X_true, item.p_AI, z);
  r.image = Paint(r.X_true, r.state, sc);
  ViewInput v;
  v.image = &r.image;
  v.image_index = 0;
  v.commanded = r.state;
  v.X_AR_prior = X_believed;
  v.zoomed = z >= P().camera.SnapZoom(item.zoom) - 1e-9;
  v.position_uncertainty_px = delta_px > 0 ? delta_px : (v.zoomed ? 300 : 600);
  auto insp = MakeImageInspector(type);
  ItemContext ctx{&P().prior, &item};
  r.analysis = insp->Analyze(ctx, v);
  const std::vector<Verdict> vs = insp->Decide(ctx, {r.analysis});
  if (!vs.empty()) r.verdict = vs[0];
  if (const char* dump = std::getenv("TYRE_SCENE_DUMP")) {  // development: the painted view with the detection
    cv::Mat bgr;
    cv::cvtColor(image::WrapImage(r.image), bgr, cv::COLOR_RGB2BGR);
    if (!r.analysis.projected_outline_px.empty())
      cv::polylines(bgr, image::ToCvPoints(r.analysis.projected_outline_px), true, {0, 255, 255}, 2);
    if (r.analysis.detection.found) cv::polylines(bgr, image::ToCvPoints(r.analysis.detection.contour_px), true, {0, 255, 0}, 2);
    if (r.verdict.roi.size() > 2) cv::polylines(bgr, image::ToCvPoints(r.verdict.roi), true, {0, 0, 255}, 2);
    static int n = 0;
    cv::imwrite(std::string(dump) + "/" + id + "_" + std::to_string(n++) + ".png", bgr);
  }
  std::printf("  %s zoom %.1f: %s | %s\n", id.c_str(), z, r.analysis.detection.reason.c_str(), r.verdict.reason.c_str());
  return r;
}

}  // namespace preflight::tyre_scene
