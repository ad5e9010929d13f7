"""What every baseline controller shares: batched internals, masks, array checks,
per-instance gains and the generation counter.

All controllers are batched over ``N`` crane instances: states and references are
``(N, 6)`` arrays in the paper's order ``[x, x', th_h, th_h', th_p, th_p']``, every
internal signal is an ``(N,)`` array, and per-instance gains are ``(N,)`` arrays so
each instance of a vector env can be tuned separately.

The interface the envs drive (``crane_gym.wrappers.loop``, ``crane_gym.vector``):

* ``reset(state, reference, mask=None)`` starts episodes;
* ``evaluate(state, reference, reference_rate=None) -> Evaluation`` has no side
  effects; ``compute(..., evaluation=None) -> (N,) force`` returns the force to hold
  over the next substep and advances the internal state by ``dt``;
* ``set_tunables(mask=None, **gains)`` changes the gains named in ``TUNABLES``;
* ``generation`` changes whenever internal state or gains change (an evaluation
  made since is still valid); ``xi``, ``w``, ``u_eq``, ``u_sw``, ``force`` hold the
  last computed values and ``trig`` is ``physics.trig`` of the last evaluated state
  (``None`` if the controller does not compute it; the integrator then does).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from crane_gym import physics
from crane_gym.params import TABLE2, CraneParams, validate_positive

__all__ = ["BatchedController", "Evaluation", "rows_dot"]

#: The per-instance signals every controller exposes, as ``(N,)`` arrays.
INTERNALS = ("xi", "w", "u_eq", "u_sw", "force")


def rows_dot(rows: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """``rows @ vector`` for ``(N, k)`` rows, with the same bits for a row whatever ``N``
    (BLAS picks its kernel by ``N``; einsum does not), so a batch of N equals N batches of 1."""
    return np.einsum("ij,j->i", rows, vector)


class Evaluation(NamedTuple):
    """Everything one control evaluation produces; the arrays are ``(N,)``.

    Sliding-mode controllers fill every field. The classical ones (``lqr``, ``lqi``,
    ``pd``, ``zvd``) have no sliding variable or switching term: ``xi = 0``,
    ``u_sw = 0``, ``u_eq = force``; ``w`` is LQI's integral of the position error
    (0 for the others) and ``w_rate`` its rate; the sliding-mode-only fields stay
    ``None``.
    """

    xi: np.ndarray  # sliding variable
    w: np.ndarray  # integral state used in this evaluation (super-twisting w, LQI integral)
    u_eq: np.ndarray  # equivalent control [N]
    u_sw: np.ndarray  # switching control [N]
    force: np.ndarray  # u_eq + u_sw [N]
    trig: physics.Trig | None = None  # physics.trig of the evaluated state, if computed
    w_rate: np.ndarray | None = None  # w'
    surface_rate: np.ndarray | None = None  # integrand of the surface integral
    gamma_b: np.ndarray | None = None  # Gamma B(X) (after the singularity floor)
    singular: np.ndarray | None = None  # bool: |Gamma B(X)| was below the floor
    reaching: np.ndarray | None = None  # v of xi' = v + phi, reaching offset included


class BatchedController:
    """Base class of every baseline controller.

    Subclasses set ``NAME``, ``PARAMS`` (their frozen parameter dataclass) and
    ``TUNABLES`` (the per-instance gains, fields of ``PARAMS``), and implement
    :meth:`evaluate`; they extend the hooks :meth:`_design` (what is derived once
    from the parameters and the nominal model), :meth:`_allocate_state`,
    :meth:`_reset_state` and :meth:`_advance`.

    Args:
        params: the controller's parameter dataclass (its preset by default).
        nominal_params: the crane model the controller believes in and is designed
            on, once. It may differ from the plant's (model mismatch).
        dt: the control (= physics substep) period [s].
        num_envs: number of instances ``N``; a full :meth:`reset` with another ``N``
            re-allocates.
    """

    NAME = "base"
    PARAMS: type = object
    TUNABLES: tuple[str, ...] = ()

    def __init__(
        self,
        params=None,
        *,
        nominal_params: CraneParams = TABLE2,
        dt: float = 0.001,
        num_envs: int = 1,
    ):
        params = self.PARAMS() if params is None else params
        if not isinstance(params, self.PARAMS):
            raise ValueError(
                f"{type(self).__name__} needs {self.PARAMS.__name__} params, got {params!r}"
            )
        if not isinstance(nominal_params, CraneParams):
            raise ValueError(f"nominal_params must be a CraneParams, got {nominal_params!r}")
        validate_positive(type(self).__name__, "dt", dt)
        if int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.params = params
        self.nominal_params = nominal_params
        self.generation = 0  # bumped whenever the internal state or the gains change
        self.dt = float(dt)
        self._design()
        self._allocate(int(num_envs))

    # Hooks ----------------------------------------------------------------
    def _design(self) -> None:
        """Derive what the controller needs from ``params`` and ``nominal_params``."""

    def _allocate_state(self, n: int) -> None:
        """Allocate the subclass's per-instance state for ``n`` instances."""

    def _reset_state(self, state: np.ndarray, reference: np.ndarray, sel) -> None:
        """Start the episodes of the instances ``sel`` (a slice or a bool mask)."""

    def _advance(self, evaluation: Evaluation, reference, reference_rate) -> None:
        """Advance the internal state by ``dt`` after ``evaluation`` was applied."""

    # Allocation and episodes ------------------------------------------------
    def _allocate(self, n: int) -> None:
        self.num_envs = n
        for name in INTERNALS:
            setattr(self, name, np.zeros(n))
        self.trig = None
        self._allocate_state(n)
        for name in self.TUNABLES:
            self._set_gain(name, np.full(n, float(getattr(self.params, name))))
        self._gains_changed()

    def reset(self, state, reference, mask=None) -> None:
        """Start episodes from ``state`` towards ``reference``. ``mask`` (bool ``(N,)``)
        selects instances; ``None`` means all (and re-allocates if ``N`` changed,
        restoring the default gains)."""
        state, reference = self._check_arrays(state, reference, allow_new_n=mask is None)
        sel = slice(None) if mask is None else self._check_mask(mask)
        for name in INTERNALS:  # fresh arrays: callers may still hold the last ones
            values = getattr(self, name).copy()
            values[sel] = 0.0
            setattr(self, name, values)
        self._reset_state(state, reference, sel)
        self.generation += 1

    def _check_mask(self, mask) -> np.ndarray:
        m = np.asarray(mask, dtype=bool).reshape(-1)
        if m.shape != (self.num_envs,):
            raise ValueError(f"mask must have shape ({self.num_envs},), got {np.shape(mask)}")
        return m

    def _check_arrays(self, state, reference, allow_new_n=False):
        state = np.asarray(state, dtype=np.float64)
        reference = np.asarray(reference, dtype=np.float64)
        if state.ndim != 2 or state.shape[1] != 6:
            raise ValueError(f"state must have shape (N, 6), got {state.shape}")
        if reference.shape != state.shape:
            raise ValueError(f"reference must have shape {state.shape}, got {reference.shape}")
        if state.shape[0] != self.num_envs:
            if not allow_new_n:
                raise ValueError(f"expected N={self.num_envs} instances, got {state.shape[0]}")
            self._allocate(state.shape[0])
        return state, reference

    # Gains ----------------------------------------------------------------
    def set_tunables(self, mask=None, **values) -> None:
        """Set per-instance gains (``(N,)`` arrays or scalars) named in ``TUNABLES``.

        This is the only way to change them: the gain attributes are read-only arrays.
        """
        unknown = set(values) - set(self.TUNABLES)
        if unknown:
            raise ValueError(
                f"{type(self).__name__} has no tunable(s) {sorted(unknown)}; "
                f"allowed: {list(self.TUNABLES)}"
            )
        sel = slice(None) if mask is None else self._check_mask(mask)
        for name, value in values.items():
            arr = np.asarray(value, dtype=np.float64)
            self._validate_tunable(name, arr)
            gains = getattr(self, name).copy()
            gains[sel] = arr
            self._set_gain(name, gains)
        self._gains_changed()

    def _set_gain(self, name: str, gains: np.ndarray) -> None:
        # Read-only, so that gains change only here and derived values stay in step.
        gains.flags.writeable = False
        setattr(self, name, gains)

    def _gains_changed(self) -> None:
        """Hook: recompute what subclasses derive from their gains (call the base)."""
        self.generation += 1

    def _validate_tunable(self, name: str, values: np.ndarray) -> None:
        if not np.isfinite(values).all() or (values < 0.0).any():
            raise ValueError(f"{type(self).__name__}.{name} must be finite and >= 0")

    # The control law -------------------------------------------------------
    def evaluate(self, state, reference, reference_rate=None) -> Evaluation:
        """The control for ``(N, 6)`` states without advancing any internal state.

        ``reference_rate`` is ``dX^d/dt`` (``None``: the reference is at rest, as the
        paper's step)."""
        raise NotImplementedError

    def compute(self, state, reference, reference_rate=None, *, evaluation=None) -> np.ndarray:
        """The force ``(N,)`` [N] to hold over the next substep; then advance by ``dt``.

        ``evaluation`` is :meth:`evaluate` of these same arguments, if the caller has
        it already (made since :attr:`generation` last changed).
        """
        ev = self.evaluate(state, reference, reference_rate) if evaluation is None else evaluation
        self.xi, self.w, self.u_eq, self.u_sw, self.force = ev.xi, ev.w, ev.u_eq, ev.u_sw, ev.force
        self.trig = ev.trig  # of the state just evaluated (the plant's integrator reuses it)
        self._advance(ev, reference, reference_rate)
        self.generation += 1
        return ev.force

    def __repr__(self) -> str:
        return f"{type(self).__name__}(num_envs={self.num_envs}, dt={self.dt})"
