// The tyre inspector (thesis §3.7.2), USABLE/USED. Detection and segmentation (§3.7.2.2):
// bilateral filter, NCC template matching (Eq. 3.10), the binarized score map, vertical elongated
// regions (ellipse fit, height > 2 × width), GrabCut seeded by the chosen region, erode / open /
// dilate. Inspection (§3.7.2.3): Frangi vesselness ridges (from the Hessian's eigenvalues) over the
// middle 80 % of the tyre's height, horizontal profile lines across them, and USED when fewer
// than the expected grooves are seen over a length beyond a threshold.
//
// The robot also knows its believed pose and its CAD prior (the thesis used neither for tyres):
// the search is bounded by the tyre's projection grown by δ (Eq. 3.8), the template has the
// projection's size, the tyre is told from its axle neighbour by the projections of all the tyres
// together (a common image offset), and the number of grooves a profile line should cross is the
// number the CAD's groove part shows from this viewpoint (an oblique view hides a shoulder groove).
//
// The precondition (§3.7.3): the chock's absence. The tyre inspector runs the chock test under its
// own tyre first; a tyre behind a chock is inspected over the part above the chock only (the
// chock hides its lower part), and its verdict says so — the chock itself is reported by the
// wheel chock item.

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "inspect/image/cad_projection.h"
#include "inspect/image/image_internal.h"
#include "inspect/image/inspector_internal.h"
#include "inspect/image/item_inspector.h"
#include "inspect/image/tyre_internal.h"
#include "sim/pointing.h"

