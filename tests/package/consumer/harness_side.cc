// Links preflight::scenarios (the harness, with the renderers under it): a scenario from text, the
// oxygen bay's view from checkpoint P3 rendered through the effects chain. Prints the photo's
// size and mean; exit 0 when it is a full-size, neither black nor white photo.
#include <cstdio>
#include <numeric>

#include "scenarios/case_record.h"
#include "scenarios/scenario.h"
#include "scenarios/view.h"
#include "scenarios/world.h"
#include "sim/pointing.h"

int main() {
  using namespace preflight;
  const CaseRecord rec = CaseFromSpec(LoadScenarioText("version: 1\nseed: 9\nrobot:\n  checkpoints: [P3]\n", "t.yaml"), 9);
  const PtzCameraConfig cam = WorldPtzCamera(rec.world);
  ViewRenderer r;
  r.SetCase(rec);
  const CatalogItem& item = r.aircraft().catalog.Item("oxygen_bay");
  const PtzState d = BlindPoint(cam, BelievedPoseOf(FindStation(rec.world, "P3")), item.p_AI, item.zoom);
  const RenderedView v = r.Render(PlanView(rec, cam, "P3", "oxygen_bay/0", d));
  const double mean = std::accumulate(v.photo.data.begin(), v.photo.data.end(), 0.0) /
                      static_cast<double>(std::max<size_t>(1, v.photo.data.size()));
  std::printf("oxygen bay from P3: %dx%d photo, mean %.1f\n", v.photo.width, v.photo.height, mean);
  return v.photo.width == cam.IntrinsicsAt(d.zoom).width && mean > 5 && mean < 250 ? 0 : 1;
}
