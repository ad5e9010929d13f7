baseline: nsstc
controller_kwargs:
  theta: 6.451152942777395
  gamma: 42.64740069196186
  lambda1: 4.8633458468752355
  lambda2: 25.5972503933492
  lambda3: 4.1637163268905715
  lambda4: 0.7003385820269213
  surface_blend: 0.07845413557784899
scenario: noisy
cost: positioning
study: nsstc-noisy-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.766688406548123
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.7640694148697869
  table3_cost: 0.7743510285752881
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
