# TD3 hyperparameters for crane-gym (rl-zoo3 format: one key per env id, `default`
# for any other id). Usable as is with
#   python -m rl_zoo3.train --algo td3 --gym-packages crane_gym --env DPCraneResidual-v0 \
#       --conf-file agents/hyperparams/td3.yml

default: &td3_default
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 1e-3
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  train_freq: 8
  gradient_steps: 8
  noise_type: normal
  noise_std: 0.1
  policy_kwargs: "dict(net_arch=[64, 64])"

DPCrane-v0:
  <<: *td3_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneNominal-v0:
  <<: *td3_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneResidual-v0:
  <<: *td3_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneTuning-v0:
  <<: *td3_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneGainSchedule-v0:
  <<: *td3_default
  env_wrapper: agents.wrappers.RandomizedStart
