# Pose robustness of the hangar loop (issue 6 acceptance): the robot's localization error grows
# from 0 to a 0.2 m disk and ±5° of heading. The depths must not change, and the location error
# of each defect in A must be explained by the pose error alone (metrics:
# location_unexplained_max_mm).
version: 1
base: hangar_acceptance_base.yaml
seed: 33
samples: 4
grid:
  robot.pose_error.disk_radius_m: [0.0, 0.1, 0.2]
  robot.pose_error.max_heading_deg: [0, 5]
