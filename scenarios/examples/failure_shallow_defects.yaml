# Field failure (thesis §4.6, Fig. 4.30): shallow, wide dents are missed at the default angle
# threshold αth = 0.25° and need a lower αth (the thesis used 0.2–1°). Depth 0.1–0.3 mm over
# 80–150 mm: a slope well below a quarter of a degree.
version: 1
description: shallow dents that need a lower angle threshold
seed: 46
environment: {site: hangar, time: day, sky: overcast}
robot:
  # No poses: each scan target gets a planned scan station (scenarios/scan_world.h) with
  # the localization error of robot.pose_error.
  pose_error: {shape: disk, disk_radius_m: 0.05, max_heading_deg: 1}
skin:
  dents:
    - {patch: {name: forward_left, u_mm: 0, v_mm: 0}, depth_mm: {uniform: [0.1, 0.3]}, diameter_mm: {uniform: [80, 150]}, profile: cosine}
    - {center_A: [7.8, -1.97, 3.6], depth_mm: 0.15, diameter_mm: 100, profile: gaussian}
scanner:
  mode: one-shot
  noise_sigma_mm: 0.05
  targets:
    - {id: S1, patch: {name: forward_left, u_mm: 0, v_mm: 0}}
