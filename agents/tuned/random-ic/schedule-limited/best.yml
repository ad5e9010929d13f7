baseline: nsstc
controller_kwargs:
  blend_force_limit: true
  theta: 2.214470255617474
  gamma: 21.82942214790311
  lambda1: 22.849356023349124
  lambda2: 15.010007030283074
  lambda3: 1.0117678438986184
  lambda4: 4.83246221284071
  surface_blend: 0.5514293647479717
scenario: random-ic
cost: positioning
study: nsstc-random-ic-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend-blend_force_limit=True
training_seeds:
  start: 100000
  count: 64
training_cost: 0.5972333582616844
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.6036866806992205
  table3_cost: 0.91315675073191
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever-limited
