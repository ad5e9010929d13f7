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
train_seconds: 720.7
vec_env: native
command: python -m agents.train --algo sac --env DPCraneGainSchedule-v0 --zoo --no-progress-bar
  --eval-freq 10000
hyperparams_source: agents/hyperparams/sac.yml[DPCraneGainSchedule-v0]
hyperparams:
  policy: MlpPolicy
  n_timesteps: 200000
  n_envs: 128
  normalize:
    norm_obs: true
    norm_reward: false
    gamma: 0.95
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
  gamma: 0.95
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
  mae_position: 0.20878128746030178
  mse_position: 0.12602588271434853
  mae_hook: 0.0144644417449704
  mse_hook: 0.0005525622697822236
  mae_payload: 0.01693749538489507
  mse_payload: 0.0007880527833995181
  mae_force: 12.104786208641347
  mse_force: 313.9087349893175
  peak_force: 49.63028217165241
  peak_payload: 0.0845679395283601
  success: 0.4375
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
