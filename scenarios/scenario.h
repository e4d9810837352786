#pragma once
/// @file The scenario language (SPEC §1, §4–5, §7; issue 3): one declarative YAML description of
/// the world — aircraft, item states, skin defects, environment, robot, camera effects, scanner —
/// whose numeric parameters may be distributions (scenarios/param.h). Loading validates the file
/// strictly (unknown keys, wrong types, out-of-range values, unknown ids are InputErrors naming
/// `file:line:column`, the key path, the bad value and what is valid); Resolve(seed) draws every
/// distribution and gives a ResolvedWorld with plain values only.
///
/// Config-as-struct (HOUSE_STYLE): each section is a struct template `XxxT<S>`; `XxxT<true>` is the
/// schema with Param<T> members (the file), `XxxT<false>` the resolved section with plain values.
/// A section's static `Fields(f, objs...)` lists its keys once; the loader, the resolver, the
/// case-record writer/reader and operator== are all generated from that one list, so they cannot
/// drift apart. Values are in file units (the key names the unit: `_m`, `_mm`, `_deg`); consumers
/// convert to SI where they use them (like ItemState::Si).
///
/// Frames: positions `*_A` are in the aircraft frame A (metres; X aft, Y starboard, Z up).
/// Skin patches (scenarios/skin_patches.h) give a local surface frame with u (mm, along +X_A),
/// v (mm, around the fuselage) and the outward normal.

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "assets/catalog.h"
#include "assets/items.h"
#include "scenarios/param.h"
#include "sim/localization.h"

namespace preflight {

/// What a key may hold, used by the loader for validation and error messages.
struct FieldSpec {
  enum class Ids { kNone, kCheckpoint, kPatch };
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices;  ///< strings: the valid values (empty: any string)
  Ids ids = Ids::kNone;              ///< strings naming checkpoints or skin patches
};
inline FieldSpec FieldRange(double lo, double hi) {
  FieldSpec s;
  s.lo = lo;
  s.hi = hi;
  return s;
}
inline FieldSpec FieldChoices(std::vector<std::string> c) {
  FieldSpec s;
  s.choices = std::move(c);
  return s;
}
inline FieldSpec FieldIds(FieldSpec::Ids ids) {
  FieldSpec s;
  s.ids = ids;
  return s;
}
inline FieldSpec FieldAny() { return {}; }

/// Schema type selector: Param<T> in the schema (S = true), T once resolved (S = false).
template <bool S, class T>
using P = std::conditional_t<S, Param<T>, T>;

// Lists one key: its YAML/JSON name is the member name.
#define PREFLIGHT_FIELD(name, spec) f(#name, spec, o.name...)

/// Prior knowledge given to the inspectors, perturbed on purpose (SPEC invariant 3).
template <bool S>
struct AircraftPriorT {
  P<S, double> catalog_sigma_m = 0.0;          ///< σ of the error added to catalog item positions, metres
  P<S, double> assumed_height_offset_m = 0.0;  ///< airframe height offset the robot assumes, metres
  P<S, std::string> pitot_cad = "same";         ///< "alternative": the CAD Pitot differs from the real one
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(catalog_sigma_m, FieldRange(0, 1));
    PREFLIGHT_FIELD(assumed_height_offset_m, FieldRange(-0.5, 0.5));
    PREFLIGHT_FIELD(pitot_cad, FieldChoices({"same", "alternative"}));
  }
};

/// `aircraft:` — the built-in A320 or an external model + catalog.
template <bool S>
struct AircraftT {
  std::string model = "a320";   ///< "a320" or a mesh path (relative to the scenario file)
  std::string catalog;          ///< catalog JSON path, required for an external model
  P<S, double> height_offset_m = 0.0;  ///< true airframe raised (+) / lowered (−), metres
  P<S, int64_t> tessellation = 1;
  AircraftPriorT<S> prior;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(model, FieldAny());
    PREFLIGHT_FIELD(catalog, FieldAny());
    PREFLIGHT_FIELD(height_offset_m, FieldRange(-0.5, 0.5));
    PREFLIGHT_FIELD(tessellation, FieldRange(1, 3));
    PREFLIGHT_FIELD(prior, FieldAny());
  }
};

