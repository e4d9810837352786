# The air inlet vent CI sweep (issue 17): the left vent at P4 closed, or open by 5–60° (the range
# the inspector claims; 1–3° is reported by angle in the README, not gated), clear day, believed
# pose off by up to 1 m / 20°. tests/tools/walkaround_vent_o2_ci_test.cc runs it behind the issue's
# goals: --gate "air_inlet_vent.fnr<=0,air_inlet_vent.closed_open.fpr<=0.02,air_inlet_vent.detection>=0.98".
version: 1
base: nominal_transit.yaml
seed: 1735
samples: 3
grid:
  items.air_inlet_vent_left: [closed, {state: open, open_angle_deg: {uniform: [5, 60]}}]
set:
  robot.checkpoints: [P4]
  robot.pose_error.shape: disk
  robot.pose_error.disk_radius_m: 1.0
  robot.pose_error.max_heading_deg: 20
