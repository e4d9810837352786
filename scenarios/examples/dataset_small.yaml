# A small dataset (issue 19): `preflight dataset scenarios/examples/dataset_small.yaml --count 3
# --positives 0.5 --out DIR` photographs the items of checkpoint P3 (the acquisition and the
# catalog zoom of each), on a clear day with the sun anywhere above 25°, from a believed pose off by
# up to 0.5 m / 5°. With --positives the dataset's items are drawn irregular half of the time.
version: 1
description: dataset example, the items of checkpoint P3 on a clear day
seed: 1901
robot:
  checkpoints: [P3]
  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 5}
environment:
  site: tarmac
  time: day
  sky: clear
  sun_elevation_deg: {uniform: [25, 60]}
  sun_azimuth_deg: {uniform: [0, 360]}
