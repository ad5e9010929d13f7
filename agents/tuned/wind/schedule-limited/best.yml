baseline: nsstc
controller_kwargs:
  blend_force_limit: true
  theta: 2.0490054820077925
  gamma: 7.268918075393851
  lambda1: 36.19522321580663
  lambda2: 16.575434616133762
  lambda3: 2.3380974611986582
  lambda4: 1.9698401423252094
  surface_blend: 0.4487970772473814
scenario: wind
cost: positioning
study: nsstc-wind-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend-blend_force_limit=True
training_seeds:
  start: 100000
  count: 64
training_cost: 19.575880462631012
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 19.37871541523052
  table3_cost: 19.437215665079332
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever-limited
