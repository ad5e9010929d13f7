baseline: nsstc
controller_kwargs:
  theta: 2.082826354480034
  gamma: 50.17744314480839
scenario: paper-nonzero
cost: paper
study: nsstc-paper-nonzero-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 1.0821992233067377
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.0737166832842933
  table3_cost: 1.0819254718597393
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
