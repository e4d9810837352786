# Pose-robustness sweep (SPEC "who uses it"; thesis §3.6.1.9 dataset): the robot is displaced
# uniformly in a disk of up to 1 m radius and its heading is wrong by up to ±20°, exactly as the
# trolley images of the thesis were taken. Grid: envelope size × oxygen bay state, so every
# envelope has positives and negatives; 50 random samples per grid point.
# CI fails the build when a missed defect (FN) appears anywhere in the envelope.
version: 1
base: nominal_transit.yaml
seed: 20
samples: 50
grid:
  robot.pose_error.disk_radius_m: [0.25, 0.5, 1.0]
  robot.pose_error.max_heading_deg: [5, 10, 20]
  items.oxygen_bay: [closed_latched, closed_unlatched, {state: open, open_angle_deg: 5}]
set:                          # fixed overrides of the base scenario
  robot.pose_error.shape: disk
  robot.checkpoints: [P3]     # the oxygen bay's checkpoint
