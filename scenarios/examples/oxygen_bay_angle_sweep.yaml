# The smallest opening the walk-around can be trusted to see (issue 16): the oxygen bay open by
# 0.5° (the catalog's smallest) to 8°, at P3, with the believed pose off by up to 1 m and 20° (SPEC §2),
# on a clear day on the tarmac. Per opening angle, the README gives the CLOSED/OPEN detection (TP
# rate among the detected doors) from `preflight sweep scenarios/examples/oxygen_bay_angle_sweep.yaml`.
version: 1
base: nominal_transit.yaml
seed: 1602
samples: 8
grid:
  items.oxygen_bay.open_angle_deg: [0.5, 1, 2, 3, 5, 8]
set:
  items.oxygen_bay.state: open
  robot.checkpoints: [P3]
  robot.pose_error.shape: disk
  robot.pose_error.disk_radius_m: 1.0
  robot.pose_error.max_heading_deg: 20
