# preflight 3D scanner rig (SPEC §3, thesis §4.4.1): structured-light scanner on a pan-tilt
# unit lifted by a pantograph. Chain: R robot -> B base (base_xyz_m) -> E (+elevation along
# Z_R) -> P PTU head (pan right-positive, tilt up-positive) -> S scanner optical frame
# (scanner_offset_xyz_m in P; z = viewing axis). Every key is required.
version: 1
model: "Artec Eva"
rig:
  base_xyz_m: [-0.3, 0, 0.45]
  elevation_min_m: 0.6
  elevation_max_m: 2.6
  pan_min_deg: -180
  pan_max_deg: 180
  tilt_min_deg: -60
  tilt_max_deg: 90
  scanner_offset_xyz_m: [0.1, 0, 0.06]
scanner:
  range_min_m: 0.4      # working distance along the viewing axis
  range_max_m: 1
  hfov_deg: 30          # 214 x 148 mm at 0.4 m, 536 x 371 mm at 1.0 m
  vfov_deg: 21
  resolution_mm: 0.5
  accuracy_mm: 0.1
  frame_rate_hz: 16
  projector_baseline_m: 0.085
