#pragma once
/// @file Minimal HTML building for reports: escaping, tables, an SVG plan view of the model.

#include <string>
#include <vector>

#include "assets/a320.h"

namespace preflight {

std::string HtmlEscape(const std::string& s);

/// A table: header cells and rows of cells (cells are escaped).
std::string HtmlTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);

/// SVG plan (seen from above: X right, starboard up) or side (from port: X right, Z up) view:
/// each part drawn as the convex hull of its projected vertices, checkpoints as arrows (heading),
/// items as dots, lines from each checkpoint to the items it inspects.
std::string SvgView(const Aircraft& ac, bool plan, int width_px);

/// A complete HTML page around `body`.
std::string HtmlPage(const std::string& title, const std::string& body);

}  // namespace preflight
