# Static ports (thesis §3.7.1, issue 18 acceptance): the four ports at P4 and P12 under a clear
# day, an overcast day, dusk, night (the apron spot of lighting_base.yaml and its mirror on the right) and in the hangar, with the
# believed pose off within the thesis's envelope (0.5 m / ±15°, §3.7.2.4) and the SPEC's full
# 1 m / ±20°. Grid: condition × envelope; each port uncovered or covered at random (base).
# HELD-OUT seeds, chosen once before any measurement, never used while developing: 8181, 8182
# (`tools/measure_walkaround.py` runs them; the inspector was developed on seed 1801 only).
version: 1
base: walkaround_static_port_base.yaml
seed: 1801
samples: 5
grid:
  environment:
    - {site: tarmac, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: day, sky: overcast, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: dusk, sky: clear, sun_elevation_deg: {uniform: [0, 5]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: night, sky: clear, sun_elevation_deg: -20, spots: [{position_A: [2, -12, 8], target_A: [6, -2, 3], intensity: 2.0, cone_deg: 35}, {position_A: [2, 12, 8], target_A: [6, 2, 3], intensity: 2.0, cone_deg: 35}]}
    - {site: hangar, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
  robot.pose_error:
    - {shape: disk, disk_radius_m: 0.5, max_heading_deg: 15}
    - {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
