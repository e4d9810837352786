# The Pitot CI sweep (issue 17): the left forward probe at P2 intact, covered and broken (half
# its tube missing), clear day on the tarmac, believed pose within 0.5 m / ±15° (the thesis's
# envelope); the aft probe intact. `tests/inspect/image/pitot_probe_test.cc` runs it behind the
# issue's goals `pitot_probe.removed_in_place.fnr<=0,pitot_probe.intact_broken.fnr<=0`.
version: 1
base: walkaround_pitot_base.yaml
seed: 1902
samples: 1
grid:
  items.pitot_left_fwd: [intact, covered, {state: broken, broken_fraction: 0.5, bend_deg: 0}]
set:
  robot.checkpoints: [P2]
  robot.pose_error.disk_radius_m: 0.5
  robot.pose_error.max_heading_deg: 15
  items.pitot_left_aft: intact
  environment.sky: clear
  environment.time: day
