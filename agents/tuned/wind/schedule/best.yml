baseline: nsstc
controller_kwargs:
  theta: 2.261059020602447
  gamma: 4.013339824655343
  lambda1: 27.24919345081753
  lambda2: 16.441478486651498
  lambda3: 0.8011946136381449
  lambda4: 3.808506856774264
  surface_blend: 0.5245740242790866
scenario: wind
cost: positioning
study: nsstc-wind-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 19.56565814247996
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 19.417637550275664
  table3_cost: 19.437215665079332
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
