#pragma once
/// @file Geometry shared by the wing, engine and landing-gear builders of the built-in A320 and
/// by their tests (internal to assets/, not for other modules). Frame A (X aft, Y starboard,
/// Z up), metres, radians; every height already includes the airframe offset dz where stated.

#include <Eigen/Core>
#include <array>
#include <functional>
#include <vector>

#include "assets/a320.h"
#include "assets/mesh.h"

namespace preflight::a320 {

/// Planform of the basic (right) wing, derived from A320Params (SPEC §4): leading edge a straight
/// line from the fuselage side to the tip (sweep solved so that the outer-panel quarter-chord
/// sweep is params.wing_sweep_deg), unswept inner trailing edge up to the Yehudi kink, straight
/// outer trailing edge. Inside the fuselage (|y| < y_side) the inner panel is continued.
struct WingPlanform {
  double y_side = 0;        ///< fuselage side station (root chord), m
  double y_kink = 0;        ///< trailing-edge kink station, m
  double y_tip = 0;         ///< semi-span of the basic wing (wingspan / 2), m
  double x_le_side = 0;     ///< leading-edge X at y_side, m
  double tan_le = 0;        ///< tangent of the leading-edge sweep
  double x_te_inner = 0;    ///< trailing-edge X of the inner (unswept) panel, m
  double chord_tip = 0;     ///< chord at y_tip, m
  double z_root = 0;        ///< chord-plane Z at y = 0, dz included, m
  double tan_dihedral = 0;  ///< tangent of the dihedral angle

