baseline: nsstc
controller_kwargs:
  theta: 9.116988560253082
  gamma: 21.71708327936709
  lambda1: 58.489954684170215
  lambda2: 50.81946209258423
  lambda3: 37.32690763183203
  lambda4: 3.108147032819896
scenario: wind
cost: paper
study: nsstc-wind-paper-theta-gamma-lambda1-lambda2-lambda3-lambda4
training_seeds:
  start: 100000
  count: 64
training_cost: 61.156230126570506
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 62.69139020368677
  table3_cost: 111.48011330191613
episode_duration: 10.0
generated_by: python -m agents.tune report --preset docs
