// PlanView (the harness's twin of PlanScan) and the robot's prior: seeds by view name, the true and
// believed camera poses, the auto-focus settling, and a CAD prior that is the robot's, not the world.
#include <gtest/gtest.h>

#include "assets/a320.h"
#include "scenarios/case_record.h"
#include "scenarios/scenario.h"
#include "scenarios/view.h"
#include "scenarios/walkaround.h"
#include "scenarios/world.h"
#include "sim/error.h"
#include "sim/pointing.h"

namespace preflight {
namespace {

CaseRecord Case(const std::string& extra) {
  const std::string yaml = "version: 1\nseed: 9\nrobot:\n  checkpoints: [P3]\n"
                           "  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}\n" +
                           extra;
  return CaseFromSpec(LoadScenarioText(yaml, "t.yaml"), 9);
}

TEST(PlanView, SameViewNameSameDrawsOtherNameOtherDraws) {
  const CaseRecord rec = Case("");
  const PtzCameraConfig cam = WorldPtzCamera(rec.world);
  PtzState d;
  d.pan = -1.6, d.tilt = 0.4, d.zoom = 4;
  const ViewPlan a = PlanView(rec, cam, "P3", "oxygen_bay/0", d), b = PlanView(rec, cam, "P3", "oxygen_bay/0", d);
  const ViewPlan c = PlanView(rec, cam, "P3", "oxygen_bay/1", d);
  EXPECT_EQ(a.command.state.pan, b.command.state.pan);
  EXPECT_EQ(a.effects_seed, b.effects_seed);
  EXPECT_NE(a.effects_seed, c.effects_seed);
  EXPECT_NE(a.command.state.pan, c.command.state.pan);  // another repeatability draw
  // The image is rendered from the TRUE pose; the believed camera differs by the pose error.
  EXPECT_TRUE(a.X_AC_true.isApprox(X_AC(cam, a.X_AR_true, a.command.state)));
  EXPECT_TRUE(a.X_AC_believed.isApprox(X_AC(cam, a.X_AR_believed, a.command.state)));
  EXPECT_GT((a.X_AR_true.translation() - a.X_AR_believed.translation()).norm(), 1e-3);
  EXPECT_EQ(a.command.state.zoom, 4);
}

TEST(PlanView, AutofocusSettlesAfterTheConfiguredCaptures) {
  const CaseRecord never = Case("camera: {defocus_blur_px: 6}\n");
  const CaseRecord settles = Case("camera: {defocus_blur_px: 6, defocus_settles_after: 1}\n");
  const PtzCameraConfig cam = WorldPtzCamera(never.world);
  PtzState d;
  d.tilt = 0.3;
  EXPECT_EQ(PlanView(never, cam, "P3", "v", d, 3).effects.defocus_radius_px, 6);
  EXPECT_FALSE(PlanView(never, cam, "P3", "v", d, 3).focus_settled);
  EXPECT_EQ(PlanView(settles, cam, "P3", "v", d, 0).effects.defocus_radius_px, 6);
  const ViewPlan later = PlanView(settles, cam, "P3", "v", d, 1);
  EXPECT_TRUE(later.focus_settled);
  EXPECT_EQ(later.effects.defocus_mode, DefocusMode::kOff);
}

TEST(PlanView, UnknownStationIsAnInputError) {
  const CaseRecord rec = Case("");
  EXPECT_THROW(PlanView(rec, WorldPtzCamera(rec.world), "P99", "v", PtzState{}), InputError);
}

// SPEC invariant 3: the robot's CAD is its own — nominal item states, the assumed airframe height,
// items moved with the perturbed catalog, no radome latches — never the rendered world.
TEST(RobotPrior, IsTheRobotsCadNotTheWorld) {
  const CaseRecord rec = Case(
      "aircraft: {height_offset_m: 0.3, prior: {assumed_height_offset_m: 0.0, catalog_sigma_m: 0.05}}\n"
      "items:\n  oxygen_bay: {state: open, open_angle_deg: 30}\n");
  const RobotPrior prior = MakeRobotPrior(rec);
  const Aircraft world = BuildA320(WorldA320Params(rec.world), rec.world.items);
  const Part* cad_door = prior.cad.FindPart("oxygen_bay/door");
  const Part* true_door = world.model.FindPart("oxygen_bay/door");
  ASSERT_TRUE(cad_door && true_door);
  // The door is closed in the CAD (nominal), open in the world; the airframe is 0.3 m lower.
  ASSERT_FALSE(cad_door->mesh.positions.empty());
  const Eigen::Vector3d cad_c = cad_door->mesh.positions[0].cast<double>();
  const Eigen::Vector3d true_c = true_door->mesh.positions[0].cast<double>();
  EXPECT_GT((cad_c - true_c).norm(), 0.05);
  // The CAD door moved with the believed catalog item (same shift as its centre).
  const Aircraft nominal = BuildA320(A320Params{}, {});
  const Eigen::Vector3f shift = (prior.catalog.Item("oxygen_bay").p_AI - nominal.catalog.Item("oxygen_bay").p_AI).cast<float>();
  EXPECT_GT(shift.norm(), 0.0f);
  EXPECT_TRUE(cad_door->mesh.positions[0].isApprox(nominal.model.FindPart("oxygen_bay/door")->mesh.positions[0] + shift, 1e-5f));
  // Items the robot's CAD does not have.
  int absent = 0;
  for (const CatalogItem& it : prior.catalog.items) {
    if (it.in_cad_prior) continue;
    ++absent;
    EXPECT_TRUE(prior.cad.PartsOfItem(it.id).empty()) << it.id;
  }
  EXPECT_GE(absent, 2);  // the two radome latches
}

}  // namespace
}  // namespace preflight
