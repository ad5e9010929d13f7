"""Integral-sliding-mode machinery shared by ISMC, MSTC-ISM and NSSTC-ISM (Sect. 3).

One control step (called once per physics substep, with the state at its start):

1. ``e = X - X^d``; ``g(X)``, ``b(X)`` from the *nominal* model (``physics.control_affine``);
2. ``xi = Gamma (e - e(0)) - I`` with ``I`` the surface integral (eq. 11);
3. ``u_eq = -(Gamma B)^-1 Gamma G - F e`` (eq. 16);
4. ``u_sw = (Gamma B)^-1 v(xi, w, t)``, the law of the subclass, so that on the
   surface ``xi' = v + phi`` with ``phi`` the lumped uncertainty (eq. 17);
5. the force ``u_eq + u_sw`` is held over the substep, then ``I``, ``w`` and the
   clock advance by ``dt`` (explicit Euler, as a fixed-step Simulink loop does).

Why ``F`` (and not ``Gamma`` or the switching gains) sets the motion: the integral
surface starts at ``xi = 0`` and the switching law keeps it there, so
``Gamma e' = Gamma (A - B F) e``; with ``u_eq`` cancelling the nominal remainder
``G``, the error then obeys ``e' ~ (A_lin - B0 F) e`` near the target. ``Gamma``
only chooses which combination of the uncertainty the switching term rejects, and
the lambdas how hard. Table 3's ``F`` leaves slow, lightly damped poles;
``surface="designed"`` (:func:`baselines.design.designed_surface`) replaces it by an
LQR gain on ``(A_lin, B0)``, and the tunable ``surface_blend`` sigma in ``[0, 1]``
schedules between the two per instance: ``F(sigma) = (1 - sigma) F + sigma F_designed``
(``A_lin - B0 F(sigma)`` is Hurwitz over the whole range on Table 2,
``tests/test_lever.py``). With ``SurfaceParams.blend_force_limit`` the blend applied
at a step is the largest value in ``[0, sigma]`` that keeps the force within the larger
of the episode's peak command so far (``peak_command``) and the force at ``sigma = 0``;
the force is linear in sigma, so the value is in closed form.

What the controller-loop envs read or set besides the protocol:

* ``reaching``: the last computed ``v`` (the reaching-law value, so that on the
  surface ``xi' = v + phi``); ``(xi_end - xi_start)/T - mean(v)`` over a step is
  then the lumped uncertainty ``phi`` the integral surface sees;
* ``set_reaching_offset(r, mask=None)``: an ``(N,)`` offset added to ``v``, so
  ``u_sw = (Gamma B)^-1 (v + r)`` (zeroed at every reset).
"""

from __future__ import annotations

import numpy as np

from crane_gym import physics, straight_line

from .base import BatchedController, Evaluation, rows_dot
from .design import designed_surface
from .params import validate_blend

__all__ = ["SlidingModeController"]


class SurfaceModel:
    """``(Gamma B(X), Gamma f(X), *physics.trig(X))`` of the nominal model, with
    ``f = (v, g1, wh, g2, wp, g3)`` the drift of ``X' = f(X) + B(X) F`` (eq. 2),
    written over ``xp`` so that :class:`~crane_gym.straight_line.BatchedFunction` can
    trace it with ``Gamma`` baked in. The trigonometry is returned for the plant's
    integrator, which needs it at the same state. (A class, not a closure, so that
    controllers and the envs holding them pickle.)"""

    def __init__(self, gamma):
        self.gamma = tuple(float(g) for g in gamma)

    def __call__(self, xp, c, v, th, wh, tp, wp):
        G0, G1, G2, G3, G4, G5 = self.gamma
        tr = physics.trig(xp, th, tp)
        g1, g2, g3, b1, b2, b3 = physics.control_affine(xp, c, th, wh, tp, wp, tr)
        gamma_b = G1 * b1 + G3 * b2 + G5 * b3
        gamma_f = G0 * v + G1 * g1 + G2 * wh + G3 * g2 + G4 * wp + G5 * g3
        return (gamma_b, gamma_f, *tr)


