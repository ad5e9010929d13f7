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
    # NSSTC holds the F blend back wherever it would raise the commanded force above
    # the larger of the episode's peak so far and the force without the blend
    # (SurfaceParams.blend_force_limit), so an early blend by itself cannot push the
    # command past that on a start that is already moving.
    controller_kwargs:
      blend_force_limit: true
    # The action is a residual (scale 0.05 in normalised units, a fortieth of each range
    # each way) around an open-loop schedule: the one schedule (NSSTC over the first
    # step, then each gain piecewise linear in time and an F blend schedule) that
    # python -m tools.lever_ceiling found for the three target scenarios at once under
    # that limit and refined on the target's positioning cost against the best fixed
    # gains under it (docs/LEVER_CEILING.md, whose block a test pins equal to this one;
    # agents/zoo/NOTES.md items 10, 11, 15 and 16).
    prior:
      times: [0, 0.25, 0.5, 1, 1.5, 2, 2.5, 3, 4, 6]
      values:
        theta: [3, 2.91, 2.908, 2.904, 2.9, 2.822, 2.744, 2.666, 2.51, 2.51]
        gamma: [50, 66.4, 69.16, 74.68, 80.2, 79.82, 79.44, 79.06, 78.3, 78.3]
        lambda1: [30, 4.13, 6.704, 11.852, 17, 14.852, 12.704, 10.556, 6.26, 6.26]
        lambda2: [30, 10.8, 17.06, 29.58, 42.1, 35.102, 28.104, 21.106, 7.11, 7.11]
        lambda3: [20, 16.9, 13.52, 6.76, 0, 0.1292, 0.2584, 0.3876, 0.646, 0.646]
        lambda4: [5, 1.3, 1.314, 1.342, 1.37, 1.38, 1.39, 1.4, 1.42, 1.42]
        surface_blend: [0, 0.315, 0.25, 0, 0.09, 1, 0.95, 0.82, 0.43, 0.77]
      scale: 0.05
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
