# Base of walkaround_vent_sweep.yaml: the two air inlet vents (thesis §3.6.3, issue 17) at P4
# (left) and P12 (right), each closed or open independently; open by 1–60° (the catalog's range),
# half of the openings "partially open" (1–8°, the thesis's hard case).
version: 1
description: air inlet vents at P4 and P12 (issue 17)
seed: 1731
robot:
  checkpoints: [P4, P12]
  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
environment:
  site: tarmac
  sun_elevation_deg: {uniform: [5, 40]}
  sun_azimuth_deg: {uniform: [0, 360]}
items:
  air_inlet_vent_left: {state: {choice: [closed, open, closed, open]}, open_angle_deg: {choice: [1, 2, 3, 5, 8, 15, 30, 60]}}
  air_inlet_vent_right: {state: {choice: [closed, open, closed, open]}, open_angle_deg: {choice: [1, 2, 3, 5, 8, 15, 30, 60]}}
