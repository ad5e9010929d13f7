baseline: nsstc
controller_kwargs:
  blend_force_limit: true
  theta: 3.0
  gamma: 50.0
  lambda1: 30.0
  lambda2: 30.0
  lambda3: 20.0
  lambda4: 5.0
  surface_blend: 0.0
scenario: paper-zero
cost: positioning
study: nsstc-paper-zero-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend-blend_force_limit=True
training_seeds:
  start: 100000
  count: 64
training_cost: 0.738255528196692
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.7427866206133633
  table3_cost: 0.7427866206133633
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever-limited
