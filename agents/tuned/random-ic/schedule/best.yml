baseline: nsstc
controller_kwargs:
  theta: 8.773855183470063
  gamma: 32.73402039165755
  lambda1: 40.4726178320516
  lambda2: 45.53468358255805
  lambda3: 33.8002636126494
  lambda4: 5.515099632381736
  surface_blend: 0.9474597933665894
scenario: random-ic
cost: tracking
study: nsstc-random-ic-tracking-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.07705848377832689
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.06838888597804962
  table3_cost: 0.1260967723770066
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