class SlidingModeController(BatchedController):
    """Base class: the integral sliding surface and equivalent control of eqs. (11)-(16).

    Subclasses set ``NAME``, ``PARAMS`` (their dataclass), ``TUNABLES`` (the
    per-instance gains) and implement :meth:`_switching`. Arguments as
    :class:`~baselines.base.BatchedController`; friction is not in the nominal model: it
    is part of the matched uncertainty, as in the paper.
    """

    # Construction -------------------------------------------------------
    def _design(self) -> None:
        surface = self.params.surface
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

    def _allocate_state(self, n: int) -> None:
        model = SurfaceModel(self.surface.Gamma)
        args = ("v", "th", "wh", "tp", "wp")
        key = ("surface", self.surface.Gamma)
        self._model = straight_line.BatchedFunction(model, args, self.coefs, n, key)
        self.e0 = np.zeros((n, 6))
        self.integral = np.zeros(n)
        self.w_state = np.zeros(n)
        self.clock = np.zeros(n)
        self.singular = np.zeros(n, dtype=bool)
        self.reaching = np.zeros(n)
        self.reaching_offset = np.zeros(n)
        self._offset_active = False
        self._F_designed = None  # designed on first use of surface_blend
        # The episode's largest |force|, kept only under the blend limit (else zeros).
        self.peak_command = np.zeros(n)

    @property
    def model(self) -> straight_line.BatchedFunction:
        """The nominal model ``(Gamma B(X), Gamma f(X), *physics.trig(X))`` of
        ``(v, th, wh, tp, wp)``."""
        return self._model

    # Episode state ------------------------------------------------------
    def _reset_state(self, state, reference, sel) -> None:
        """``e(0) = state - reference``; zero the surface integral, ``w`` and the clock."""
        self.e0[sel] = (state - reference)[sel]
        for arr in (self.integral, self.w_state, self.clock, self.peak_command):
            arr[sel] = 0.0
        self.singular[sel] = False
        self.reaching = self.reaching.copy()  # fresh: callers may still hold the last one
        self.reaching[sel] = 0.0
        offset = self.reaching_offset.copy()
        offset[sel] = 0.0
        self._store_offset(offset)

    # Gains and the reaching offset ----------------------------------------------
    def _validate_tunable(self, name, values):
        if name == "surface_blend":
            validate_blend(f"{type(self).__name__}.surface_blend", values)
        else:
            super()._validate_tunable(name, values)

    def _gains_changed(self) -> None:
        super()._gains_changed()
        blend = self.surface_blend
        self._blended = bool(blend.any())
        if self._blended and self._F_designed is None:
            surface = designed_surface(self.nominal_params, surface=self.surface)
            self._F_designed = np.array(surface.F)

    @property
    def state_feedback(self) -> np.ndarray:
        """``(N, 6)``: each instance's ``F(sigma) = (1 - sigma) F + sigma F_designed``."""
        rows = np.broadcast_to(self.F, (self.num_envs, 6))
        if not self._blended:
            return rows.copy()
        sigma = self.surface_blend[:, None]
        return (1.0 - sigma) * rows + sigma * self._F_designed

    def set_reaching_offset(self, values, mask=None) -> None:
        """Add ``values`` (``(N,)`` or a scalar, finite) to the reaching law ``v`` of the
        instances in ``mask`` (all if ``None``) until changed or reset."""
        arr = np.asarray(values, dtype=np.float64)
        if not np.isfinite(arr).all():
            raise ValueError(f"{type(self).__name__}: the reaching offset must be finite")
        offset = self.reaching_offset.copy()
        offset[slice(None) if mask is None else self._check_mask(mask)] = arr
        self._store_offset(offset)
        self.generation += 1

    def _store_offset(self, offset: np.ndarray) -> None:
        self.reaching_offset = offset
        self._offset_active = bool(offset.any())

    def compute(self, state, reference, reference_rate=None, *, evaluation=None) -> np.ndarray:
        ev = self.evaluate(state, reference, reference_rate) if evaluation is None else evaluation
        self.reaching = ev.reaching
        return super().compute(state, reference, reference_rate, evaluation=ev)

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
        gamma_ae = rows_dot(e, self.Gamma_A)
        gamma_g = gamma_f - gamma_ae
        if reference_rate is not None:
            gamma_g = gamma_g - rows_dot(np.asarray(reference_rate, dtype=np.float64), Gm)
        xi = rows_dot(e - self.e0, Gm) - self.integral
        v_sw, w_rate = self._switching(xi, self.w_state, self.clock)
        if self._offset_active:
            v_sw = v_sw + self.reaching_offset
        u_sw = v_sw / gamma_b
        u_model = -gamma_g / gamma_b  # u_eq without the state feedback
        fe = rows_dot(e, self.F)
        if self._blended:  # F(sigma) e, exactly F e where sigma = 0
            designed = rows_dot(e, self._F_designed)
            sigma = self.surface_blend
            if self.surface.blend_force_limit:
                sigma = self._limited_blend(sigma, u_sw + u_model - fe, designed - fe)
            fe = (1.0 - sigma) * fe + sigma * designed
        u_eq = u_model - fe
        return Evaluation(
            xi,
            self.w_state.copy(),
            u_eq,
            u_sw,
            u_eq + u_sw,
            trig=physics.Trig(*trig),
            w_rate=w_rate,
            surface_rate=gamma_ae - gamma_b * fe,
            gamma_b=gamma_b,
            singular=singular,
            reaching=v_sw,
        )

    def _limited_blend(self, sigma, unblended, slope) -> np.ndarray:
        """The largest blend in ``[0, sigma]`` at which the force ``unblended - blend *
        slope`` stays within the larger of the episode's peak command and
        ``|unblended|`` (``SurfaceParams.blend_force_limit``)."""
        bound = np.maximum(self.peak_command, np.abs(unblended))
        size = np.abs(slope)
        room = bound + np.sign(slope) * unblended  # >= 0: the zero blend keeps the bound
        with np.errstate(divide="ignore", invalid="ignore"):
            reach = np.where(size > 0.0, room / size, np.inf)
        return np.minimum(sigma, reach)

    def _advance(self, evaluation: Evaluation, reference, reference_rate) -> None:
        if self.surface.blend_force_limit:
            self.peak_command = np.maximum(self.peak_command, np.abs(evaluation.force))
        self.singular |= evaluation.singular
        self.integral = self.integral + self.dt * evaluation.surface_rate
        self.w_state = self.w_state + self.dt * evaluation.w_rate
        self.clock = self.clock + self.dt

    def _switching(self, xi, w, t):
        """``(v, w')``: the sliding-variable law ``xi' = v`` and the integral's rate."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(formulation={self.surface.formulation!r}, "
            f"num_envs={self.num_envs}, dt={self.dt})"
        )
