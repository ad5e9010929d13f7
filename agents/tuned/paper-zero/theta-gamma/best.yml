baseline: nsstc
controller_kwargs:
  theta: 2.082826354480034
  gamma: 50.17744314480839
scenario: paper-zero
cost: paper
study: nsstc-paper-zero-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 0.914406521658045
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.9214387791185753
  table3_cost: 0.9299260181107504
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
