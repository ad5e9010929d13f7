baseline: nsstc
controller_kwargs:
  theta: 3.669160196683642
  gamma: 18.91914029073848
  lambda1: 4.278471330813899
  lambda2: 32.85071921930482
  lambda3: 23.684896998805034
  lambda4: 5.848210166068159
  surface_blend: 0.45612219897958317
scenario: s-curve
cost: motion
study: nsstc-s-curve-motion-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 1.1245862373799818
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.1147613700304946
  table3_cost: 1.1717390226424766
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
