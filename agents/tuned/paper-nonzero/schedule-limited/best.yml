baseline: nsstc
controller_kwargs:
  blend_force_limit: true
  theta: 2.9908843776236713
  gamma: 13.970418465235948
  lambda1: 16.71018826095047
  lambda2: 6.893221601431234
  lambda3: 8.709520453569567
  lambda4: 1.7999917806018644
  surface_blend: 0.37976145332008565
scenario: paper-nonzero
cost: positioning
study: nsstc-paper-nonzero-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend-blend_force_limit=True
training_seeds:
  start: 100000
  count: 64
training_cost: 0.637566638735779
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.6316939260973564
  table3_cost: 0.7717191449892605
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever-limited
