# Base of the hangar acceptance sweep (issue 6): one dent under the scan target and one
# protrusion beside it, sizes and depths drawn over the acceptance envelope (0.3–3 mm deep,
# 15–100 mm wide), σ = 0.1 mm, one-shot, on the forward fuselage (T1) and on the radome (T2,
# strong curvature). hangar_clean_sweep.yaml removes the defects (false-alarm rate).
version: 1
description: acceptance envelope, one dent and one protrusion per cloud
seed: 30
environment: {site: hangar, time: day, sky: overcast}
robot:
  pose_error: {shape: disk, disk_radius_m: 0.05, max_heading_deg: 1}
skin:
  dents:
    - {patch: {name: forward_left, u_mm: 0, v_mm: 0}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 100]}, profile: {choice: [spherical, gaussian, cosine]}}
    - {patch: {name: radome, u_mm: 0, v_mm: 0}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 100]}, profile: {choice: [spherical, gaussian, cosine]}}
  protrusions:
    - {patch: {name: forward_left, u_mm: 120, v_mm: -50}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 60]}, profile: {choice: [spherical, gaussian, cosine]}}
    - {patch: {name: radome, u_mm: 100, v_mm: 50}, depth_mm: {uniform: [0.3, 3.0]}, diameter_mm: {uniform: [15, 40]}, profile: {choice: [spherical, gaussian, cosine]}}
scanner:
  mode: one-shot
  noise_sigma_mm: 0.1
  points: 30000
  targets:
    - {id: T1, patch: {name: forward_left, u_mm: 40, v_mm: -20}}
    - {id: T2, patch: {name: radome, u_mm: 40, v_mm: 20}}
