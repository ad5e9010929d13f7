baseline: nsstc
controller_kwargs:
  theta: 9.930240241517296
  gamma: 21.153525108563084
scenario: wind
cost: paper
study: nsstc-wind-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 63.95935581004279
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 63.42140632263731
  table3_cost: 111.48011330191613
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
