# Pitot probes and covers (thesis §3.6.5 INTACT/BROKEN, §3.6.6 REMOVED/IN PLACE; issue 17): the
# four probes at P2 (left) and P13 (right) under a clear day, an overcast day, dusk, night lit by
# apron spots on both sides, and the hangar, with the believed pose off within the thesis's 0.5 m /
# ±15° and the SPEC's full 1 m / ±20°. Grid: condition × envelope; every probe draws its state
# (intact, broken with broken_fraction 0.05–1 and bend 0–60°, covered) at random (base).
# DEVELOPMENT seed 1901 (the only seed used while developing and choosing thresholds). The
# held-out copy is walkaround_pitot_heldout.yaml. Measured with
#   build/tools/preflight sweep scenarios/examples/walkaround_pitot_sweep.yaml --count N --jobs 2 --out DIR
version: 1
base: walkaround_pitot_base.yaml
seed: 1901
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
