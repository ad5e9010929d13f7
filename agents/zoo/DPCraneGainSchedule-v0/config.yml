algo: sac
env_id: DPCraneGainSchedule-v0
env_kwargs:
  control_period: 0.05
  scenario: mismatch
  reward: motion
  baseline_subtracted: true
  observe_plant: true
seed: 0
status: complete
total_timesteps: 280000
train_seconds: 737.0
vec_env: native
command: python -m agents.train --algo sac --env DPCraneGainSchedule-v0 --zoo --no-progress-bar
hyperparams_source: agents/hyperparams/sac.yml[DPCraneGainSchedule-v0]
hyperparams:
  policy: MlpPolicy
  n_timesteps: 280000
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: false
    gamma: 0.99
  env_kwargs:
    control_period: 0.05
    scenario: mismatch
    reward: motion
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
  gamma: 0.99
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
  mae_position: 0.20166476080428777
  mse_position: 0.1266018258325503
  mae_hook: 0.013973963016091205
  mse_hook: 0.0005132414170053787
  mae_payload: 0.015791684168982762
  mse_payload: 0.0006886274198713603
  mae_force: 15.232056281474861
  mse_force: 493.6097708315526
  peak_force: 77.09060858162815
  peak_payload: 0.09162392995853114
  success: 0.3333333333333333
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
