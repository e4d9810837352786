# Hangar acceptance sweep (issue 6, the CI gate): random dents and protrusions over the
# envelope on the forward fuselage and on the radome, 10 samples (20 clouds). Run it with
#   preflight sweep scenarios/examples/hangar_acceptance_sweep.yaml --out DIR --jobs 2 \
#     --gate "fnr<=0,false_defects<=0,features_as_defects<=0"
version: 1
base: hangar_acceptance_base.yaml
seed: 31
samples: 10
