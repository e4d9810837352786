# Lighting envelope of the walk-around (issue 16 acceptance): the oxygen bay in each state at P3,
# with the believed pose off by up to 1 m and 20° (SPEC §2), under a clear day, an overcast day,
# dusk and night on the tarmac (the night lit by the apron spot of lighting_base.yaml), and in the
# hangar. Grid: condition × door state; `samples` per grid point.
version: 1
base: lighting_base.yaml
seed: 1603
samples: 4
grid:
  environment:    # a whole environment section per condition (a grid value replaces the section)
    - {site: tarmac, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}, spots: [{position_A: [2, -12, 8], target_A: [6, -2, 3], intensity: 2.0, cone_deg: 35}]}
    - {site: tarmac, time: day, sky: overcast, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}, spots: [{position_A: [2, -12, 8], target_A: [6, -2, 3], intensity: 2.0, cone_deg: 35}]}
    - {site: tarmac, time: dusk, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}, spots: [{position_A: [2, -12, 8], target_A: [6, -2, 3], intensity: 2.0, cone_deg: 35}]}
    - {site: tarmac, time: night, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}, spots: [{position_A: [2, -12, 8], target_A: [6, -2, 3], intensity: 2.0, cone_deg: 35}]}
    - {site: hangar, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}, spots: [{position_A: [2, -12, 8], target_A: [6, -2, 3], intensity: 2.0, cone_deg: 35}]}
  items.oxygen_bay: [closed_latched, closed_unlatched, {state: open, open_angle_deg: {uniform: [2, 8]}}]
set:
  robot.checkpoints: [P3]
  robot.pose_error.shape: disk
  robot.pose_error.disk_radius_m: 1.0
  robot.pose_error.max_heading_deg: 20
