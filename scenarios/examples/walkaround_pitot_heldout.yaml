# HELD-OUT copy of walkaround_pitot_sweep.yaml: seed 8191, chosen ONCE before any measurement,
# never used while developing or choosing a threshold (measured with --count 2: 20 cases).
# Pitot probes and covers (thesis §3.6.5, §3.6.6; issue 17): the four probes at P2 and P13,
# clear day, overcast, dusk, night with apron spots on both sides, hangar; 0.5 m / ±15° and
# 1 m / ±20° pose error; every probe intact, broken (fraction 0.05–1, bend 0–60°) or covered.
# Measured with
#   build/tools/preflight sweep scenarios/examples/walkaround_pitot_heldout.yaml --count N --jobs 2 --out DIR
version: 1
base: walkaround_pitot_base.yaml
seed: 8191
samples: 5
grid:
  environment:
    - {site: tarmac, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: day, sky: overcast, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: dusk, sky: clear, sun_elevation_deg: {uniform: [0, 5]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: night, sky: clear, sun_elevation_deg: -20, spots: [{position_A: [0, -12, 8], target_A: [4, -2, 3.5], intensity: 2.0, cone_deg: 35}, {position_A: [0, 12, 8], target_A: [4, 2, 3.5], intensity: 2.0, cone_deg: 35}]}
    - {site: hangar, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
  robot.pose_error:
    - {shape: disk, disk_radius_m: 0.5, max_heading_deg: 15}
    - {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
