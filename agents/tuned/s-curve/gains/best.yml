baseline: nsstc
controller_kwargs:
  theta: 6.967396744648825
  gamma: 13.397021325395277
  lambda1: 15.750463187660824
  lambda2: 40.369533565438246
  lambda3: 39.32676153576205
  lambda4: 9.141417653133697
scenario: s-curve
cost: paper
study: nsstc-s-curve-paper-theta-gamma-lambda1-lambda2-lambda3-lambda4
training_seeds:
  start: 100000
  count: 64
training_cost: 1.2474808695134478
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.2411336714498244
  table3_cost: 1.264673764633028
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
