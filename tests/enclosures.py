"""Validated arithmetic for the property tests: interval Taylor series over arrays.

A :class:`Series` holds, for each of ``N`` independent cases, the first ``K + 1`` Taylor
coefficients of a quantity, each coefficient as an interval ``[lo, hi]`` that contains
its exact (real-number) value. Every operation rounds its result outwards, so an
enclosure stays an enclosure however many operations follow. :data:`INTERVAL_MATH` is
the ``xp`` namespace that runs :mod:`crane_gym.physics`, which is written generically
over ``xp`` and plain operators, on such series:

* order 0 (``K = 0``) with point inputs: an interval that contains both the exact
  value of a float computation and the value the same operations give in floating
  point (each float operation errs by at most one rounding, inside the outward margin);
* order ``K`` with the step ``dt`` as the variable (base coefficient the interval
  ``[0, h]``): coefficient ``j`` then encloses ``f^(j)(xi) / j!`` for every ``xi`` in
  ``[0, h]``, the Lagrange remainder of Taylor's theorem.

Rounding model: IEEE double arithmetic rounds to nearest (relative error <= 2^-53, or an
absolute 2^-1075 below the normal range); each result here is widened by
``4 * 2^-52`` relative plus the smallest subnormal, which covers that error and the
rounding of the widening itself. ``sin``, ``cos`` and ``tanh`` (NumPy's and ``math``'s)
are assumed within 4 ulp of the exact value and widened by 8 ulp; glibc's manual lists
at most 2 ulp for them on x86-64, and ``tests/test_enclosures.py`` checks the
enclosures against 40-digit evaluations.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["INTERVAL_MATH", "Series", "hull", "point", "width"]

_EPS = 2.0**-52
_TINY = 5e-324
_ARITH_MARGIN = 4.0 * _EPS
_TRANSCENDENTAL_MARGIN = 8.0 * _EPS
_ANGLE_SLACK = 1e-9  # a range is taken to reach an extremum of sin/cos this close to it


def _down(x, margin=_ARITH_MARGIN):
    return x - (np.abs(x) * margin + _TINY)


def _up(x, margin=_ARITH_MARGIN):
    return x + (np.abs(x) * margin + _TINY)


def _mul(alo, ahi, blo, bhi):
    """Interval product, rounded outwards (elementwise on arrays)."""
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    low = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
    high = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
    return _down(low), _up(high)


def _sum(lo_terms, hi_terms):
    """Interval sum along axis 0: a float sum of ``m`` terms errs by at most
    ``(m - 1) 2^-53 sum |x_i|`` (+ underflow), inside the margin added here."""
    m = lo_terms.shape[0]
    if m == 1:
        return lo_terms[0], hi_terms[0]
    margin = 2.0 * m * _EPS
    lo, hi = lo_terms.sum(axis=0), hi_terms.sum(axis=0)
    lo = lo - (np.abs(lo_terms).sum(axis=0) * margin + m * _TINY)
    hi = hi + (np.abs(hi_terms).sum(axis=0) * margin + m * _TINY)
    return _down(lo), _up(hi)


def _dot(alo, ahi, blo, bhi):
    """``sum_j [a_j] [b_j]`` over axis 0."""
    return _sum(*_mul(alo, ahi, blo, bhi))


def _recip(lo, hi):
    if not (np.all(lo > 0.0) or np.all(hi < 0.0)):
        raise ZeroDivisionError("interval divisor contains 0")
    return _down(1.0 / hi), _up(1.0 / lo)


def _reaches(lo, hi, phase):
    """Whether ``[lo, hi]`` contains ``phase + 2 pi n`` for some integer ``n`` (generous)."""
    n = np.floor((hi - phase) / (2.0 * math.pi) + _ANGLE_SLACK)
    return phase + 2.0 * math.pi * n >= lo - _ANGLE_SLACK


def _sin_cos_range(lo, hi, fn, top, bottom):
    """Range of ``fn`` (sin or cos) over ``[lo, hi]``: its ends, and +-1 where the
    interval reaches a maximum (at ``top``) or minimum (at ``bottom``) phase."""
    a, b = fn(lo), fn(hi)
    low = _down(np.minimum(a, b), _TRANSCENDENTAL_MARGIN)
    high = _up(np.maximum(a, b), _TRANSCENDENTAL_MARGIN)
    whole_turn = hi - lo >= 2.0 * math.pi
    high = np.where(whole_turn | _reaches(lo, hi, top), 1.0, np.minimum(high, 1.0))
    low = np.where(whole_turn | _reaches(lo, hi, bottom), -1.0, np.maximum(low, -1.0))
    return low, high


class Series:
    """Interval Taylor coefficients ``lo[j], hi[j]`` (shape ``(K + 1, N)``)."""

    def __init__(self, lo, hi):
        self.lo, self.hi = lo, hi
        self._sin_cos = None

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        """``np.sin(series)`` and NumPy-scalar arithmetic (``np.float64(2) * series``)."""
        if method != "__call__" or kwargs:
            return NotImplemented
        if ufunc in _UNARY:
            return _UNARY[ufunc](inputs[0])
        if ufunc in _BINARY and len(inputs) == 2:
            a, b = inputs
            return _BINARY[ufunc](a, b)
        return NotImplemented

    @property
    def order(self) -> int:
        return self.lo.shape[0] - 1

    # Construction -----------------------------------------------------------------
    def _like(self, value) -> Series:
        """``value`` (a float or an ``(N,)`` array) as a constant series of this order."""
        if isinstance(value, Series):
            return value
        lo = np.zeros_like(self.lo)
        lo[0] = value
        return Series(lo, lo.copy())

    @staticmethod
    def _is_constant(value) -> bool:
        return isinstance(value, (int, float, np.ndarray, np.floating))

    # Arithmetic -------------------------------------------------------------------
    def __add__(self, other):
        if not (isinstance(other, Series) or self._is_constant(other)):
            return NotImplemented
        o = self._like(other)
        return Series(_down(self.lo + o.lo), _up(self.hi + o.hi))

    __radd__ = __add__

    def __neg__(self):
        return Series(-self.hi, -self.lo)

    def __sub__(self, other):
        if not (isinstance(other, Series) or self._is_constant(other)):
            return NotImplemented
        o = self._like(other)
        return Series(_down(self.lo - o.hi), _up(self.hi - o.lo))

    def __rsub__(self, other):
        return (-self).__add__(other)

    def __mul__(self, other):
        if self._is_constant(other):  # scale every coefficient
            return Series(*_mul(self.lo, self.hi, other, other))
        if not isinstance(other, Series):
            return NotImplemented
        lo, hi = np.empty_like(self.lo), np.empty_like(self.hi)
        for k in range(self.order + 1):  # c_k = sum_j a_j b_{k-j}
            lo[k], hi[k] = _dot(
                self.lo[: k + 1], self.hi[: k + 1], other.lo[k::-1], other.hi[k::-1]
            )
        return Series(lo, hi)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if self._is_constant(other):
            other = self._like(other)
        if not isinstance(other, Series):
            return NotImplemented
        inv = _recip(other.lo[0], other.hi[0])
        lo, hi = np.empty_like(self.lo), np.empty_like(self.hi)
        for k in range(self.order + 1):  # q_k = (a_k - sum_{j>=1} b_j q_{k-j}) / b_0
            nlo, nhi = self.lo[k], self.hi[k]
            if k:
                slo, shi = _dot(other.lo[1 : k + 1], other.hi[1 : k + 1], lo[k - 1 :: -1][:k],
                                hi[k - 1 :: -1][:k])  # fmt: skip
                nlo, nhi = _down(nlo - shi), _up(nhi - slo)
            lo[k], hi[k] = _mul(nlo, nhi, *inv)
        return Series(lo, hi)

    def __rtruediv__(self, other):
        if not self._is_constant(other):
            return NotImplemented
        return self._like(other) / self

    # Elementary functions ---------------------------------------------------------
    def _derivative_weighted(self):
        """Coefficients ``j u_j`` (``j = 1..K``) of ``u' ``, times the variable."""
        j = np.arange(1, self.order + 1, dtype=float)[:, None]
        return _mul(self.lo[1:], self.hi[1:], j, j)

    def _chain(self, f0, g_of):
        """Series of ``f(u)`` with ``f(u)' = g u'``: ``f_k = (1/k) sum_j j u_j g_{k-j}``,
        ``g_of(flo, fhi, k)`` giving the coefficient ``g_k`` from ``f_0..f_k``."""
        du_lo, du_hi = self._derivative_weighted()
        flo, fhi = np.empty_like(self.lo), np.empty_like(self.hi)
        glo, ghi = np.empty_like(self.lo), np.empty_like(self.hi)
        flo[0], fhi[0] = f0
        glo[0], ghi[0] = g_of(flo, fhi, 0)
        for k in range(1, self.order + 1):
            slo, shi = _dot(du_lo[:k], du_hi[:k], glo[k - 1 :: -1][:k], ghi[k - 1 :: -1][:k])
            flo[k], fhi[k] = _div_int(slo, shi, k)
            glo[k], ghi[k] = g_of(flo, fhi, k)
        return Series(flo, fhi)

    def sin_cos(self):
        """``(sin u, cos u)``: ``sin' = cos u'``, ``cos' = -sin u'``, built together
        (and kept: physics asks for both of each angle)."""
        if self._sin_cos is not None:
            return self._sin_cos
        base = (self.lo[0], self.hi[0])
        s0 = _sin_cos_range(*base, np.sin, math.pi / 2, -math.pi / 2)
        c0 = _sin_cos_range(*base, np.cos, 0.0, math.pi)
        du_lo, du_hi = self._derivative_weighted()
        s = Series(np.empty_like(self.lo), np.empty_like(self.hi))
        c = Series(np.empty_like(self.lo), np.empty_like(self.hi))
        (s.lo[0], s.hi[0]), (c.lo[0], c.hi[0]) = s0, c0
        for k in range(1, self.order + 1):
            rev = slice(k - 1, None, -1)
            slo, shi = _dot(du_lo[:k], du_hi[:k], c.lo[rev][:k], c.hi[rev][:k])
            clo, chi = _dot(du_lo[:k], du_hi[:k], s.lo[rev][:k], s.hi[rev][:k])
            s.lo[k], s.hi[k] = _div_int(slo, shi, k)
            c.lo[k], c.hi[k] = _div_int(-chi, -clo, k)
        self._sin_cos = (s, c)
        return s, c

    def tanh(self):
        """``tanh u``: ``tanh' = (1 - tanh^2) u'``."""
        a, b = np.tanh(self.lo[0]), np.tanh(self.hi[0])
        t0 = (
            np.maximum(_down(a, _TRANSCENDENTAL_MARGIN), -1.0),
            np.minimum(_up(b, _TRANSCENDENTAL_MARGIN), 1.0),
        )

        def one_minus_square(flo, fhi, k):  # coefficient k of 1 - t^2
            sq_lo, sq_hi = _dot(flo[: k + 1], fhi[: k + 1], flo[k::-1], fhi[k::-1])
            if k == 0:
                sq_lo = np.maximum(sq_lo, 0.0)  # a square: the interval product overshoots
                return _down(1.0 - sq_hi), _up(1.0 - sq_lo)
            return -sq_hi, -sq_lo

        return self._chain(t0, one_minus_square)


