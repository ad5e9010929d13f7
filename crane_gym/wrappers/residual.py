"""Residual RL over a paper controller: the agent adds a correction to its force."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..params import validate_positive
from .core import residual_force
from .loop import ControllerLoopEnv

__all__ = ["ResidualAction"]


class ResidualAction(ControllerLoopEnv):
    r"""
    ## Description

    The double-pendulum crane of :class:`~crane_gym.envs.dp_crane.DPCraneEnv` with
    one of the paper's controllers (NSSTC-ISM by default) in the loop. At every
    1 ms physics substep of an env step the controller computes its force from the
    measured state (exact unless the scenario has a sensor model) and the reference
    ``X^d(t)`` (with its feed-forward), and the agent's residual, held over the
    step, is added to it:
    ``F_c = F_baseline(X(t)) + residual_scale * max_force * a``. With ``a = 0`` the
    env reproduces the baseline controller alone, bit for bit.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the residual as a fraction of
    ``residual_scale * max_force`` (default 0.2 x 250 N = 50 N). Values outside
    ``[-1, 1]`` are clipped; NaN, infinite or wrongly shaped actions raise
    ``ValueError``. The sum is saturated at the actuator limit; in voltage mode it
    is turned into a voltage with eq. (9) and the nominal model.

    ## Observation Space

    ``Box(-high, high, (11,), float32)``: the crane's 8 observations, then the
    controller's internals evaluated at the current state (before the next step):

    | Num | Observation                                        | high     | Unit |
    |-----|----------------------------------------------------|----------|------|
    | 0-7 | ``DPCraneEnv`` observation (see its table)          | as there |      |
    | 8   | sliding variable ``xi / 10`` (eq. 11)               | 10       | -    |
    | 9   | super-twisting integral ``w / 50`` (0 for ISMC)     | 10       | -    |
    | 10  | baseline force ``F_baseline / max_force``           | 1        | -    |

    Values beyond ``high`` are clipped. ``info["controller"]`` has the unscaled
    ``xi``, ``w``, ``u_eq``, ``u_sw``, the last substep's ``baseline_force`` and
    ``applied_force`` [N] and the controller's gains.

    ## Rewards

    The crane's reward (:class:`crane_gym.reward.QuadraticCost` by default) on the
    applied force.

    ## Starting State

    As ``DPCraneEnv`` (``reset(options={"initial_state": ..., "target": ...})``).
    The controller's ``e(0)``, surface integral, ``w`` and clock reset with it.

    ## Episode End

    As ``DPCraneEnv``: termination on sway, rail or divergence (with
    ``info["termination_reason"]``), truncation after ``episode_duration``.

    ## Arguments

    | argument | default | meaning |
    |---|---|---|
    | ``env`` | - | a ``DPCraneEnv`` (wrappers around it are bypassed) |
    | ``controller`` | - | a ``baselines`` controller, or ``"ismc"``/``"mstc"``/``"nsstc"`` |
    | ``residual_scale`` | ``0.2`` | largest residual as a fraction of ``max_force`` |

    Registered as ``DPCraneResidual-v0`` (``crane_gym.wrappers.make_residual_env``):
    ``gym.make("DPCraneResidual-v0", baseline="mstc", residual_scale=0.1,
    controller_kwargs={"theta": 4}, control_period=0.02)``. Every ``DPCraneEnv``
    keyword passes through, ``scenario=`` included (see ``DPCraneEnv``'s Scenarios
    section): the controller keeps the nominal model under ``"mismatch"``.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, env: gym.Env, controller, residual_scale: float = 0.2):
        super().__init__(env, controller)
        validate_positive("ResidualAction", "residual_scale", residual_scale)
        self.residual_scale = float(residual_scale)
        self.max_residual = self.residual_scale * self.env.force_scale
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)

    def step(self, action):
        a = self._check_action(action, 1)
        residual = float(residual_force(a[None], self.max_residual)[0])
        obs, reward, terminated, truncated, info = self._run_step(lambda f: f + residual)
        info["controller"]["residual_force"] = residual
        return obs, reward, terminated, truncated, info
