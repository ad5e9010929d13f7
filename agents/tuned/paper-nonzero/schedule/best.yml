baseline: nsstc
controller_kwargs:
  theta: 9.604290894858256
  gamma: 1.773375984515173
  lambda1: 45.13029810878745
  lambda2: 59.753522932926096
  lambda3: 0.5402073597384307
  lambda4: 6.076100951875341
  surface_blend: 0.618884058452085
scenario: paper-nonzero
cost: tracking
study: nsstc-paper-nonzero-tracking-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.11613359340002641
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.11550587035511764
  table3_cost: 0.14196766905097982
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
