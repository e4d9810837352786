#pragma once
/// @file The fuselage 3D inspector (thesis chapter 4, §4.5): detection (D1 MLS smoothing, D2 PCA
/// normals and curvature, D3 region growing, D4 labelling) and characterization (C1 projection to
/// the mean-normal plane, C2 grid/dilation/connected components/convex hull, C3 weighted
/// least-squares ideal surface, C4 depth, oriented box, location in A) of dents, protrusions and
/// scratches in a scanner point cloud.
///
/// This is a system under test (SPEC invariant 1): it sees only the cloud (points in the scanner
/// frame S, metres), the *believed* scanner pose X_AS (wrong by the robot's localization error),
/// the scanner's noise/resolution and prior knowledge (optionally a reference surface). It never
/// sees labels or the true defect list. No PCL/OpenCV type appears here (pImpl in the .cc files).
///
/// Deliberate extensions beyond the thesis, each switchable by an option (see
/// CloudInspectorOptions): E1 screw/rivet-row recognition (kFeature instead of dents), E7
/// repair-patch (plateau) recognition (kFeature instead of a protrusion), E2 higher
/// order / CAD reference surface for strong curvature (radome), E3 a rule relating αth to the
/// smallest defect (SuggestAngleThreshold), E4 residual-based candidate detection against a
/// robust global surface (the thesis's local angle test cannot see wide shallow dents), E5 a
/// grid-based MLS formulation (same local quadric, no k-d tree) as the fast default backend,
/// E6 sub-sample peak refinement of the depth, E8 scratches (line detector on the raw residual,
/// merging of collinear fragments, per-section groove depth).

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace preflight {

struct ScannerRigConfig;

/// Which implementation runs the detection steps D1–D3.
enum class CloudBackend {
  /// E5 (default): the cloud is a height field over its mean plane (thesis §4.5.2.1 assumption),
  /// so neighbours come from a regular grid in that plane; D1 is the same 2nd-order local
  /// polynomial MLS fit, D2 the same PCA, D3 the same Algorithm 1. Multithreaded, deterministic.
  kGrid,
  /// The thesis pipeline with PCL: pcl::MovingLeastSquares (order 2), pcl::NormalEstimationOMP,
  /// pcl::RegionGrowing on a pcl::search::KdTree. Slower; kept as the reference implementation.
  kPcl,
};

/// Options; defaults are the thesis's where it gives them (§4.6: αth = 0.25°, cth = 0.3), the
/// Artec Eva's figures (σ = 0.1 mm, 0.5 mm resolution) and documented choices otherwise.
/// Lengths in metres, angles in radians.
struct CloudInspectorOptions {
  CloudBackend backend = CloudBackend::kGrid;
  // --- D1 MLS (§4.5.1.1) ---
  double mls_radius = 3.0e-3;          ///< search radius of the local quadric fit (m)
  int min_neighbors = 8;               ///< fewer neighbours: point left unsmoothed, never a seed
  // --- D2 normals and curvature (§4.5.1.2) ---
  double normal_radius = 3.0e-3;       ///< PCA neighbourhood radius (m)
  /// Sparse (decimated) clouds: the MLS and PCA radii are raised to at least this many
  /// estimated point spacings (a 30 000-point one-shot over 0.37 × 0.26 m has a 1.9 mm spacing,
  /// so 3 mm would hold ~8 neighbours and normals noisier than αth). 0 = off.
  double min_radius_spacings = 4.0;
  /// E3 applied to the neighbourhood: the MLS / PCA radius is also raised until the expected
  /// noise of neighbour-normal differences (3 σ_Δ, the model of SuggestAngleThreshold with
  /// noise_sigma and the estimated spacing) is at most this fraction of αth, so the sound skin
  /// does not fragment into thousands of regions (capped at 12 mm). 0 = off.
  double radius_noise_margin = 0.6;
  // --- D3 region growing (§4.5.1.3, Algorithm 1) ---
  double angle_threshold = 0.25 * 0.017453292519943295;  ///< αth (rad), thesis 0.25°
  double curvature_threshold = 0.3;    ///< cth on σ = λ0/(λ0+λ1+λ2) (dimensionless, ≤ 1/3)
  /// Neighbourhood radius of the growth step (m); 0 = automatic (1.6 × estimated spacing, about
  /// the 8 nearest neighbours). The PCL backend uses region_neighbors nearest neighbours instead.
  double region_radius = 0.0;
  int region_neighbors = 30;           ///< kPcl only: K of pcl::RegionGrowing
  // --- D4 labelling (§4.5.1.4) ---
  /// Regions with at least this fraction of the points are sound skin (the largest always is).
  double sound_min_fraction = 0.10;
  /// E4: also mark as candidates the points whose smoothed height departs from a robust global
  /// surface fitted to the sound region by more than max(residual_threshold, 3.5 σ_s), σ_s the
  /// measured smoothed-residual spread. Without it, wide shallow dents (curvature below the
  /// skin's) are missed by the thesis's local angle test.
  bool residual_detection = true;
  double residual_threshold = 0.08e-3;  ///< (m)
  // --- C1/C2 projection, data preparation (§4.5.2.1–2) ---
  /// Resampling grid cell (m); 0 = automatic (the estimated point spacing).
  double grid_cell = 0.0;
  double merge_distance = 6.0e-3;      ///< defects closer than this are merged by dilation (m)
  int min_defect_points = 10;          ///< candidate blobs with fewer points are dropped (noise)
  // --- C3 reconstruction (§4.5.2.3) ---
  /// Order of the ideal-surface polynomial: 2 = thesis; 3 or 4 = E2 for strong curvature.
  int surface_fit_order = 2;
  /// The fit uses points outside the hull grown by this fraction of the hull's radius, up to
  /// fit_margin_min + hull radius further out (weights favour points near the defect).
  double fit_exclusion_fraction = 0.5;
  double fit_margin_min = 20.0e-3;     ///< (m)
  // --- C4 extraction (§4.5.2.4) ---
  /// A point belongs to a defect when |Δz| ≥ this (m) (the thesis's "predefined threshold").
  double point_depth_threshold = 0.05e-3;
  /// A defect is reported only when its depth |Δz|max ≥ max(min_defect_depth, 5 σ_s) (m).
  double min_defect_depth = 0.15e-3;
  double scratch_min_aspect = 4.0;     ///< length/width at or above which a defect is a scratch
  // --- E8 scratches ---
  /// Line detector on the raw residual (finds grooves too thin for the MLS/PCA steps), merging
  /// of collinear fragments into one scratch and per-section groove depth (scratches.cc).
  bool detect_scratches = true;
  double scratch_line_length = 40.0e-3;  ///< window length of the line detector (m)
  /// Detection threshold of the line detector: groove band below BOTH side bands by at least
  /// this many standard errors (dimensionless). 4.0 (was 4.5 until session 10): at 4.5 the
  /// hangar scratch at 1.9 mm spacing was missed in 5 of 50 noise seeds; at 4.0 in none, and the
  /// per-section groove fits still reject the noise (0 defects on 50 clean clouds,
  /// tests/inspect/cloud_property_test.cc).
  double scratch_line_z = 4.0;
  /// Fragments whose long axes differ by at most this are collinear (rad).
  double scratch_merge_angle = 6.0 * 0.017453292519943295;
  /// Largest gap between collinear fragments' extents along the axis that is still merged (m).
  double scratch_merge_gap = 25.0e-3;
  bool refine_peak = true;             ///< E6: quadric fit of raw Δz around the deepest point
  bool fit_profile = true;             ///< E6: depth from a bowl fitted to the whole defect (profile_fit.h); falls back to refine_peak
  // --- E1 screw/rivet rows ---
  bool detect_features = true;
  double feature_max_size = 20.0e-3;   ///< blobs longer than this are never features (m); noise inflates an 8 mm head's blob to ~15 mm in a sparse one-shot
  double feature_max_depth = 1.5e-3;   ///< |depth| above this is never a feature (m)
  int feature_min_count = 3;           ///< at least this many similar blobs on a line
  double feature_line_tolerance = 2.0e-3;  ///< distance of a blob centre to the row line (m)
  double feature_spacing_tolerance = 0.25; ///< max deviation of each gap from a whole multiple (1–3) of the pitch, relative to the pitch
  // --- E7 repair patches (doublers) ---
  /// A protrusion at least plateau_min_size wide whose points stand at ≥ 0.7 of its height
  /// over at least plateau_fraction of its area is a doubler (kFeature), not an impact.
  bool detect_plateaus = true;
  double plateau_min_size = 20.0e-3;   ///< (m)
  double plateau_fraction = 0.6;
  // --- noise and runtime ---
  double noise_sigma = 0.1e-3;         ///< scanner range noise σ (m), Artec Eva accuracy
  int num_threads = 2;                 ///< results identical for any value ≥ 1
  int min_points = 200;                ///< fewer input points: inconclusive

  /// @return false and a one-line message naming the option, its value and the valid range
  /// when a value is invalid (not finite, non-positive where a size is needed, αth outside
  /// (0, 90°), cth outside (0, 1], fit order outside 2..4, ...). `error` may be null.
  bool IsValid(std::string* error) const;
};

/// Options with the noise σ and the spacing-dependent radii taken from a scanner config
/// (accuracy → noise_sigma; mls/normal radius = max(3 mm, 6 × resolution)).
CloudInspectorOptions OptionsForScanner(const ScannerRigConfig& scanner);

/// Reference surface prior (E2): signed distance (m) of a point given in the aircraft frame A
/// from the reference (CAD) surface, positive outside the airframe (towards the scanner);
/// std::nullopt where the reference has no surface. Heights come from within 0.1 m of it; out to
/// 0.6 m it serves to register a believed pose that is too far off (E2b). The inspector maps points with the
/// *believed* pose, so the reference is registered locally (a polynomial correction fitted to
/// the sound skin) before depths are computed.
using ReferenceSurface = std::function<std::optional<double>(const Eigen::Vector3d& p_A)>;

/// kFeature: a known non-defect structure (a screw/rivet row, E1; a doubler plateau, E7).
enum class CloudDefectType { kDent, kProtrusion, kScratch, kFeature };

/// "dent", "protrusion", "scratch", "feature".
const char* ToString(CloudDefectType type);

/// One characterized defect (§4.5.2.4). Projection frame Q: origin at the cloud centroid,
/// z_Q = mean normal pointing towards the scanner (§4.5.2.1 C1.1), x_Q/y_Q in the plane.
struct CloudDefect {
  CloudDefectType type = CloudDefectType::kDent;
  /// Signed depth (m): Δz = z_ideal − z at the extreme point; > 0 dent (below the ideal
  /// surface), < 0 protrusion (§4.5.2.4 sign convention).
  double depth = 0;
  double length = 0;                   ///< PCA oriented box, long side (m); for a kScratch found by E8, the length along the groove (polyline through the per-section centreline: the arc length of a bent scratch)
  double width = 0;                    ///< PCA oriented box, short side (m)
  double orientation = 0;              ///< long axis angle from x_Q in [0, π) (rad)
  Eigen::Vector3d direction_S = Eigen::Vector3d::UnitX();  ///< long axis, unit, in S
  Eigen::Vector3d direction_A = Eigen::Vector3d::UnitX();  ///< long axis, unit, in A (believed)
  Eigen::Vector3d centre_S = Eigen::Vector3d::Zero();      ///< centroid of the defect points on the smoothed surface, S
  Eigen::Vector3d centre_A = Eigen::Vector3d::Zero();      ///< X_AS(believed) · centre_S
  Eigen::Vector3d deepest_S = Eigen::Vector3d::Zero();     ///< the extreme point, S
  Eigen::Vector3d deepest_A = Eigen::Vector3d::Zero();     ///< X_AS(believed) · deepest_S
  std::vector<Eigen::Vector2d> hull_Q; ///< convex hull (§4.5.2.2), (x, y) in Q (m)
  int point_count = 0;                 ///< points with |Δz| ≥ point_depth_threshold
  double score = 0;                    ///< |depth| / σ_s (signal-to-noise of the depth)
  bool found_by_region_growing = false;  ///< the thesis's D3 flagged points of it
  bool found_by_residual = false;        ///< E4 flagged points of it
  bool found_by_line_detector = false;   ///< E8 (scratches): the line detector flagged it
  /// E9 (inspect/cloud/closeup.h): depth, length, width and score come from a close-up scan
  /// of this defect; the location (centre, deepest point, hull, direction) stays the survey's.
  bool closeup = false;
  double survey_depth = 0;             ///< the survey scan's depth when `closeup` (m)
  int closeup_point_count = 0;         ///< point_count of the close-up report when `closeup`
};

/// Wall time per stage (seconds).
struct CloudStageTimings {
  double d1_smoothing = 0, d2_normals = 0, d3_segmentation = 0, d4_labelling = 0;
  double c1_projection = 0, c2_preparation = 0, c3_reconstruction = 0, c4_extraction = 0;
  double total = 0;
};

/// Outcome of one inspection (Ceres-style summary).
enum class CloudInspectionStatus {
  kOk,            ///< ran to the end; `defects` may be empty (sound skin)
  kInvalidOptions,///< options failed IsValid; nothing ran
  kInconclusive,  ///< too few / non-finite points, degenerate cloud: no verdict
};

struct CloudInspectionResult {
  CloudInspectionStatus status = CloudInspectionStatus::kInconclusive;
  std::string reason;                  ///< one line a maintenance engineer can read
  std::vector<CloudDefect> defects;    ///< real defects and kFeature blobs, deepest first
  CloudStageTimings timings;
  CloudInspectorOptions options;       ///< the options used (automatic values resolved)
  int num_points = 0;                  ///< valid input points
  int num_candidate_points = 0;        ///< points labelled non-sound by D4 (+E4)
  int num_regions = 0;                 ///< regions found by D3
  double spacing = 0;                  ///< estimated point spacing (m)
  double smoothed_noise = 0;           ///< σ_s: robust spread of smoothed residuals (m)
  Eigen::Vector3d mean_normal_S = Eigen::Vector3d::UnitZ();  ///< z_Q in S
  /// E2b (issue 22): the believed pose was too far off for the reference (more than half the
  /// points over 0.1 m from it) and was registered to it before the heights were taken; the
  /// correction's size. Located positions (centre_A, …) still use the believed pose.
  bool reference_registered = false;
  double registration_translation = 0;  ///< m
  double registration_rotation = 0;     ///< rad
  /// Number of defects that are not kFeature.
  int NumDefects() const;
};

/// The inspector. Stateless apart from its options; Inspect is const and thread-safe.
class FuselageInspector {
 public:
  explicit FuselageInspector(CloudInspectorOptions options = {});

  /// Inspects one cloud. `points_S`: points in the scanner frame S (metres); non-finite points
  /// are ignored. `X_AS_believed`: believed scanner pose in A, used only to locate the results
  /// (and to query `reference`). Never throws on bad data: invalid options or an unusable cloud
  /// give a result with that status and a reason.
  CloudInspectionResult Inspect(const std::vector<Eigen::Vector3d>& points_S,
                                const Eigen::Isometry3d& X_AS_believed,
                                const ReferenceSurface& reference = nullptr) const;

  const CloudInspectorOptions& options() const { return options_; }

 private:
  CloudInspectorOptions options_;
};

/// E3 — the thesis's open question (§4.6: "for detecting these shallow defects, αth had to be
/// decreased"): an αth for the smallest defect to be found. Signal: a spherical-cap dent of depth
/// d and diameter D tilts the normal at its rim by θ = atan(4dD / (D² − 4d²)) ≈ 4d/D; PCA over a
/// radius r spreads that kink over ≈ 2r, so two points a growth step ρ = 1.6·spacing apart differ
/// by ≈ θ·ρ/(2r) (a smooth dent of the same d, D tilts less: this is the best case). Noise: MLS
/// leaves σ_s ≈ σ·sqrt(6/k) with k = π r²/spacing² points; a PCA normal over k such points tilts
/// by σ_n ≈ 2σ_s/(r·√k); two neighbours share most of their neighbourhoods, so their difference
/// has σ_Δ ≈ σ_n·sqrt(8ρ/(π r)). Rule: αth = max(0.5·θ·ρ/(2r), 3·σ_Δ) — half the weakest
/// signal, never below three times the neighbour-difference noise (else the sound skin
/// fragments). When the first term is the smaller, region growing cannot see that defect at
/// this density/noise and the value returned is the noise floor (the E4 residual test is then
/// what finds it). Defaults (σ 0.1 mm, spacing 0.5 mm, r 3 mm) give a floor of ≈ 0.2°, near
/// the thesis's 0.25°. Arguments in metres; returns radians.
/// @throws InputError for non-positive or non-finite arguments or d_min ≥ D_max/2.
double SuggestAngleThreshold(double d_min, double D_max, double sigma, double spacing = 0.5e-3,
                             double normal_radius = 3.0e-3);

}  // namespace preflight
