baseline: nsstc
controller_kwargs:
  theta: 2.3084819886900547
  gamma: 5.294409787421335
scenario: random-ic
cost: paper
study: nsstc-random-ic-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 1.2069055640942852
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.176421616327609
  table3_cost: 1.1796235547576919
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
