# The Slurm test's sweep (issue 20, tests/slurm/): tiny on purpose, so that a 4-task job array of
# it runs in well under a minute on the test's 2-CPU node — and yet every kind of output a sweep
# writes is in it: a hangar part (one structured-light scan of the hangar example's skin, with its
# dents, scratch, screws and repair patch: clouds, defect rows, failure records) and a walk-around
# part (the oxygen bay at P3 in its three states, the believed pose off by up to 0.5 m: PTZ
# images, verdicts, view records). `preflight sweep` of it unsharded and `preflight slurm sweep`
# of it in 4 tasks + merge must give the same bytes.
version: 1
base: hangar_skin_scan.yaml
seed: 2020
samples: 2
grid:
  items.oxygen_bay: [closed_latched, closed_unlatched, {state: open, open_angle_deg: {uniform: [2, 8]}}]
set:
  robot.checkpoints: [P3]
  robot.pose_error: {shape: disk, disk_radius_m: 0.5, max_heading_deg: 5}
  scanner.points: 12000
  scanner.targets: [{id: S1, patch: {name: forward_left, u_mm: 0, v_mm: 0}}]
