baseline: nsstc
controller_kwargs:
  theta: 2.6320862351636944
  gamma: 30.379756653327856
  lambda1: 21.2924467698376
  lambda2: 10.838823464600894
  lambda3: 11.662175539093829
  lambda4: 8.507441093325168
  surface_blend: 0.756107723778496
scenario: random-ic
cost: motion
study: nsstc-random-ic-motion-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 1.1710807521128834
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.1327112968411126
  table3_cost: 1.483173221357932
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
