algo: sac
env_id: DPCraneTuning-v0
env_kwargs:
  control_period: 0.05
  scenario: mismatch
  reward: paper
  ranges: safe
  baseline_subtracted: true
  observe_plant: true
seed: 0
status: complete
total_timesteps: 120000
train_seconds: 289.3
vec_env: native
command: python -m agents.train --algo sac --env DPCraneTuning-v0 --zoo --no-progress-bar
hyperparams_source: agents/hyperparams/sac.yml[DPCraneTuning-v0]
hyperparams:
  policy: MlpPolicy
  n_timesteps: 120000
  n_envs: 32
  normalize:
    norm_obs: true
    norm_reward: false
    gamma: 0.98
  env_kwargs:
    control_period: 0.05
    scenario: mismatch
    reward: paper
    ranges: safe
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
  mae_position: 0.25102028923523473
  mse_position: 0.14406168182357013
  mae_hook: 0.012165797967601304
  mse_hook: 0.00042271284164152904
  mae_payload: 0.016191964663315503
  mse_payload: 0.0006512940069078203
  mae_force: 16.44276211169119
  mse_force: 589.0726744676732
  peak_force: 92.86631183884042
  peak_payload: 0.08800208998655307
  success: 0.16666666666666666
versions:
  python: 3.11.7
  crane_gym: 0.1.0
  gymnasium: 1.4.0
  stable_baselines3: 2.9.2
  torch: 2.13.0+cpu
model_selection: best mean eval return
