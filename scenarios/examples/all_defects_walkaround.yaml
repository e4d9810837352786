# Every item type in an irregular state at once (positive-defect dataset, SPEC "who uses it"):
# the thesis had no broken Pitot probe and few open doors; here each inspector gets a positive.
version: 1
description: walk-around with one defect per item type
seed: 2
robot:
  checkpoints: all
  pose_error: {shape: disk, disk_radius_m: 0.3, max_heading_deg: 5}
items:
  oxygen_bay: {state: open, open_angle_deg: {uniform: [2, 8]}}     # barely open (§3.6.1)
  oxygen_indicator: discharged
  radome_latch_left: {state: unlatched, handle_angle_deg: 45}         # §3.6.2
  air_inlet_vent_left: {state: open, open_angle_deg: 15}              # partially open (§3.6.3)
  air_inlet_vent_right: {state: open, open_angle_deg: 45}
  engine_left: {state: foreign_object, shape: {choice: [box, bag, bottle]}, size_mm: {uniform: [80, 250]}}
  engine_right: {state: missing_blade, blade_index: {uniform: [0, 35]}}   # §3.6.4
  pitot_left_fwd: {state: broken, broken_fraction: 0.5, bend_deg: 10}      # §3.6.5
  pitot_right_fwd: covered                                                # §3.6.6
  static_port_left_fwd: covered_type1                                     # §3.7.1
  static_port_right_aft: covered_type2
  all tyres: {state: worn, tread_depth_fraction: {uniform: [0.0, 0.3]}}   # each tyre draws its own wear
  tyre_nose_right: {state: worn, tread_depth_fraction: 0.1, wear_start_deg: 90, wear_extent_deg: 60}  # partial wear
  chock_main_left: in_place                                               # §3.7.3
environment:
  site: tarmac
  time: day
  sky: overcast
