# Field failure (thesis §3.7.2.3): strong backlight when the robot is placed under the fuselage
# made tyre inspection hard. The robot stands under the fuselage looking aft-left at the left
# main gear (the camera's axis points to azimuth ≈ 320°, 10.6° down) with a low sun straight
# ahead, 1–4° above the horizon: 12–18° from the optical axis, at the top edge of the frame
# (azimuth 0 = sun towards +X_A, aft). What makes the failure is the camera: its veiling glare
# (camera.veiling_glare) lays a veil over the shaded tyre, and the metering auto-exposure
# (camera.auto_exposure) reacts to the bright sky and sun at the top of the frame.
version: 1
description: backlit tyres seen from under the fuselage
seed: 44
robot:
  poses:
    # Named like the listed checkpoint, the pose stands in for it: P7's items seen from here.
    - {id: P7, x_m: 14.0, y_m: -1.0, heading_deg: -40}
  checkpoints: [P7]
  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 5}
items:
  tyre_main_left_outer: {state: {choice: [new, worn]}, tread_depth_fraction: 0.1}
  tyre_main_left_inner: new
environment:
  site: tarmac
  time: day
  sky: clear
  sun_elevation_deg: {uniform: [1, 4]}
  sun_azimuth_deg: {uniform: [315, 330]}
