#pragma once
/// @file A simulated AIRBUS standardized dial gauge (thesis §4.1.1, Fig. 4.1–4.2; §4.6.1 and
/// Table 4.1): the instrument the thesis compares its depths with, run on the true skin geometry.
///
/// Model. The gauge is a rigid ring (the measuring stand, diameter D = 34 mm, §4.6.1) with a probe
/// on its axis at the ring centre. Placed at a position c = (x, y) of a local tangent frame P
/// (z_P outward, heights z_P(x, y) in metres), the ring is pressed onto the skin and comes to rest
/// where its centre is as low as possible without the rim entering the surface: the stand plane
/// z = a + b·(x − cx) + c·(y − cy) minimizes a subject to lying on or above every rim sample.
/// That plane is the facet of the upper convex hull of the lifted rim samples above c (it
/// touches the highest rim points, usually three of them; solved exactly by a small simplex). The
/// rim is a circle in the tilted stand plane, so its samples are taken on the ellipse it projects
/// to (fixed-point iteration on the tilt; the same reading under any tilt of P). The probe reads
/// the distance from the stand plane down to the surface along the stand's axis: positive below
/// the plane (a dent), negative above it (a bump under the ring).
///
/// Zeroing. The gauge is zeroed on sound skin: every reading is the raw reading minus the raw
/// reading of the same gauge at the same place on the undisplaced base surface, so the fuselage
/// curvature does not count as depth (on a concave skin the raw reading of sound skin is the
/// sagitta of the chord D; on a convex one the stand rocks on the crown and reads ≈ 0).
///
/// Operator. The inspector moves the gauge around the defect and keeps the maximum reading:
/// positions on a grid of step search_step_m within search_radius_m of the given centre (coarse
/// stage: the surface on a ≤ 0.5 mm bilinear raster, zeroed with the base reading at the centre),
/// then a pattern search on the exact surface from the best few distinct grid maxima down to
/// refine_step_m, staying within search_radius_m + search_step_m; the kept value is the exact
/// zeroed reading where the best search ended, rounded to the dial graduation. Cost with the
/// defaults: ≈ 20k height evaluations for the raster plus ≈ 1.1k–2k stand placements, 1.5–2.5 ms
/// per defect on a DefectPatch (up to ≈ 6 ms on plateaus such as wide spherical caps).
///
/// A dent narrower than the stand reads its depth (the ring rests on sound skin
/// around it); a wider one reads less, because the stand sinks into it (Fig. 4.2): for a
/// spherical-cap dent of sphere radius Rs the reading is Rs − sqrt(Rs² − (D/2)²) wherever the
/// ring lies inside the cap.
///
/// Protrusions. Over a bump narrower than the stand the ring rests on the skin around it and the
/// probe is pushed up: the reading is negative, the bump height. DialGaugeMax with
/// DialGaugeSense::kProtrusion keeps the largest upward reading (≥ 0, metres); on a bump wider
/// than the stand the ring sits (and rocks) on the bump itself and under-reads, like a dent.
/// DialGaugeDepth (the dent reading) of a protrusion is the rocking artifact a careless
/// operator would see: the stand tipped with its rim on the crown and the opposite side on the
/// skin reads half the bump height as depth (0 with the gauge centred on the bump). Use
/// kProtrusion for protrusions.
///
/// The probe is a point: it does not model the tip radius, so it reads the full depth of grooves
/// narrower than a real tip (callers should not use it for scratches or holes).

#include <Eigen/Core>
#include <functional>
#include <string>

namespace preflight {

/// Instrument and operator parameters. Lengths in metres.
struct DialGaugeOptions {
  double stand_diameter_m = 0.034;  ///< measuring-stand (ring) diameter, §4.6.1
  int rim_samples = 72;             ///< rim samples (every 5°), ≥ 6
  double search_radius_m = 0.017;   ///< operator search: positions within this of the centre (≥ 0)
  double search_step_m = 1e-3;      ///< coarse grid step of the search (> 0)
  double refine_step_m = 0.05e-3;   ///< the pattern search stops below this step (> 0)
  double resolution_m = 0.01e-3;    ///< dial graduation: readings are rounded to it (≥ 0; 0 = none)
  /// @return false and a message naming the field and value when invalid.
  bool IsValid(std::string* error) const;
};

/// Height of a surface: z_P(x, y) in metres, (x, y) in metres of P.
using HeightFunction = std::function<double(double, double)>;

/// Where the stand rests at one position, and the raw (unzeroed) probe reading.
struct DialGaugeStand {
  Eigen::Vector3d p_PC = Eigen::Vector3d::Zero();     ///< ring centre on the stand plane (P, m)
  Eigen::Vector3d n_P = Eigen::Vector3d::UnitZ();     ///< stand axis (unit, outward, P)
  /// Distance (m) from the stand plane to the surface along −n_P: > 0 surface below the plane.
  /// NaN when the height function returned a non-finite value there.
  double probe_m = 0;
};

/// Places the stand with its centre above `position_P` on the surface `height_P` and reads the
/// probe (no zeroing, no rounding).
/// @throws InputError when `options` is invalid (names the field).
DialGaugeStand PlaceDialGauge(const HeightFunction& height_P, const Eigen::Vector2d& position_P,
                              const DialGaugeOptions& options = {});

/// The zeroed reading at a fixed position (m, unrounded): PlaceDialGauge on the surface minus
/// PlaceDialGauge on the base. > 0 inward (dent), < 0 outward. NaN if either is NaN.
/// @throws InputError when `options` is invalid.
double DialGaugeReadingAt(const HeightFunction& height_P, const HeightFunction& base_height_P,
                          const Eigen::Vector2d& position_P, const DialGaugeOptions& options = {});

/// What the operator keeps: the largest inward (kDent) or outward (kProtrusion) reading.
enum class DialGaugeSense { kDent, kProtrusion };

/// Result of the operator's search.
struct DialGaugeResult {
  double value_m = 0;   ///< max reading in the chosen sense, ≥ 0, rounded to the graduation (m)
  double raw_m = 0;     ///< the same, unrounded (m)
  Eigen::Vector2d position_P = Eigen::Vector2d::Zero();  ///< where it was read (P, m)
  int placements = 0;   ///< stand placements evaluated (coarse, exact surface and base), for cost reports
};

/// The operator's search around `centre_P` (see the file comment). value_m is NaN only when no
/// position gave a finite reading.
/// @throws InputError when `options` is invalid.
DialGaugeResult DialGaugeMax(const HeightFunction& height_P, const HeightFunction& base_height_P,
                             const Eigen::Vector2d& centre_P, DialGaugeSense sense,
                             const DialGaugeOptions& options = {});

/// Dent depth as read by the gauge (m, ≥ 0, rounded to the graduation): DialGaugeMax(kDent).
/// Typical use: DialGaugeDepth([&](double x, double y) { return patch.Height(x, y); },
/// [&](double x, double y) { return patch.base().Height(x, y); }, centre_P).
/// @throws InputError when `options` is invalid.
double DialGaugeDepth(const HeightFunction& height_P, const HeightFunction& base_height_P,
                      const Eigen::Vector2d& centre_P, const DialGaugeOptions& options = {});

}  // namespace preflight
