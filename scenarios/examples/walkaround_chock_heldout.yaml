# HELD-OUT copy of walkaround_chock_sweep.yaml (seed 8381, chosen once before any measurement, never used
# while developing the chock inspector; the development seed is the sweep's own).
version: 1
base: walkaround_chock_base.yaml
seed: 8381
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
