# Base of lighting_sweep.yaml: the static port / air inlet vent station and the oxygen bay
# station, a light spot for the night samples (it is ignored by day), sun low in the sky.
version: 1
description: lighting sweep base (static ports, oxygen bay)
seed: 31
robot:
  checkpoints: [P3, P4, P12]
  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 10}
environment:
  site: tarmac
  sun_elevation_deg: {uniform: [5, 40]}
  sun_azimuth_deg: {uniform: [0, 360]}
  spots:
    - {position_A: [2, -12, 8], target_A: [6, -2, 3], intensity: 2.0, cone_deg: 35}
items:
  static_port_left_fwd: {state: {choice: [uncovered, covered_type1, covered_type2]}}
  oxygen_bay: {state: {choice: [closed_latched, open]}, open_angle_deg: {uniform: [3, 30]}}
