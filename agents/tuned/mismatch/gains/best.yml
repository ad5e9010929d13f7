baseline: nsstc
controller_kwargs:
  theta: 2.2376194598195944
  gamma: 29.435715178266648
  lambda1: 16.513898833024367
  lambda2: 40.60431178445183
  lambda3: 2.0269019941255633
  lambda4: 2.8766980412085914
scenario: mismatch
cost: paper
study: nsstc-mismatch-paper-theta-gamma-lambda1-lambda2-lambda3-lambda4
training_seeds:
  start: 100000
  count: 64
training_cost: 1.7905123584477542
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 1.9523467184628687
  table3_cost: 4.398201095690719
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
