algo: sac
env_id: DPCraneGainSchedule-v0
env_kwargs:
  control_period: 0.25
  scenario: mismatch
  reward: positioning
  baseline_subtracted: true
  observe_plant: true
  observe_progress: true
  controller_kwargs:
    blend_force_limit: true
  prior:
    times:
    - 0
    - 0.25
    - 0.5
    - 1
    - 1.5
    - 2
    - 2.5
    - 3
    - 4
    - 6
    values:
      theta:
      - 3
      - 2.91
      - 2.908
      - 2.904
      - 2.9
      - 2.822
      - 2.744
      - 2.666
      - 2.51
      - 2.51
      gamma:
      - 50
      - 66.4
      - 69.16
      - 74.68
      - 80.2
      - 79.82
      - 79.44
      - 79.06
      - 78.3
      - 78.3
      lambda1:
      - 30
      - 4.13
      - 6.704
      - 11.852
      - 17
      - 14.852
      - 12.704
      - 10.556
      - 6.26
      - 6.26
      lambda2:
      - 30
      - 10.8
      - 17.06
      - 29.58
      - 42.1
      - 35.102
      - 28.104
      - 21.106
      - 7.11
      - 7.11
      lambda3:
      - 20
      - 16.9
      - 13.52
      - 6.76
      - 0
      - 0.1292
      - 0.2584
      - 0.3876
      - 0.646
      - 0.646
      lambda4:
      - 5
      - 1.3
      - 1.314
      - 1.342
      - 1.37
      - 1.38
      - 1.39
      - 1.4
      - 1.42
      - 1.42
      surface_blend:
      - 0
      - 0.315
      - 0.25
      - 0
      - 0.09
      - 1
      - 0.95
      - 0.82
      - 0.43
      - 0.77
    scale: 0.05
seed: 0
status: complete
total_timesteps: 200064
train_seconds: 878.9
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
    reward: positioning
    baseline_subtracted: true
    observe_plant: true
    observe_progress: true
    controller_kwargs:
      blend_force_limit: true
    prior:
      times:
      - 0
      - 0.25
      - 0.5
      - 1
      - 1.5
      - 2
      - 2.5
      - 3
      - 4
      - 6
      values:
        theta:
        - 3
        - 2.91
        - 2.908
        - 2.904
        - 2.9
        - 2.822
        - 2.744
        - 2.666
        - 2.51
        - 2.51
        gamma:
        - 50
        - 66.4
        - 69.16
        - 74.68
        - 80.2
        - 79.82
        - 79.44
        - 79.06
        - 78.3
        - 78.3
        lambda1:
        - 30
        - 4.13
        - 6.704
        - 11.852
        - 17
        - 14.852
        - 12.704
        - 10.556
        - 6.26
        - 6.26
        lambda2:
        - 30
        - 10.8
        - 17.06
        - 29.58
        - 42.1
        - 35.102
        - 28.104
        - 21.106
        - 7.11
        - 7.11
        lambda3:
        - 20
        - 16.9
        - 13.52
        - 6.76
        - 0
        - 0.1292
        - 0.2584
        - 0.3876
        - 0.646
        - 0.646
        lambda4:
        - 5
        - 1.3
        - 1.314
        - 1.342
        - 1.37
        - 1.38
        - 1.39
        - 1.4
        - 1.42
        - 1.42
        surface_blend:
        - 0
        - 0.315
        - 0.25
        - 0
        - 0.09
        - 1
        - 0.95
        - 0.82
        - 0.43
        - 0.77
      scale: 0.05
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
  mae_position: 0.19336567051601125
  mse_position: 0.12139206219719853
  mae_hook: 0.013401166606201463
  mse_hook: 0.0005419755849862973
  mae_payload: 0.015276927608743678
  mse_payload: 0.0007358617085248137
  mae_force: 10.144844648667993
  mse_force: 289.56678147179684
  peak_force: 49.503630692777264
  peak_payload: 0.08660486519746882
  success: 0.53125
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
selected_at_timesteps: 119808
best_mean_eval_return: 1.8427971171127329
