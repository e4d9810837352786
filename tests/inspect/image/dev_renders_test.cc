// Development driver (not a CI test): runs the oxygen bay inspector and the acquisition loop on
// images rendered by the `preflight` CLI, and compares with the render's ground truth (which
// the inspector never sees). Skipped unless its environment variables are set:
//
//   PREFLIGHT_DEV_DIRS=dir1:dir2:...    `preflight render` output folders: analyse each image
//                                       from the believed pose, print IoU vs the true mask and
//                                       the evidence, write dirN/overlay.png.
//   PREFLIGHT_DEV_LOOP=s1.yaml:s2.yaml  scenarios: run ItemAcquisition in closed loop, rendering
//   PREFLIGHT_DEV_SEEDS=1-10            every request with PREFLIGHT_DEV_CLI (the preflight
//   PREFLIGHT_DEV_CLI=/path/preflight   binary) into PREFLIGHT_DEV_OUT (default /tmp/ox/loop).
//   PREFLIGHT_DEV_ITEM=oxygen_bay, PREFLIGHT_DEV_CHECKPOINT=P3 (defaults)
//
// One line per image / per run on stdout (grep "DEV").

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "assets/a320.h"
#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/item_inspector.h"
#include "inspect/image/walkaround.h"
#include "sim/frames.h"
#include "sim/pointing.h"

namespace preflight {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string x;
  while (std::getline(ss, x, sep))
    if (!x.empty()) out.push_back(x);
  return out;
}

Eigen::Isometry3d Mat4(const nlohmann::json& j) {
  std::array<double, 16> a;
  for (int i = 0; i < 16; ++i) a[i] = j.at(i).get<double>();
  return FromRowMajor(a);
}

struct Frame {
  Image8 image;
  cv::Mat truth;  // CV_8U 255 = the item's true mask
  PtzState commanded;
  Eigen::Isometry3d X_AC_true, X_AC_believed;
  std::string state;
};

