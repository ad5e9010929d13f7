"""Online gain tuning: the agent sets the controller's theta and gamma every step."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .core import TuningSpec
from .loop import ControllerLoopEnv

__all__ = ["GainTuning"]


class GainTuning(ControllerLoopEnv):
    r"""
    ## Description

    The double-pendulum crane of :class:`~crane_gym.envs.dp_crane.DPCraneEnv` under
    one of the paper's controllers (NSSTC-ISM by default), whose gains the agent
    re-tunes online, as the paper's Remark 4 and conclusions suggest. Each env step
    maps the action affinely onto the gain ranges; the controller then runs at every
    1 ms substep with those gains until the next step. Only the gains change: the
    surface integral, ``w`` and the clock carry on.

    ## Action Space

    ``Box(-1, 1, (k,), float32)``, one component per name in ``tunables``; component
    ``a_j`` (clipped to ``[-1, 1]``) gives ``low_j + (a_j + 1)/2 (high_j - low_j)``.
    Default ranges (``crane_gym.wrappers.core.DEFAULT_RANGES``):

    | tunable | range | note |
    |---|---|---|
    | ``theta`` | [2, 10] | smoothness factor, ``y = (theta-1)/theta``, ``M = (theta-2)/theta`` |
    | ``gamma`` | [1, 100] 1/s | decay of ``exp(-abs(gamma) t)``; the paper's 50 inside |
    | ``lambda1``..``lambda4`` | [0, 2 x Table 3] | i.e. [0, 60], [0, 60], [0, 40], [0, 10] |
    | ``k``, ``eta`` (ISMC) | [0, 60] | |

    ## Observation Space

    ``Box(-high, high, (11 + k,), float32)``:

    | Num | Observation                                          | high     | Unit |
    |-----|------------------------------------------------------|----------|------|
    | 0-7 | ``DPCraneEnv`` observation (see its table)            | as there |      |
    | 8   | sliding variable ``xi / 10`` (eq. 11)                 | 10       | -    |
    | 9   | super-twisting integral ``w / 50``                    | 10       | -    |
    | 10  | baseline force ``F_baseline / max_force``             | 1        | -    |
    | 11+j | current value of tunable ``j``, mapped back to [-1, 1] | 1      | -    |

    The internals are evaluated at the current state with the current gains;
    values beyond ``high`` are clipped. ``info["controller"]`` has the unscaled
    internals and every gain of the controller.

    ## Rewards

    The crane's reward (:class:`crane_gym.reward.QuadraticCost` by default).

    ## Starting State

    As ``DPCraneEnv``. At reset the controller restarts and its gains return to
    their parameter defaults (clipped into the ranges): theta = 3, gamma = 50 for
    NSSTC.

    ## Episode End

    As ``DPCraneEnv``.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``env`` | - | a ``DPCraneEnv`` (wrappers around it are bypassed) |
    | ``controller`` | - | a ``baselines`` controller, or ``"ismc"``/``"mstc"``/``"nsstc"`` |
    | ``tunables`` | ``("theta", "gamma")`` | names from the controller's ``TUNABLES`` |
    | ``ranges`` | ``None`` | ``{name: (low, high)}`` overriding the defaults |

    Bad input raises ``ValueError``: an unknown tunable, ``low >= high``, a theta
    range reaching below 2, negative gains, non-finite bounds.

    Registered as ``DPCraneTuning-v0`` (``crane_gym.wrappers.make_tuning_env``):
    ``gym.make("DPCraneTuning-v0", tunables=("theta", "gamma", "lambda2"),
    ranges={"gamma": (5, 80)})``. Every ``DPCraneEnv`` keyword passes through,
    ``scenario=`` included; the controller computes on the measured state and
    tracks ``X^d(t)``, as in ``ResidualAction``.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, env: gym.Env, controller, tunables=("theta", "gamma"), ranges=None):
        super().__init__(env, controller)
        self.tuning = TuningSpec.build(self.controller.TUNABLES, tunables, ranges)
        self._set_observation_space()
        self.action_space = spaces.Box(-1.0, 1.0, (self.tuning.size,), dtype=np.float32)
        defaults = {n: getattr(self.controller.params, n) for n in self.tuning.names}
        self.default_gains = self.tuning.clip(defaults)

    def _extra_columns(self) -> int:
        return self.tuning.size if hasattr(self, "tuning") else 0

    def _extra_names(self) -> tuple[str, ...]:
        return tuple(f"{n}_fraction" for n in self.tuning.names)

    def _on_reset(self) -> None:
        self.controller.set_tunables(**self.default_gains)

    def _extra_observation(self) -> np.ndarray:
        current = {n: getattr(self.controller, n) for n in self.tuning.names}
        return self.tuning.normalized(current)[0].astype(np.float32)

    def step(self, action):
        a = self._check_action(action, self.tuning.size)
        self.controller.set_tunables(**self.tuning.values(a[None]))
        return self._run_step(lambda f: f)