/// A point on a named skin patch: u along +X_A, v around the fuselage, millimetres.
template <bool S>
struct PatchPosT {
  std::string name;
  P<S, double> u_mm = 0.0;
  P<S, double> v_mm = 0.0;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(name, FieldIds(FieldSpec::Ids::kPatch));
    PREFLIGHT_FIELD(u_mm, FieldRange(-3000, 3000));
    PREFLIGHT_FIELD(v_mm, FieldRange(-3000, 3000));
  }
};

/// Dent (pushed in) or protrusion (pushed out) with a smooth profile (thesis §4.5).
/// Exactly one of center_A / patch.
template <bool S>
struct DentT {
  std::optional<P<S, Vec3>> center_A;  ///< metres in A (projected onto the skin by the consumer)
  std::optional<PatchPosT<S>> patch;
  P<S, double> depth_mm = 1.0;         ///< > 0; the list (dents/protrusions) gives the sign
  P<S, double> diameter_mm = 50.0;
  P<S, std::string> profile = "spherical";
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(center_A, FieldRange(-100, 100));
    PREFLIGHT_FIELD(patch, FieldAny());
    PREFLIGHT_FIELD(depth_mm, FieldRange(0.01, 50));
    PREFLIGHT_FIELD(diameter_mm, FieldRange(1, 1000));
    PREFLIGHT_FIELD(profile, FieldChoices({"spherical", "gaussian", "cosine"}));
  }
};

/// Scratch: a polyline in A (metres) or on a patch (u, v in mm).
template <bool S>
struct ScratchT {
  std::vector<P<S, Vec3>> polyline_A;
  std::string patch;                       ///< patch name for polyline_uv_mm
  std::vector<P<S, Vec2>> polyline_uv_mm;
  P<S, double> width_mm = 0.5;
  P<S, double> depth_mm = 0.2;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(polyline_A, FieldRange(-100, 100));
    PREFLIGHT_FIELD(patch, FieldIds(FieldSpec::Ids::kPatch));
    PREFLIGHT_FIELD(polyline_uv_mm, FieldRange(-3000, 3000));
    PREFLIGHT_FIELD(width_mm, FieldRange(0.01, 20));
    PREFLIGHT_FIELD(depth_mm, FieldRange(0.01, 10));
  }
};

/// Through-hole in the skin.
template <bool S>
struct HoleT {
  std::optional<P<S, Vec3>> center_A;
  std::optional<PatchPosT<S>> patch;
  P<S, double> diameter_mm = 5.0;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(center_A, FieldRange(-100, 100));
    PREFLIGHT_FIELD(patch, FieldAny());
    PREFLIGHT_FIELD(diameter_mm, FieldRange(0.5, 200));
  }
};

/// A row of screw or rivet heads: a non-defect that the 3D method may mistake for one (§4.6).
/// Starts at center_A (then runs along direction_A) or on a patch (then along direction_deg in
/// the patch's u–v plane, 0 = +u).
template <bool S>
struct FastenerRowT {
  P<S, std::string> kind = "rivet";
  std::optional<P<S, Vec3>> center_A;
  std::optional<PatchPosT<S>> patch;
  P<S, Vec3> direction_A = Vec3{1, 0, 0};
  P<S, double> direction_deg = 0.0;
  P<S, int64_t> count = 10;
  P<S, double> pitch_mm = 25.0;
  P<S, double> head_diameter_mm = 6.0;
  P<S, double> height_mm = 0.2;  ///< head above the skin (+) or countersunk recess (−)
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(kind, FieldChoices({"rivet", "screw"}));
    PREFLIGHT_FIELD(center_A, FieldRange(-100, 100));
    PREFLIGHT_FIELD(patch, FieldAny());
    PREFLIGHT_FIELD(direction_A, FieldRange(-1, 1));
    PREFLIGHT_FIELD(direction_deg, FieldRange(-360, 360));
    PREFLIGHT_FIELD(count, FieldRange(1, 500));
    PREFLIGHT_FIELD(pitch_mm, FieldRange(3, 500));
    PREFLIGHT_FIELD(head_diameter_mm, FieldRange(1, 40));
    PREFLIGHT_FIELD(height_mm, FieldRange(-3, 3));
  }
};

