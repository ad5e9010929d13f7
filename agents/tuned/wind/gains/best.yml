baseline: nsstc
controller_kwargs:
  theta: 6.080058607403114
  gamma: 45.04659203668825
  lambda1: 42.58018286696544
  lambda2: 22.87595163770476
  lambda3: 38.09238437263188
  lambda4: 7.787633144122734
scenario: wind
cost: paper
study: nsstc-wind-paper-theta-gamma-lambda1-lambda2-lambda3-lambda4
training_seeds:
  start: 100000
  count: 64
training_cost: 56.33671575884942
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 53.16419455817085
  table3_cost: 104.0843283947166
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
