// The hangar mapping (scenarios/scan_world.h): skin features on the exact skin, scan targets, the
// scan plan from the believed pose, and a scan that carries the scenario's defects.
#include <gtest/gtest.h>

#include <cmath>

#include "assets/fuselage_shape.h"
#include "render/ray/aircraft_scan.h"
#include "scenarios/scan_world.h"
#include "scenarios/skin_patches.h"
#include "scenarios/world.h"
#include "sim/error.h"

namespace preflight {
namespace {

ResolvedWorld Hangar(uint64_t seed = 3) {
  const ScenarioSpec spec =
      LoadScenario(std::string(PREFLIGHT_SOURCE_DIR) + "/scenarios/examples/hangar_skin_scan.yaml");
  return Resolve(spec, seed);
}

ResolvedWorld FromText(const std::string& yaml) { return Resolve(LoadScenarioText(yaml, "test.yaml"), 1); }

TEST(SkinPatches, FramesLieOnTheExactSkin) {
  const A320Params p;
  const FuselageShape shape(p);
  for (const std::string& name : SkinPatchNames()) {
    const Eigen::Isometry3d X = SkinPatchFrame(name, p);
    double x = 0, phi = 0;
    // Tolerance: Gauss-Newton projection converges to ~1e-9 m.
    EXPECT_LT(std::abs(shape.Project(X.translation(), &x, &phi)), 1e-7) << name;
    EXPECT_GT(X.linear().col(2).dot(shape.Normal(x, phi)), 1.0 - 1e-9) << name;
    EXPECT_GT(X.linear().col(0).x(), 0.5) << name << ": u runs along +X_A";
  }
}

TEST(SkinFeatures, HangarExampleMapsEveryEntryInOrder) {
  const ResolvedWorld w = Hangar();
  const auto f = WorldSkinFeatures(w);
  // 3 dents, 1 protrusion, 1 scratch, 2 fastener rows, 1 riveted repair patch (+ 4 rivet rows).
  ASSERT_EQ(f.size(), 12u);
  for (size_t i = 0; i < f.size(); ++i) EXPECT_EQ(f[i].defect.id, i + 1);
  EXPECT_EQ(f[0].key, "skin.dents[0]");
  EXPECT_EQ(f[0].defect.type, SkinFeatureType::kDent);
  EXPECT_EQ(f[1].defect.profile, DefectProfile::kGaussian);
  EXPECT_EQ(f[3].defect.type, SkinFeatureType::kProtrusion);
  EXPECT_NEAR(f[3].defect.depth_m, 0.6e-3, 1e-12);
  EXPECT_EQ(f[4].defect.type, SkinFeatureType::kScratch);
  ASSERT_EQ(f[4].defect.polyline_m.size(), 3u);
  EXPECT_EQ(f[5].defect.type, SkinFeatureType::kRivetRow);
  EXPECT_FALSE(f[5].defect.countersunk);
  EXPECT_TRUE(f[6].defect.countersunk);  // height_mm: -0.1
  EXPECT_EQ(f[7].defect.type, SkinFeatureType::kRepairPatch);
  EXPECT_EQ(f[8].key, "skin.repair_patches[0].rivets[0]");
  // Every centre is on the true skin (tolerance: projection accuracy).
  const FuselageShape shape(WorldA320Params(w));
  for (const auto& e : f) EXPECT_LT(std::abs(shape.SignedDistance(e.defect.p_A)), 1e-6) << e.key;
  // The first dent sits at the patch origin of forward_left.
  EXPECT_LT((f[0].defect.p_A - SkinPatchFrame("forward_left", WorldA320Params(w)).translation()).norm(), 1e-6);
  // The scratch polyline keeps its u-v lengths (tangent plane): segment 1 is 60.8 mm.
  const auto& pl = f[4].defect.polyline_m;
  EXPECT_NEAR((pl[1] - pl[0]).norm(), std::hypot(60.0, 10.0) * 1e-3, 0.5e-3);
}

TEST(SkinFeatures, BadEntriesNameTheKey) {
  const std::string base =
      "version: 1\nenvironment: {site: hangar}\nskin:\n  dents:\n    - {center_A: [7.5, -8.0, 3.9], depth_mm: 1}\n";
  try {
    WorldSkinFeatures(FromText(base));
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("skin.dents[0]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("from the skin"), std::string::npos) << e.what();
  }
}

TEST(ScanPlan, AimsFromTheBelievedPoseAndScansFromTheTrueOne) {
  const ResolvedWorld w = Hangar();
  const auto targets = WorldScanTargets(w);
  ASSERT_EQ(targets.size(), 2u);
  EXPECT_EQ(targets[0].id, "S1");
  const ScanPlan plan = PlanScan(w, 3, targets[0]);
  EXPECT_EQ(plan.station_id, "scan/S1");
  EXPECT_TRUE(plan.station_planned);
  ASSERT_TRUE(plan.aim.reachable) << plan.aim.reason;
  EXPECT_EQ(plan.request.mode, ScanMode::kOneShot);
  EXPECT_EQ(plan.request.defects.size(), 12u);
  EXPECT_NEAR(plan.request.scanner.sigma_m, 0.1e-3, 1e-15);
  EXPECT_EQ(plan.request.scanner.target_points, 30000);
  // The believed pose looks at the target at the standoff (when the rig reaches it).
  const Eigen::Vector3d p_S = plan.request.X_AS_believed.inverse() * targets[0].p_A;
  if (plan.aim.reachable) {
    EXPECT_NEAR(p_S.z(), 0.7, 1e-6);
    EXPECT_NEAR(std::hypot(p_S.x(), p_S.y()), 0.0, 1e-6);
  }
  // True and believed differ by the station's localization error only (same rig state).
  const Eigen::Isometry3d X_RS_b = plan.X_AR_believed.inverse() * plan.request.X_AS_believed;
  const Eigen::Isometry3d X_RS_t = plan.X_AR_true.inverse() * plan.request.X_AS_true;
  EXPECT_TRUE(X_RS_b.isApprox(X_RS_t, 1e-9));
  const double err_m = (plan.X_AR_true.translation() - plan.X_AR_believed.translation()).norm();
  EXPECT_GT(err_m, 0.0);
  EXPECT_LE(err_m, 0.05 + 1e-12);  // robot.pose_error disk radius of the example
  // The planned station is on the ground, on the port side, facing the skin.
  EXPECT_LT(plan.X_AR_believed.translation().y(), targets[0].p_A.y());
  EXPECT_NEAR(plan.X_AR_believed.translation().z(), 0.0, 1e-12);
  // An explicit robot pose with the target's id is used instead.
  ResolvedWorld w2 = w;
  Station s;
  s.id = "S1";
  s.x_m = plan.X_AR_believed.translation().x() + 0.1;
  s.y_m = plan.X_AR_believed.translation().y();
  w2.stations.push_back(s);
  const ScanPlan p2 = PlanScan(w2, 3, targets[0]);
  EXPECT_EQ(p2.station_id, "S1");
  EXPECT_FALSE(p2.station_planned);
  // Scanning mode override.
  EXPECT_EQ(PlanScan(w, 3, targets[0], ScanMode::kScanning).request.mode, ScanMode::kScanning);
  EXPECT_THROW(FindScanTarget(w, "S9"), InputError);
  EXPECT_THROW(ScanTargetAt(w, Eigen::Vector3d(7.5, -9.0, 3.9)), InputError);
  EXPECT_THROW(ParseScanMode("sweep"), InputError);
}

// E9: the close-up of a survey report is a one-shot scan aimed (from the believed pose) at the
// reported point at the close-up standoff, from a station whose localization error is the
// survey's plus a little odometry, with its own seed.
TEST(ScanPlan, CloseupAimsAtTheReportFromCloserWithTheSurveysPoseError) {
  const ResolvedWorld w = Hangar();
  const WorldScanTarget t = WorldScanTargets(w)[0];
  const ScanPlan survey = PlanScan(w, 3, t, ScanMode::kScanning);
  const Eigen::Vector3d report_A = t.p_A + 0.03 * (t.n_A.unitOrthogonal());
  const ScanPlan cu = PlanCloseupScan(w, 3, survey, report_A, 0.45, 1);
  EXPECT_EQ(cu.target.id, t.id + "/closeup/1");
  EXPECT_EQ(cu.station_id, "scan/" + t.id + "/closeup/1");
  EXPECT_EQ(cu.request.mode, ScanMode::kOneShot);  // whatever the survey's mode
  EXPECT_EQ(cu.request.defects.size(), survey.request.defects.size());
  EXPECT_NE(cu.request.seed, survey.request.seed);
  ASSERT_TRUE(cu.aim.reachable) << cu.aim.reason;
  const Eigen::Vector3d p_S = cu.request.X_AS_believed.inverse() * cu.target.p_A;
  EXPECT_NEAR(p_S.z(), 0.45, 1e-6);
  EXPECT_NEAR(std::hypot(p_S.x(), p_S.y()), 0.0, 1e-6);
  EXPECT_LT((cu.target.p_A - report_A).norm(), 2e-3);  // projected on the assumed skin
  // Same localization error as the survey station, up to the odometry of a short drive.
  const Eigen::Vector3d e_survey = survey.X_AR_true.translation() - survey.X_AR_believed.translation();
  const Eigen::Vector3d e_cu = cu.X_AR_true.translation() - cu.X_AR_believed.translation();
  const double driven = (cu.X_AR_believed.translation() - survey.X_AR_believed.translation()).norm();
  EXPECT_GT(driven, 0.1);  // it drove closer
  EXPECT_LT((e_cu - e_survey).norm(), 0.05 * driven + 1e-9);  // ≤ 5σ of 1 % odometry per axis (3.5σ radial)
  // Deterministic.
  const ScanPlan again = PlanCloseupScan(w, 3, survey, report_A, 0.45, 1);
  EXPECT_TRUE(again.request.X_AS_true.isApprox(cu.request.X_AS_true, 0));
  EXPECT_EQ(again.request.seed, cu.request.seed);
}

TEST(ScanPlan, ScanCarriesTheScenarioDentWithItsDepth) {
  const ResolvedWorld w = Hangar();
  const ScanPlan plan = PlanScan(w, 3, WorldScanTargets(w)[0]);
  const Aircraft ac = BuildA320(WorldA320Params(w), w.items);
  const AircraftScanner scanner(ac);
  const ScanResult scan = scanner.Scan(plan.request);
  ASSERT_TRUE(plan.aim.reachable) << plan.aim.reason;
  ASSERT_GT(scan.cloud.size(), 20000u);
  // Dent #1 (uniform 0.5–2.0 mm, 40 mm) is under the target: its deepest true depth ≈ −depth.
  double depth = WorldSkinFeatures(w)[0].defect.depth_m, deepest = 0;
  for (size_t i = 0; i < scan.cloud.size(); ++i)
    if (scan.cloud.labels[i] == 1) deepest = std::min<double>(deepest, scan.cloud.true_depth_m[i]);
  // Tolerance: the 0.5 mm lattice misses the exact centre of a 40 mm cap by < 0.35 mm:
  // sagitta change < 0.35² / (2 R_sphere) ≈ 0.02 mm for R ≥ 0.1 m.
  EXPECT_NEAR(deepest, -depth, 0.03e-3);
  bool any_screw = false;
  for (const auto& r : scan.metadata.defects) any_screw |= r.type == std::string("rivet_row") && r.points > 0;
  EXPECT_TRUE(any_screw);
}

}  // namespace
}  // namespace preflight
