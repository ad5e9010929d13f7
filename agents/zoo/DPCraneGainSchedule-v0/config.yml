algo: sac
env_id: DPCraneGainSchedule-v0
env_kwargs:
  control_period: 0.05
  scenario: mismatch
  baseline_subtracted: true
  observe_plant: true
seed: 0
status: complete
total_timesteps: 150016
train_seconds: 454.9
vec_env: native
command: python -m agents.train --algo sac --env DPCraneGainSchedule-v0 --zoo --no-progress-bar
hyperparams_source: agents/hyperparams/sac.yml[DPCraneGainSchedule-v0]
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
    scenario: mismatch
    baseline_subtracted: true
    observe_plant: true
  env_wrapper:
  - agents.wrappers.RandomizedStart:
      targets:
      - 0.5
      - 1.5
  - agents.wrappers.ForceBudget:
      budget: 110.0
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
  mae_position: 0.18651483210970454
  mse_position: 0.10941124124516839
  mae_hook: 0.01644788623067868
  mse_hook: 0.0007028051995096466
  mae_payload: 0.01819471070304073
  mse_payload: 0.0008663811287531954
  mae_force: 14.3020640226261
  mse_force: 490.74572223347536
  peak_force: 79.36201229145804
  peak_payload: 0.09819763758279804
  success: 0.3333333333333333
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
