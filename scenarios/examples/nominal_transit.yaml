# Nominal transit check (SPEC §4: ~40 items on a transit check): every item regular, a clear
# day on the tarmac, the walk-around checkpoints P1..P14, and the navigation error the thesis
# reports for the real robot (§2.4: up to 1 m along X_A, 0.5 m along Y_A) drawn per station.
# Every inspector must answer "regular" (no false alarms) or "object not found".
version: 1
description: nominal transit check, all items regular, clear day on the tarmac
seed: 1
aircraft:
  model: a320
  height_offset_m: {uniform: [-0.1, 0.1]}   # tyre pressure / fuel load
robot:
  checkpoints: all
  pose_error:
    shape: box
    max_dx_m: 1.0
    max_dy_m: 0.5
    max_heading_deg: 3.0
  camera_height_m: 1.40
environment:
  site: tarmac
  time: day
  sky: clear
  sun_elevation_deg: {uniform: [25, 60]}
  sun_azimuth_deg: {uniform: [0, 360]}
camera:
  jpeg_quality: 90
  noise: {shot_scale: 1.0, read_sigma_dn: 1.5}