/// A doubler/repair patch riveted over the skin: a non-defect.
template <bool S>
struct RepairPatchT {
  std::optional<P<S, Vec3>> center_A;
  std::optional<PatchPosT<S>> patch;
  P<S, double> width_mm = 200.0;
  P<S, double> height_mm = 150.0;
  P<S, double> thickness_mm = 1.0;
  P<S, double> rotation_deg = 0.0;
  P<S, bool> riveted = true;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(center_A, FieldRange(-100, 100));
    PREFLIGHT_FIELD(patch, FieldAny());
    PREFLIGHT_FIELD(width_mm, FieldRange(10, 3000));
    PREFLIGHT_FIELD(height_mm, FieldRange(10, 3000));
    PREFLIGHT_FIELD(thickness_mm, FieldRange(0, 10));
    PREFLIGHT_FIELD(rotation_deg, FieldRange(-180, 180));
    PREFLIGHT_FIELD(riveted, FieldAny());
  }
};

/// `skin:` — fuselage/radome condition for the 3D scanner (SPEC §4 last row).
template <bool S>
struct SkinT {
  std::vector<DentT<S>> dents;
  std::vector<DentT<S>> protrusions;
  std::vector<ScratchT<S>> scratches;
  std::vector<HoleT<S>> holes;
  std::vector<FastenerRowT<S>> fasteners;
  std::vector<RepairPatchT<S>> repair_patches;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(dents, FieldAny());
    PREFLIGHT_FIELD(protrusions, FieldAny());
    PREFLIGHT_FIELD(scratches, FieldAny());
    PREFLIGHT_FIELD(holes, FieldAny());
    PREFLIGHT_FIELD(fasteners, FieldAny());
    PREFLIGHT_FIELD(repair_patches, FieldAny());
  }
};

/// An artificial spot light: lit in the hangar at any time and on the tarmac at dusk and night;
/// off on the tarmac by day (a flood light is set against the dark, not against the sun).
template <bool S>
struct SpotT {
  P<S, Vec3> position_A = Vec3{0, -8, 6};
  P<S, Vec3> target_A = Vec3{5, 0, 3};
  P<S, double> intensity = 1.0;      ///< relative to a clear-day sun = 1
  P<S, double> cone_deg = 40.0;      ///< full cone angle
  P<S, double> color_temperature_k = 4000.0;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(position_A, FieldRange(-200, 200));
    PREFLIGHT_FIELD(target_A, FieldRange(-200, 200));
    PREFLIGHT_FIELD(intensity, FieldRange(0, 100));
    PREFLIGHT_FIELD(cone_deg, FieldRange(1, 170));
    PREFLIGHT_FIELD(color_temperature_k, FieldRange(1500, 10000));
  }
};

/// Background clutter densities in [0, 1] (0 = none).
template <bool S>
struct ClutterT {
  P<S, double> vehicles = 0.3;
  P<S, double> staff = 0.2;
  P<S, double> buildings = 0.5;
  P<S, double> hangar_equipment = 0.0;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(vehicles, FieldRange(0, 1));
    PREFLIGHT_FIELD(staff, FieldRange(0, 1));
    PREFLIGHT_FIELD(buildings, FieldRange(0, 1));
    PREFLIGHT_FIELD(hangar_equipment, FieldRange(0, 1));
  }
};

