# The widened hangar acceptance sweep (issue 25): hangar_wide_acceptance_base.yaml, 50 samples
# (100 clouds). The seed was chosen once, before the first run, and nothing was tuned on it:
#   preflight sweep scenarios/examples/hangar_wide_acceptance_sweep.yaml --out DIR --jobs 2
version: 1
base: hangar_wide_acceptance_base.yaml
seed: 2501
samples: 50
