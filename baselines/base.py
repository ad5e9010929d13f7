"""Integral-sliding-mode machinery shared by ISMC, MSTC-ISM and NSSTC-ISM (Sect. 3).

All controllers are batched over ``N`` crane instances: states and references are
``(N, 6)`` arrays in the paper's order ``[x, x', th_h, th_h', th_p, th_p']``, every
internal signal is an ``(N,)`` array, and per-instance gains are ``(N,)`` arrays so
each instance of a vector env can be tuned separately.

One control step (called once per physics substep, with the state at its start):

1. ``e = X - X^d``; ``g(X)``, ``b(X)`` from the *nominal* model (``physics.control_affine``);
2. ``xi = Gamma (e - e(0)) - I`` with ``I`` the surface integral (eq. 11);
3. ``u_eq = -(Gamma B)^-1 Gamma G - F e`` (eq. 16);
4. ``u_sw = (Gamma B)^-1 v(xi, w, t)``, the law of the subclass, so that on the
   surface ``xi' = v + phi`` with ``phi`` the lumped uncertainty (eq. 17);
5. the force ``u_eq + u_sw`` is held over the substep, then ``I``, ``w`` and the
   clock advance by ``dt`` (explicit Euler, as a fixed-step Simulink loop does).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from crane_gym import physics, straight_line
from crane_gym.params import TABLE2, CraneParams, validate_positive

from .params import SurfaceParams

__all__ = ["Evaluation", "SlidingModeController"]


def _rows_dot(rows: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """``rows @ vector`` for ``(N, 6)`` rows, with the same bits for a row whatever ``N``
    (BLAS picks its kernel by ``N``; einsum does not), so a batch of N equals N batches of 1."""
    return np.einsum("ij,j->i", rows, vector)


def _surface_model(gamma):
    """``(Gamma B(X), Gamma f(X), *physics.trig(X))`` of the nominal model, with
    ``f = (v, g1, wh, g2, wp, g3)`` the drift of ``X' = f(X) + B(X) F`` (eq. 2),
    written over ``xp`` so that :class:`~crane_gym.straight_line.BatchedFunction` can
    trace it with ``Gamma`` baked in. The trigonometry is returned for the plant's
    integrator, which needs it at the same state."""
    G0, G1, G2, G3, G4, G5 = (float(g) for g in gamma)

    def model(xp, c, v, th, wh, tp, wp):
        tr = physics.trig(xp, th, tp)
        g1, g2, g3, b1, b2, b3 = physics.control_affine(xp, c, th, wh, tp, wp, tr)
        gamma_b = G1 * b1 + G3 * b2 + G5 * b3
        gamma_f = G0 * v + G1 * g1 + G2 * wh + G3 * g2 + G4 * wp + G5 * g3
        return (gamma_b, gamma_f, *tr)

    return model


class Evaluation(NamedTuple):
    """Everything one control evaluation produces; all fields are ``(N,)`` arrays."""

    xi: np.ndarray  # sliding variable
    w: np.ndarray  # super-twisting integral state used in this evaluation
    u_eq: np.ndarray  # equivalent control [N]
    u_sw: np.ndarray  # switching control [N]
    force: np.ndarray  # u_eq + u_sw [N]
    surface_rate: np.ndarray  # integrand of the surface integral
    w_rate: np.ndarray  # w'
    gamma_b: np.ndarray  # Gamma B(X) (after the singularity floor)
    singular: np.ndarray  # bool: |Gamma B(X)| was below the floor
    trig: physics.Trig  # physics.trig of the evaluated state


class SlidingModeController:
    """Base class: the integral sliding surface and equivalent control of eqs. (11)-(16).

    Subclasses set ``NAME``, ``PARAMS`` (their dataclass), ``TUNABLES`` (the
    per-instance gains) and implement :meth:`_switching`.

    Args:
        params: the controller's parameter dataclass (Table 3 preset by default).
        nominal_params: the crane model the controller believes in. It may differ
            from the plant's (model mismatch). Friction is not modelled: it is part
            of the matched uncertainty, as in the paper.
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
        self._setup_surface(params.surface)
        self._allocate(int(num_envs))

    # Construction -------------------------------------------------------
    def _setup_surface(self, surface: SurfaceParams) -> None:
        self.surface = surface
        self.coefs = physics.coefficients(self.nominal_params, friction=False)
        self.Gamma = np.array(surface.Gamma)
        self.F = np.array(surface.F)
        A_lin, B0 = physics.linearize(self.nominal_params)
        chain = np.zeros((6, 6))
        chain[0, 1] = chain[2, 3] = chain[4, 5] = 1.0
        self.A_lin = A_lin
        self.A = A_lin if surface.formulation == "linearized" else chain
        self.Gamma_A = self.Gamma @ self.A
        gamma_b0 = float(self.Gamma @ B0)
        if abs(gamma_b0) < surface.min_gamma_b:
            raise ValueError(
                f"Gamma B at rest is {gamma_b0:.3g}: |Gamma B| must be >= min_gamma_b "
                f"({surface.min_gamma_b}) for (Gamma B)^-1 to exist; choose another Gamma"
            )
        self.gamma_b0 = gamma_b0

    def _allocate(self, n: int) -> None:
        self.num_envs = n
        model = _surface_model(self.surface.Gamma)
        args = ("v", "th", "wh", "tp", "wp")
        key = ("surface", self.surface.Gamma)
        self._model = straight_line.BatchedFunction(model, args, self.coefs, n, key)
        self.e0 = np.zeros((n, 6))
        self.integral = np.zeros(n)
        self.w_state = np.zeros(n)
        self.clock = np.zeros(n)
        for name in ("xi", "w", "u_eq", "u_sw", "force"):
            setattr(self, name, np.zeros(n))
        self.singular = np.zeros(n, dtype=bool)
        self.trig = None  # physics.Trig of the last evaluated state
        for name in self.TUNABLES:
            self._set_gain(name, np.full(n, float(getattr(self.params, name))))
        self._gains_changed()

    @property
    def model(self) -> straight_line.BatchedFunction:
        """The nominal model ``(Gamma B(X), Gamma f(X), *physics.trig(X))`` of
        ``(v, th, wh, tp, wp)``."""
        return self._model

    # Episode state ------------------------------------------------------
    def reset(self, state, reference, mask=None) -> None:
        """Start episodes: ``e(0) = state - reference``; zero the surface integral,
        ``w`` and the clock. ``mask`` (bool ``(N,)``) selects instances; ``None`` means
        all (and re-allocates if ``N`` changed, restoring the default gains)."""
        state, reference = self._check_arrays(state, reference, allow_new_n=mask is None)
        sel = slice(None) if mask is None else self._check_mask(mask)
        e = state - reference
        self.e0[sel] = e[sel]
        for arr in (self.integral, self.w_state, self.clock, self.xi, self.w, self.u_sw):
            arr[sel] = 0.0
        self.singular[sel] = False
        self.u_eq[sel] = self.force[sel] = 0.0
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
        """Set per-instance gains (``(N,)`` arrays or scalars), e.g. ``theta=``, ``gamma=``.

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

        ``reference_rate`` is ``dX^d/dt`` (zero for the paper's step reference).
        """
        state, reference = self._check_arrays(state, reference)
        e = state - reference
        x, v, th, wh, tp, wp = state.T  # the six components (physics.state_components)
        gamma_b, gamma_f, *trig = self._model(v, th, wh, tp, wp)
        Gm = self.Gamma
        floor = self.surface.min_gamma_b
        singular = np.abs(gamma_b) < floor
        if singular.any():
            gamma_b = np.where(singular, np.where(gamma_b < 0.0, -floor, floor), gamma_b)
        # Gamma G: G is everything in e' that is neither A e nor B u.
        gamma_ae = _rows_dot(e, self.Gamma_A)
        gamma_g = gamma_f - gamma_ae
        if reference_rate is not None:
            gamma_g = gamma_g - _rows_dot(np.asarray(reference_rate, dtype=np.float64), Gm)
        fe = _rows_dot(e, self.F)
        u_eq = -gamma_g / gamma_b - fe
        xi = _rows_dot(e - self.e0, Gm) - self.integral
        v_sw, w_rate = self._switching(xi, self.w_state, self.clock)
        u_sw = v_sw / gamma_b
        surface_rate = gamma_ae - gamma_b * fe
        return Evaluation(
            xi,
            self.w_state.copy(),
            u_eq,
            u_sw,
            u_eq + u_sw,
            surface_rate,
            w_rate,
            gamma_b,
            singular,
            physics.Trig(*trig),
        )

    def compute(self, state, reference, reference_rate=None, *, evaluation=None) -> np.ndarray:
        """The force ``(N,)`` [N] to hold over the next substep; then advance by ``dt``.

        ``evaluation`` is :meth:`evaluate` of these same arguments, if the caller has
        it already (made since :attr:`generation` last changed).
        """
        ev = self.evaluate(state, reference, reference_rate) if evaluation is None else evaluation
        self.xi, self.w, self.u_eq, self.u_sw, self.force = ev.xi, ev.w, ev.u_eq, ev.u_sw, ev.force
        self.trig = ev.trig  # of the state just evaluated (the plant's integrator reuses it)
        self.singular |= ev.singular
        self.integral = self.integral + self.dt * ev.surface_rate
        self.w_state = self.w_state + self.dt * ev.w_rate
        self.clock = self.clock + self.dt
        self.generation += 1
        return ev.force

    def _switching(self, xi, w, t):
        """``(v, w')``: the sliding-variable law ``xi' = v`` and the integral's rate."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(formulation={self.surface.formulation!r}, "
            f"num_envs={self.num_envs}, dt={self.dt})"
        )