def _div_int(lo, hi, k: int):
    """``[lo, hi] / k`` for a positive integer ``k``, rounded outwards."""
    return _down(lo / k), _up(hi / k)


class _IntervalMath:
    """The ``xp`` namespace for :mod:`crane_gym.physics` on :class:`Series`."""

    @staticmethod
    def sin(u):
        return u.sin_cos()[0]

    @staticmethod
    def cos(u):
        return u.sin_cos()[1]

    @staticmethod
    def tanh(u):
        return u.tanh()


INTERVAL_MATH = _IntervalMath()
_UNARY = {np.sin: INTERVAL_MATH.sin, np.cos: INTERVAL_MATH.cos, np.tanh: INTERVAL_MATH.tanh,
          np.negative: lambda u: -u}  # fmt: skip
_BINARY = {
    np.add: lambda a, b: a + b if isinstance(a, Series) else b.__radd__(a),
    np.subtract: lambda a, b: a - b if isinstance(a, Series) else b.__rsub__(a),
    np.multiply: lambda a, b: a * b if isinstance(a, Series) else b.__rmul__(a),
    np.true_divide: lambda a, b: a / b if isinstance(a, Series) else b.__rtruediv__(a),
}


def point(values, order: int = 0) -> Series:
    """Exact (point) values, an ``(N,)`` array, as constant series of ``order``."""
    values = np.asarray(values, dtype=np.float64)
    lo = np.zeros((order + 1, values.size))
    lo[0] = values
    return Series(lo, lo.copy())


def hull(a: Series, b: Series) -> Series:
    """The smallest interval series containing both."""
    return Series(np.minimum(a.lo, b.lo), np.maximum(a.hi, b.hi))


def width(s: Series) -> np.ndarray:
    """Width of the base coefficient, rounded up."""
    return _up(s.hi[0] - s.lo[0])
