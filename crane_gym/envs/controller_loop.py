"""Envs that run a controller at every 1 ms physics substep inside the env step.

* :class:`DPCraneResidualEnv` (``DPCraneResidual-v0``): the agent adds a residual
  force to the controller's.
* :class:`DPCraneTuningEnv` (``DPCraneTuning-v0``): the agent re-tunes the
  controller's gains online (theta and gamma of NSSTC by default).

Both compose a :class:`~crane_gym.envs.dp_crane.DPCraneEnv` and any controller that
follows :class:`~crane_gym.protocols.Controller`; the registered ids build the
paper's controllers by name through ``baselines.envs`` (this package never imports
``baselines``). Their per-step pieces (:mod:`crane_gym.envs.features`) are batched,
shared with the native vector versions in :mod:`crane_gym.vector.controller_loop`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..episodes import OBSERVATION_NAMES, checked_actions
from ..params import validate_positive
from ..protocols import Controller
from .dp_crane import DPCraneEnv
from .features import INTERNAL_BOUNDS, INTERNAL_NAMES, TuningSpec, internal_features, residual_force

__all__ = [
    "CRANE_ATTRIBUTES",
    "ControllerLoopEnv",
    "DPCraneResidualEnv",
    "DPCraneTuningEnv",
    "check_controller",
]

#: The crane's public attributes these envs answer for it (as ``get_attr`` on any
#: vector backend expects of every id).
CRANE_ATTRIBUTES = (
    "state",
    "measured_state",
    "time",
    "target",
    "params",
    "base_params",
    "nominal_params",
    "scenario",
    "actuator",
    "constraints",
    "dt",
    "n_substeps",
    "control_period",
    "episode_duration",
    "max_substeps",
    "force_scale",
    "book",
    "config",
    "reward_fn",
    "matched_disturbance",
    "unmatched_disturbance",
    "force_of_input",
    "reference_state",
)


def check_controller(controller, dt: float, num_envs: int):
    """``controller`` if it follows :class:`~crane_gym.protocols.Controller` with this
    ``dt`` and batch size, else ``ValueError``."""
    if not isinstance(controller, Controller):
        raise ValueError(
            "controller must follow crane_gym.protocols.Controller (reset, evaluate, "
            f"compute, set_tunables, NAME, TUNABLES, internals), got {controller!r}"
        )
    if abs(controller.dt - dt) > 1e-12:
        raise ValueError(
            f"controller.dt ({controller.dt}) must equal the env's physics substep ({dt})"
        )
    if controller.num_envs != num_envs:
        raise ValueError(f"controller.num_envs ({controller.num_envs}) must be {num_envs}")
    return controller


def controller_info(controller, baseline, applied) -> dict[str, Any]:
    """The ``info["controller"]`` entries as ``(N,)`` arrays."""
    c = controller
    return {
        "xi": c.xi,
        "w": c.w,
        "u_eq": c.u_eq,
        "u_sw": c.u_sw,
        "baseline_force": baseline,
        "applied_force": applied,
        **{name: getattr(c, name) for name in c.TUNABLES},
    }


class ControllerLoopEnv(gym.Env):
    """Base class. It composes a :class:`~crane_gym.envs.dp_crane.DPCraneEnv` and runs a
    controller at every physics substep via ``DPCraneEnv.step_with``, on the state
    the crane's sensor measures (exact without a sensor model). It tracks the
    crane's reference ``X^d(t)``, with its rate as feed-forward. It is a ``gym.Env``
    rather than a ``gym.Wrapper`` because it replaces the crane's step by its own
    1 kHz loop; ``.env`` is the crane env and random numbers are the crane's.

    Subclasses define the action space, the extra observation columns
    (``extra_names``) and ``step``, which calls :meth:`_run_step` with
    ``force_fn(baseline_force) -> applied force``.
    """

    def __init__(self, env: DPCraneEnv, controller: Controller, extra_names=()):
        if not isinstance(env, DPCraneEnv):
            raise ValueError(f"env must be a DPCraneEnv, got {env!r}")
        self.env = env
        self.controller = check_controller(controller, env.dt, 1)
        self.render_mode = env.render_mode
        self.metadata = dict(env.metadata)
        self.extra_names = tuple(extra_names)
        base = env.observation_space.high
        extra = np.ones(len(self.extra_names), dtype=np.float32)
        high = np.concatenate([base, INTERNAL_BOUNDS, extra]).astype(np.float32)
        self.observation_space = spaces.Box(-high, high, dtype=np.float32)
        self._last_baseline = np.zeros(1)
        self._last_applied = np.zeros(1)

    def __getattr__(self, name: str):
        if name in CRANE_ATTRIBUTES and "env" in self.__dict__:
            return getattr(self.__dict__["env"], name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def observation_names(self) -> tuple[str, ...]:
        return (*OBSERVATION_NAMES, *INTERNAL_NAMES, *self.extra_names)

    @property
    def spec(self):
        return self.env.spec

    @spec.setter
    def spec(self, value) -> None:
        self.env.spec = value

    # Random numbers are the crane's (so seeding and the env checker see one stream).
    @property
    def np_random(self) -> np.random.Generator:
        return self.env.np_random

    @np_random.setter
    def np_random(self, value: np.random.Generator) -> None:
        self.env.np_random = value

    @property
    def _np_random(self):
        return self.env._np_random

    @_np_random.setter
    def _np_random(self, value) -> None:
        self.env._np_random = value

    @property
    def np_random_seed(self) -> int:
        return self.env.np_random_seed

    # Substep listeners are the crane's.
    def add_substep_listener(self, listener) -> None:
        self.env.add_substep_listener(listener)

    def remove_substep_listener(self, listener) -> None:
        self.env.remove_substep_listener(listener)

    # Gymnasium API --------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        book = self.env.book
        self.controller.reset(book.measured, book.reference_state())
        self._on_reset()
        self._last_baseline = np.zeros(1)
        self._last_applied = np.zeros(1)
        return self._augment(obs), self._with_controller_info(info)

    def _on_reset(self) -> None:
        """Subclasses restore what an episode starts with (e.g. default gains)."""

    def _run_step(self, force_fn):
        """One env step with ``force_fn(baseline_force) -> applied force`` per substep."""
        crane, ctrl = self.env, self.controller
        book, nominal, actuator = crane.book, crane.nominal_params, crane.actuator

        def input_fn(state: np.ndarray, t: float) -> float:
            baseline = ctrl.compute(state[None], book.reference_state(t), book.reference_rate(t))
            applied = force_fn(baseline)
            self._last_baseline, self._last_applied = baseline, applied
            return float(actuator.input_from_force(nominal, applied, state[1])[0])

        obs, reward, terminated, truncated, info = crane.step_with(input_fn)
        return self._augment(obs), reward, terminated, truncated, self._with_controller_info(info)

    def _augment(self, obs: np.ndarray) -> np.ndarray:
        """Crane observation + controller internals evaluated at the current state."""
        book = self.env.book
        t = self.env.time
        ev = self.controller.evaluate(book.measured, book.reference_state(), book.reference_rate(t))
        extra = internal_features(ev.xi, ev.w, ev.force, book.force_scale)
        parts = [obs, extra[0].astype(np.float32), self._extra_observation()]
        out = np.concatenate(parts).astype(np.float32)
        return np.clip(out, self.observation_space.low, self.observation_space.high)

    def _extra_observation(self) -> np.ndarray:
        return np.zeros(0, dtype=np.float32)

    def _with_controller_info(self, info: dict) -> dict:
        c = self.controller
        values = controller_info(c, self._last_baseline, self._last_applied)
        info["controller"] = {"name": c.NAME, **{k: float(v[0]) for k, v in values.items()}}
        return info

    def render(self):
        return self.env.render()

    def close(self):
        self.env.close()


class DPCraneResidualEnv(ControllerLoopEnv):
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
    | ``baseline`` | ``"nsstc"`` | a name of ``baselines.CONTROLLERS``, or a controller |
    | ``residual_scale`` | ``0.2`` | largest residual as a fraction of ``max_force`` |
    | ``controller_kwargs`` | ``None`` | the controller's parameters, e.g. ``{"theta": 4}`` |
    | every ``DPCraneEnv`` keyword | | the crane (``scenario=``, ``control_period=``, ...) |

    ``gym.make("DPCraneResidual-v0", baseline="mstc", residual_scale=0.1,
    controller_kwargs={"theta": 4}, control_period=0.02)``; the entry point is
    ``baselines.envs.make_residual_env``, which builds the controller on the
    crane's nominal model (it keeps it under ``"mismatch"``). The class itself takes
    a ``DPCraneEnv`` and any object following
    :class:`~crane_gym.protocols.Controller`.

    ## Version History

    * v0: initial release.
    """

    def __init__(self, env: DPCraneEnv, controller: Controller, residual_scale: float = 0.2):
        validate_positive("DPCraneResidualEnv", "residual_scale", residual_scale)
        super().__init__(env, controller)
        self.residual_scale = float(residual_scale)
        self.max_residual = self.residual_scale * self.env.force_scale
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float32)

    def step(self, action):
        a = checked_actions(action, 1, 1, single=True)
        residual = residual_force(a, self.max_residual)
        obs, reward, terminated, truncated, info = self._run_step(lambda f: f + residual)
        info["controller"]["residual_force"] = float(residual[0])
        return obs, reward, terminated, truncated, info


