# PPO hyperparameters for crane-gym (rl-zoo3 format: one key per env id, `default`
# for any other id). Usable as is with
#   python -m rl_zoo3.train --algo ppo --gym-packages crane_gym --env DPCraneResidual-v0 \
#       --conf-file agents/hyperparams/ppo.yml
# Episodes are 10 s at a 10 ms control period (1000 steps).

default: &ppo_default
  n_timesteps: !!float 1e6
  policy: MlpPolicy
  n_envs: 8
  normalize: true
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 3e-4
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

DPCrane-v0:
  <<: *ppo_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneNominal-v0:
  <<: *ppo_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneResidual-v0:
  <<: *ppo_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneTuning-v0:
  <<: *ppo_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneGainSchedule-v0:
  <<: *ppo_default
  env_wrapper: agents.wrappers.RandomizedStart
