# The oxygen discharge indicator CI sweep (issue 17): intact or discharged at P3, clear day,
# believed pose off by up to 1 m / 20°. tests/tools/walkaround_vent_o2_ci_test.cc runs it behind the
# issue's goals: --gate "oxygen_indicator.fnr<=0,oxygen_indicator.intact_broken.fpr<=0.02,oxygen_indicator.detection>=0.98".
version: 1
base: nominal_transit.yaml
seed: 1745
samples: 3
grid:
  items.oxygen_indicator: [intact, discharged]
set:
  robot.checkpoints: [P3]
  robot.pose_error.shape: disk
  robot.pose_error.disk_radius_m: 1.0
  robot.pose_error.max_heading_deg: 20
