algo: sac
env_id: DPCraneGainSchedule-v0
env_kwargs:
  control_period: 0.25
  scenario: mismatch
  reward: positioning
  baseline_subtracted: true
  observe_plant: true
  observe_progress: true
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
      - 2.9
      - 2.9
      - 2.9
      - 2.9
      - 2.9
      - 2.9
      - 2.9
      - 2.9
      - 2.9
      gamma:
      - 50
      - 10
      - 10
      - 10
      - 10
      - 10
      - 10
      - 10
      - 10
      - 10
      lambda1:
      - 30
      - 5.85
      - 5.85
      - 5.85
      - 5.85
      - 5.85
      - 5.85
      - 5.85
      - 5.85
      - 5.85
      lambda2:
      - 30
      - 9.99
      - 9.99
      - 9.99
      - 9.99
      - 9.99
      - 9.99
      - 9.99
      - 9.99
      - 9.99
      lambda3:
      - 20
      - 16.5
      - 16.5
      - 16.5
      - 16.5
      - 16.5
      - 16.5
      - 16.5
      - 16.5
      - 16.5
      lambda4:
      - 5
      - 0.928
      - 0.928
      - 0.928
      - 0.928
      - 0.928
      - 0.928
      - 0.928
      - 0.928
      - 0.928
      surface_blend:
      - 0
      - 0.065
      - 0.13
      - 0.2
      - 0.03
      - 0.85
      - 0.96
      - 1
      - 0.72
      - 0.98
    scale: 0.25
seed: 0
status: complete
total_timesteps: 200064
train_seconds: 849.1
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
        - 2.9
        - 2.9
        - 2.9
        - 2.9
        - 2.9
        - 2.9
        - 2.9
        - 2.9
        - 2.9
        gamma:
        - 50
        - 10
        - 10
        - 10
        - 10
        - 10
        - 10
        - 10
        - 10
        - 10
        lambda1:
        - 30
        - 5.85
        - 5.85
        - 5.85
        - 5.85
        - 5.85
        - 5.85
        - 5.85
        - 5.85
        - 5.85
        lambda2:
        - 30
        - 9.99
        - 9.99
        - 9.99
        - 9.99
        - 9.99
        - 9.99
        - 9.99
        - 9.99
        - 9.99
        lambda3:
        - 20
        - 16.5
        - 16.5
        - 16.5
        - 16.5
        - 16.5
        - 16.5
        - 16.5
        - 16.5
        - 16.5
        lambda4:
        - 5
        - 0.928
        - 0.928
        - 0.928
        - 0.928
        - 0.928
        - 0.928
        - 0.928
        - 0.928
        - 0.928
        surface_blend:
        - 0
        - 0.065
        - 0.13
        - 0.2
        - 0.03
        - 0.85
        - 0.96
        - 1
        - 0.72
        - 0.98
      scale: 0.25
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
  mae_position: 0.19965859332705765
  mse_position: 0.12815955340295604
  mae_hook: 0.013245100861202636
  mse_hook: 0.0005067138321057454
  mae_payload: 0.015258408283029056
  mse_payload: 0.0007152098747900962
  mae_force: 10.928074622350817
  mse_force: 376.7709114138838
  peak_force: 55.89582454879434
  peak_payload: 0.08482066992813142
  success: 0.5625
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
selected_at_timesteps: 129792
best_mean_eval_return: 1.8791515544517097
