# SAC hyperparameters for crane-gym (rl-zoo3 format: one key per env id, `default`
# for any other id). Usable as is with
#   python -m rl_zoo3.train --algo sac --gym-packages crane_gym --env DPCraneResidual-v0 \
#       --conf-file agents/hyperparams/sac.yml

default: &sac_default
  n_timesteps: !!float 2e5
  policy: MlpPolicy
  n_envs: 1
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.01
  train_freq: 8
  gradient_steps: 8
  ent_coef: auto
  policy_kwargs: "dict(net_arch=[64, 64])"

DPCrane-v0:
  <<: *sac_default
  env_wrapper: agents.wrappers.RandomizedStart

DPCraneNominal-v0:
  <<: *sac_default
  env_wrapper: agents.wrappers.RandomizedStart

# The shipped agents (agents/zoo/): native vector envs, 32 with a 50 ms agent step
# (the gain-schedule agent: 128 with a 250 ms step; the controller still runs every
# 1 ms inside it), one gradient step per 4 transitions.
# Training draws a plant per episode over the mismatch ranges (scenario "mismatch"),
# a start from the paper cases or the random-IC box and a target in 0.5 .. 1.5 m.
# The reward is the baseline-subtracted one: NSSTC with its default gains runs in
# lockstep on the same draws, so the return measures only what the agent changed.
DPCraneResidual-v0: &sac_in_the_loop
  <<: *sac_default
  env_wrapper:
    - agents.wrappers.RandomizedStart:
        targets: [0.5, 1.5]
    - agents.wrappers.ForceBudget:
        budget: 20.0
        relative: 0.95
  env_kwargs:
    control_period: 0.05
    scenario: mismatch
    residual_scale: 0.4
    reward: tracking
    baseline_subtracted: true
    observe_plant: true
  n_timesteps: !!float 3e5
  n_envs: 32
  learning_starts: 6400
  train_freq: 1
  gradient_steps: 8
  gamma: 0.98

# The extended tuner (every NSSTC gain and the schedule of the state feedback F
# between Table 3's and the designed one) on the "positioning" reward: the cart error
# and the payload sway, and the payload sway and force peak above those of NSSTC's twin
# on the same draw (crane_gym.costs.POSITIONING), what its target asks for. Its lever
# pulls against the last two: a faster F alone swings the payload more and, blended in
# while the error is large, raises the force peak. It observes the elapsed time and
# the episode's peak force so far (observe_progress), on which that reward's peak
# charge depends.
DPCraneGainSchedule-v0:
  <<: *sac_in_the_loop
  env_wrapper:
    - agents.wrappers.RandomizedStart:
        targets: [0.5, 1.5]
  env_kwargs:
    control_period: 0.25
    scenario: mismatch
    reward: positioning
    baseline_subtracted: true
    observe_plant: true
    observe_progress: true
    # The action is a residual (scale 0.25 in normalised units, an eighth of each range
    # each way) around an open-loop schedule: the one "kick" schedule (NSSTC over the
    # first step, then constant gains and an F blend that rises at 2 s) that
    # python -m tools.lever_prior found for the three target scenarios at once
    # (docs/LEVER_PRIOR.md, whose block a test pins equal to this one;
    # agents/zoo/NOTES.md items 10 and 11).
    prior:
      times: [0, 0.25, 0.5, 1, 1.5, 2, 2.5, 3, 4, 6]
      values:
        theta: [3, 2.9, 2.9, 2.9, 2.9, 2.9, 2.9, 2.9, 2.9, 2.9]
        gamma: [50, 10, 10, 10, 10, 10, 10, 10, 10, 10]
        lambda1: [30, 5.85, 5.85, 5.85, 5.85, 5.85, 5.85, 5.85, 5.85, 5.85]
        lambda2: [30, 9.99, 9.99, 9.99, 9.99, 9.99, 9.99, 9.99, 9.99, 9.99]
        lambda3: [20, 16.5, 16.5, 16.5, 16.5, 16.5, 16.5, 16.5, 16.5, 16.5]
        lambda4: [5, 0.928, 0.928, 0.928, 0.928, 0.928, 0.928, 0.928, 0.928, 0.928]
        surface_blend: [0, 0.065, 0.13, 0.2, 0.03, 0.85, 0.96, 1, 0.72, 0.98]
      scale: 0.25
  # A 250 ms agent step (NSSTC still runs at every 1 ms substep): the gains move on the
  # time scale of the open-loop schedules of docs/LEVER_FRONTIER.md, and the same
  # transitions and gradient steps as a 50 ms step cover five times the episodes. The
  # five times longer simulation per transition stays cheap on 128 instances, which
  # cost little more than 32 per step of the native vector env (its cost is mostly
  # per-call overhead, docs/PERFORMANCE.md). gamma 0.97 (an 8 s horizon at 250 ms) won
  # over 0.95 and 0.99 on the training-time evaluation and on fresh validation episodes
  # (python -m agents.validate; agents/zoo/NOTES.md item 9). Evaluated every 10k steps
  # (--eval-freq 10000).
  n_envs: 128
  gradient_steps: 32
  buffer_size: 500000  # holds every transition of the run
  n_timesteps: !!float 2e5  # what fits the 15-minute training limit on 2 cores
  gamma: 0.97

# The theta/gamma tuner (the paper's future work) on the paper's criteria, inside the
# ranges that stay safe on a plant the controller does not know.
DPCraneTuning-v0:
  <<: *sac_in_the_loop
  env_wrapper:
    - agents.wrappers.RandomizedStart:
        targets: [0.5, 1.5]
  env_kwargs:
    control_period: 0.05
    scenario: mismatch
    reward: paper
    ranges: safe
    baseline_subtracted: true
    observe_plant: true
  n_timesteps: !!float 1.2e5