class DPCraneTuningEnv(ControllerLoopEnv):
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
    Default ranges (``crane_gym.envs.features.DEFAULT_RANGES``):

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
    | ``baseline`` | ``"nsstc"`` | a name of ``baselines.CONTROLLERS``, or a controller |
    | ``tunables`` | ``("theta", "gamma")`` | names from the controller's ``TUNABLES`` |
    | ``ranges`` | ``None`` | ``{name: (low, high)}`` overriding the defaults |
    | ``controller_kwargs`` | ``None`` | overrides of the controller's parameters |
    | every ``DPCraneEnv`` keyword | | the crane (``scenario=``, ``control_period=``, ...) |

    Bad input raises ``ValueError``: an unknown tunable, ``low >= high``, a theta
    range reaching below 2, negative gains, non-finite bounds.

    ``gym.make("DPCraneTuning-v0", tunables=("theta", "gamma", "lambda2"),
    ranges={"gamma": (5, 80)})``; the entry point is
    ``baselines.envs.make_tuning_env``. The controller computes on the measured
    state and tracks ``X^d(t)``, as in ``DPCraneResidualEnv``.

    ## Version History

    * v0: initial release.
    """

    def __init__(
        self, env: DPCraneEnv, controller: Controller, tunables=("theta", "gamma"), ranges=None
    ):
        tuning = TuningSpec.build(controller.TUNABLES, tunables, ranges)
        super().__init__(env, controller, extra_names=[f"{n}_fraction" for n in tuning.names])
        self.tuning = tuning
        self.action_space = spaces.Box(-1.0, 1.0, (tuning.size,), dtype=np.float32)
        defaults = {n: getattr(self.controller.params, n) for n in tuning.names}
        self.default_gains = tuning.clip(defaults)

    def _on_reset(self) -> None:
        self.controller.set_tunables(**self.default_gains)

    def _extra_observation(self) -> np.ndarray:
        current = {n: getattr(self.controller, n) for n in self.tuning.names}
        return self.tuning.normalized(current)[0].astype(np.float32)

    def step(self, action):
        a = checked_actions(action, 1, self.tuning.size, single=True)
        self.controller.set_tunables(**self.tuning.values(a))
        return self._run_step(lambda f: f)
