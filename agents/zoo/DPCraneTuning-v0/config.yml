algo: sac
env_id: DPCraneTuning-v0
env_kwargs:
  control_period: 0.05
seed: 0
total_timesteps: 150016
train_seconds: 338.6
vec_env: native
command: python -m agents.train --algo sac --env DPCraneTuning-v0 --zoo
hyperparams_source: agents/hyperparams/sac.yml[DPCraneTuning-v0]
hyperparams:
  policy: MlpPolicy
  n_timesteps: 150000
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: false
    gamma: 0.98
  env_kwargs:
    control_period: 0.05
  env_wrapper:
  - agents.wrappers.RandomizedStart
  - agents.wrappers.ForceBudget:
      budget: 20.0
      relative: 0.95
  learning_rate: 0.0003
  buffer_size: 300000
  batch_size: 256
  learning_starts: 6400
  gamma: 0.98
  tau: 0.01
  train_freq: 1
  gradient_steps: 8
  ent_coef: auto
  policy_kwargs: dict(net_arch=[64, 64])
eval_seeds:
- 10000
- 10001
- 10002
- 10003
- 10004
- 10005
eval_metrics:
  mae_position: 0.2192773627783651
  mse_position: 0.10383721916314907
  mae_hook: 0.011884891366760733
  mse_hook: 0.0003942626105094464
  mae_payload: 0.018055924325881188
  mse_payload: 0.0006912195651608607
  mae_force: 11.992819689139532
  mse_force: 267.27826715744357
  peak_force: 67.31183641835277
  peak_payload: 0.08558844268118133
  success: 0.3333333333333333
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