namespace preflight {
namespace image {
namespace {

/// Parameters: the thesis's where it gives them, else ours with the reason.
struct SegmentParams {
  /// Working scale: the tyre's projected height in the reduced copy (speed; GrabCut on a
  /// downscaled ROI, documented in the README).
  double work_height_px = 120;
  /// Template (ours, the thesis cut a patch from a real image): a dark vertical band of this
  /// fraction of the projected width and height, bright margins left and right.
  double band_w = 0.55, band_h = 0.55, margin_w = 0.35;
  /// Binarization of the score map: above max(abs, rel × the best score).
  double min_score = 0.45, rel_score = 0.7;
  /// §3.7.2.2 "dominantly vertical" (ellipse major axis within this of vertical) and "height more
  /// than twice the width".
  double max_tilt_deg = 25, min_elongation = 2.0;
  /// GrabCut iterations.
  int grabcut_iterations = 3;
  /// Ours: Lab chroma above which a pixel is not rubber (tyres read ≤ 4 on renders; the chocks 20–60).
  double max_chroma = 12;
  /// Accepted mask area relative to the projection's (range known to ±1 m of 4–5 m).
  /// (a chock in front hides up to a third of the tyre: 0.39 on the development sweep).
  double min_area = 0.3, max_area = 2.0;
  /// Ours: the region's box elongation (height / width) within this factor of the projection's.
  double max_elongation_ratio = 1.6;
};

struct Candidate {
  cv::Point2d centre;  ///< image pixels
  double score = 0;
  int support = 0;
};

double KeyPointDistance(const ProjectedItem& p, const char* a, const char* b) {
  const ProjectedKeyPoint *pa = nullptr, *pb = nullptr;
  for (const auto& k : p.key_points) {
    if (k.name == a) pa = &k;
    if (k.name == b) pb = &k;
  }
  if (!pa || !pb || !pa->in_front || !pb->in_front) return 0;
  return (pa->px - pb->px).norm();
}

}  // namespace

TyreSegment SegmentTyre(const ItemContext& ctx, const ViewInput& view, const OpenedView& opened, const CatalogItem& tyre,
                        std::map<std::string, double>* timings) {
  const SegmentParams P;
  TyreSegment out;
  auto t = Clock::now();
  const PtzCameraConfig& cam = *ctx.prior->camera;
  const cv::Mat& gray = opened.gray;
  const cv::Rect img_rect(0, 0, gray.cols, gray.rows);
  const ProjectedItem proj =
      ProjectItem(cam, *ctx.prior->cad, tyre, view.X_AR_prior, view.commanded, {tyre.id + "/tyre", tyre.id + "/grooves"});
  if (!proj.in_view || proj.outline_px.size() < 3 || !proj.centre_in_front) {
    out.reason = "the CAD projection of the tyre is not in the image";
    return out;
  }
  // The box of the whole silhouette (the grooves split the tread's into strips).
  const cv::Rect qb = cv::boundingRect(WrapImage(proj.mask));
  out.projected_box = qb;
  out.projected_cut = proj.touches_border;
  // The projected size from the key points (the silhouette may be cut by the frame).
  double h_p = KeyPointDistance(proj, "tread_top", "tread_bottom");
  if (h_p < 4) h_p = qb.height;
  const double w_p = proj.touches_border ? 0.36 * h_p : std::max(0.2 * h_p, static_cast<double>(qb.width));
  out.px_per_m = h_p / std::max(0.1, tyre.size_m);
  const cv::Point2d c_p(proj.centre_px.x(), proj.centre_px.y());
  // The other tyres' projected centres (the common offset).
  std::vector<cv::Point2d> others;
  for (const CatalogItem& o : ctx.prior->catalog->items) {
    if (o.type != ItemType::kTyre || o.id == tyre.id) continue;
    Eigen::Vector2d px;
    const Eigen::Vector3d p_C = X_AC(cam, view.X_AR_prior, view.commanded).inverse() * o.p_AI;
    if (p_C.z() <= 0 || !opened.K->Project(p_C, &px)) continue;
    if (px.x() >= 0 && px.y() >= 0 && px.x() < gray.cols && px.y() < gray.rows) others.emplace_back(px.x(), px.y());
  }

  // Search window: the projection grown by δ (the tyre cannot be farther) and half a tyre.
  const double delta = view.position_uncertainty_px;
  const int gx = static_cast<int>(std::ceil(delta + 0.5 * w_p)), gy = static_cast<int>(std::ceil(delta + 0.25 * h_p));
  const cv::Rect pb(static_cast<int>(c_p.x - 0.5 * w_p), static_cast<int>(c_p.y - 0.5 * h_p), static_cast<int>(w_p),
                    static_cast<int>(h_p));
  const cv::Rect win = cv::Rect(pb.x - gx, pb.y - gy, pb.width + 2 * gx, pb.height + 2 * gy) & img_rect;
  if (win.width < 8 || win.height < 8) {
    out.reason = "search window outside the image";
    return out;
  }
  const double s = std::min(1.0, P.work_height_px / std::max(1.0, h_p));
  cv::Mat roi, bf;
  cv::resize(gray(win), roi, cv::Size(), s, s, cv::INTER_AREA);
  // §3.7.2.2: bilateral filter on the image and the template, then NCC (Eq. 3.10, mean-subtracted:
  // cv::TM_CCOEFF_NORMED, invariant to the brightness and contrast of the tyre and the ground).
  cv::bilateralFilter(roi, bf, 5, 25, 5);
  const int bw = std::max(3, static_cast<int>(std::lround(P.band_w * w_p * s)));
  const int mw = std::max(2, static_cast<int>(std::lround(P.margin_w * w_p * s)));
  // A tyre cut by the frame (the chock's zoom shows its lower part): the template as high as the window allows.
  const double visible_h = std::min(h_p, static_cast<double>((qb & img_rect).height));
  const int th = std::min(std::max(5, static_cast<int>(std::lround(P.band_h * visible_h * s))), bf.rows - 2);
  if (bf.cols <= bw + 2 * mw || th < 5) {
    out.reason = "search window smaller than the tyre template";
    return out;
  }
  cv::Mat tpl(th, bw + 2 * mw, CV_8U, cv::Scalar(170));
  tpl(cv::Rect(mw, 0, bw, th)).setTo(40);
  cv::Mat tplf, score;
  cv::bilateralFilter(tpl, tplf, 5, 25, 5);
  cv::matchTemplate(bf, tplf, score, cv::TM_CCOEFF_NORMED);
  cv::patchNaNs(score, 0);
  double best = 0;
  cv::minMaxLoc(score, nullptr, &best);
  // Binarize the score map; vertical elongated regions (§3.7.2.2, Fig. 3.79).
  cv::Mat bin = score > std::max(P.min_score, P.rel_score * best);
  cv::Mat labels, stats, cents;
  const int n = cv::connectedComponentsWithStats(bin, labels, stats, cents, 8, CV_32S);
  std::vector<Candidate> cands;
  int not_vertical = 0;
  for (int l = 1; l < n; ++l) {
    const int rw = stats.at<int>(l, cv::CC_STAT_WIDTH), rh = stats.at<int>(l, cv::CC_STAT_HEIGHT);
    const cv::Rect rb(stats.at<int>(l, cv::CC_STAT_LEFT), stats.at<int>(l, cv::CC_STAT_TOP), rw, rh);
    const cv::Mat comp = labels(rb) == l;
    // The ellipse of the region (its second moments) must be vertical and the region twice as high as wide.
    const cv::Moments m = cv::moments(comp, true);
    const double theta = 0.5 * std::atan2(2 * m.mu11, m.mu20 - m.mu02) * 180 / CV_PI;  // major axis from x
    const bool vertical = rh >= 3 && std::abs(std::abs(theta) - 90) <= P.max_tilt_deg;
    // The thesis's "height more than twice the width" is a tyre seen front-on; ours asks it only
    // when the projection is that elongated (from P5 the nose tyres are seen from the side).
    const double need = h_p >= P.min_elongation * w_p ? P.min_elongation : 1.0;
    if (!vertical || rh < need * rw) {
      ++not_vertical;
      continue;
    }
    double v = 0;
    cv::Point at;
    cv::minMaxLoc(score(rb), nullptr, &v, nullptr, &at, comp);
    Candidate c;
    c.centre = cv::Point2d(win.x + (rb.x + at.x + 0.5 * tpl.cols) / s, win.y + (rb.y + 0.5 * rh + 0.5 * tpl.rows) / s);
    c.score = v;
    cands.push_back(c);
  }
  // One tyre wider than the template's band gives a score region along each of its sides: merge
  // regions within 0.8 of a tyre width (their mean position, the best score).
  {
    std::stable_sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    std::vector<Candidate> merged;
    std::vector<int> n_in;
    for (const Candidate& k : cands) {
      size_t j = 0;
      for (; j < merged.size(); ++j)
        if (std::abs(k.centre.x - merged[j].centre.x) < 0.8 * w_p && std::abs(k.centre.y - merged[j].centre.y) < 0.5 * h_p) break;
      if (j == merged.size()) {
        merged.push_back(k);
        n_in.push_back(1);
      } else {
        merged[j].centre = (merged[j].centre * n_in[j] + k.centre) / (n_in[j] + 1);
        ++n_in[j];
      }
    }
    cands = std::move(merged);
  }
  // The common offset: another tyre found where this candidate's offset puts it. The tolerance is
  // relative to the projected separation (with the robot nearly in line with the outer tyre, a 1 m
  // error changes the pair's apparent separation by a third), but the side is kept: the outer
  // tyre is the one with its neighbour on the projection's side.
  for (Candidate& c : cands) {
    const cv::Point2d shift = c.centre - c_p;
    for (const cv::Point2d& o : others) {
      const double sep = cv::norm(o - c_p);
      for (const Candidate& g : cands)
        if (&g != &c && cv::norm(g.centre - (o + shift)) < 0.45 * sep + 0.3 * w_p &&
            (g.centre.x - c.centre.x) * (o.x - c_p.x) > 0) {
          ++c.support;
          break;
        }
    }
  }
  // The most other tyres where the offset puts them first, then the nearest the projection (under
  // a 1 m / 20° error the projection may be nearer the neighbour than the tyre). A pair far away
  // supports itself too (the main gear seen from P5): its GrabCut area is then too small, and the
  // next candidate is tried.
  std::stable_sort(cands.begin(), cands.end(), [&](const Candidate& a, const Candidate& b) {
    if (a.support != b.support) return a.support > b.support;
    return cv::norm(a.centre - c_p) < cv::norm(b.centre - c_p);
  });
  if (timings) (*timings)["tyre_match"] = Seconds(t);
  char buf[400];
  if (cands.empty() || cv::norm(cands.front().centre - c_p) > delta + 0.5 * h_p) {
    std::snprintf(buf, sizeof buf,
                  "no vertical elongated dark region like the tyre (best NCC %.2f, %d regions, %d not vertical or "
                  "not twice as high as wide)",
                  best, n - 1, not_vertical);
    out.reason = buf;
    return out;
  }
  // Ours: the candidates in order, at most 3, until one segments like the projected tyre (GrabCut
  // area and the box's elongation); the thesis took the two best regions.
  const TyreSegment base = out;
  auto attempt = [&](Candidate c) -> TyreSegment {
    TyreSegment out = base;
    // Ours: the NCC peak may sit anywhere across the tyre (the template's band is narrower than the
    // tyre): centre it on the dark (Otsu) component under the peak when that has the tyre's size.
    {
      cv::Mat dark;
      cv::threshold(bf, dark, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
      const cv::Point pk(static_cast<int>((c.centre.x - win.x) * s), static_cast<int>((c.centre.y - win.y) * s));
      cv::Mat dl, ds, dc;
      cv::connectedComponentsWithStats(dark, dl, ds, dc, 4, CV_32S);
      if (cv::Rect(0, 0, dl.cols, dl.rows).contains(pk) && dl.at<int>(pk) > 0) {
        const int l = dl.at<int>(pk);
        const double dw = ds.at<int>(l, cv::CC_STAT_WIDTH) / s, dh = ds.at<int>(l, cv::CC_STAT_HEIGHT) / s;
        const double cx = win.x + (ds.at<int>(l, cv::CC_STAT_LEFT) + 0.5 * ds.at<int>(l, cv::CC_STAT_WIDTH)) / s;
        if (dw > 0.6 * w_p && dw < 1.25 * w_p && dh > 0.5 * visible_h && dh < 1.3 * h_p && std::abs(cx - c.centre.x) < 0.4 * w_p)
          c.centre.x = cx;
      }
    }
    out.ncc = c.score;
    out.support = c.support;

    // GrabCut (§3.7.2.2, Fig. 3.80): probable foreground = a box of the tyre's projected size at
    // the region, certain foreground = the middle of the region, background = the rest of a crop.
    t = Clock::now();
    const cv::Rect crop_full = cv::Rect(static_cast<int>(c.centre.x - 1.3 * w_p), static_cast<int>(c.centre.y - 0.95 * h_p),
                                        static_cast<int>(2.6 * w_p), static_cast<int>(1.9 * h_p)) & img_rect;
    cv::Mat crop;
    const cv::Mat src = opened.rgb.empty() ? gray : opened.rgb;
    cv::resize(src(crop_full), crop, cv::Size(), s, s, cv::INTER_AREA);
    if (crop.channels() == 1) cv::cvtColor(crop, crop, cv::COLOR_GRAY2RGB);
    cv::Mat gc(crop.size(), CV_8U, cv::Scalar(cv::GC_BGD));
    auto local = [&](double x, double y) { return cv::Point(static_cast<int>((x - crop_full.x) * s), static_cast<int>((y - crop_full.y) * s)); };
    const cv::Rect crop_rect(0, 0, crop.cols, crop.rows);
    const cv::Rect pr = cv::Rect(local(c.centre.x - 0.65 * w_p, c.centre.y - 0.6 * h_p), local(c.centre.x + 0.65 * w_p, c.centre.y + 0.6 * h_p)) & crop_rect;
    const cv::Rect fg = cv::Rect(local(c.centre.x - 0.15 * w_p, c.centre.y - 0.3 * h_p), local(c.centre.x + 0.15 * w_p, c.centre.y + 0.3 * h_p)) & crop_rect;
    if (pr.area() < 16 || fg.area() < 2) {
      out.reason = "tyre region too small for GrabCut";
      return out;
    }
    gc(pr).setTo(cv::GC_PR_FGD);
    gc(fg).setTo(cv::GC_FGD);
    cv::Mat bgd, fgd;
    cv::setRNGSeed(18);  // GrabCut's GMM initialisation (k-means) is seeded: determinism
    cv::grabCut(crop, gc, cv::Rect(), bgd, fgd, P.grabcut_iterations, cv::GC_INIT_WITH_MASK);
    cv::Mat m = (gc == cv::GC_FGD) | (gc == cv::GC_PR_FGD);
    // Ours: rubber is neutral — a coloured pixel (a wooden or rubber chock against the tyre, which
    // GrabCut may join to it) is not tyre.
    if (!opened.rgb.empty()) {
      cv::Mat lab;
      cv::cvtColor(crop, lab, cv::COLOR_RGB2Lab);
      std::vector<cv::Mat> ch;
      cv::split(lab, ch);
      cv::Mat a, b;
      ch[1].convertTo(a, CV_32F, 1, -128);
      ch[2].convertTo(b, CV_32F, 1, -128);
      cv::Mat chroma;
      cv::magnitude(a, b, chroma);
      m.setTo(0, chroma > P.max_chroma);
    }
    // Clean-up (§3.7.2.2): erode (detach non-convex irregularities), open (small outliers), dilate.
    const int k = std::max(3, static_cast<int>(std::lround(0.08 * w_p * s)) | 1);
    const cv::Mat ke = cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k});
    cv::erode(m, m, ke);
    cv::morphologyEx(m, m, cv::MORPH_OPEN, ke);
    cv::dilate(m, m, ke);
    cv::Mat lab2;
    cv::connectedComponents(m, lab2, 8, CV_32S);
    const cv::Point seed((fg.x + fg.width / 2), (fg.y + fg.height / 2));
    const int keep = lab2.at<int>(seed);
    if (timings) (*timings)["tyre_grabcut"] = Seconds(t);
    if (keep == 0) {
      out.reason = "GrabCut lost the tyre region";
      return out;
    }
    m = lab2 == keep;
    cv::Mat up;
    cv::resize(m, up, crop_full.size(), 0, 0, cv::INTER_NEAREST);
    out.mask = cv::Mat::zeros(gray.size(), CV_8U);
    up.copyTo(out.mask(crop_full));
    std::vector<std::vector<cv::Point>> cs;
    cv::findContours(out.mask.clone(), cs, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    size_t bi = 0;
    for (size_t i = 0; i < cs.size(); ++i)
      if (cv::contourArea(cs[i]) > cv::contourArea(cs[bi])) bi = i;
    if (cs.empty()) {
      out.reason = "GrabCut gave no region";
      return out;
    }
    out.outline = cs[bi];
    out.box = cv::boundingRect(out.outline);
    out.width_px = out.box.width;
    const double area = cv::contourArea(out.outline), expected = CV_PI / 4 * w_p * h_p;
    const double elong = static_cast<double>(out.box.height) / std::max(1, out.box.width);
    const double q_elong = std::min(h_p, visible_h) / std::max(1.0, w_p);
    if (area < P.min_area * expected || area > P.max_area * expected ||
        std::max(elong, q_elong) / std::max(1e-9, std::min(elong, q_elong)) > P.max_elongation_ratio) {
      std::snprintf(buf, sizeof buf,
                    "GrabCut region %.2f x the projected tyre's area (valid %.2f..%.2f), elongation %.2f (projection %.2f)",
                    area / expected, P.min_area, P.max_area, elong, q_elong);
      out.reason = buf;
      return out;
    }
    out.found = true;
    std::snprintf(buf, sizeof buf,
                  "tyre: NCC %.2f, %d of %zu other tyres where the offset puts them, %.0f px from the projection, area "
                  "%.2f x projected",
                  c.score, c.support, others.size(), cv::norm(c.centre - c_p), area / expected);
    out.reason = buf;
    return out;
  };
  TyreSegment first;
  for (size_t i = 0; i < cands.size() && i < 3; ++i) {
    if (cv::norm(cands[i].centre - c_p) > delta + 0.5 * h_p) break;
    TyreSegment r = attempt(cands[i]);
    if (r.found) {
      if (i > 0) r.reason += " (candidate " + std::to_string(i + 1) + ")";
      return r;
    }
    if (i == 0) first = std::move(r);
  }
  return first;
}

cv::Mat Frangi(const cv::Mat& img, const std::vector<double>& sigmas, double beta, double c) {
  cv::Mat out = cv::Mat::zeros(img.size(), CV_32F);
  cv::Mat l1(img.size(), CV_32F), l2(img.size(), CV_32F);
  for (double sg : sigmas) {
    cv::Mat g, dxx, dyy, dxy;
    cv::GaussianBlur(img, g, cv::Size(), sg, sg);
    cv::Sobel(g, dxx, CV_32F, 2, 0, 3);
    cv::Sobel(g, dyy, CV_32F, 0, 2, 3);
    cv::Sobel(g, dxy, CV_32F, 1, 1, 3);
    const float s2 = static_cast<float>(sg * sg);
    float s_max = 0;
    for (int y = 0; y < img.rows; ++y) {
      const float *a = dxx.ptr<float>(y), *b = dyy.ptr<float>(y), *d = dxy.ptr<float>(y);
      float *p1 = l1.ptr<float>(y), *p2 = l2.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x) {
        const float xx = s2 * a[x], yy = s2 * b[x], xy = s2 * d[x];
        const float tr = 0.5f * (xx + yy), q = std::sqrt(0.25f * (xx - yy) * (xx - yy) + xy * xy);
        float e1 = tr - q, e2 = tr + q;
        if (std::abs(e1) > std::abs(e2)) std::swap(e1, e2);
        p1[x] = e1;
        p2[x] = e2;
        s_max = std::max(s_max, e1 * e1 + e2 * e2);
      }
    }
    // c ≤ 0: Frangi's own choice, half the largest Hessian norm of the image at this scale.
    const float cc = c > 0 ? static_cast<float>(c) : std::max(1e-6f, 0.5f * std::sqrt(s_max));
    const float kb = static_cast<float>(2 * beta * beta), kc = 2 * cc * cc;
    for (int y = 0; y < img.rows; ++y) {
      const float *p1 = l1.ptr<float>(y), *p2 = l2.ptr<float>(y);
      float* o = out.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x) {
        if (p2[x] <= 0) continue;  // dark ridges only
        const float rb = p1[x] / p2[x], S2 = p1[x] * p1[x] + p2[x] * p2[x];
        o[x] = std::max(o[x], std::exp(-rb * rb / kb) * (1.0f - std::exp(-S2 / kc)));
      }
    }
  }
  return out;
}