/// `environment:` — site, sun, sky, time of day, artificial spots, clutter.
/// Sun azimuth: from +X_A (aft) towards +Y_A (starboard); elevation above the ground plane.
template <bool S>
struct EnvironmentT {
  P<S, std::string> site = "tarmac";
  P<S, double> sun_elevation_deg = 45.0;
  P<S, double> sun_azimuth_deg = 135.0;
  P<S, std::string> sky = "clear";
  P<S, std::string> time = "day";
  std::vector<SpotT<S>> spots;
  ClutterT<S> clutter;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(site, FieldChoices({"tarmac", "hangar"}));
    PREFLIGHT_FIELD(sun_elevation_deg, FieldRange(-90, 90));
    PREFLIGHT_FIELD(sun_azimuth_deg, FieldRange(0, 360));
    PREFLIGHT_FIELD(sky, FieldChoices({"clear", "overcast"}));
    PREFLIGHT_FIELD(time, FieldChoices({"day", "dusk", "night"}));
    PREFLIGHT_FIELD(spots, FieldAny());
    PREFLIGHT_FIELD(clutter, FieldAny());
  }
};

/// An explicit believed robot pose (in addition to / instead of checkpoints).
template <bool S>
struct PoseT {
  std::string id;
  P<S, double> x_m = 0.0;
  P<S, double> y_m = 0.0;
  P<S, double> heading_deg = 0.0;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(id, FieldAny());
    PREFLIGHT_FIELD(x_m, FieldRange(-200, 200));
    PREFLIGHT_FIELD(y_m, FieldRange(-200, 200));
    PREFLIGHT_FIELD(heading_deg, FieldRange(-360, 360));
  }
};

/// Localization error model (sim/localization.h; thesis §2.4, §3.6.1.9 dataset: disk of 1 m,
/// heading ±20°). The aircraft height offset is aircraft.height_offset_m, not part of this.
template <bool S>
struct PoseErrorT {
  P<S, std::string> shape = "none";
  P<S, double> disk_radius_m = 0.0;
  P<S, double> max_dx_m = 0.0;
  P<S, double> max_dy_m = 0.0;
  P<S, double> sigma_x_m = 0.0;
  P<S, double> sigma_y_m = 0.0;
  P<S, double> max_heading_deg = 0.0;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(shape, FieldChoices({"none", "disk", "box", "normal"}));
    PREFLIGHT_FIELD(disk_radius_m, FieldRange(0, 5));
    PREFLIGHT_FIELD(max_dx_m, FieldRange(0, 5));
    PREFLIGHT_FIELD(max_dy_m, FieldRange(0, 5));
    PREFLIGHT_FIELD(sigma_x_m, FieldRange(0, 2));
    PREFLIGHT_FIELD(sigma_y_m, FieldRange(0, 2));
    PREFLIGHT_FIELD(max_heading_deg, FieldRange(0, 180));
  }
};

/// PTZ pointing error: Gaussian repeatability and preset quantization (SPEC §3).
template <bool S>
struct PointingErrorT {
  P<S, double> pan_sigma_deg = 0.05;
  P<S, double> tilt_sigma_deg = 0.05;
  P<S, double> quantization_deg = 0.1;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(pan_sigma_deg, FieldRange(0, 10));
    PREFLIGHT_FIELD(tilt_sigma_deg, FieldRange(0, 10));
    PREFLIGHT_FIELD(quantization_deg, FieldRange(0, 5));
  }
};

/// `robot:` — where it stops, how wrong navigation is, camera height, pointing error.
/// `checkpoints: all` (or omitting both checkpoints and poses) visits every checkpoint.
template <bool S>
struct RobotT {
  std::vector<std::string> checkpoints;
  std::vector<PoseT<S>> poses;
  PoseErrorT<S> pose_error;
  P<S, double> camera_height_m = 1.40;
  PointingErrorT<S> pointing_error;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(checkpoints, FieldIds(FieldSpec::Ids::kCheckpoint));
    PREFLIGHT_FIELD(poses, FieldAny());
    PREFLIGHT_FIELD(pose_error, FieldAny());
    PREFLIGHT_FIELD(camera_height_m, FieldRange(0.5, 3.0));
    PREFLIGHT_FIELD(pointing_error, FieldAny());
  }
};

