# Wheel chocks (thesis §3.7.3, issue 18 acceptance): the three chocks from the checkpoints that see them (P5, P7, P10) under a
# clear day, an overcast day, dusk, night (apron spots on both main gears and the nose) and in
# the hangar, with the believed pose off within the thesis's envelope (0.5 m / ±15°, §3.7.2.4)
# and the SPEC's full 1 m / ±20°. Grid: condition × envelope; chock and tyre states at random (base).
# DEV seed: 1838 (the inspector is tuned on it and on the synthetic tests only).
# HELD-OUT seeds, chosen once before any measurement, never used while developing: 8381, 8382.
version: 1
base: walkaround_chock_base.yaml
seed: 1838
samples: 1
grid:
  environment:
    - {site: tarmac, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: day, sky: overcast, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: dusk, sky: clear, sun_elevation_deg: {uniform: [0, 5]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: night, sky: clear, sun_elevation_deg: -20, spots: [{position_A: [2, -8, 8], target_A: [6, -2, 0.5], intensity: 2.0, cone_deg: 40}, {position_A: [14, -12, 8], target_A: [19, -4, 0.5], intensity: 2.0, cone_deg: 40}, {position_A: [14, 12, 8], target_A: [19, 4, 0.5], intensity: 2.0, cone_deg: 40}]}
    - {site: hangar, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
  robot.pose_error:
    - {shape: disk, disk_radius_m: 0.5, max_heading_deg: 15}
    - {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
