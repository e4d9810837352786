// §3.5 CAD/image primitive matching: the similarity of Eq. 3.2–3.4 and the mutual best match in
// a bipartite graph (§3.5.1.2).

#include <algorithm>
#include <cmath>

#include "inspect/image/image_internal.h"

namespace preflight::image {

Primitive Primitive::FromSegment(const Segment& s) { return Primitive{s.Mid(), s.Length(), s.Angle()}; }
Primitive Primitive::FromEllipse(const EllipseFeature& e) { return Primitive{e.centre, e.Area(), e.angle_rad}; }

double PrimitiveSimilarity(const Primitive& x, const Primitive& y, const SimilarityParams& p) {
  // Eq. 3.2 (class c1, ratio): length or area.
  const double hi = std::max(x.size, y.size);
  const double s_size = hi > 0 ? std::min(x.size, y.size) / hi : 1.0;
  // Eq. 3.3 (class c2, bounded difference): centre distance, orientation (axial, modulo π).
  const double s_centre = (p.delta_centre_px - cv::norm(x.centre - y.centre)) / p.delta_centre_px;
  double dth = std::fmod(std::abs(x.orientation - y.orientation), CV_PI);
  dth = std::min(dth, CV_PI - dth);
  const double s_orient = (p.delta_orientation_rad - dth) / p.delta_orientation_rad;
  // Eq. 3.4: weighted sum.
  return p.w_size * s_size + p.w_centre * s_centre + p.w_orientation * s_orient;
}

std::vector<PrimitiveMatch> MatchPrimitives(const std::vector<Primitive>& model, const std::vector<Primitive>& image,
                                            double threshold, const SimilarityParams& p) {
  const size_t nm = model.size(), ni = image.size();
  // Matching matrix; edges of the bipartite graph where the score meets the threshold and is in [0, 1].
  std::vector<std::vector<double>> s(nm, std::vector<double>(ni, 0));
  auto edge = [&](size_t k, size_t m) { return s[k][m] >= threshold && s[k][m] >= 0 && s[k][m] <= 1; };
  for (size_t k = 0; k < nm; ++k)
    for (size_t m = 0; m < ni; ++m) s[k][m] = PrimitiveSimilarity(model[k], image[m], p);
  // Stage 1: best image node for every model node.
  std::vector<int> best(nm, -1);
  for (size_t k = 0; k < nm; ++k)
    for (size_t m = 0; m < ni; ++m)
      if (edge(k, m) && (best[k] < 0 || s[k][m] > s[k][best[k]])) best[k] = static_cast<int>(m);
  // Stage 2: an image node chosen by several model nodes keeps only its mutual best.
  std::vector<PrimitiveMatch> out;
  for (size_t k = 0; k < nm; ++k) {
    if (best[k] < 0) continue;
    const size_t m = static_cast<size_t>(best[k]);
    bool keep = true;
    for (size_t j = 0; j < nm; ++j)
      if (j != k && best[j] == best[k] && (s[j][m] > s[k][m] || (s[j][m] == s[k][m] && j < k))) keep = false;
    if (keep) out.push_back(PrimitiveMatch{static_cast<int>(k), best[k], s[k][m]});
  }
  return out;
}

}  // namespace preflight::image
