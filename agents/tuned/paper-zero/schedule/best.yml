baseline: nsstc
controller_kwargs:
  theta: 2.148736474448235
  gamma: 42.839302731377764
  lambda1: 12.64721357665514
  lambda2: 23.802978856526387
  lambda3: 0.942157476539117
  lambda4: 4.077734394866637
  surface_blend: 0.91360311617255
scenario: paper-zero
cost: tracking
study: nsstc-paper-zero-tracking-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.13806018343577825
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.13861081120810742
  table3_cost: 0.1827228693425373
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
