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
      - 2.57
      - 2.57
      - 2.57
      - 2.57
      - 2.57
      - 2.57
      - 2.57
      - 2.57
      - 2.57
      gamma:
      - 50
      - 35.8
      - 35.8
      - 35.8
      - 35.8
      - 35.8
      - 35.8
      - 35.8
      - 35.8
      - 35.8
      lambda1:
      - 30
      - 4.26
      - 4.26
      - 4.26
      - 4.26
      - 4.26
      - 4.26
      - 4.26
      - 4.26
      - 4.26
      lambda2:
      - 30
      - 32.7
      - 32.7
      - 32.7
      - 32.7
      - 32.7
      - 32.7
      - 32.7
      - 32.7
      - 32.7
      lambda3:
      - 20
      - 14.9
      - 14.9
      - 14.9
      - 14.9
      - 14.9
      - 14.9
      - 14.9
      - 14.9
      - 14.9
      lambda4:
      - 5
      - 0
      - 0
      - 0
      - 0
      - 0
      - 0
      - 0
      - 0
      - 0
      surface_blend:
      - 0
      - 0.15
      - 0.27
      - 0.03
      - 0.08
      - 0.9
      - 0.89
      - 0.98
      - 0.49
      - 0.88
    scale: 0.5
seed: 0
status: complete
total_timesteps: 200064
train_seconds: 673.9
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
        - 2.57
        - 2.57
        - 2.57
        - 2.57
        - 2.57
        - 2.57
        - 2.57
        - 2.57
        - 2.57
        gamma:
        - 50
        - 35.8
        - 35.8
        - 35.8
        - 35.8
        - 35.8
        - 35.8
        - 35.8
        - 35.8
        - 35.8
        lambda1:
        - 30
        - 4.26
        - 4.26
        - 4.26
        - 4.26
        - 4.26
        - 4.26
        - 4.26
        - 4.26
        - 4.26
        lambda2:
        - 30
        - 32.7
        - 32.7
        - 32.7
        - 32.7
        - 32.7
        - 32.7
        - 32.7
        - 32.7
        - 32.7
        lambda3:
        - 20
        - 14.9
        - 14.9
        - 14.9
        - 14.9
        - 14.9
        - 14.9
        - 14.9
        - 14.9
        - 14.9
        lambda4:
        - 5
        - 0
        - 0
        - 0
        - 0
        - 0
        - 0
        - 0
        - 0
        - 0
        surface_blend:
        - 0
        - 0.15
        - 0.27
        - 0.03
        - 0.08
        - 0.9
        - 0.89
        - 0.98
        - 0.49
        - 0.88
      scale: 0.5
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
  mae_position: 0.20353465649824865
  mse_position: 0.12902375435291094
  mae_hook: 0.012957958751742969
  mse_hook: 0.0004925943102529404
  mae_payload: 0.015066426129686863
  mse_payload: 0.0007031372610981064
  mae_force: 10.816703695971517
  mse_force: 311.10826391504645
  peak_force: 52.05484659366911
  peak_payload: 0.08365376583027927
  success: 0.5625
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
selected_at_timesteps: 199680
best_mean_eval_return: 2.0657986570392914
