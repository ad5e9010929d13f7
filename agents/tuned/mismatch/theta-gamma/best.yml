baseline: nsstc
controller_kwargs:
  theta: 2.004230516083851
  gamma: 14.042595591745895
scenario: mismatch
cost: paper
study: nsstc-mismatch-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 1.9367242245338168
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 2.1510282897064825
  table3_cost: 4.398201095690719
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
