baseline: nsstc
controller_kwargs:
  theta: 9.739877414680281
  gamma: 13.050361678103394
  lambda1: 49.50137101197349
  lambda2: 46.69870082907716
  lambda3: 32.39662896194717
  lambda4: 0.9291005832506805
  surface_blend: 0.9966713957815518
scenario: s-curve
cost: tracking
study: nsstc-s-curve-tracking-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.26238245487692247
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.2594063098666997
  table3_cost: 0.3348677166613811
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
