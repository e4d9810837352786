# The hangar loop under the robot's full navigation error (issue 22; SPEC §2: up to 1 m along X
# and 0.5 m along Y, here with ±5° of heading): a box of errors growing to that, 3 samples per
# grid point (54 clouds). A survey the error leaves outside the scanner's working range has no
# cloud and says so; every close-up a survey asks for is merged, refuted, or explained in
# metrics.json (clouds[].closeup_notes) and the report. Seed chosen once (session 10).
version: 1
base: hangar_acceptance_base.yaml
seed: 2701
samples: 3
set:
  robot.pose_error: {shape: box, max_dx_m: 0.25, max_dy_m: 0.1, max_heading_deg: 5}
grid:
  robot.pose_error.max_dx_m: [0.25, 0.5, 1.0]
  robot.pose_error.max_dy_m: [0.1, 0.25, 0.5]
