// The camera's metering auto-exposure and veiling glare on rendered views (issue 23): the scenario
// keys camera.auto_exposure and camera.veiling_glare change the photo as they say, and the photo
// records what was applied.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "scenarios/case_record.h"
#include "scenarios/scenario.h"
#include "scenarios/view.h"
#include "scenarios/world.h"
#include "sim/pointing.h"

namespace preflight {
namespace {

constexpr double kDeg = M_PI / 180.0;

CaseRecord Case(const std::string& extra) {
  const std::string yaml = "version: 1\nseed: 9\nrobot:\n  checkpoints: [P3]\n" + extra;
  return CaseFromSpec(LoadScenarioText(yaml, "t.yaml"), 9);
}

double Mean(const Image8& im) {
  return std::accumulate(im.data.begin(), im.data.end(), 0.0) / static_cast<double>(im.data.size());
}

// The oxygen bay's view from P3 at the catalog zoom.
ViewPlan OxygenBayView(const CaseRecord& rec) {
  const PtzCameraConfig cam = WorldPtzCamera(rec.world);
  ViewRenderer r;
  r.SetCase(rec);
  const CatalogItem& item = r.aircraft().catalog.Item("oxygen_bay");
  const Station& st = FindStation(rec.world, "P3");
  PtzState d = BlindPoint(cam, BelievedPoseOf(st), item.p_AI, item.zoom);
  return PlanView(rec, cam, "P3", "oxygen_bay/0", d);
}

// Renders the oxygen bay's view of `env` with the camera on automatic and on manual exposure and
// checks that only the automatic one moves, by the settled loop's shift, in the sign the meter
// asks for. Returns the shift.
double AutomaticVersusManual(const std::string& env) {
  const CaseRecord automatic = Case(env), manual = Case(env + "camera: {auto_exposure: false}\n");
  ViewRenderer r;
  r.SetCase(automatic);
  const ViewPlan pa = OxygenBayView(automatic), pm = OxygenBayView(manual);
  const RenderedView a = r.Render(pa);
  r.SetCase(manual);
  const RenderedView m = r.Render(pm);
  EXPECT_TRUE(a.auto_exposure.enabled);
  EXPECT_FALSE(m.auto_exposure.enabled);
  EXPECT_EQ(m.auto_exposure.correction_ev, 0.0);
  EXPECT_EQ(m.effects.exposure_ev, pm.effects.exposure_ev);  // the nominal exposure
  // The same frame metered the same; only the automatic camera acts on it.
  EXPECT_EQ(a.auto_exposure.meter, m.auto_exposure.meter);
  const double e = a.auto_exposure.error_ev, tol = pa.auto_exposure.tolerance_ev;
  const double shift = a.effects.exposure_ev - pa.effects.exposure_ev;
  EXPECT_NEAR(shift, std::clamp(std::copysign(std::max(std::abs(e) - tol, 0.0), e), -3.0, 3.0), 1e-9);
  if (shift > 0) {
    EXPECT_GT(Mean(a.photo), Mean(m.photo) + 3);
  } else if (shift < 0) {
    EXPECT_LT(Mean(a.photo), Mean(m.photo) - 3);
  }
  return shift;
}

TEST(ViewExposure, AtNightTheMeterDarkensTheFloodlitSkinAndBrightensTheUnlitOne) {
  // The apron spot aimed at the bay: the skin clips at the nominal night exposure.
  const double lit = AutomaticVersusManual(
      "environment: {time: night, sun_elevation_deg: -20, spots: [{position_A: [2, -12, 8], target_A: [6, -2, 3], "
      "intensity: 2.0, cone_deg: 35}]}\n");
  EXPECT_LT(lit, -1.0);
  // No spot: only the sky glow and the site's own lights.
  const double unlit = AutomaticVersusManual("environment: {time: night, sun_elevation_deg: -20}\n");
  EXPECT_GT(unlit, 0.5);
}

// A case whose sun is at (azimuth, elevation) in degrees, on a clear day.
CaseRecord SunCase(double az_deg, double el_deg, const std::string& camera = "") {
  az_deg = std::fmod(std::fmod(az_deg, 360.0) + 360.0, 360.0);
  return Case("environment: {time: day, sky: clear, sun_azimuth_deg: " + std::to_string(az_deg) +
              ", sun_elevation_deg: " + std::to_string(el_deg) + "}\n" + camera);
}

TEST(ViewExposure, TheSunNearTheAxisVeilsThePhotoUnlessTheAircraftHidesIt) {
  // The view's optical axis, as a sun direction.
  const ViewPlan probe = OxygenBayView(SunCase(0, 30));
  const Eigen::Vector3d z = probe.X_AC_true.rotation().col(2);
  const double axis_az = std::atan2(z.y(), z.x()) / kDeg;
  // The camera looks at the oxygen bay on the fuselage's side: a sun on the axis' bearing just
  // above the axis is behind the fuselage; on the reciprocal bearing it is behind the camera;
  // high on the axis' bearing it clears the fuselage.
  const double axis_el = std::asin(z.z()) / kDeg;
  ViewRenderer r;

  const CaseRecord behind = SunCase(axis_az + 180, 20);
  r.SetCase(behind);
  const RenderedView b = r.Render(OxygenBayView(behind));
  EXPECT_GT(b.sun_angle_deg, 90);
  EXPECT_EQ(b.effects.veil_rgb[0], 0.0);

  const CaseRecord hidden = SunCase(axis_az, std::max(axis_el, 1.0) + 2);
  r.SetCase(hidden);
  const RenderedView h = r.Render(OxygenBayView(hidden));
  EXPECT_LT(h.sun_angle_deg, 10);
  EXPECT_EQ(h.sun_visible_fraction, 0.0) << "the fuselage is between the camera and the sun";
  EXPECT_EQ(h.effects.veil_rgb[0], 0.0);

  // The veil itself: the same law the view applies, checked on a sun that the camera sees
  // (above the fuselage: 65° up, on the axis' bearing).
  const CaseRecord seen = SunCase(axis_az, 65), off = SunCase(axis_az, 65, "camera: {veiling_glare: 0}\n");
  r.SetCase(seen);
  const RenderedView s = r.Render(OxygenBayView(seen));
  r.SetCase(off);
  const RenderedView o = r.Render(OxygenBayView(off));
  ASSERT_LT(s.sun_angle_deg, 90);
  EXPECT_EQ(s.sun_visible_fraction, 1.0);
  const double th = s.sun_angle_deg;
  const double expect = 0.25 * 0.9 * 10 * M_PI * std::cos(th * kDeg) / (0.8 * th * th);
  const Eigen::Vector3d sun = SunAtNominalExposure(WorldRasterEnvironment(seen.world, seen.seed));
  EXPECT_NEAR(s.effects.veil_rgb[1], expect * sun.y(), 1e-9);
  EXPECT_GT(s.effects.veil_rgb[1], 0.0);
  EXPECT_EQ(o.effects.veil_rgb[1], 0.0);
  EXPECT_EQ(o.sun_angle_deg, s.sun_angle_deg);
}

}  // namespace
}  // namespace preflight
