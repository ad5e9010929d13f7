algo: sac
env_id: DPCraneGainSchedule-v0
env_kwargs:
  control_period: 0.05
  scenario: mismatch
  baseline_subtracted: true
  observe_plant: true
seed: 0
status: complete
total_timesteps: 250016
train_seconds: 620.4
vec_env: native
command: python -m agents.train --algo sac --env DPCraneGainSchedule-v0 --zoo --no-progress-bar
hyperparams_source: agents/hyperparams/sac.yml[DPCraneGainSchedule-v0]
hyperparams:
  policy: MlpPolicy
  n_timesteps: 250000
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: false
    gamma: 0.98
  env_kwargs:
    control_period: 0.05
    scenario: mismatch
    baseline_subtracted: true
    observe_plant: true
  env_wrapper:
  - agents.wrappers.RandomizedStart:
      targets:
      - 0.5
      - 1.5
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
  mae_position: 0.17278695183748383
  mse_position: 0.09984479991969668
  mae_hook: 0.01651323921688874
  mse_hook: 0.0008175221679965573
  mae_payload: 0.018512950385996402
  mse_payload: 0.0009874555326878512
  mae_force: 13.937095154497428
  mse_force: 587.4834794800314
  peak_force: 126.69983167275528
  peak_payload: 0.0955657216882768
  success: 0.5
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