/// Sensor noise: shot noise scale (1 = the nominal sensor, 0 = none) and read noise.
template <bool S>
struct NoiseT {
  P<S, double> shot_scale = 1.0;
  P<S, double> read_sigma_dn = 1.5;  ///< 8-bit digital numbers
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(shot_scale, FieldRange(0, 20));
    PREFLIGHT_FIELD(read_sigma_dn, FieldRange(0, 50));
  }
};

/// `camera:` — the effects chain (SPEC §5, in this order): distortion, defocus, motion blur,
/// exposure/saturation, noise, JPEG, vignetting, Schlick bias/gain (0.5 = identity).
template <bool S>
struct CameraT {
  P<S, bool> distortion = true;
  P<S, double> max_zoom = 20.0;         ///< highest zoom the PTZ reaches (1 = zoom not applied)
  P<S, double> defocus_blur_px = 0.0;   ///< blur radius (auto-focus not settled)
  /// Captures at an unchanged PTZ state after which the auto-focus has settled and
  /// defocus_blur_px no longer applies (a robot that waits / takes the image again gets a sharp
  /// one). 0 = it never settles: every image has the blur (what `preflight render` shows).
  P<S, int64_t> defocus_settles_after = 0;
  P<S, double> motion_blur_px = 0.0;    ///< blur length
  P<S, double> motion_blur_angle_deg = 0.0;
  /// The camera's metering loop (render/auto_exposure.h): true = each photo's exposure is the
  /// condition's nominal one shifted by the settled centre-weighted meter; false = the nominal
  /// exposure (a camera on manual exposure set for the condition).
  P<S, bool> auto_exposure = true;
  P<S, double> exposure_ev = 0.0;       ///< on top of auto exposure (exposure compensation)
  /// Veiling glare of lens and dome from the sun, as a multiple of the CIE disability-glare law
  /// of the human eye (L_veil = 10 E / θ², scenarios/view.cc); 0 = off.
  P<S, double> veiling_glare = 0.25;
  P<S, double> saturation_level = 1.0;  ///< fraction of full scale where the sensor clips
  NoiseT<S> noise;
  P<S, int64_t> jpeg_quality = 90;      ///< 0 = no JPEG compression
  P<S, double> vignetting = 0.2;        ///< relative fall-off at the image corner
  P<S, double> bias = 0.5;              ///< Schlick bias (brightness)
  P<S, double> gain = 0.5;              ///< Schlick gain (contrast)
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(distortion, FieldAny());
    PREFLIGHT_FIELD(max_zoom, FieldRange(1, 20));
    PREFLIGHT_FIELD(defocus_blur_px, FieldRange(0, 50));
    PREFLIGHT_FIELD(defocus_settles_after, FieldRange(0, 10));
    PREFLIGHT_FIELD(motion_blur_px, FieldRange(0, 100));
    PREFLIGHT_FIELD(motion_blur_angle_deg, FieldRange(-180, 180));
    PREFLIGHT_FIELD(auto_exposure, FieldAny());
    PREFLIGHT_FIELD(exposure_ev, FieldRange(-8, 8));
    PREFLIGHT_FIELD(veiling_glare, FieldRange(0, 4));
    PREFLIGHT_FIELD(saturation_level, FieldRange(0.05, 1));
    PREFLIGHT_FIELD(noise, FieldAny());
    PREFLIGHT_FIELD(jpeg_quality, FieldRange(0, 100));
    PREFLIGHT_FIELD(vignetting, FieldRange(0, 1));
    PREFLIGHT_FIELD(bias, FieldRange(0.01, 0.99));
    PREFLIGHT_FIELD(gain, FieldRange(0.01, 0.99));
  }
};

