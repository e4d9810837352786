# Base of walkaround_tyre_sweep.yaml (issue 18, thesis §3.7.2): every tyre from each of its
# checkpoints (P5, P14 nose; P7, P8 left main; P9, P10 right main: 12 tyre views per case), each
# tyre new or worn at random — the worn ones at the wear limit or beyond (at most 20 % of the
# groove depth left, ≈ 2 mm of 9.5) over the whole circumference or a part of it — and the chocks
# removed (the tyre sweep measures tyres; walkaround_chock_sweep.yaml measures chocks).
version: 1
description: tyres at every tyre checkpoint (issue 18)
seed: 1818
robot:
  checkpoints: [P5, P7, P8, P9, P10, P14]
  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
environment:
  site: tarmac
  sun_elevation_deg: {uniform: [5, 40]}
  sun_azimuth_deg: {uniform: [0, 360]}
items:
  all tyres: {state: {choice: [new, worn]}, tread_depth_fraction: {uniform: [0.0, 0.2]},
              wear_start_deg: {uniform: [0, 360]}, wear_extent_deg: {choice: [360, 360, 180, 120]}}
