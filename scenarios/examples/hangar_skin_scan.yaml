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
  poses:
    - {id: H1, x_m: 7.5, y_m: -3.2, heading_deg: 90}
skin:
  dents:
    - {patch: {name: forward_left, u_mm: 0, v_mm: 0}, depth_mm: {uniform: [0.5, 2.0]}, diameter_mm: 40, profile: spherical}
    - {patch: {name: forward_left, u_mm: 180, v_mm: 60}, depth_mm: 0.8, diameter_mm: 25, profile: gaussian}
  protrusions:
    - {patch: {name: forward_left, u_mm: -150, v_mm: -80}, depth_mm: 0.6, diameter_mm: 30}
  scratches:
    - patch: forward_left
      polyline_uv_mm: [[-200, 100], [-60, 120], [40, 150]]
      width_mm: 0.6
      depth_mm: 0.25
  fasteners:
    - {kind: screw, patch: {name: forward_left, u_mm: -250, v_mm: -150}, direction_deg: 0, count: 20, pitch_mm: 25, head_diameter_mm: 8, height_mm: 0.3}
    - {kind: rivet, patch: {name: forward_left, u_mm: -250, v_mm: 200}, direction_deg: 0, count: 24, pitch_mm: 20, head_diameter_mm: 5, height_mm: -0.1}
  repair_patches:
    - {patch: {name: forward_left, u_mm: 300, v_mm: -120}, width_mm: 120, height_mm: 90, thickness_mm: 1.0}
scanner:
  mode: one-shot
  standoff_m: 0.7
  noise_sigma_mm: 0.1
  points: 30000
  targets:
    - {id: S1, patch: {name: forward_left, u_mm: 0, v_mm: 0}}
    - {id: S2, patch: {name: forward_left, u_mm: 250, v_mm: 0}}
