algo: sac
env_id: DPCraneGainSchedule-v0
env_kwargs:
  control_period: 0.25
  scenario: mismatch
  reward: motion
  baseline_subtracted: true
  observe_plant: true
  observe_progress: true
seed: 0
status: complete
total_timesteps: 200064
train_seconds: 830.1
vec_env: native
command: python -m agents.train --algo sac --env DPCraneGainSchedule-v0 --zoo --eval-freq
  10000 --no-progress-bar
hyperparams_source: agents/hyperparams/sac.yml[DPCraneGainSchedule-v0]
hyperparams:
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 128
  normalize:
    norm_obs: true
    norm_reward: false
    gamma: 0.97
  env_kwargs:
    control_period: 0.25
    scenario: mismatch
    reward: motion
    baseline_subtracted: true
    observe_plant: true
    observe_progress: true
  env_wrapper:
  - agents.wrappers.RandomizedStart:
      targets:
      - 0.5
      - 1.5
  learning_rate: 0.0003
  buffer_size: 500000
  batch_size: 256
  learning_starts: 6400
  gamma: 0.97
  tau: 0.01
  train_freq: 1
  gradient_steps: 32
  ent_coef: auto
  policy_kwargs: dict(net_arch=[64, 64])
eval_seeds:
- 10000
- 10001
- 10002
- 10003
- 10004
- 10005
- 10006
- 10007
- 10008
- 10009
- 10010
- 10011
- 10012
- 10013
- 10014
- 10015
- 10016
- 10017
- 10018
- 10019
- 10020
- 10021
- 10022
- 10023
- 10024
- 10025
- 10026
- 10027
- 10028
- 10029
- 10030
- 10031
eval_metrics:
  mae_position: 0.20357390814287674
  mse_position: 0.12421679442178368
  mae_hook: 0.013843756231589479
  mse_hook: 0.0005317999810474151
  mae_payload: 0.01591298313488091
  mse_payload: 0.0007302155737696596
  mae_force: 10.841260479738382
  mse_force: 267.79552786963814
  peak_force: 45.37007803488915
  peak_payload: 0.08510221760924586
  success: 0.53125
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
selected_at_timesteps: 119808
best_mean_eval_return: 3.8748036992740253
