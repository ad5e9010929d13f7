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
      - 2.92
      - 2.888
      - 2.824
      - 2.76
      - 2.698
      - 2.636
      - 2.574
      - 2.45
      - 2.45
      gamma:
      - 50
      - 54
      - 52.84
      - 50.52
      - 48.2
      - 51.58
      - 54.96
      - 58.34
      - 65.1
      - 65.1
      lambda1:
      - 30
      - 2.18
      - 5.244
      - 11.372
      - 17.5
      - 15.19
      - 12.88
      - 10.57
      - 5.95
      - 5.95
      lambda2:
      - 30
      - 9.24
      - 14.592
      - 25.296
      - 36
      - 28.8904
      - 21.7808
      - 14.6712
      - 0.452
      - 0.452
      lambda3:
      - 20
      - 14.8
      - 13.826
      - 11.878
      - 9.93
      - 8.606
      - 7.282
      - 5.958
      - 3.31
      - 3.31
      lambda4:
      - 5
      - 1.92
      - 1.758
      - 1.434
      - 1.11
      - 1.0074
      - 0.9048
      - 0.8022
      - 0.597
      - 0.597
      surface_blend:
      - 0
      - 0.275
      - 0.31
      - 0
      - 0.01
      - 0.88
      - 0.88
      - 0.92
      - 0.39
      - 0.66
    scale: 0.05
seed: 0
status: complete
total_timesteps: 200064
train_seconds: 833.8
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
        - 2.92
        - 2.888
        - 2.824
        - 2.76
        - 2.698
        - 2.636
        - 2.574
        - 2.45
        - 2.45
        gamma:
        - 50
        - 54
        - 52.84
        - 50.52
        - 48.2
        - 51.58
        - 54.96
        - 58.34
        - 65.1
        - 65.1
        lambda1:
        - 30
        - 2.18
        - 5.244
        - 11.372
        - 17.5
        - 15.19
        - 12.88
        - 10.57
        - 5.95
        - 5.95
        lambda2:
        - 30
        - 9.24
        - 14.592
        - 25.296
        - 36
        - 28.8904
        - 21.7808
        - 14.6712
        - 0.452
        - 0.452
        lambda3:
        - 20
        - 14.8
        - 13.826
        - 11.878
        - 9.93
        - 8.606
        - 7.282
        - 5.958
        - 3.31
        - 3.31
        lambda4:
        - 5
        - 1.92
        - 1.758
        - 1.434
        - 1.11
        - 1.0074
        - 0.9048
        - 0.8022
        - 0.597
        - 0.597
        surface_blend:
        - 0
        - 0.275
        - 0.31
        - 0
        - 0.01
        - 0.88
        - 0.88
        - 0.92
        - 0.39
        - 0.66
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
  mae_position: 0.19257753104017006
  mse_position: 0.12059053751224871
  mae_hook: 0.013415086769854064
  mse_hook: 0.0005476977741691407
  mae_payload: 0.015384236403635062
  mse_payload: 0.0007434630900513305
  mae_force: 10.104394518091686
  mse_force: 284.79228948911873
  peak_force: 49.26812732166039
  peak_payload: 0.08663012958440303
  success: 0.625
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
selected_at_timesteps: 199680
best_mean_eval_return: 1.6551655095274782
