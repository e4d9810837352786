# Hangar scenario on the radome (thesis §4.6: the method's stated limitation is strong
# curvature). Dents and a protrusion on the lower radome and the nose, where the skin curves
# in both directions; the inspector gets the CAD skin as reference surface there (E2).
version: 1
description: radome and nose dents under strong curvature
seed: 11
environment: {site: hangar, time: day, sky: overcast}
robot:
  # No poses: each scan target gets a planned scan station with this localization error.
  pose_error: {shape: disk, disk_radius_m: 0.05, max_heading_deg: 1}
skin:
  dents:
    - {patch: {name: radome, u_mm: 0, v_mm: 0}, depth_mm: 1.2, diameter_mm: 45, profile: spherical}
    - {patch: {name: radome, u_mm: 90, v_mm: -60}, depth_mm: 0.4, diameter_mm: 20, profile: gaussian}
    - {patch: {name: radome_lower, u_mm: 0, v_mm: 0}, depth_mm: 2.5, diameter_mm: 80, profile: cosine}
    - {patch: {name: nose_left, u_mm: -40, v_mm: 30}, depth_mm: 0.3, diameter_mm: 15, profile: spherical}
  protrusions:
    - {patch: {name: radome_lower, u_mm: -110, v_mm: 60}, depth_mm: 0.5, diameter_mm: 25}
scanner:
  mode: one-shot
  standoff_m: 0.7
  noise_sigma_mm: 0.1
  points: 30000
  targets:
    - {id: R1, patch: {name: radome, u_mm: 0, v_mm: 0}}
    - {id: R2, patch: {name: radome_lower, u_mm: 0, v_mm: 0}}
    - {id: N1, patch: {name: nose_left, u_mm: 0, v_mm: 0}}
