# Base of walkaround_pitot_sweep.yaml / walkaround_pitot_heldout.yaml: the two Pitot stations
# (P2 left, P13 right: four probes), every probe independently intact, broken (a fraction of the
# tube missing, optionally bent) or covered (red sleeve with its streamer).
version: 1
description: Pitot probes and covers at P2 and P13 (issue 17)
seed: 1901
robot:
  checkpoints: [P2, P13]
  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
environment:
  site: tarmac
  sun_elevation_deg: {uniform: [5, 40]}
  sun_azimuth_deg: {uniform: [0, 360]}
items:
  pitot_left_fwd: {state: {choice: [intact, broken, covered]}, broken_fraction: {uniform: [0.05, 1.0]}, bend_deg: {uniform: [0, 60]}}
  pitot_left_aft: {state: {choice: [intact, broken, covered]}, broken_fraction: {uniform: [0.05, 1.0]}, bend_deg: {uniform: [0, 60]}}
  pitot_right_fwd: {state: {choice: [intact, broken, covered]}, broken_fraction: {uniform: [0.05, 1.0]}, bend_deg: {uniform: [0, 60]}}
  pitot_right_aft: {state: {choice: [intact, broken, covered]}, broken_fraction: {uniform: [0.05, 1.0]}, bend_deg: {uniform: [0, 60]}}