Frame LoadFrame(const fs::path& dir, const std::string& item_id) {
  Frame f;
  cv::Mat bgr = cv::imread((dir / "image.png").string(), cv::IMREAD_COLOR);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  f.image = image::FromMat(rgb);
  std::ifstream in(dir / "frame.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  f.commanded.pan = j.at("pan_deg").get<double>() * kDegToRad;
  f.commanded.tilt = j.at("tilt_deg").get<double>() * kDegToRad;
  f.commanded.zoom = j.at("zoom").get<double>();
  f.X_AC_true = Mat4(j.at("X_AC_true"));
  f.X_AC_believed = Mat4(j.at("X_AC_believed"));
  cv::Mat ids = cv::imread((dir / "instance.png").string(), cv::IMREAD_UNCHANGED);
  f.truth = cv::Mat::zeros(ids.size(), CV_8UC1);
  for (const auto& e : j.at("instance_ids"))
    if (e.at("item_id").get<std::string>() == item_id) f.truth.setTo(255, ids == e.at("id").get<int>());
  for (const auto& v : j.at("visible_items"))
    if (v.at("item_id").get<std::string>() == item_id) {
      f.state = v.at("state").at("name").get<std::string>();
      for (const auto& [k, val] : v.at("state").at("params").items()) f.state += ":" + k + "=" + val.dump();
    }
  return f;
}

double IoU(const cv::Mat& truth, const std::vector<Eigen::Vector2d>& contour) {
  if (contour.size() < 3) return 0;
  cv::Mat m = cv::Mat::zeros(truth.size(), CV_8UC1);
  std::vector<std::vector<cv::Point>> cs{image::ToCvPoints(contour)};
  cv::drawContours(m, cs, 0, cv::Scalar(255), cv::FILLED);
  const double i = cv::countNonZero(m & truth), u = cv::countNonZero(m | truth);
  return u > 0 ? i / u : 0;
}

void DrawPoly(cv::Mat& img, const std::vector<Eigen::Vector2d>& p, cv::Scalar c, int t = 2) {
  if (p.size() < 2) return;
  std::vector<std::vector<cv::Point>> cs{image::ToCvPoints(p)};
  cv::polylines(img, cs, true, c, t, cv::LINE_AA);
}

struct Prior {
  PtzCameraConfig camera = BuiltinPtzCamera();
  Aircraft ac = BuildA320();
  WalkaroundPrior prior{&camera, &ac.catalog, &ac.model};
};

Prior& GetPrior() {
  static Prior p;
  return p;
}

std::string EvidenceLine(const std::vector<Verdict>& vs) {
  std::string s;
  char buf[200];
  for (const auto& v : vs) {
    std::snprintf(buf, sizeof buf, " %s=%s(%.3f/%.3f)", ToString(v.type).c_str(), OutcomeName(v.outcome), v.score,
                  v.threshold);
    s += buf;
  }
  return s;
}

TEST(DevRenders, AnalyzeDirs) {
  const char* env = std::getenv("PREFLIGHT_DEV_DIRS");
  if (!env) GTEST_SKIP() << "set PREFLIGHT_DEV_DIRS";
  const char* item_env = std::getenv("PREFLIGHT_DEV_ITEM");
  const std::string item_id = item_env ? item_env : "oxygen_bay";
  Prior& P = GetPrior();
  const CatalogItem& item = P.ac.catalog.Item(item_id);
  auto inspector = MakeImageInspector(item.type);
  ASSERT_TRUE(inspector);
  ItemContext ctx{&P.prior, &item};
  for (const std::string& d : Split(env, ':')) {
    const Frame f = LoadFrame(d, item_id);
    ViewInput v;
    v.image = &f.image;
    v.image_index = 0;
    v.commanded = f.commanded;
    v.X_AR_prior = RobotPoseFromCamera(P.camera, f.X_AC_believed, f.commanded);
    const CameraIntrinsics& k = P.camera.IntrinsicsAt(f.commanded.zoom);
    const double range = (f.X_AC_believed.translation() - item.p_AI).norm();
    const double ang = std::atan(1.0 / range) + 20 * kDegToRad;
    v.position_uncertainty_px = std::min(std::hypot(k.width, k.height), k.fx * std::tan(ang));
    v.zoomed = f.commanded.zoom >= P.camera.SnapZoom(item.zoom) - 1e-9;
    const ViewAnalysis a = inspector->Analyze(ctx, v);
    const double iou = IoU(f.truth, a.detection.contour_px);
    double dt = -1, dr = -1;
    if (a.pose.ok) {
      dt = (a.pose.X_AC.translation() - f.X_AC_true.translation()).norm();
      dr = Eigen::AngleAxisd(a.pose.X_AC.linear() * f.X_AC_true.linear().transpose()).angle() / kDegToRad;
    }
    const double dt0 = (f.X_AC_believed.translation() - f.X_AC_true.translation()).norm();
    const double dr0 = Eigen::AngleAxisd(f.X_AC_believed.linear() * f.X_AC_true.linear().transpose()).angle() / kDegToRad;
    std::printf("DEV %s state=%s zoom=%.0f found=%d iou=%.3f score=%.3f sharp=%.1f pose=%d dt=%.3f(was %.3f) dr=%.2f(was %.2f)%s t=%.1fms [%s]\n",
                d.c_str(), f.state.c_str(), f.commanded.zoom, a.detection.found, iou, a.detection.score, a.sharpness,
                a.pose.ok, dt, dt0, dr, dr0, EvidenceLine(a.evidence).c_str(), 1e3 * a.timings_s.at("total"),
                a.detection.reason.c_str());
    for (const auto& e : a.evidence) std::printf("DEVEV %s %s %s\n", d.c_str(), ToString(e.type).c_str(), e.reason.c_str());
    for (const auto& e : a.evidence) {
      if (e.type != Verification::kLatchedUnlatched || e.roi.size() < 3) continue;
      const cv::Mat g = image::ToGray(f.image);
      const auto roi = image::ToCvPoints(e.roi);
      const cv::Rect bb = cv::boundingRect(roi) & cv::Rect(0, 0, g.cols, g.rows);
      cv::Mat m = cv::Mat::zeros(bb.size(), CV_8UC1);
      std::vector<std::vector<cv::Point>> cs{roi};
      cv::drawContours(m, cs, 0, cv::Scalar(255), cv::FILLED, cv::LINE_8, cv::noArray(), 0, -bb.tl());
      double otsu = 0;
      image::BlackAreaRatio(g, roi, &otsu);
      cv::Mat white = (g(bb) > otsu) & m;
      cv::Mat lab, st, ce;
      const int n = cv::connectedComponentsWithStats(white, lab, st, ce);
      int best = 0;
      for (int l = 1; l < n; ++l)
        if (best == 0 || st.at<int>(l, cv::CC_STAT_AREA) > st.at<int>(best, cv::CC_STAT_AREA)) best = l;
      if (!best) continue;
      std::vector<cv::Point> wp;
      cv::findNonZero(lab == best, wp);
      const cv::RotatedRect rw = cv::minAreaRect(wp), rr = cv::minAreaRect(roi);
      const double lw = std::max(rw.size.width, rw.size.height), lr = std::max(rr.size.width, rr.size.height);
      const double ang = (rr.size.width >= rr.size.height ? rr.angle : rr.angle + 90) * CV_PI / 180;
      const cv::Point2d ax(std::cos(ang), std::sin(ang));
      const cv::Point2d off = cv::Point2d(rw.center) + cv::Point2d(bb.tl()) * 0 - cv::Point2d(rr.center) + cv::Point2d(bb.tl());
      std::printf("DEVLATCH %s len_ratio=%.3f offset=%.3f white_frac=%.3f\n", d.c_str(), lw / lr, off.dot(ax) / lr,
                  static_cast<double>(st.at<int>(best, cv::CC_STAT_AREA)) / cv::countNonZero(m));
    }
    std::string tim;
    for (const auto& [kk, vv] : a.timings_s) tim += " " + kk + "=" + std::to_string(vv * 1e3).substr(0, 5);
    std::printf("DEV   timings_ms%s\n", tim.c_str());
    cv::Mat vis;
    cv::cvtColor(image::WrapImage(f.image), vis, cv::COLOR_RGB2BGR);
    std::vector<std::vector<cv::Point>> tc;
    cv::findContours(f.truth.clone(), tc, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
    cv::drawContours(vis, tc, -1, cv::Scalar(255, 255, 255), 1);
    DrawPoly(vis, a.projected_outline_px, cv::Scalar(255, 0, 0));
    DrawPoly(vis, a.detection.contour_px, cv::Scalar(0, 255, 0));
    DrawPoly(vis, a.reprojected_outline_px, cv::Scalar(0, 0, 255), 1);
    for (const auto& e : a.evidence)
      if (e.type == Verification::kLatchedUnlatched) DrawPoly(vis, e.roi, cv::Scalar(0, 255, 255), 1);
    if (a.detection.found) {
      cv::Mat g = image::ToGray(f.image), eq;
      cv::equalizeHist(g, eq);
      const auto c = image::ToCvPoints(a.detection.contour_px);
      const cv::RotatedRect rr = cv::minAreaRect(c);
      const int win = std::max(7, static_cast<int>(std::lround(0.12 * std::min(rr.size.width, rr.size.height))) | 1);
      const auto sw = image::SlidingWindowContrast(eq, c, win, 0.5 * win);
      for (size_t i = 0; i < sw.positions.size(); ++i) {
        const double v = std::min(1.0, sw.differences[i] / 0.4);
        cv::circle(vis, sw.positions[i], 4, cv::Scalar(0, 255 * (1 - v), 255 * v), cv::FILLED);
      }
    }
    cv::imwrite((fs::path(d) / "overlay.png").string(), vis);
  }
}

// Renders one PTZ state with the CLI; returns the folder.
fs::path Render(const std::string& cli, const std::string& scenario, int seed, const std::string& checkpoint,
                const PtzState& s, const fs::path& out) {
  char cmd[1024];
  const std::string seed_arg = fs::path(scenario).extension() == ".json" ? "" : " --seed " + std::to_string(seed);
  std::snprintf(cmd, sizeof cmd, "%s render %s --checkpoint %s --pan %.6f --tilt %.6f --zoom %.3f%s --out %s > /dev/null",
                cli.c_str(), scenario.c_str(), checkpoint.c_str(), s.pan / kDegToRad, s.tilt / kDegToRad, s.zoom,
                seed_arg.c_str(), out.string().c_str());
  EXPECT_EQ(std::system(cmd), 0) << cmd;
  return out;
}

TEST(DevRenders, ClosedLoop) {
  const char* env = std::getenv("PREFLIGHT_DEV_LOOP");
  const char* cli = std::getenv("PREFLIGHT_DEV_CLI");
  if (!env || !cli) GTEST_SKIP() << "set PREFLIGHT_DEV_LOOP and PREFLIGHT_DEV_CLI";
  const char* seeds_env = std::getenv("PREFLIGHT_DEV_SEEDS");
  const char* out_env = std::getenv("PREFLIGHT_DEV_OUT");
  const char* item_env = std::getenv("PREFLIGHT_DEV_ITEM");
  const char* cp_env = std::getenv("PREFLIGHT_DEV_CHECKPOINT");
  const char* refocus_env = std::getenv("PREFLIGHT_DEV_REFOCUS");
  const std::string item_id = item_env ? item_env : "oxygen_bay";
  const std::string checkpoint = cp_env ? cp_env : "P3";
  const fs::path out_root = out_env ? out_env : "/tmp/ox/loop";
  int s0 = 1, s1 = 5;
  if (seeds_env) std::sscanf(seeds_env, "%d-%d", &s0, &s1);
  Prior& P = GetPrior();
  for (const std::string& scen : Split(env, ':')) {
    for (int seed = s0; seed <= s1; ++seed) {
      const fs::path run = out_root / (fs::path(scen).stem().string() + "_s" + std::to_string(seed));
      fs::create_directories(run);
      // The believed pose: from a first render with --item (the CLI's blind pointing).
      {
        char cmd[1024];
        const std::string seed_arg = fs::path(scen).extension() == ".json" ? "" : " --seed " + std::to_string(seed);
        std::snprintf(cmd, sizeof cmd, "%s render %s --checkpoint %s --item %s --zoom 1%s --out %s > /dev/null", cli,
                      scen.c_str(), checkpoint.c_str(), item_id.c_str(), seed_arg.c_str(), (run / "probe").string().c_str());
        ASSERT_EQ(std::system(cmd), 0) << cmd;
      }
      const Frame probe = LoadFrame(run / "probe", item_id);
      const Eigen::Isometry3d X_AR_believed = RobotPoseFromCamera(P.camera, probe.X_AC_believed, probe.commanded);
      AcquisitionOptions opt;
      if (refocus_env) opt.refocus_retries = std::atoi(refocus_env);
      ItemAcquisition acq(P.prior, X_AR_believed, checkpoint, item_id, opt);
      auto r = acq.Next(nullptr);
      int k = 0;
      std::vector<Frame> frames;
      while (!r.done) {
        const fs::path dir = Render(cli, scen, seed, checkpoint, r.ptz, run / ("img" + std::to_string(k++)));
        frames.push_back(LoadFrame(dir, item_id));
        r = acq.Next(&frames.back().image);
      }
      const ItemInspection& res = acq.result();
      std::string imgs;
      for (size_t i = 0; i < res.images.size(); ++i) {
        const ImageRecord& rec = res.images[i];
        char buf[160];
        std::snprintf(buf, sizeof buf, " %s(z%.0f,%s,iou=%.2f,%.0fms)", rec.purpose.c_str(), rec.commanded.zoom,
                      rec.detection.found ? "det" : "miss", IoU(frames[i].truth, rec.detection.contour_px),
                      1e3 * (rec.timings_s.count("total") ? rec.timings_s.at("total") : 0));
        imgs += buf;
        cv::Mat vis;
        cv::cvtColor(image::WrapImage(frames[i].image), vis, cv::COLOR_RGB2BGR);
        DrawPoly(vis, rec.projected_outline_px, cv::Scalar(255, 0, 0));
        DrawPoly(vis, rec.detection.contour_px, cv::Scalar(0, 255, 0));
        DrawPoly(vis, rec.reprojected_outline_px, cv::Scalar(0, 0, 255), 1);
        for (const auto& v : res.verdicts)
          if (v.image_index == static_cast<int>(i) && v.type == Verification::kLatchedUnlatched)
            DrawPoly(vis, v.roi, cv::Scalar(0, 255, 255), 1);
        cv::imwrite((run / ("overlay" + std::to_string(i) + ".png")).string(), vis);
      }
      double dt = -1, dr = -1;
      if (res.pose.ok && res.pose.image_index >= 0) {
        const Frame& f = frames[res.pose.image_index];
        dt = (res.pose.X_AC.translation() - f.X_AC_true.translation()).norm();
        dr = Eigen::AngleAxisd(res.pose.X_AC.linear() * f.X_AC_true.linear().transpose()).angle() / kDegToRad;
      }
      const double dt0 = (probe.X_AC_believed.translation() - probe.X_AC_true.translation()).norm();
      std::printf("DEVLOOP %s seed=%d state=%s found=%d%s pose_err=%.3fm/%.2fdeg (believed %.3fm) imgs:%s | %s\n",
                  fs::path(scen).stem().c_str(), seed, probe.state.c_str(), res.found, EvidenceLine(res.verdicts).c_str(),
                  dt, dr, dt0, imgs.c_str(), res.reason.c_str());
      for (const auto& v : res.verdicts) std::printf("DEVEV %s_s%d %s img%d %s\n", fs::path(scen).stem().c_str(), seed, ToString(v.type).c_str(), v.image_index, v.reason.c_str());
      std::fflush(stdout);
    }
  }
}

}  // namespace
}  // namespace preflight
