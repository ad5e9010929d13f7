baseline: nsstc
controller_kwargs:
  theta: 9.523240293733277
  gamma: 14.070131409778368
  lambda1: 4.679728555997191
  lambda2: 4.12978790284037
  lambda3: 6.388923359096783
  lambda4: 0.2501879118582706
  surface_blend: 0.00357781074361848
scenario: mismatch
cost: motion
study: nsstc-mismatch-motion-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 1.0708924477642308
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.0696500255920298
  table3_cost: 1.3800100904564123
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
