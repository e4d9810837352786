#include "scenarios/html.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace preflight {
namespace {

std::string F(double v) {
  std::ostringstream ss;
  ss << std::fixed << std::setprecision(1) << v;
  return ss.str();
}

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Andrew's monotone chain.
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

std::string Color(const std::string& material) {
  if (material.find("red") != std::string::npos) return "#c0392b";
  if (material.find("glass") != std::string::npos || material.find("rubber") != std::string::npos) return "#333";
  if (material.find("chock") != std::string::npos) return "#d4a017";
  if (material.find("metal") != std::string::npos || material.find("gear") != std::string::npos) return "#8a9099";
  return "#d9dde3";
}

}  // namespace

std::string HtmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string HtmlTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::ostringstream s;
  s << "<table><thead><tr>";
  for (const auto& h : header) s << "<th>" << HtmlEscape(h) << "</th>";
  s << "</tr></thead><tbody>\n";
  for (const auto& r : rows) {
    s << "<tr>";
    for (const auto& c : r) s << "<td>" << HtmlEscape(c) << "</td>";
    s << "</tr>\n";
  }
  s << "</tbody></table>\n";
  return s.str();
}

std::string SvgView(const Aircraft& ac, bool plan, int width_px) {
  Eigen::AlignedBox3d box = ac.model.Bounds();
  for (const auto& cp : ac.catalog.checkpoints) box.extend(Eigen::Vector3d(cp.x, cp.y, 0));
  const double margin = 1.5;
  const double x0 = box.min().x() - margin, x1 = box.max().x() + margin;
  const double v0 = plan ? box.min().y() - margin : -0.5, v1 = plan ? box.max().y() + margin : box.max().z() + margin;
  const double scale = width_px / (x1 - x0);
  const int height_px = static_cast<int>(std::ceil((v1 - v0) * scale));
  auto X = [&](double x) { return (x - x0) * scale; };
  // Plan: seen from above with the nose to the left, so starboard (+Y) is up.
  auto V = [&](double v) { return (v1 - v) * scale; };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width_px << "' height='" << height_px
    << "' style='background:#2b2f33'>\n";
  if (!plan) s << "<line x1='0' x2='" << width_px << "' y1='" << F(V(0)) << "' y2='" << F(V(0)) << "' stroke='#777'/>\n";
  // Parts, largest first so small items stay visible.
  std::vector<const Part*> parts;
  for (const auto& p : ac.model.parts) parts.push_back(&p);
  std::stable_sort(parts.begin(), parts.end(), [](const Part* a, const Part* b) {
    return a->mesh.SurfaceArea() > b->mesh.SurfaceArea();
  });
  for (const Part* p : parts) {
    std::vector<Eigen::Vector2d> pts;
    const size_t stride = std::max<size_t>(1, p->mesh.positions.size() / 4000);
    for (size_t i = 0; i < p->mesh.positions.size(); i += stride) {
      const auto& q = p->mesh.positions[i];
      pts.emplace_back(q.x(), plan ? q.y() : q.z());
    }
    const auto hull = ConvexHull(pts);
    if (hull.size() < 3) continue;
    s << "<polygon fill='" << Color(p->material) << "' fill-opacity='0.85' stroke='#555' stroke-width='0.5' points='";
    for (const auto& h : hull) s << F(X(h.x())) << "," << F(V(h.y())) << " ";
    s << "'><title>" << HtmlEscape(p->name) << "</title></polygon>\n";
  }
  for (const auto& it : ac.catalog.items) {
    const double v = plan ? it.p_AI.y() : it.p_AI.z();
    s << "<circle cx='" << F(X(it.p_AI.x())) << "' cy='" << F(V(v)) << "' r='3' fill='#f39c12'><title>"
      << HtmlEscape(it.id) << "</title></circle>\n";
  }
  if (plan) {
    for (const auto& cp : ac.catalog.checkpoints) {
      for (const auto& id : cp.items) {
        const auto* it = ac.catalog.FindItem(id);
        if (!it) continue;
        s << "<line x1='" << F(X(cp.x)) << "' y1='" << F(V(cp.y)) << "' x2='" << F(X(it->p_AI.x())) << "' y2='"
          << F(V(it->p_AI.y())) << "' stroke='#3498db' stroke-opacity='0.5' stroke-dasharray='3,3'/>\n";
      }
      const double hx = std::cos(cp.heading), hy = std::sin(cp.heading);
      s << "<circle cx='" << F(X(cp.x)) << "' cy='" << F(V(cp.y)) << "' r='6' fill='#2ecc71'/>"
        << "<line x1='" << F(X(cp.x)) << "' y1='" << F(V(cp.y)) << "' x2='" << F(X(cp.x + 1.2 * hx)) << "' y2='"
        << F(V(cp.y + 1.2 * hy)) << "' stroke='#2ecc71' stroke-width='3'/>"
        << "<text x='" << F(X(cp.x) + 8) << "' y='" << F(V(cp.y) - 8) << "' fill='#fff' font-size='12'>"
        << HtmlEscape(cp.id) << "</text>\n";
    }
  }
  s << "</svg>\n";
  return s.str();
}

std::string HtmlPage(const std::string& title, const std::string& body) {
  return "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>" + HtmlEscape(title) +
         "</title>\n<style>body{font-family:sans-serif;margin:2em;background:#fafafa;color:#222}"
         "table{border-collapse:collapse;margin:1em 0;font-size:13px}td,th{border:1px solid #ccc;padding:3px 8px;"
         "text-align:left}th{background:#eee}h1,h2{font-weight:600}.ok{color:#1e8449}.bad{color:#c0392b}"
         "code{background:#eee;padding:1px 4px}</style></head><body>\n<h1>" +
         HtmlEscape(title) + "</h1>\n" + body + "</body></html>\n";
}

}  // namespace preflight
