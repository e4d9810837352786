# Base of walkaround_o2_indicator_sweep.yaml: the crew oxygen discharge indicator (issue 17) at P3
# (left side, under the oxygen bay), intact or discharged.
version: 1
description: oxygen discharge indicator at P3 (issue 17)
seed: 1741
robot:
  checkpoints: [P3]
  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
environment:
  site: tarmac
  sun_elevation_deg: {uniform: [5, 40]}
  sun_azimuth_deg: {uniform: [0, 360]}
items:
  oxygen_indicator: {state: {choice: [intact, discharged]}}
