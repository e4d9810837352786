# The walk-around CI gate (issue 16): the oxygen bay in each state — closed and latched, closed and
# unlatched, barely open (2–8°) — at P3, with the robot's believed pose off by up to 1 m and 20°
# (SPEC §2) and the light of a day on the tarmac. `tests/tools/walkaround_loop_test.cc` runs it
# behind `--gate "oxygen_bay.fnr<=0"`: a missed open or unlatched door fails the build.
version: 1
base: nominal_transit.yaml
seed: 1601
samples: 4
grid:
  items.oxygen_bay: [closed_latched, closed_unlatched, {state: open, open_angle_deg: {uniform: [2, 8]}}]
set:
  robot.checkpoints: [P3]
  robot.pose_error.shape: disk
  robot.pose_error.disk_radius_m: 1.0
  robot.pose_error.max_heading_deg: 20
