// The wheel chock inspector (thesis §3.7.3), REMOVED/IN PLACE. The chock is not in the CAD (ground
// equipment): the search starts from the segmented tyre it guards (§3.7.2.2, tyre.cc), whose
// projection from the believed pose and δ bound the search; then the thesis's window under the
// tyre (Fig. 3.89), adaptive Gaussian threshold (the contact edge), Otsu tyre mask subtracted,
// median filter, Sobel x − y (horizontal edges), probabilistic Hough; a long horizontal line away
// from the contact edge = chock present.
//
// Where the published rule fails on the harness's images it is kept and reported beside ours
// (the verdict's reason): the tyre's own shadow on the ground and the tarmac's joints are long
// horizontal lines off the contact edge too. Ours asks more of the line: the band between the
// contact edge and the line (the chock's face) must be another material than the ground beyond
// the line — another chroma, or brighter (a shadow is the same ground, darker).

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/inspector_internal.h"
#include "inspect/image/item_inspector.h"
#include "inspect/image/tyre_internal.h"

namespace preflight {
namespace image {
namespace {

struct ChockParams {
  /// Fig. 3.89: the window spans the tyre's width plus this fraction each side, from this fraction
  /// of its height down to this fraction below its contact edge (a chock 0.3 m in front of the
  /// tyre stands lower in the image than the contact seen from 1.4 m up).
  double side = 0.35, from = 0.55, below = 0.45;
  /// Adaptive Gaussian threshold: block (fraction of the tyre's width, odd), offset C.
  double block = 0.25;
  double adaptive_c = 4;
  int median = 5;
  /// Sobel |∂y| − |∂x| above this (DN per px, on the binary × 1) is a horizontal edge.
  double edge = 60;
  /// Ours: |∂y| − |∂x| on the smoothed grey (Sobel 3×3 ≈ 4 × the step per px) above this.
  double grey_edge = 40;
  /// PHT: votes and the gap, fractions of the tyre's width; lines within this angle of horizontal
  /// (the chock may be turned by 30°; perspective).
  double votes = 0.25, max_gap = 0.06, max_tilt_deg = 20;
  /// A line is "at the contact edge" within this fraction of the tyre's height of it.
  double contact_band = 0.05;
  /// §3.7.3 "a long line": at least this fraction of the tyre's width.
  double min_length = 0.6;
  /// Ours: the band above the line (the chock's face, at most this fraction of the tyre's height)
  /// against the ground below it: Lab chroma distance, or lightness ratio.
  double face_h = 0.3;
  double min_chroma_diff = 8, min_brighter = 1.12;
};

}  // namespace

ChockFinding FindChock(const OpenedView& opened, const TyreSegment& tyre, std::map<std::string, double>* timings) {
  const ChockParams P;
  ChockFinding f;
  const auto t = Clock::now();
  const cv::Mat& gray = opened.gray;
  const cv::Rect img_rect(0, 0, gray.cols, gray.rows);
  const cv::Rect b = tyre.box;
  // The contact edge: the lowest row of the tyre mask over its middle half (the rim of the mask).
  int contact = b.y;
  for (int y = b.y + b.height - 1; y >= b.y; --y)
    if (cv::countNonZero(tyre.mask(cv::Rect(b.x + b.width / 4, y, std::max(1, b.width / 2), 1)))) {
      contact = y;
      break;
    }
  f.contact_y = contact;
  const int sx = static_cast<int>(P.side * b.width);
  const int y_top = b.y + static_cast<int>(P.from * b.height);
  f.window = cv::Rect(b.x - sx, y_top, b.width + 2 * sx, contact + static_cast<int>(P.below * b.height) - y_top) & img_rect;
  if (f.window.width < 8 || f.window.height < 8) {
    f.reason = "chock window outside the image";
    return f;
  }
  // Working scale: the tyre ≈ 100 px wide.
  const double s = std::min(1.0, 100.0 / std::max(1, b.width));
  cv::Mat roi, tm;
  cv::resize(gray(f.window), roi, cv::Size(), s, s, cv::INTER_AREA);
  cv::resize(tyre.mask(f.window), tm, roi.size(), 0, 0, cv::INTER_NEAREST);
  // Lengths relative to one tyre (the window of the nose chock spans two).
  const double W = (tyre.width_px > 0 ? tyre.width_px : b.width) * s, H = b.height * s;
  const double cy = (contact - f.window.y) * s;
  // (1) Adaptive Gaussian threshold: dark = 255 (the tyre, the chock's shadowed face, the contact).
  cv::Mat ad;
  const int block = std::max(3, static_cast<int>(P.block * W) | 1);
  cv::adaptiveThreshold(roi, ad, 255, cv::ADAPTIVE_THRESH_GAUSSIAN_C, cv::THRESH_BINARY_INV, block, P.adaptive_c);
  // (2) Otsu on the window: the tyre (dark), restricted to the segmented tyre's component(s) —
  // subtracted from (1).
  cv::Mat otsu;
  cv::threshold(roi, otsu, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  cv::Mat tyre_px = otsu & tm;
  cv::dilate(tyre_px, tyre_px, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  cv::Mat rest = ad & ~tyre_px;
  // (3) Median filter.
  cv::medianBlur(rest, rest, P.median);
  // (4) Sobel; horizontal edges: |∂y| − |∂x|.
  cv::Mat gx, gy;
  cv::Sobel(rest, gx, CV_32F, 1, 0, 3);
  cv::Sobel(rest, gy, CV_32F, 0, 1, 3);
  cv::Mat d = cv::abs(gy) - cv::abs(gx);
  cv::Mat edges = d > P.edge;
  // (5) Probabilistic Hough.
  std::vector<cv::Vec4i> lines;
  cv::HoughLinesP(edges, lines, 1, CV_PI / 180, std::max(5, static_cast<int>(P.votes * W)), P.min_length * W * 0.5,
                  std::max(2.0, P.max_gap * W));
  const size_t n_thesis = lines.size();
  // Ours, more lines: the same Sobel |∂y| − |∂x| on the smoothed grey window itself (the binary of
  // (1) keeps only a dark chock's borders when it is wider than the threshold's block: a wooden
  // chock gave no line), the tyre masked out. Judged only by our band test below.
  {
    cv::Mat sm, oy, ox;
    cv::GaussianBlur(roi, sm, {5, 5}, 0);
    cv::Sobel(sm, ox, CV_32F, 1, 0, 3);
    cv::Sobel(sm, oy, CV_32F, 0, 1, 3);
    cv::Mat e2 = (cv::abs(oy) - cv::abs(ox)) > P.grey_edge;
    cv::Mat tyre_d;
    cv::dilate(tm, tyre_d, cv::getStructuringElement(cv::MORPH_RECT, {5, 5}));
    e2.setTo(0, tyre_d);
    std::vector<cv::Vec4i> more;
    cv::HoughLinesP(e2, more, 1, CV_PI / 180, std::max(5, static_cast<int>(P.votes * W)), P.min_length * W * 0.5,
                    std::max(2.0, P.max_gap * W));
    lines.insert(lines.end(), more.begin(), more.end());
  }
  if (timings) (*timings)["chock_lines"] = Seconds(t);

  // Lab of the window for our band test.
  cv::Mat lab;
  if (!opened.rgb.empty()) {
    cv::Mat rgb;
    cv::resize(opened.rgb(f.window), rgb, roi.size(), 0, 0, cv::INTER_AREA);
    cv::cvtColor(rgb, lab, cv::COLOR_RGB2Lab);
  }
  // Ours: the contact edge per column (the lowest tyre pixel; perspective tilts it, and the nose
  // chock spans two tyres at different heights).
  std::vector<int> col_contact(tm.cols, -1);
  for (int x = 0; x < tm.cols; ++x)
    for (int y = tm.rows - 1; y >= 0; --y)
      if (tm.at<uint8_t>(y, x)) {
        col_contact[x] = y;
        break;
      }
  // Columns beside the tyre take the nearest tyre column's contact.
  {
    int last = -1;
    for (int x = 0; x < tm.cols; ++x) {
      if (col_contact[x] >= 0) {
        if (last < 0)
          for (int k = 0; k < x; ++k) col_contact[k] = col_contact[x];
        last = col_contact[x];
      } else if (last >= 0) {
        col_contact[x] = last;
      }
    }
  }
  auto contact_at = [&](double x) {
    const int xi = std::clamp(static_cast<int>(std::lround(x)), 0, tm.cols - 1);
    return col_contact[xi] >= 0 ? static_cast<double>(col_contact[xi]) : cy;
  };
  double best_ours = 0;
  int best_line = -1;
  for (size_t i = 0; i < lines.size(); ++i) {
    const cv::Vec4i& l = lines[i];
    const double dx = l[2] - l[0], dy = l[3] - l[1];
    const double len = std::hypot(dx, dy);
    const double tilt = std::abs(std::atan2(dy, dx) * 180 / CV_PI);
    if (std::min(tilt, 180 - tilt) > P.max_tilt_deg || len < P.min_length * W) continue;
    const double ym = 0.5 * (l[1] + l[3]);
    // The thesis: not at the contact edge (one row), below it (above: the tyre's own tread).
    if (i < n_thesis && ym - cy > P.contact_band * H) {
      f.longest_line_px = std::max(f.longest_line_px, len / s);
      f.thesis_in_place = true;
    }
    // Ours: below the contact edge at both ends, and the band between them (the chock's face)
    // another material than a band of ground below the line.
    if (lab.empty() || std::abs(dx) < 3) continue;
    if (l[1] - contact_at(l[0]) <= P.contact_band * H || l[3] - contact_at(l[2]) <= P.contact_band * H) continue;
    const int xa = std::max(0, std::min(l[0], l[2])), xb = std::min(roi.cols - 1, std::max(l[0], l[2]));
    const int gh = std::max(3, static_cast<int>(0.06 * H));
    cv::Scalar face(0, 0, 0), ground(0, 0, 0);
    int nf = 0, ng = 0;
    for (int x = xa; x <= xb; ++x) {
      const double yl = l[1] + dy * (x - l[0]) / dx;
      const int ya = std::max(0, static_cast<int>(std::max(contact_at(x) + P.contact_band * H, yl - P.face_h * H)));
      for (int y = ya; y < static_cast<int>(yl) - 2 && y < roi.rows; ++y, ++nf) face += cv::Scalar(lab.at<cv::Vec3b>(y, x));
      for (int y = static_cast<int>(yl) + 3; y < static_cast<int>(yl) + 3 + gh && y < roi.rows; ++y, ++ng)
        ground += cv::Scalar(lab.at<cv::Vec3b>(y, x));
    }
    if (nf < 10 || ng < 10) continue;
    face /= nf;
    ground /= ng;
    const double chroma = std::hypot(face[1] - ground[1], face[2] - ground[2]);
    const double bright = (face[0] + 1) / (ground[0] + 1);
    const double score = std::max(chroma / P.min_chroma_diff, bright / P.min_brighter);
    if (score > best_ours) {
      best_ours = score;
      best_line = static_cast<int>(i);
      f.band_contrast = chroma;
    }
  }
  f.in_place = best_ours >= 1.0;
  if (best_line >= 0 && f.in_place) {
    const cv::Vec4i& l = lines[best_line];
    const int ya = contact;
    auto full = [&](int x, int y) { return cv::Point(f.window.x + static_cast<int>(x / s), f.window.y + static_cast<int>(y / s)); };
    f.evidence = {cv::Point(full(l[0], 0).x, ya), cv::Point(full(l[2], 0).x, ya), full(l[2], l[3]), full(l[0], l[1])};
  }
  f.chock_top_y = contact;
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%zu PHT lines, longest off the contact edge %.0f px (thesis: %s), chock face vs ground: chroma %.1f "
                "(>= %.0f) or lightness ratio (>= %.2f): score %.2f",
                lines.size(), f.longest_line_px, f.thesis_in_place ? "IN PLACE" : "REMOVED", f.band_contrast,
                P.min_chroma_diff, P.min_brighter, best_ours);
  f.reason = buf;
  return f;
}

namespace {

class WheelChockInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kWheelChock; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;
};

// The tyres a chock guards: those of the catalog whose centre lies across the chock's span
// (its key points' lateral extent ± 0.1 m) within 1.5 m along X.
std::vector<const CatalogItem*> GuardedTyres(const Catalog& catalog, const CatalogItem& chock) {
  double y0 = chock.p_AI.y(), y1 = chock.p_AI.y();
  for (const auto& k : chock.key_points) y0 = std::min(y0, k.p_A.y()), y1 = std::max(y1, k.p_A.y());
  std::vector<const CatalogItem*> out;
  for (const CatalogItem& t : catalog.items)
    if (t.type == ItemType::kTyre && t.p_AI.y() >= y0 - 0.1 && t.p_AI.y() <= y1 + 0.1 &&
        std::abs(t.p_AI.x() - chock.p_AI.x()) < 1.5)
      out.push_back(&t);
  return out;
}

ViewAnalysis WheelChockInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  OpenedView opened;
  if (!OpenView(ctx, view, /*need_rgb=*/false, &a, &opened)) return a;
  // The tyre(s) the chock guards, nearest the image centre first (the robot pointed at the chock).
  std::vector<const CatalogItem*> tyres = GuardedTyres(*ctx.prior->catalog, item);
  if (tyres.empty()) {
    det.reason = "no tyre of the catalog under this chock";
    return a;
  }
  // Every guarded tyre found whole in the image (the chock's own zoom may show only the bottom of
  // the tyre: then the image is not used, and the verdict is the wider image's); their union is
  // the tyre the window is under (the nose chock spans both nose tyres).
  TyreSegment seg;
  std::string why;
  int cut = 0;
  for (const CatalogItem* t : tyres) {
    TyreSegment s = SegmentTyre(ctx, view, opened, *t, &a.timings_s);
    if (s.projected_cut) {
      ++cut;
      why += (why.empty() ? "" : "; ") + t->id + ": cut by the frame at this zoom";
      continue;
    }
    if (!s.found) {
      why += (why.empty() ? "" : "; ") + t->id + ": " + s.reason;
      continue;
    }
    if (!seg.found) {
      seg = std::move(s);
    } else {
      seg.mask |= s.mask;
      seg.box |= s.box;
      seg.width_px = std::max(seg.width_px, s.width_px);
      seg.reason += "; " + s.reason;
    }
  }
  if (!seg.found) {
    det.reason = std::string(cut ? "the tyre under the chock is not whole in this image (" : "the tyre under the chock is not found (") + why + ")";
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  const ChockFinding f = FindChock(opened, seg, &a.timings_s);
  const cv::Rect& w = f.window;
  if (w.area() == 0) {
    det.reason = f.reason;
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  // The detection is the window the chock is judged on (the harness scores it by the chock's
  // pixels it holds, or the chock's place when there is none).
  det.found = true;
  det.contour_px = ToEigen({w.tl(), {w.x + w.width, w.y}, w.br(), {w.x, w.y + w.height}});
  det.centre_px = Eigen::Vector2d(w.x + 0.5 * w.width, w.y + 0.5 * w.height);
  det.score = seg.ncc;
  det.reason = "window under the tyre: " + seg.reason;
  Verdict v;
  v.item_id = item.id;
  v.type = Verification::kRemovedInPlace;
  v.image_index = view.image_index;
  v.roi = f.evidence.empty() ? det.contour_px : ToEigen(f.evidence);
  v.score = f.band_contrast;
  v.threshold = 0;
  v.outcome = f.in_place ? Outcome::kIrregular : Outcome::kRegular;
  v.reason = std::string(f.in_place ? "IN PLACE: " : "REMOVED: ") + f.reason;
  a.evidence.push_back(v);
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

}  // namespace
}  // namespace image

std::unique_ptr<ItemInspector> MakeWheelChockInspector() { return std::make_unique<image::WheelChockInspector>(); }

}  // namespace preflight