  double XLe(double y) const;           ///< leading-edge X at |y|
  double XTe(double y) const;           ///< trailing-edge X at |y|
  double Chord(double y) const { return XTe(y) - XLe(y); }
  double ZChord(double y) const;        ///< chord-plane Z at |y| (dz included)
  double ThicknessRatio(double y) const;  ///< t/c at |y|: 15 % root -> 11 % tip
  /// Z of the upper (upper = true) or lower wing surface at (x, |y|); x clamped to the chord.
  double SurfaceZ(double x, double y, bool upper) const;
};

/// The planform for `p` with the airframe raised by dz.
WingPlanform MakeWingPlanform(const A320Params& p, double dz);

/// Main dimensions of the nacelle and fan (CFM56-5B class), relative to the fan face.
struct EngineGeometry {
  double fan_radius = 0;         ///< fan_diameter / 2 (blade tips reach fan_radius - tip gap)
  double blade_tip_radius = 0;   ///< outermost blade radius
  double hub_radius = 0;         ///< hub (spinner base) radius
  double highlight_dx = 0;       ///< inlet highlight X minus fan-face X (negative: ahead)
  double highlight_radius = 0;   ///< inlet highlight (lip leading edge) radius
  double lip_outer_radius = 0;   ///< outer radius at the end of the lip (inlet outer diameter / 2)
  double max_radius = 0;         ///< maximum cowling radius
  double length = 0;             ///< highlight to nozzle exit
};

/// The engine geometry for `p`.
EngineGeometry MakeEngineGeometry(const A320Params& p);

/// Fan centre (centre of the fan face disc) of the left (side = -1) or right (+1) engine, frame A.
Eigen::Vector3d FanCentre(const A320Params& p, double dz, int side);

/// Unit vector, in the plane of the fan face, at `angle` from +Z turning clockwise seen from the
/// front (from -X looking aft), i.e. towards -Y first: the convention of blade_index/angle_deg.
Eigen::Vector3d FanDirection(double angle);

/// Tyre cross-section and tread of one wheel type (§3.7.2: 4 circumferential treads).
struct TyreGeometry {
  double radius = 0;         ///< unloaded outer radius (diameter / 2), m
  double width = 0;          ///< maximum section width, m
  double rim_radius = 0;     ///< radius where the tyre meets the rim flange, m
  double rim_half_width = 0; ///< axial half width at the rim flange, m
  double tread_half_width = 0;
  double groove_width = 0;   ///< new groove width at the surface, m
  double groove_depth = 0;   ///< new groove depth, m
  std::array<double, 4> groove_offsets{};  ///< axial offsets of the groove centres, descending
  double deflection = 0;     ///< static flattening at the ground: centre Z = radius - deflection
  double wheel_spacing = 0;  ///< centre-to-centre spacing of the pair on the axle, m
};

/// 46x17R20 main-wheel tyre.
TyreGeometry MainTyreGeometry(const A320Params& p);
/// 30x8.8R15 nose-wheel tyre.
TyreGeometry NoseTyreGeometry(const A320Params& p);

/// Tread-surface radius of the crown at axial offset w (|w| <= tread half width), m.
double TyreCrownRadius(const TyreGeometry& g, double w);

/// Wear weight in [0, 1] of the tread at circumferential angle psi (0 = ground contact,
/// increasing forward then up): 1 inside the worn arc [start, start + extent], 0 outside, with
/// smooth (smoothstep) ramps just inside both ends. extent >= 2 pi: 1 everywhere.
double TyreWearWeight(double psi, double start, double extent);

/// Remaining depth of groove k (0..3, groove_offsets order), as a fraction of the new depth, at
/// angle psi, for the state's tread_depth_fraction `frac` and the arc's wear weight `weight`
/// (TyreWearWeight): 1 - weight (1 - f) (1 + wobble) clamped to [0, 1], with f = frac^1.15 for
/// the centre grooves and frac^0.87 for the shoulder ones (the centre wears faster) and a slow
/// +-6 % wobble round the circumference that vanishes when new and when fully worn.
/// Continuous and non-decreasing in frac; 1 at frac = 1 or weight = 0, 0 at frac = 0, weight = 1
/// (up to the wobble, which is zero there).
double TyreGrooveRemaining(int k, double psi, double frac, double weight);

/// Tread wear indicator bars: kTyreBars across every groove, centred at psi = 2 pi (b + 0.5) /
/// kTyreBars, kTyreBarLengthM long round the crown; the bar's top stands kTyreBarHeightFraction
/// of the new groove depth above the groove floor (flush with the tread once the remaining
/// depth is that fraction: the groove is then interrupted, the remove-from-service sign).
constexpr int kTyreBars = 6;
constexpr double kTyreBarLengthM = 0.025;
constexpr double kTyreBarHeightFraction = 0.2;

/// One wheel of the built-in aircraft: its tyre item, centre and outward axle direction.
struct WheelPlacement {
  const char* tyre_id;
  Eigen::Vector3d centre;  ///< frame A; Z = radius - deflection (ground contact at Z = 0)
  int outward;             ///< +1: outward axle direction +Y, -1: -Y
  bool nose;
};

/// The six wheels (nose left/right, main left outer/inner, right inner/outer).
std::vector<WheelPlacement> WheelPlacements(const A320Params& p);

// --- small mesh helpers shared by the three builders ---

/// Mirrors a mesh through the plane y = 0 (positions and normals; orientation kept outward).
void MirrorY(TriangleMesh* mesh);

/// Cylinder of `radius` from p0 to p1 (with caps), `segments` around.
void AddTube(TriangleMesh* mesh, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius,
             int segments);

/// One section of a lifting surface (wing, tail, pylon): the chord plane is spanned by +X and
/// the spine direction; thickness is measured along `normal`, a unit vector in the YZ plane
/// (the "upper" side).
struct SpanStation {
  Eigen::Vector2d spine_yz;   ///< (y, z) of the section's chord plane
  Eigen::Vector2d normal_yz;  ///< unit thickness direction in (y, z)
  double x_le = 0;            ///< leading-edge X
  double chord = 0;
  double thickness = 0.12;    ///< t/c of the NACA 4-digit thickness form
  double camber = 0.0;        ///< maximum camber / chord (at 40 % chord)
  double thickness_scale = 1; ///< multiplies the thickness (rounded tip caps reach 0)
};

/// Closed-TE NACA 4-digit lifting surface through the stations (in order, the surface between
/// consecutive stations is ruled). `n_chord` points per side, cosine spaced; sharp trailing
/// edge (split normals), smooth elsewhere. Outward orientation when normal_yz is the spine
/// direction rotated by +90 degrees in (y, z).
void AddLiftingSurface(TriangleMesh* mesh, const std::vector<SpanStation>& stations, int n_chord);

}  // namespace preflight::a320