/// Scanner dropouts: grazing incidence, dark surfaces, random.
template <bool S>
struct DropoutsT {
  P<S, double> grazing_deg = 75.0;     ///< no points beyond this incidence angle
  P<S, double> dark_albedo = 0.05;     ///< no points on surfaces darker than this
  P<S, double> random_fraction = 0.0;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(grazing_deg, FieldRange(0, 90));
    PREFLIGHT_FIELD(dark_albedo, FieldRange(0, 1));
    PREFLIGHT_FIELD(random_fraction, FieldRange(0, 1));
  }
};

/// A scan station: the skin point the scanner looks at. Exactly one of center_A / patch.
template <bool S>
struct ScanTargetT {
  std::string id;
  std::optional<P<S, Vec3>> center_A;
  std::optional<PatchPosT<S>> patch;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(id, FieldAny());
    PREFLIGHT_FIELD(center_A, FieldRange(-100, 100));
    PREFLIGHT_FIELD(patch, FieldAny());
  }
};

/// `scanner:` — the structured-light scanner (SPEC §3).
template <bool S>
struct ScannerT {
  P<S, std::string> mode = "one-shot";
  P<S, double> sweep_pan_deg = 10.0;
  P<S, int64_t> frames = 150;
  P<S, int64_t> points = 30000;        ///< one-shot output after decimation
  P<S, double> standoff_m = 0.7;
  P<S, double> noise_sigma_mm = 0.1;  ///< range noise σ at standoff_m, normal incidence (∝ range²)
  P<S, double> registration_error_mm = 0.05;
  DropoutsT<S> dropouts;
  std::vector<ScanTargetT<S>> targets;
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(mode, FieldChoices({"one-shot", "scanning"}));
    PREFLIGHT_FIELD(sweep_pan_deg, FieldRange(0, 90));
    PREFLIGHT_FIELD(frames, FieldRange(1, 2000));
    PREFLIGHT_FIELD(points, FieldRange(100, 2000000));
    PREFLIGHT_FIELD(standoff_m, FieldRange(0.4, 1.0));
    PREFLIGHT_FIELD(noise_sigma_mm, FieldRange(0, 2));
    PREFLIGHT_FIELD(registration_error_mm, FieldRange(0, 5));
    PREFLIGHT_FIELD(dropouts, FieldAny());
    PREFLIGHT_FIELD(targets, FieldAny());
  }
};

/// A robot station in the resolved world: the believed pose (the commanded checkpoint or the
/// explicit pose) and the drawn localization error (true = believed + error, see TruePoseOf).
struct Station {
  std::string id;
  double x_m = 0, y_m = 0, heading_deg = 0;       ///< believed, in A
  double error_dx_m = 0, error_dy_m = 0;          ///< true minus believed, along X_A, Y_A
  double error_heading_deg = 0;                   ///< true minus believed heading
  template <class F, class... O>
  static void Fields(F& f, O&... o) {
    PREFLIGHT_FIELD(id, FieldAny());
    PREFLIGHT_FIELD(x_m, FieldAny());
    PREFLIGHT_FIELD(y_m, FieldAny());
    PREFLIGHT_FIELD(heading_deg, FieldAny());
    PREFLIGHT_FIELD(error_dx_m, FieldAny());
    PREFLIGHT_FIELD(error_dy_m, FieldAny());
    PREFLIGHT_FIELD(error_heading_deg, FieldAny());
  }
};

#undef PREFLIGHT_FIELD

/// One `items:` entry: an item id or `all <type>s` (e.g. "all tyres"), a state (or a choice of
/// states) and state parameters in file units (choice parameters hold choice indices).
/// Parameters apply to the drawn state when it has them.
struct ItemEntrySpec {
  std::string key;          ///< as written: "oxygen_bay", "all tyres"
  bool all_of_type = false;
  ItemType type = ItemType::kOxygenBay;
  Param<std::string> state;
  std::map<std::string, Param<double>> params;
};

/// Identity of a file the scenario depends on (hash = HashBytes of its bytes, hex).
struct SourceFile {
  std::string role;  ///< "scenario", "sweep", "model", "catalog"
  std::string path;
  std::string hash;
  bool operator==(const SourceFile& o) const { return role == o.role && path == o.path && hash == o.hash; }
};