int CountRuns(const uint8_t* row, int x0, int x1, int min_gap) {
  int runs = 0, gap = min_gap;
  for (int x = x0; x < x1; ++x) {
    if (row[x]) {
      if (gap >= min_gap) ++runs;
      gap = 0;
    } else {
      ++gap;
    }
  }
  return runs;
}

// The longest run of rows (allowing 1-row interruptions) whose count is below `need`.
int LongestShortRun(const std::vector<int>& counts, int need) {
  int best = 0, cur = 0, slack = 0;
  for (int v : counts) {
    if (v < need) {
      cur += 1 + slack;
      slack = 0;
      best = std::max(best, cur);
    } else if (cur > 0 && slack < 1) {
      ++slack;
    } else {
      cur = 0;
      slack = 0;
    }
  }
  return best;
}

namespace {

struct TyreParams {
  /// Working width of the tyre for the ridge analysis (its grooves ≈ 3 px wide at it).
  double work_width_px = 120;
  /// Frangi: scales (px at the working width), β, and c — the thesis's c is relative (half the
  /// largest Hessian norm); ours is absolute on a contrast-normalised image (below).
  std::vector<double> sigmas{1.0, 1.5, 2.0};
  double beta = 0.5;
  double c_thesis = 0;     ///< on the grey levels: ≤ 0 = Frangi's half the largest Hessian norm
  /// On grey / the tyre's local mean: a groove must be about this much darker (relative) than
  /// the tread round it to respond fully (a groove worn to the limit still shows as a faint line).
  double c_ours = 0.12;
  double ridge = 0.35;     ///< vesselness above which a pixel is a ridge
  /// §3.7.2.3: the middle 80 % of the tyre's height.
  double middle = 0.8;
  /// The profile line's margin from the tyre's edge (fraction of the row's width in the mask).
  double edge_margin = 0.06;
  /// §3.7.2.3 "the length of the discontinuity … set by the user": USED beyond this (metres of
  /// image height at the tyre; the rows of one profile line cover 1/px_per_m each). Set on the
  /// development sweeps (seeds 1838, 1839): new tyres' longest runs 0–0.13 m (shading near the
  /// ground), tyres worn to the limit all round 0.6–1.1 m.
  double max_gap_m = 0.25;
};

class TyreInspector : public ItemInspector {
 public:
  ItemType type() const override { return ItemType::kTyre; }
  ViewAnalysis Analyze(const ItemContext& ctx, const ViewInput& view) const override;

