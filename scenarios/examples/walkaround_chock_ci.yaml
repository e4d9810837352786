# The CI sweep of the tyre (§3.7.2) and wheel chock (§3.7.3) inspectors (issue 18), run by
# tests/tools/walkaround_tyre_chock_test.cc: the left main gear from P7 on a clear day, the
# believed pose within the thesis's 0.5 m / ±15° (§3.7.2.4); the chock removed or in place in
# front of the outer tyre, the outer tyre new or worn to the limit. 2 × 2 grid points, 1 case
# each (12 verdicts: 8 tyres, 4 chocks). Seed 1839 (a development seed).
version: 1
base: walkaround_chock_base.yaml
seed: 1839
samples: 1
grid:
  items.chock_main_left: [removed, {state: in_place, side: front, material: {choice: [wood, yellow_rubber]}}]
  items.tyre_main_left_outer: [new, {state: worn, tread_depth_fraction: {uniform: [0.0, 0.1]}}]
set:
  robot.checkpoints: [P7]
  robot.pose_error.disk_radius_m: 0.5
  robot.pose_error.max_heading_deg: 15
  environment.time: day
  environment.sky: clear
