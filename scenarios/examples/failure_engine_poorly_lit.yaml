# Field failure (thesis §3.6.4, SPEC §6): engine inspection in poor light, and with the zoom not
# applied, produced false alarms (FPR 16 %): the periodicity of the fan blades is lost in the
# dark inlet and at low resolution. Dusk, sun behind the aircraft, zoom capped at 1.
version: 1
description: poorly lit, not-zoomed engine (false alarms)
seed: 42
robot:
  checkpoints: [P6, P11]
  pose_error: {shape: box, max_dx_m: 1.0, max_dy_m: 0.5, max_heading_deg: 5}
items:
  engine_left: clear
  engine_right: clear
environment:
  site: tarmac
  time: dusk
  sky: overcast
  sun_elevation_deg: {uniform: [2, 8]}
  sun_azimuth_deg: 0           # from behind the aircraft: the inlet faces away from the sun
camera:
  max_zoom: {choice: [1, 2]}
  exposure_ev: -1.0
