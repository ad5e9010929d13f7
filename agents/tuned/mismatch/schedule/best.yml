baseline: nsstc
controller_kwargs:
  theta: 2.8199025059143685
  gamma: 48.53866420430256
  lambda1: 18.723069697156483
  lambda2: 25.540859296033
  lambda3: 3.9142770468749646
  lambda4: 4.244158514057465
  surface_blend: 0.013243546747900604
scenario: mismatch
cost: positioning
study: nsstc-mismatch-positioning-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.8361143241979951
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.8284082102971537
  table3_cost: 0.9296596446705883
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
