baseline: nsstc
controller_kwargs:
  theta: 9.882302762709319
  gamma: 22.780585130119103
scenario: wind
cost: paper
study: nsstc-wind-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 57.47076021215017
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 54.36163891584459
  table3_cost: 104.0843283947166
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
