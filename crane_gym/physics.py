"""Equations of motion of the cart-hook-payload crane, written once for floats and batches.

Every function here takes the state as six components ``(x, v, th, wh, tp, wp)``
(paper ``X = [x1..x6]``). A component is either a Python float (the fast scalar
path, with ``xp=math``) or a NumPy array of shape ``(N,)`` (the batched path,
with ``xp=numpy``). The same source serves both, so the two paths cannot drift
apart; ``tests/test_physics.py`` pins them equal anyway.

Derivation (ERRATA item 1): with the cart at ``x``, the hook at
``(x + L1 sin th, -L1 cos th)`` and the payload a further ``(L2 sin tp, -L2 cos tp)``
away, the Euler-Lagrange equations are ``M(q) q'' + c(q, q') + G(q) = Q`` with

    M = [[M_chp,          M_hp L1 cos th,      m_p L2 cos tp],
         [M_hp L1 cos th, M_hp L1^2,           m_p L1 L2 cos(th-tp)],
         [m_p L2 cos tp,  m_p L1 L2 cos(th-tp), m_p L2^2]]
    c = [-M_hp L1 sin th wh^2 - m_p L2 sin tp wp^2,
          m_p L1 L2 sin(th-tp) wp^2,
         -m_p L1 L2 sin(th-tp) wh^2]
    G = [0, M_hp g L1 sin th, m_p g L2 sin tp]
    Q = [F_c - F_f + d_matched, 0, 0]

The paper's ``C_c(1,2)`` and ``G_c(2)`` print ``M_chp`` where this gives ``M_hp``.
Unmatched disturbances are added to the three accelerations (paper eq. 3).

Wind is a horizontal force ``F_w`` on the payload, entering as the generalised forces
``F_w (1, L1 cos th, L2 cos tp)``. It is given in one of two forms: a held force
(``payload_force``), or a held air speed ``w`` with a drag gain ``k = 0.5 rho C_d A``
(``air_speed``, ``drag_gain``), for which ``F_w = k (w - v_p) |w - v_p|`` is the drag
on the payload's relative air speed, ``v_p`` its horizontal velocity at the state
being evaluated (so at every RK4 stage): drag that damps the swing.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = [
    "Coefficients",
    "coefficients",
    "control_affine",
    "derivatives",
    "energy",
    "friction_force",
    "linearize",
    "mass_matrix_entries",
    "trig",
    "mechanical_power",
    "payload_velocity",
    "relative_drag",
    "rk4_step",
    "stack_components",
    "state_components",
]


class Coefficients(NamedTuple):
    """Constants of the EOM, derived once from :class:`~crane_gym.params.CraneParams`.

    Each field is a float, or an ``(N,)`` array for a batch of different plants.
    ``input_gain``/``input_damping`` turn the held input ``u`` into the cart force
    ``F_c = input_gain * u - input_damping * v``: ``(1, 0)`` when ``u`` is a force,
    eq. (9)'s ``(K_m/(R r_p), K_m K_E/(R r_p^2))`` when ``u`` is a voltage.
    """

    M_chp: float
    M_hp_L1: float  # M_hp L1
    mp_L2: float  # m_p L2
    M_hp_L1sq: float  # M_hp L1^2
    mp_L1_L2: float  # m_p L1 L2
    mp_L2sq: float  # m_p L2^2
    M_hp_g_L1: float  # M_hp g L1
    mp_g_L2: float  # m_p g L2
    alpha1: float
    alpha2: float
    alpha3: float
    beta1: float
    beta2: float
    beta3: float
    input_gain: float
    input_damping: float
    L1: float
    L2: float


def coefficients(params, *, friction: bool = True, voltage_input: bool = False) -> Coefficients:
    """Build :class:`Coefficients` from one ``CraneParams`` (or attribute arrays)."""
    p = params
    M_hp = p.m_h + p.m_p
    on = 1.0 if friction else 0.0
    if voltage_input:
        gain = p.K_m / (p.R * p.r_p)
        damping = p.K_m * p.K_E / (p.R * p.r_p**2)
    else:
        gain, damping = 1.0, 0.0
    return Coefficients(
        M_chp=p.m_c + M_hp,
        M_hp_L1=M_hp * p.L1,
        mp_L2=p.m_p * p.L2,
        M_hp_L1sq=M_hp * p.L1**2,
        mp_L1_L2=p.m_p * p.L1 * p.L2,
        mp_L2sq=p.m_p * p.L2**2,
        M_hp_g_L1=M_hp * p.g * p.L1,
        mp_g_L2=p.m_p * p.g * p.L2,
        alpha1=on * p.alpha1,
        alpha2=on * p.alpha2,
        alpha3=on * p.alpha3,
        beta1=p.beta1,
        beta2=p.beta2,
        beta3=p.beta3,
        input_gain=gain,
        input_damping=damping,
        L1=p.L1,
        L2=p.L2,
    )


def stack_coefficients(coefs: list[Coefficients]) -> Coefficients:
    """Stack per-instance coefficients into ``(N,)`` arrays for the batched path."""
    return Coefficients(*(np.array(col, dtype=np.float64) for col in zip(*coefs)))


def friction_force(xp, c: Coefficients, v):
    """Eq. (7): Stribeck + Coulomb + viscous friction. Odd in ``v``: it opposes motion."""
    return (
        c.alpha1 * (xp.tanh(c.beta1 * v) - xp.tanh(c.beta2 * v))
        + c.alpha2 * xp.tanh(c.beta3 * v)
        + c.alpha3 * v
    )


class Trig(NamedTuple):
    """Sines and cosines of the rope angles and of their difference."""

    sh: float
    ch: float
    sp: float
    cp: float
    s_hp: float  # sin(th - tp)
    c_hp: float  # cos(th - tp)


def trig(xp, th, tp) -> Trig:
    """Four transcendental calls, not six: the difference angle by its addition
    formulas (they cost most of a batched step, and agree to a few ulp)."""
    sh, ch, sp, cp = xp.sin(th), xp.cos(th), xp.sin(tp), xp.cos(tp)
    return Trig(sh, ch, sp, cp, sh * cp - ch * sp, ch * cp + sh * sp)


def mass_matrix_entries(xp, c: Coefficients, th, tp, tr: Trig | None = None):
    """Upper triangle ``(a, b, cc, d, e, f)`` of the symmetric mass matrix ``M(q)``."""
    tr = trig(xp, th, tp) if tr is None else tr
    return (
        c.M_chp + 0.0 * th,
        c.M_hp_L1 * tr.ch,
        c.mp_L2 * tr.cp,
        c.M_hp_L1sq + 0.0 * th,
        c.mp_L1_L2 * tr.c_hp,
        c.mp_L2sq + 0.0 * th,
    )


def _minus_bias(c: Coefficients, tr: Trig, wh, wp):
    """``-(c(q, q') + G(q))``, the Coriolis/centrifugal and gravity terms moved to the
    right-hand side (negated here, where the signs fold into the constants)."""
    sh, sp, shp = tr.sh, tr.sp, tr.s_hp
    wh2, wp2 = wh * wh, wp * wp
    return (
        c.M_hp_L1 * sh * wh2 + c.mp_L2 * sp * wp2,
        -c.mp_L1_L2 * shp * wp2 - c.M_hp_g_L1 * sh,
        c.mp_L1_L2 * shp * wh2 - c.mp_g_L2 * sp,
    )


def _solve_sym3(a, b, cc, d, e, f, r1, r2, r3):
    """Solve the symmetric 3x3 system by its adjugate (no pivoting: M is SPD)."""
    A11 = d * f - e * e
    A12 = cc * e - b * f
    A13 = b * e - d * cc
    A22 = a * f - cc * cc
    A23 = b * cc - a * e
    A33 = a * d - b * b
    inv_det = 1.0 / (a * A11 + b * A12 + cc * A13)
    return (
        (A11 * r1 + A12 * r2 + A13 * r3) * inv_det,
        (A12 * r1 + A22 * r2 + A23 * r3) * inv_det,
        (A13 * r1 + A23 * r2 + A33 * r3) * inv_det,
    )


def control_affine(xp, c: Coefficients, th, wh, tp, wp, tr: Trig | None = None):
    """Paper eq. (2): accelerations ``q'' = g(X) + b(X) F`` for a net cart force ``F``.

    Returns ``(g1, g2, g3, b1, b2, b3)``; each is a float or an ``(N,)`` array.
    ``tr`` is ``trig(xp, th, tp)`` if the caller has it.
    """
    tr = trig(xp, th, tp) if tr is None else tr
    m = mass_matrix_entries(xp, c, th, tp, tr)
    r1, r2, r3 = _minus_bias(c, tr, wh, wp)
    g1, g2, g3 = _solve_sym3(*m, r1, r2, r3)
    zero = 0.0 * th
    b1, b2, b3 = _solve_sym3(*m, 1.0 + zero, zero, zero)
    return g1, g2, g3, b1, b2, b3


def payload_velocity(xp, c: Coefficients, state, tr: Trig | None = None):
    """Horizontal velocity of the payload, ``x' + L1 cos th th' + L2 cos tp tp'``."""
    x, v, th, wh, tp, wp = state
    ch, cp = (xp.cos(th), xp.cos(tp)) if tr is None else (tr.ch, tr.cp)
    return v + c.L1 * ch * wh + c.L2 * cp * wp


def relative_drag(xp, c: Coefficients, state, air_speed, drag_gain, tr: Trig | None = None):
    """Drag on the payload [N] in a horizontal wind of speed ``air_speed``:
    ``k (w - v_p) |w - v_p|`` with ``k = drag_gain`` and ``v_p`` the payload's
    horizontal velocity (:func:`payload_velocity`). Its power ``F v_p`` is never
    positive in still air."""
    relative = air_speed - payload_velocity(xp, c, state, tr)
    return drag_gain * relative * abs(relative)  # builtin abs: floats, arrays, traced values


def _only_air_speed(payload_force) -> None:
    if payload_force is not None:
        raise ValueError("give the wind as payload_force or as air_speed, not both")


def derivatives(
    xp,
    c: Coefficients,
    state,
    u,
    d_matched,
    d_unmatched,
    payload_force=None,
    tr=None,
    air_speed=None,
    drag_gain=None,
):
    """Time derivative of the six state components.

    ``u`` is the held input (force or voltage, see :class:`Coefficients`),
    ``d_matched`` the matched disturbance force [N], ``d_unmatched`` the three
    unmatched accelerations ``(D1, D2, D3)``. The wind is either ``payload_force``,
    a horizontal force on the payload [N], or ``air_speed`` [m/s] with ``drag_gain``
    [kg/m], whose :func:`relative_drag` at this state is that force (see the module
    docs); at most one of the two forms is given. ``tr`` is ``trig(xp, th, tp)`` of
    this state, if the caller has it.
    """
    x, v, th, wh, tp, wp = state
    force = c.input_gain * u - c.input_damping * v - friction_force(xp, c, v) + d_matched
    tr = trig(xp, th, tp) if tr is None else tr
    m = mass_matrix_entries(xp, c, th, tp, tr)
    r1, q2, q3 = _minus_bias(c, tr, wh, wp)
    q1 = force + r1
    if air_speed is not None:
        _only_air_speed(payload_force)
        payload_force = relative_drag(xp, c, state, air_speed, drag_gain, tr)
    if payload_force is not None:  # None skips the wind terms on the hot path
        q1 = q1 + payload_force
        q2 = q2 + payload_force * c.L1 * tr.ch
        q3 = q3 + payload_force * c.L2 * tr.cp
    a1, a2, a3 = _solve_sym3(*m, q1, q2, q3)
    D1, D2, D3 = d_unmatched
    return (v, a1 + D1, wh, a2 + D2, wp, a3 + D3)


def rk4_step(
    xp,
    c: Coefficients,
    state,
    u,
    dt,
    t,
    matched,
    d_unmatched,
    payload_force=None,
    air_speed=None,
    drag_gain=None,
):
    """One classical RK4 step of length ``dt`` with ``u``, ``d_unmatched`` and the
    wind (``payload_force``, or ``air_speed`` with ``drag_gain``, see
    :func:`derivatives`) held.

    ``matched`` is a callable of time, evaluated at the RK4 stage times since it is
    a smooth function of ``t`` (``None`` means no matched disturbance). A held air
    speed gives the drag of each stage's own state.
    """
    wind = (payload_force,) if air_speed is None else (payload_force, None, air_speed, drag_gain)
    half = 0.5 * dt
    if matched is None:
        d0 = dh = d1 = 0.0
    else:
        d0, dh, d1 = matched(t), matched(t + half), matched(t + dt)
    k1 = derivatives(xp, c, state, u, d0, d_unmatched, *wind)
    s2 = tuple(s + half * k for s, k in zip(state, k1))
    k2 = derivatives(xp, c, s2, u, dh, d_unmatched, *wind)
    s3 = tuple(s + half * k for s, k in zip(state, k2))
    k3 = derivatives(xp, c, s3, u, dh, d_unmatched, *wind)
    s4 = tuple(s + dt * k for s, k in zip(state, k3))
    k4 = derivatives(xp, c, s4, u, d1, d_unmatched, *wind)
    sixth = dt / 6.0
    return tuple(
        s + sixth * (q1 + 2.0 * q2 + 2.0 * q3 + q4)
        for s, q1, q2, q3, q4 in zip(state, k1, k2, k3, k4)
    )


def energy(xp, c: Coefficients, state):
    """Total mechanical energy ``T + V`` with ``V = 0`` at rest (both ropes vertical)."""
    x, v, th, wh, tp, wp = state
    a, b, cc, d, e, f = mass_matrix_entries(xp, c, th, tp)
    kinetic = 0.5 * (
        a * v * v + d * wh * wh + f * wp * wp + 2.0 * (b * v * wh + cc * v * wp + e * wh * wp)
    )
    potential = c.M_hp_g_L1 * (1.0 - xp.cos(th)) + c.mp_g_L2 * (1.0 - xp.cos(tp))
    return kinetic + potential


def mechanical_power(
    xp,
    c: Coefficients,
    state,
    u,
    d_matched,
    d_unmatched,
    payload_force=None,
    air_speed=None,
    drag_gain=None,
):
    """Power of all non-conservative inputs: ``dE/dt`` along the true motion.

    The cart force (actuator minus friction plus matched disturbance) does work at
    ``v``; unmatched accelerations ``D`` act as generalised forces ``M D``; the wind
    force on the payload (held, or the drag of a held air speed, as
    :func:`derivatives`) does work at the payload's horizontal speed.
    """
    x, v, th, wh, tp, wp = state
    force = c.input_gain * u - c.input_damping * v - friction_force(xp, c, v) + d_matched
    a, b, cc, d, e, f = mass_matrix_entries(xp, c, th, tp)
    D1, D2, D3 = d_unmatched
    gen1 = a * D1 + b * D2 + cc * D3
    gen2 = b * D1 + d * D2 + e * D3
    gen3 = cc * D1 + e * D2 + f * D3
    power = force * v + gen1 * v + gen2 * wh + gen3 * wp
    if air_speed is not None:
        _only_air_speed(payload_force)
        payload_force = relative_drag(xp, c, state, air_speed, drag_gain)
    if payload_force is not None:
        power = power + payload_force * payload_velocity(xp, c, state)
    return power


def state_components(state: np.ndarray):
    """View an ``(N, 6)`` state array as six ``(N,)`` component arrays."""
    return tuple(state[:, i] for i in range(6))


def stack_components(components) -> np.ndarray:
    """Inverse of :func:`state_components`."""
    return np.stack(components, axis=1)


def linearize(params, *, friction: bool = False, voltage_input: bool = False, eps: float = 1e-6):
    """Jacobians ``(A, B)`` of the nominal drift at rest: ``dX/dt ~ A X + B u``.

    Central differences on :func:`derivatives` (exact to O(eps^2) for this smooth
    model); no matched or unmatched disturbance.
    """
    c = coefficients(params, friction=friction, voltage_input=voltage_input)
    zero3 = (0.0, 0.0, 0.0)

    def f(xvec, u):
        return np.array(derivatives(math, c, tuple(float(s) for s in xvec), u, 0.0, zero3))

    A = np.zeros((6, 6))
    for j in range(6):
        dx = np.zeros(6)
        dx[j] = eps
        A[:, j] = (f(dx, 0.0) - f(-dx, 0.0)) / (2 * eps)
    B = (f(np.zeros(6), eps) - f(np.zeros(6), -eps)) / (2 * eps)
    return A, B
