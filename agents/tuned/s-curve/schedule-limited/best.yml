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
scenario: s-curve
cost: positioning
study: nsstc-s-curve-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend-blend_force_limit=True
training_seeds:
  start: 100000
  count: 64
training_cost: 1.2037491350396672
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.1958287018411957
  table3_cost: 1.1958287018411957
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever-limited
