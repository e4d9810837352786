# Air inlet vents (thesis §3.6.3, issue 17 acceptance): the two vents at P4 and P12 (both sides)
# under a clear day, an overcast day, dusk, night (two apron spots) and in the hangar, with the
# believed pose off within 0.5 m / ±15° and the SPEC's 1 m / ±20°. Grid: condition × envelope;
# each vent closed or open (1–60°) at random (base).
# Development seed 1731. HELD-OUT seeds, chosen once before any measurement, never used while
# developing: 9171, 9172 (replace the seed line to run them).
version: 1
base: walkaround_vent_base.yaml
seed: 1731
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
