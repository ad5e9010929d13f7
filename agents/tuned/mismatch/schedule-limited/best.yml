baseline: nsstc
controller_kwargs:
  blend_force_limit: true
  theta: 2.0920411679525244
  gamma: 8.940772718707423
  lambda1: 26.205902405321424
  lambda2: 9.03006963410002
  lambda3: 2.617107487572652
  lambda4: 5.277147127051718
  surface_blend: 0.25213250205041093
scenario: mismatch
cost: positioning
study: nsstc-mismatch-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend-blend_force_limit=True
training_seeds:
  start: 100000
  count: 64
training_cost: 0.8104907798311871
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.8529268297855812
  table3_cost: 0.9296596446705884
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever-limited
