baseline: nsstc
controller_kwargs:
  theta: 8.073815257987778
  gamma: 6.917254104997264
  lambda1: 16.1555105907355
  lambda2: 45.171138959605
  lambda3: 36.23635552762894
  lambda4: 9.610886594500471
scenario: random-ic
cost: paper
study: nsstc-random-ic-paper-theta-gamma-lambda1-lambda2-lambda3-lambda4
training_seeds:
  start: 100000
  count: 64
training_cost: 1.1916223126628598
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.1592052722438475
  table3_cost: 1.1796235547576919
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
