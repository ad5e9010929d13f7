baseline: nsstc
controller_kwargs:
  theta: 3.576659707430453
  gamma: 99.10138682806475
  lambda1: 11.961181833372596
  lambda2: 55.60334964248487
  lambda3: 8.893751546401687
  lambda4: 7.551588826094977
  surface_blend: 0.7627030373277812
scenario: mismatch
cost: tracking
study: nsstc-mismatch-tracking-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.14544618822880853
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.14637998428296442
  table3_cost: 0.20235586146226178
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
