baseline: nsstc
controller_kwargs:
  blend_force_limit: true
  theta: 2.6737777068741653
  gamma: 83.44031671955746
  lambda1: 28.305911108758167
  lambda2: 8.755295607744873
  lambda3: 22.650471769825746
  lambda4: 0.9813892405199267
  surface_blend: 0.07819198301126877
scenario: noisy
cost: positioning
study: nsstc-noisy-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend-blend_force_limit=True
training_seeds:
  start: 100000
  count: 64
training_cost: 0.7706188383865789
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.7665085574564501
  table3_cost: 0.7743510285752881
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever-limited
