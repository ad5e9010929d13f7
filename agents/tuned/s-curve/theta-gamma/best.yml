baseline: nsstc
controller_kwargs:
  theta: 2.3503035346929098
  gamma: 94.93817209688603
scenario: s-curve
cost: paper
study: nsstc-s-curve-paper-theta-gamma
training_seeds:
  start: 100000
  count: 64
training_cost: 1.2660832462141078
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.260708187399796
  table3_cost: 1.264673764633028
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
