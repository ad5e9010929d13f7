baseline: nsstc
controller_kwargs:
  theta: 5.224101487328891
  gamma: 12.203887895923582
  lambda1: 0.515562702892111
  lambda2: 11.42334313915229
  lambda3: 5.13523439500597
  lambda4: 0.04600152425122195
  surface_blend: 0.13490843142942172
scenario: wind
cost: motion
study: nsstc-wind-motion-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 17.971456520257934
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 17.319877945130134
  table3_cost: 21.423654362467296
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
