// Links only preflight::inspect (+ the sim and assets it depends on): the fuselage inspector
// (thesis chapter 4) on a flat 0.3 m patch with a 2 mm spherical dent, and the walk-around
// inspector registry. Prints what it found; exit 0 when the dent is found and the oxygen bay has
// an image inspector.
#include <cmath>
#include <cstdio>
#include <vector>

#include "assets/a320.h"
#include "inspect/cloud/fuselage_inspector.h"
#include "inspect/image/walkaround.h"
#include "sim/version.h"

int main() {
  using namespace preflight;
  std::vector<Eigen::Vector3d> pts;
  const double R = 0.06, depth = 0.002;  // dent: radius 6 cm, 2 mm deep, at the centre
  for (double x = -0.15; x <= 0.15; x += 0.001)
    for (double y = -0.15; y <= 0.15; y += 0.001) {
      const double r2 = x * x + y * y;
      const double z = 1.0 + (r2 < R * R ? depth * (1 - r2 / (R * R)) : 0.0);  // S looks along +z
      pts.emplace_back(x, y, z);
    }
  const FuselageInspector inspector;
  const CloudInspectionResult r = inspector.Inspect(pts, Eigen::Isometry3d::Identity());
  const Catalog catalog = BuildA320Catalog();
  std::printf("preflight %s: %d points, %d defect(s): %s; catalog %zu items; oxygen bay inspector: %s\n",
              VersionString().c_str(), r.num_points, r.NumDefects(), r.reason.c_str(), catalog.items.size(),
              HasImageInspector(ItemType::kOxygenBay) ? "yes" : "no");
  return r.NumDefects() >= 1 && HasImageInspector(ItemType::kOxygenBay) ? 0 : 1;
}
