# Field failure (thesis §4.6): the 3D method reports screws, rivet heads and the textured
# static-port area as defects. No real defect here: every detection is a false positive.
version: 1
description: false 3D defects on screws and the textured static-port area
seed: 45
environment: {site: hangar, time: day, sky: overcast}
robot:
  # No poses: each scan target gets a planned scan station (scenarios/scan_world.h) with
  # the localization error of robot.pose_error.
  pose_error: {shape: disk, disk_radius_m: 0.05, max_heading_deg: 1}
skin:
  fasteners:
    - {kind: screw, patch: {name: static_port_area_left, u_mm: -200, v_mm: -120}, direction_deg: 0, count: 16, pitch_mm: 25, head_diameter_mm: 8, height_mm: {uniform: [0.1, 0.5]}}
    - {kind: rivet, patch: {name: static_port_area_left, u_mm: -200, v_mm: 150}, direction_deg: 0, count: 20, pitch_mm: 20, head_diameter_mm: 5, height_mm: 0.15}
  repair_patches:
    - {patch: {name: static_port_area_left, u_mm: 250, v_mm: 0}, width_mm: 100, height_mm: 80, thickness_mm: 0.8}
scanner:
  mode: scanning
  sweep_pan_deg: 10
  frames: 150
  targets:
    - {id: static_port_area, patch: {name: static_port_area_left, u_mm: 0, v_mm: 0}}
