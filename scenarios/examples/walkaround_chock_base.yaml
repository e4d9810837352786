# Base of walkaround_chock_sweep.yaml (issue 18, thesis §3.7.3): the three chocks from the
# checkpoints that look at them (P5 nose, P7 left main, P10 right main), each removed or in
# place at random; in place: in front of the tyre or behind it, up to 0.2 m off, turned up to
# ±25°, of the item's own material, wood or yellow rubber. The tyres at those checkpoints are
# inspected too (new or worn at random): a tyre behind a chock is inspected above it.
version: 1
description: wheel chocks at P5, P7, P10 (issue 18)
seed: 1838
robot:
  checkpoints: [P5, P7, P10]
  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
environment:
  site: tarmac
  sun_elevation_deg: {uniform: [5, 40]}
  sun_azimuth_deg: {uniform: [0, 360]}
items:
  all tyres: {state: {choice: [new, worn]}, tread_depth_fraction: {uniform: [0.0, 0.2]}}
  chock_nose: &chock {state: {choice: [removed, in_place]}, side: {choice: [front, front, behind]},
                      gap_mm: {uniform: [0, 200]}, yaw_deg: {uniform: [-25, 25]},
                      material: {choice: [item, wood, yellow_rubber]}}
  chock_main_left: *chock
  chock_main_right: *chock
