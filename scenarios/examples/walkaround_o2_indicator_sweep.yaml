# Oxygen discharge indicator (issue 17 acceptance): the green disc at P3 under a clear day, an
# overcast day, dusk, night (an apron spot aimed at the left nose) and in the hangar, with the
# believed pose off within 0.5 m / ±15° and 1 m / ±20°. Grid: condition × envelope × state.
# The indicator is on the left side only (the catalog has one). Development seed 1741.
# HELD-OUT seeds, chosen once before any measurement, never used while developing: 9181, 9182.
version: 1
base: walkaround_o2_indicator_base.yaml
seed: 1741
samples: 5
grid:
  environment:
    - {site: tarmac, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: day, sky: overcast, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: dusk, sky: clear, sun_elevation_deg: {uniform: [0, 5]}, sun_azimuth_deg: {uniform: [0, 360]}}
    - {site: tarmac, time: night, sky: clear, sun_elevation_deg: -20, spots: [{position_A: [1, -12, 8], target_A: [5, -2, 3], intensity: 2.0, cone_deg: 35}]}
    - {site: hangar, time: day, sky: clear, sun_elevation_deg: {uniform: [5, 40]}, sun_azimuth_deg: {uniform: [0, 360]}}
  robot.pose_error:
    - {shape: disk, disk_radius_m: 0.5, max_heading_deg: 15}
    - {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
  items.oxygen_indicator: [intact, discharged]
