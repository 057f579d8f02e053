# A small, fast version of the paper's claims for CI (tests/validation/test_validation.py):
# the paper's scene at S0 = 1 and 3.5, with frictionless (mu_w = 0) and rough (mu_w = 1) walls,
# 8 seeds each: 32 runs, a few seconds on two cores.
name: validation-small
scene_file: ../../scenes/duran1996.yaml
set:
  measure.snapshots: false  # positions at five times: not needed for these claims
aspect_ratio: {values: [1, 3.5], at: fixed_width}
sweep:
  - key: contacts.mu_w
    values: [0, 1.0]
seeds: {count: 8, base: 500}
output: validation-small.h5
