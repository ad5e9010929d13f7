baseline: nsstc
controller_kwargs:
  theta: 4.236627110398965
  gamma: 16.4552116322817
  lambda1: 0.8150003840091156
  lambda2: 9.989954657669136
  lambda3: 0.6028015164441558
  lambda4: 3.4386198531144716
scenario: noisy
cost: paper
study: nsstc-noisy-paper-theta-gamma-lambda1-lambda2-lambda3-lambda4
training_seeds:
  start: 100000
  count: 64
training_cost: 4.367559844036178
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 4.394366129571716
  table3_cost: 14.727343450624263
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
