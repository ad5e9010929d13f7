baseline: nsstc
controller_kwargs:
  theta: 7.672950379468736
  gamma: 16.525406708644258
  lambda1: 14.368919292718736
  lambda2: 44.600750308260885
  lambda3: 29.069051678258433
  lambda4: 9.340853352725444
scenario: paper-zero
cost: paper
study: nsstc-paper-zero-paper-theta-gamma-lambda1-lambda2-lambda3-lambda4
training_seeds:
  start: 100000
  count: 64
training_cost: 0.8922915785587637
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.8993539005460459
  table3_cost: 0.9299260181107504
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
