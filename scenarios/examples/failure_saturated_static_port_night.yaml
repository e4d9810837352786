# Field failure (thesis §3.7.1.3): at night with only artificial lighting the static port region
# saturated; region growing did not stop at the border (zero gradient) and an uncovered port was
# reported covered (the 4 % FPR). A spot aimed straight at the port and a low clip level: the
# white paint and the port plate clip (no gradient at the plate's edge) while the red frame
# stays red and detectable; a stronger spot (intensity 1 at +1 EV) whites out the frame too.
version: 1
description: saturated static port at night under artificial light (false alarm)
seed: 41
robot:
  checkpoints: [P4]
  pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 10}
items:
  static_port_left_fwd: uncovered
  static_port_left_aft: uncovered
environment:
  site: tarmac
  time: night
  sun_elevation_deg: -20
  spots:
    - {position_A: [5.9, -7.0, 3.0], target_A: [6.0, -2.0, 3.2], intensity: {uniform: [0.3, 0.6]}, cone_deg: 25}
camera:
  auto_exposure: false
  exposure_ev: {uniform: [0.25, 0.75]}
  saturation_level: 0.85
