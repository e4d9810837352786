# The demo's walk-around (issue 16): the oxygen bay (thesis §3.6.1) inspected from its checkpoint
# P3 with the navigation error of the real robot, on a clear day. `preflight demo` runs this
# scenario with the door in each of its states (closed and latched, closed and unlatched, barely
# open, open); `preflight run` on this file runs the state below.
version: 1
description: oxygen bay walk-around at P3, believed pose off by up to 0.5 m / 5 deg
seed: 7
robot:
  checkpoints: [P3]
  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 5}
items:
  oxygen_bay: {state: open, open_angle_deg: 5}
environment:
  site: tarmac
  time: day
  sky: clear
  sun_elevation_deg: 40
  sun_azimuth_deg: 120