/// A loaded, validated scenario: the schema sections plus what loading found out.
struct ScenarioSpec {
  int64_t version = 1;
  std::string description;
  AircraftT<true> aircraft;
  std::vector<ItemEntrySpec> items;  ///< in file order; id entries override `all` entries
  SkinT<true> skin;
  EnvironmentT<true> environment;
  RobotT<true> robot;
  CameraT<true> camera;
  ScannerT<true> scanner;
  uint64_t seed = 0;

  // --- found while loading ---
  std::vector<std::string> sections;         ///< top-level keys present, file order
  std::vector<SourceFile> sources;           ///< scenario (+ model, catalog) files and hashes
  std::vector<std::string> item_ids;         ///< items of the aircraft, catalog order
  std::map<std::string, ItemType> item_types;
  std::vector<Checkpoint> checkpoint_table;  ///< the aircraft's checkpoints

  /// Number of distributions (random parameters) in the file, vector components counted once.
  int CountDistributions() const;
};

/// One drawn distribution: its key path and value (numbers, or text for strings/booleans).
struct SampledValue {
  std::string path;
  bool is_text = false;
  double number = 0;
  std::string text;
  bool operator==(const SampledValue& o) const {
    return path == o.path && is_text == o.is_text && number == o.number && text == o.text;
  }
};

/// A scenario with every distribution drawn: plain values only (file units).
struct ResolvedWorld {
  int64_t version = 1;
  std::string description;
  AircraftT<false> aircraft;
  ItemStates items;                  ///< every item of the aircraft (nominal ones included)
  std::map<std::string, ItemType> item_types;  ///< type of every item in `items`
  SkinT<false> skin;
  EnvironmentT<false> environment;
  RobotT<false> robot;
  CameraT<false> camera;
  ScannerT<false> scanner;
  std::vector<Station> stations;     ///< checkpoints then explicit poses, with drawn errors

  bool operator==(const ResolvedWorld& o) const;
  bool operator!=(const ResolvedWorld& o) const { return !(*this == o); }
};

/// Loads and validates a scenario file. `overrides` (key path -> YAML text) is used by sweeps.
/// @throws InputError "file:line:col: key.path: problem (valid: ...)" for malformed YAML, an
/// unknown key, a wrong type, an out-of-range value or distribution, an unknown item id, state,
/// parameter, checkpoint or patch, a missing file.
ScenarioSpec LoadScenario(const std::string& path);

/// Like LoadScenario for text already in memory; `file_name` is used in messages and relative
/// paths resolve against `base_dir`.
ScenarioSpec LoadScenarioText(const std::string& text, const std::string& file_name,
                              const std::string& base_dir = ".");

/// Draws every distribution: parameter "a.b.c" from Rng(DeriveSeed(seed, "a.b.c")); the
/// localization error of station s from DeriveSeed(seed, "robot.pose_error/" + s).
/// `sampled` (optional) receives the key path and drawn value of every distribution.
/// Never throws for a spec produced by LoadScenario.
ResolvedWorld Resolve(const ScenarioSpec& spec, uint64_t seed, std::vector<SampledValue>* sampled = nullptr);

/// The localization error model of a resolved robot (SI units, sim/localization.h).
LocalizationErrorModel ToLocalizationModel(const PoseErrorT<false>& e);

/// Believed pose X_AR of a station (planar, on the ground).
Eigen::Isometry3d BelievedPoseOf(const Station& s);
/// True pose X_AR of a station: believed + drawn error (sim/localization.h TruePose).
Eigen::Isometry3d TruePoseOf(const Station& s);

/// Item id -> whether the item matches `all <type>s` style keys: returns the type for
/// "all tyres", "all tyre", "all pitot_probes"; nullopt otherwise.
std::optional<ItemType> ParseAllOfType(const std::string& key);

}  // namespace preflight
