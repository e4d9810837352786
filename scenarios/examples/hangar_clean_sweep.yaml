# Defect-free hangar clouds (issue 6 acceptance: at most 1 false defect per 10 clean clouds):
# the acceptance base with every skin defect removed, 10 samples (20 clouds), the screws and
# the repair patch of the hangar example kept as the non-defects that fool the thesis method.
version: 1
base: hangar_acceptance_base.yaml
seed: 32
samples: 10
set:
  skin.dents: []
  skin.protrusions: []
  skin.fasteners:
    - {kind: screw, patch: {name: forward_left, u_mm: -100, v_mm: -90}, direction_deg: 0, count: 9, pitch_mm: 25, head_diameter_mm: 8, height_mm: 0.3}
  skin.repair_patches:
    - {patch: {name: forward_left, u_mm: 110, v_mm: 40}, width_mm: 90, height_mm: 70, thickness_mm: 1.0}
