baseline: nsstc
controller_kwargs:
  theta: 4.853241455811629
  gamma: 26.251176520440342
  lambda1: 7.485880598402611
  lambda2: 31.41164985132455
  lambda3: 1.4082543690293599
  lambda4: 5.9232272730242395
  surface_blend: 0.9243270780105481
scenario: noisy
cost: tracking
study: nsstc-noisy-tracking-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.14004566505026642
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.13972648373553395
  table3_cost: 0.18606470511818438
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
