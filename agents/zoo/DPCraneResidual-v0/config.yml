algo: sac
env_id: DPCraneResidual-v0
env_kwargs:
  control_period: 0.05
  residual_scale: 0.4
seed: 0
total_timesteps: 300000
train_seconds: 575.3
vec_env: native
command: python -m agents.train --algo sac --env DPCraneResidual-v0 --zoo
hyperparams_source: agents/hyperparams/sac.yml[DPCraneResidual-v0]
hyperparams:
  policy: MlpPolicy
  n_timesteps: 300000
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: false
    gamma: 0.98
  env_kwargs:
    control_period: 0.05
    residual_scale: 0.4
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
  mae_position: 0.2153209470412175
  mse_position: 0.1018366069492278
  mae_hook: 0.01154879478615517
  mse_hook: 0.00040614341442932997
  mae_payload: 0.01331762386662167
  mse_payload: 0.000537190149980436
  mae_force: 10.939232921696892
  mse_force: 232.1587109526322
  peak_force: 59.86673021361765
  peak_payload: 0.08570229395676666
  success: 0.3333333333333333
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
