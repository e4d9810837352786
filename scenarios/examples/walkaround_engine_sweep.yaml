# Engine envelope of the walk-around (issue 17, thesis §3.6.4 CLEAR/UNCLEAR): the left engine in
# each state of the catalog at P6 and the right one at P11 (both sides), the believed pose off by
# up to 1 m and 20° (SPEC §2), under a clear day, an overcast day, dusk, night lit by two apron
# spots aimed at the inlets, and the hangar. Grid: condition × left-engine state; the right
# engine draws its state (clear, a foreign object, a missing blade) in every case.
# Foreign objects: each shape (box, sphere, bag, bottle), anywhere on the fan (angle 0–360°,
# 0.3–0.95 of the fan radius) and the whole size range 30–500 mm.
# Development seed 1701; the held-out copy is walkaround_engine_heldout.yaml (seed 8101, chosen
# once before any measurement, never used while developing). Measured with
#   build/tools/preflight sweep scenarios/examples/walkaround_engine_sweep.yaml --count 1 --jobs 1 --out DIR
version: 1
base: lighting_base.yaml
seed: 1701
samples: 2
grid:
  environment:    # a whole environment section per condition (a grid value replaces the section)
    - {site: tarmac, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 60]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: day, sky: overcast, sun_elevation_deg: {uniform: [5, 60]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: dusk, sky: clear, sun_elevation_deg: {uniform: [2, 8]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: night, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}, spots: [{position_A: [4, -9, 5], target_A: [11.5, -5.75, 1.6], intensity: 2.0, cone_deg: 35}, {position_A: [4, 9, 5], target_A: [11.5, 5.75, 1.6], intensity: 2.0, cone_deg: 35}]}
    - {site: hangar, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
  items.engine_left:
    - clear
    - {state: foreign_object, shape: {choice: [box, sphere, bag, bottle]}, angle_deg: {uniform: [0, 360]}, radius_fraction: {uniform: [0.3, 0.95]}, size_mm: {uniform: [30, 500]}}
    - {state: missing_blade, blade_index: {choice: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35]}}
set:
  robot.checkpoints: [P6, P11]
  robot.pose_error.shape: disk
  robot.pose_error.disk_radius_m: 1.0
  robot.pose_error.max_heading_deg: 20
  items.engine_right: {state: {choice: [clear, foreign_object, missing_blade]}, shape: {choice: [box, sphere, bag, bottle]}, angle_deg: {uniform: [0, 360]}, radius_fraction: {uniform: [0.3, 0.95]}, size_mm: {uniform: [30, 500]}, blade_index: {choice: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35]}}
