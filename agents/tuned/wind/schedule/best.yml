baseline: nsstc
controller_kwargs:
  theta: 2.4402494429304893
  gamma: 13.094878233499045
  lambda1: 4.211010510748655
  lambda2: 9.384473242468767
  lambda3: 12.204653031326636
  lambda4: 0.07317726032617354
  surface_blend: 0.18541812377127528
scenario: wind
cost: tracking
study: nsstc-wind-tracking-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 80.59241212126045
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 79.6485017323131
  table3_cost: 100.5043728937424
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
