# Base of walkaround_static_port_sweep.yaml: the two static-port stations (P4 left, P12 right:
# four ports, two frame variants), every port independently uncovered or covered (either cover
# type), half of them covered on average.
version: 1
description: static ports at P4 and P12 (issue 18)
seed: 1801
robot:
  checkpoints: [P4, P12]
  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
environment:
  site: tarmac
  sun_elevation_deg: {uniform: [5, 40]}
  sun_azimuth_deg: {uniform: [0, 360]}
items:
  static_port_left_fwd: {state: {choice: [uncovered, covered_type1, uncovered, covered_type2]}}
  static_port_left_aft: {state: {choice: [uncovered, covered_type1, uncovered, covered_type2]}}
  static_port_right_fwd: {state: {choice: [uncovered, covered_type1, uncovered, covered_type2]}}
  static_port_right_aft: {state: {choice: [uncovered, covered_type1, uncovered, covered_type2]}}
