"""What the envs need from the parts a user may replace: controllers, disturbances,
wind, sensor models and rewards.

Each part is a :class:`typing.Protocol`: anything with these methods works, no base
class needed. A part may also *declare capabilities* (``capabilities`` holding
:class:`Capability` values) that let the envs take a faster path which gives the
same numbers; a part that declares none runs on the generic path, and the env warns
once (:func:`warn_generic_path`) so a user knows why a run got slower.

Shapes: every part is batched over ``N`` instances (the scalar env uses ``N = 1``).
Times are floats (scalar env) or ``(N,)`` arrays (vector env); states are
``(N, 6)`` arrays in the paper's order ``[x, x', th_h, th_h', th_p, th_p']``.
"""

from __future__ import annotations

import enum
import warnings
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = [
    "Capability",
    "GenericPathWarning",
    "ControlEvaluation",
    "Controller",
    "MatchedDisturbance",
    "RewardFunction",
    "SensorModel",
    "UnmatchedDisturbance",
    "Wind",
    "has_capability",
    "warn_generic_path",
]


class Capability(enum.Enum):
    """Promises a part makes about its values, which the envs' fast paths rely on."""

    #: The value is a function of time alone: the same for every instance, no state,
    #: no random draws. The vector env tabulates a matched force with it.
    TIME_ONLY = "time-only"
    #: The value is constant within each cell of the part's own time grid (``period``
    #: seconds) and ``cells_of(t)`` gives the cell of each time. The envs then sample
    #: once per cell instead of once per substep.
    CELL_CONSTANT = "cell-constant"
    #: A wind that provides ``speed(t)`` (the ``(N,)`` held air speed [m/s]) and
    #: ``drag_gain`` (``k = 0.5 rho C_d A`` [kg/m]): the envs then evaluate the drag
    #: ``k (w - v_p) |w - v_p|`` on the payload's relative air speed at every RK4
    #: stage, instead of holding the force ``sample(t)``.
    AIR_SPEED = "air-speed"


def has_capability(part: Any, capability: Capability) -> bool:
    """Whether ``part`` declares ``capability`` in its ``capabilities``."""
    return capability in getattr(part, "capabilities", ())


class GenericPathWarning(UserWarning):
    """A part runs on the generic path because it declares no capability for a fast one."""


_WARNED: set[tuple[type, Capability]] = set()


def warn_generic_path(part: Any, capability: Capability, what: str) -> None:
    """Warn once per (type, capability) that ``part`` runs on the generic path."""
    key = (type(part), capability)
    if key in _WARNED:
        return
    _WARNED.add(key)
    warnings.warn(
        f"{type(part).__name__} does not declare Capability.{capability.name}: {what} "
        "takes the generic (slower) path. Declare the capability only if it holds.",
        GenericPathWarning,
        stacklevel=3,
    )


@runtime_checkable
class MatchedDisturbance(Protocol):
    """A force [N] in the cart-force channel, evaluated at the RK4 stage times."""

    def force(self, t): ...


@runtime_checkable
class UnmatchedDisturbance(Protocol):
    """Three accelerations added to ``x''``, ``th_h''``, ``th_p''``, held over a substep.

    ``reset`` gets one generator per instance (its own spawned stream) and a bool
    mask or index list of the instances that start an episode (``None``: all).
    ``sample(t)`` returns ``(N, 3)``. With :attr:`Capability.CELL_CONSTANT` it also
    provides ``cell_of(t: float) -> int`` and ``cells_of(t: array) -> int64 array``.
    """

    def reset(self, rngs: Sequence[np.random.Generator], indices=None) -> None: ...

    def sample(self, t) -> np.ndarray: ...


@runtime_checkable
class Wind(Protocol):
    """A horizontal payload force [N] per instance, held over a substep: ``sample(t)``
    returns ``(N,)``. ``reset`` as :class:`UnmatchedDisturbance`.

    With :attr:`Capability.AIR_SPEED` the envs read ``speed(t)`` and ``drag_gain``
    instead and apply the drag of the payload's air speed relative to its own
    motion, re-evaluated at every RK4 stage (so the wind also damps the swing);
    ``sample(t)`` is then the force on a payload at rest. A wind without the
    capability is the force ``sample(t)``, held over the substep.
    """

    def reset(self, rngs: Sequence[np.random.Generator], indices=None) -> None: ...

    def sample(self, t) -> np.ndarray: ...


@runtime_checkable
class SensorModel(Protocol):
    """What the controllers and the agent read: ``measure((N, 6)) -> (N, 6)`` after
    every substep; ``reset(rngs, state, indices)`` starts at the true state."""

    def reset(self, rngs: Sequence[np.random.Generator], state: np.ndarray, indices=None): ...

    def measure(self, state: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class RewardFunction(Protocol):
    """``reward(position_error, hook_angle, payload_angle, effort_fraction)`` for floats
    or ``(N,)`` arrays (the vector env passes arrays); ``effort_fraction = F / F_max``."""

    def __call__(self, position_error, hook_angle, payload_angle, effort_fraction): ...


@runtime_checkable
class ControlEvaluation(Protocol):
    """What one evaluation of a controller gives: ``(N,)`` arrays. ``xi`` and ``w`` are
    the sliding variable and the super-twisting integral (zero where a controller has
    none); the controller-loop envs observe them."""

    xi: np.ndarray
    w: np.ndarray
    force: np.ndarray


@runtime_checkable
class Controller(Protocol):
    """A batched controller the controller-loop envs run at every physics substep.

    * ``reset(state, reference, mask=None)``: start episodes (``(N, 6)`` measured
      states and references; ``mask`` selects instances).
    * ``evaluate(state, reference, reference_rate=None)``: the control now, without
      side effects; ``reference_rate`` is ``dX^d/dt`` or ``None`` (a step).
    * ``compute(...)``: the ``(N,)`` force [N] to hold over the next substep, then
      advance the internal state by ``dt``; ``evaluation=`` passes an
      :meth:`evaluate` of the same arguments made since ``generation`` last changed.
    * ``TUNABLES`` names the gains ``set_tunables(mask=None, **values)`` accepts; the
      current values are ``(N,)`` attributes of those names, their defaults fields
      of ``params``.
    * Per-instance internals for ``info["controller"]``: ``xi``, ``w``, ``u_eq``,
      ``u_sw`` and ``force``, ``(N,)`` arrays (zero where a law has no such signal).
    * ``generation`` changes whenever internal state or gains change; ``trig`` is
      ``physics.trig`` of the last computed state, or ``None``.
    * The controller is designed on the nominal model it was built with; the envs
      never hand it the true plant.
    """

    NAME: str
    TUNABLES: tuple[str, ...]
    dt: float
    num_envs: int
    generation: int
    params: Any
    xi: np.ndarray
    w: np.ndarray
    u_eq: np.ndarray
    u_sw: np.ndarray
    force: np.ndarray
    trig: Any

    def reset(self, state: np.ndarray, reference: np.ndarray, mask=None) -> None: ...

    def evaluate(self, state, reference, reference_rate=None) -> ControlEvaluation: ...

    def compute(self, state, reference, reference_rate=None, *, evaluation=None): ...

    def set_tunables(self, mask=None, **values) -> None: ...