 private:
  TyreParams p_;
};

ViewAnalysis TyreInspector::Analyze(const ItemContext& ctx, const ViewInput& view) const {
  const auto t_all = Clock::now();
  ViewAnalysis a;
  const CatalogItem& item = *ctx.item;
  Detection& det = a.detection;
  OpenedView opened;
  if (!OpenView(ctx, view, /*need_rgb=*/false, &a, &opened)) return a;
  const ProjectedItem proj = ProjectItem(*ctx.prior->camera, *ctx.prior->cad, item, view.X_AR_prior, view.commanded,
                                         {item.id + "/tyre", item.id + "/grooves"});
  a.projected_outline_px = proj.outline_px;
  const TyreSegment seg = SegmentTyre(ctx, view, opened, item, &a.timings_s);
  det.reason = seg.reason;
  if (!seg.found) {
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }
  det.found = true;
  det.contour_px = ToEigen(seg.outline);
  det.centre_px = Eigen::Vector2d(seg.box.x + 0.5 * seg.box.width, seg.box.y + 0.5 * seg.box.height);
  det.score = seg.ncc;
  if (!view.zoomed) {
    a.timings_s["total"] = Seconds(t_all);
    return a;
  }

  // The precondition (§3.7.3): a chock under this tyre hides its lower part.
  const ChockFinding chock = FindChock(opened, seg, &a.timings_s);

  // §3.7.2.3 on the inspection image.
  auto t = Clock::now();
  const double s = std::min(1.0, p_.work_width_px / std::max(1, seg.box.width));
  cv::Mat g, m;
  cv::resize(opened.gray(seg.box), g, cv::Size(), s, s, cv::INTER_AREA);
  cv::resize(seg.mask(seg.box), m, g.size(), 0, 0, cv::INTER_NEAREST);
  cv::Mat gf;
  g.convertTo(gf, CV_32F);
  // The thesis: vesselness on the grey levels. Ours: on grey / its local mean (a 15 % deep groove
  // reads the same under a backlight veil that halves the tyre's contrast).
  // "Ridge detection over the segmented image" (Fig. 3.85b): the background set to the tyre's mean,
  // so that Frangi's c (half the largest Hessian norm) is the tyre's, not its outline's.
  cv::Mat seg_img = gf.clone();
  seg_img.setTo(cv::mean(gf, m)[0], ~m);
  const cv::Mat v_thesis = Frangi(seg_img, p_.sigmas, p_.beta, p_.c_thesis);
  cv::Mat mean;
  cv::blur(gf, mean, cv::Size(std::max(3, g.cols / 6) | 1, std::max(3, g.cols / 6) | 1));
  const cv::Mat v_ours = Frangi(gf / (mean + 8.0f), p_.sigmas, p_.beta, p_.c_ours);
  a.timings_s["frangi"] = Seconds(t);

  t = Clock::now();
  // Expected grooves on a profile line: the CAD's groove part from this viewpoint, the middle row
  // of the tyre's projection (at most 4, the A320 tread; at least 2).
  int expected = 4;
  {
    const ProjectedItem pg =
        ProjectItem(*ctx.prior->camera, *ctx.prior->cad, item, view.X_AR_prior, view.commanded, {item.id + "/grooves"});
    if (pg.in_view && proj.in_view) {
      const cv::Mat gm = WrapImage(pg.mask);
      const cv::Rect pbx = cv::boundingRect(WrapImage(proj.mask));
      std::vector<int> counts;
      for (double f : {0.4, 0.5, 0.6}) {
        const int y = std::clamp(static_cast<int>(pbx.y + f * pbx.height), 0, gm.rows - 1);
        counts.push_back(CountRuns(gm.ptr<uint8_t>(y), std::max(0, pbx.x), std::min(gm.cols, pbx.x + pbx.width), 2));
      }
      std::sort(counts.begin(), counts.end());
      expected = std::clamp(counts[1], 2, 4);
    }
  }
  // Rows: the middle 80 % of the tyre's visible height — above the chock when one is in place.
  int top = 0, bottom = m.rows;
  for (int y = 0; y < m.rows; ++y)
    if (cv::countNonZero(m.row(y))) { top = y; break; }
  for (int y = m.rows - 1; y >= 0; --y)
    if (cv::countNonZero(m.row(y))) { bottom = y + 1; break; }
  if (chock.in_place) bottom = std::min(bottom, static_cast<int>((chock.chock_top_y - seg.box.y) * s));
  const int h = bottom - top;
  const int y0 = top + static_cast<int>(0.5 * (1 - p_.middle) * h), y1 = bottom - static_cast<int>(0.5 * (1 - p_.middle) * h);
  const cv::Mat r_thesis = v_thesis > p_.ridge, r_ours = v_ours > p_.ridge;
  std::vector<int> c_thesis, c_ours;
  for (int y = y0; y < y1; ++y) {
    const uint8_t* mr = m.ptr<uint8_t>(y);
    int xa = -1, xb = -1;
    for (int x = 0; x < m.cols; ++x)
      if (mr[x]) {
        if (xa < 0) xa = x;
        xb = x + 1;
      }
    if (xa < 0) continue;
    const int margin = static_cast<int>(p_.edge_margin * (xb - xa));
    c_thesis.push_back(CountRuns(r_thesis.ptr<uint8_t>(y), xa + margin, xb - margin, 2));
    c_ours.push_back(CountRuns(r_ours.ptr<uint8_t>(y), xa + margin, xb - margin, 2));
  }
  a.timings_s["profile"] = Seconds(t);
  const double m_per_row = 1.0 / std::max(1e-9, seg.px_per_m * s);
  const double gap_thesis = LongestShortRun(c_thesis, 4) * m_per_row;
  const double gap_ours = LongestShortRun(c_ours, expected) * m_per_row;

  Verdict v;
  v.item_id = item.id;
  v.type = Verification::kUsableUsed;
  v.image_index = view.image_index;
  v.roi = det.contour_px;
  v.score = gap_ours;
  v.threshold = p_.max_gap_m;
  char buf[600];
  if (c_ours.size() < 5) {
    v.outcome = Outcome::kNotFound;
    std::snprintf(buf, sizeof buf, "too little of the tyre visible to inspect (%zu profile lines%s)", c_ours.size(),
                  chock.in_place ? ", a chock in front hides the rest" : "");
  } else {
    v.outcome = gap_ours > p_.max_gap_m ? Outcome::kIrregular : Outcome::kRegular;
    std::snprintf(buf, sizeof buf,
                  "%s: longest run with fewer than %d grooves %.3f m (threshold %.3f m) over %zu profile lines; thesis "
                  "(4 grooves, grey-level Frangi): %.3f m%s",
                  v.outcome == Outcome::kIrregular ? "USED" : "USABLE", expected, gap_ours, p_.max_gap_m, c_ours.size(),
                  gap_thesis, chock.in_place ? "; a chock in front: inspected above it only" : "");
  }
  v.reason = buf;
  a.evidence.push_back(v);
  a.timings_s["total"] = Seconds(t_all);
  return a;
}

}  // namespace
}  // namespace image

std::unique_ptr<ItemInspector> MakeTyreInspector() { return std::make_unique<image::TyreInspector>(); }

}  // namespace preflight
