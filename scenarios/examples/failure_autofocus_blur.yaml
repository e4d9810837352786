# Field failure (thesis §3.6.1.9): the three oxygen-bay images that were not detected were all
# "closed" cases where the camera's auto-focus had not settled, giving blurred images and a
# failed watershed segmentation. Expected: "object not found" (re-acquire), never a false OPEN.
version: 1
description: blur from unsettled auto-focus on the oxygen bay (no detection)
seed: 40
robot:
  checkpoints: [P3]
  pose_error: {shape: disk, disk_radius_m: 1.0, max_heading_deg: 20}
items:
  oxygen_bay: closed_latched
camera:
  defocus_blur_px: {uniform: [4, 9]}
  # The auto-focus settles if the robot waits: a second capture at the same PTZ state is sharp.
  # The thesis's loop took one image and gave up (not found); preflight's loop takes it again
  # (`preflight run --no-refocus` runs the thesis's loop for comparison).
  defocus_settles_after: 1
environment: {site: tarmac, time: day, sky: overcast}
