baseline: nsstc
controller_kwargs:
  theta: 5.472385926082193
  gamma: 42.138736208420056
  lambda1: 14.972681172431992
  lambda2: 24.634023168388115
  lambda3: 38.47520887901019
  lambda4: 7.017164510572036
  surface_blend: 0.04695629404585541
scenario: random-ic
cost: positioning
study: nsstc-random-ic-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.9339779960187105
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.9183896454219052
  table3_cost: 0.91315675073191
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
