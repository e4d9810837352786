# Base of the widened hangar acceptance sweep (issue 25): what the README's acceptance claim
# says, not a fixed layout. Per cloud, one dent and one protrusion, each 0.3–3 mm deep and
# 15–100 mm wide, at a random position inside the one-shot's footprint (the dent in the left
# part, the protrusion in the right part, so that they never overlap; both at least half a
# diameter from the edge), a rivet row at a random height crossing the whole footprint (it
# passes through or beside a defect: fasteners near defects), and the scanner's real noise
# off the datasheet's 0.1 mm by up to ±30 % (the inspector keeps assuming the datasheet's).
# On the forward fuselage (T1) and on the radome (T2, strong curvature).
version: 1
description: widened acceptance envelope, random positions, fasteners near defects, sigma off the datasheet
seed: 40
environment: {site: hangar, time: day, sky: overcast}
robot:
  pose_error: {shape: disk, disk_radius_m: 0.05, max_heading_deg: 1}
skin:
  dents:
    - {patch: {name: forward_left, u_mm: {uniform: [-85, -15]}, v_mm: {uniform: [-90, 50]}}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 100]}, profile: {choice: [spherical, gaussian, cosine]}}
    - {patch: {name: radome, u_mm: {uniform: [-85, -15]}, v_mm: {uniform: [-50, 90]}}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 100]}, profile: {choice: [spherical, gaussian, cosine]}}
  protrusions:
    - {patch: {name: forward_left, u_mm: {uniform: [95, 165]}, v_mm: {uniform: [-90, 50]}}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 100]}, profile: {choice: [spherical, gaussian, cosine]}}
    - {patch: {name: radome, u_mm: {uniform: [95, 165]}, v_mm: {uniform: [-50, 90]}}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 100]}, profile: {choice: [spherical, gaussian, cosine]}}
  fasteners:
    - {kind: rivet, patch: {name: forward_left, u_mm: -140, v_mm: {uniform: [-100, 60]}}, direction_deg: 0, count: 14, pitch_mm: 25, head_diameter_mm: 6, height_mm: 0.2}
    - {kind: rivet, patch: {name: radome, u_mm: -140, v_mm: {uniform: [-60, 100]}}, direction_deg: 0, count: 14, pitch_mm: 25, head_diameter_mm: 6, height_mm: 0.2}
scanner:
  mode: one-shot
  noise_sigma_mm: {uniform: [0.07, 0.13]}
  points: 30000
  targets:
    - {id: T1, patch: {name: forward_left, u_mm: 40, v_mm: -20}}
    - {id: T2, patch: {name: radome, u_mm: 40, v_mm: 20}}
