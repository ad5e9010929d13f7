baseline: nsstc
controller_kwargs:
  theta: 2.582030658906899
  gamma: 3.55398756280823
  lambda1: 18.269712344155153
  lambda2: 3.086015019315219
  lambda3: 5.98185042046916
  lambda4: 2.543112835815089
  surface_blend: 0.09479177146151846
scenario: noisy
cost: motion
study: nsstc-noisy-motion-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 1.2683116054277788
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.2642882804285933
  table3_cost: 1.5656047146311616
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
