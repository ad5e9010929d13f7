baseline: nsstc
controller_kwargs:
  theta: 3.4147628899939306
  gamma: 9.104753633397188
  lambda1: 5.752004558330299
  lambda2: 0.3701989032407287
  lambda3: 6.084270469213593
  lambda4: 2.021629724039935
  surface_blend: 0.4792079591110459
scenario: paper-nonzero
cost: motion
study: nsstc-paper-nonzero-motion-theta-gamma-lambda1-lambda2-lambda3-lambda4-surface_blend
training_seeds:
  start: 100000
  count: 64
training_cost: 0.835883373094886
held_out:
  seeds:
    start: 1000000
    count: 100
  cost: 0.8268238275307125
  table3_cost: 0.983825510924357
episode_duration: 10.0
generated_by: python -m agents.tune report --preset lever
