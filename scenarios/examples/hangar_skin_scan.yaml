# Hangar scenario (thesis ch. 4): the 3D scanner on its pantograph scans the forward fuselage
# for impacts. Real defects (dents, a protrusion, a scratch) next to non-defects that look like
# defects (screw and rivet rows, a repair patch). Depths are those of the thesis dataset (§4.4.3:
# a few tenths of a millimetre to a few millimetres).
version: 1
description: hangar skin scan with dents, a scratch, screws and a repair patch
seed: 3
environment:
  site: hangar
  time: day
  sky: overcast
  clutter: {vehicles: 0, staff: 0.1, buildings: 0, hangar_equipment: 0.6}
  spots:
    - {position_A: [6, -6, 8], target_A: [6, -2, 3], intensity: 1.5, cone_deg: 60}
robot:
  # No poses: each scan target gets a planned scan station (scenarios/scan_world.h) with
  # the localization error of robot.pose_error.
  pose_error: {shape: disk, disk_radius_m: 0.05, max_heading_deg: 1}
skin:
  # Scan S1 (centred at u = 0) covers about ±180 mm along u and ±120 mm around v at the 0.7 m
  # standoff; S2 is centred at u = 380 mm.
  dents:
    - {patch: {name: forward_left, u_mm: 0, v_mm: 0}, depth_mm: {uniform: [0.5, 2.0]}, diameter_mm: 40, profile: spherical}
    - {patch: {name: forward_left, u_mm: 110, v_mm: 55}, depth_mm: 0.8, diameter_mm: 25, profile: gaussian}
    - {patch: {name: forward_left, u_mm: 330, v_mm: 50}, depth_mm: 1.5, diameter_mm: 60, profile: cosine}
  protrusions:
    - {patch: {name: forward_left, u_mm: -110, v_mm: -60}, depth_mm: 0.6, diameter_mm: 30}
  scratches:
    - patch: forward_left
      polyline_uv_mm: [[-150, 75], [-90, 85], [-20, 100]]
      width_mm: 1.5   # a one-shot cloud has ~1.8 mm point spacing: narrower grooves fall between points
      depth_mm: 0.3
  fasteners:
    - {kind: screw, patch: {name: forward_left, u_mm: -150, v_mm: -100}, direction_deg: 0, count: 9, pitch_mm: 25, head_diameter_mm: 8, height_mm: 0.3}
    - {kind: rivet, patch: {name: forward_left, u_mm: 240, v_mm: -95}, direction_deg: 0, count: 14, pitch_mm: 20, head_diameter_mm: 5, height_mm: -0.1}
  repair_patches:
    - {patch: {name: forward_left, u_mm: 430, v_mm: -20}, width_mm: 110, height_mm: 90, thickness_mm: 1.0}
scanner:
  mode: one-shot
  standoff_m: 0.7
  noise_sigma_mm: 0.1
  points: 30000
  targets:
    - {id: S1, patch: {name: forward_left, u_mm: 0, v_mm: 0}}
    - {id: S2, patch: {name: forward_left, u_mm: 380, v_mm: 0}}
