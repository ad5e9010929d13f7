baseline: nsstc
controller_kwargs:
  theta: 2.004230516083851
  gamma: 14.042595591745895
scenario: noisy
cost: paper
study: nsstc-noisy-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 10.532501255800565
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 10.513595972983769
  table3_cost: 14.727343450624263
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
