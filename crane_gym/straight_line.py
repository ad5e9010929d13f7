"""Straight-line float code for one RK4 substep, generated from :mod:`crane_gym.physics`.

The scalar env's cost is Python overhead, not arithmetic: ``physics.rk4_step`` on
floats spends much of its time in function calls, tuple building and attribute
look-ups. This module *traces* ``physics.rk4_step`` once (running it on symbolic
values that record every ``+ - * /`` and ``sin``/``cos``/``tanh``), then compiles
the recorded operations as one flat function. The operations and their order are
exactly those of ``physics.py``, so the result is bit-for-bit the reference
(``tests/test_vector.py`` pins it), and ``physics.py`` stays the one place the
model is written.

The generated code is compiled with ``exec``, the plant coefficients baked in as
constants (``repr`` of a float round-trips exactly). The source also compiles with
numba, but that did not double the scalar env's end-to-end throughput, the bar for
shipping a compiled backend, so there is none.

If ``physics.py`` ever branches on a state value, tracing fails and
:func:`rk4_step` falls back to ``physics.rk4_step`` (the pin test then fails loudly).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

from . import physics

__all__ = [
    "BatchedControlAffine",
    "BatchedRK4",
    "control_affine_source",
    "rk4_step",
    "traced_source",
]

_STATE = ("x", "v", "th", "wh", "tp", "wp")
_INPUTS = ("u", "dt", "D1", "D2", "D3", "d0", "dh", "d1")
_ANGLES = ("th", "wh", "tp", "wp")
_cache: dict = {}
_CACHE_SIZE = 256
_last_stepper: dict = {}


class _Tape:
    """Records one assignment per traced operation.

    An expression already on the tape is reused (the same IEEE operation on the
    same operands gives the same bits), so repeated terms such as ``0.0 * th`` or
    ``th - tp`` are computed once.
    """

    def __init__(self):
        self.lines: list[str] = []
        self._seen: dict[str, _Sym] = {}

    def emit(self, expr: str) -> _Sym:
        sym = self._seen.get(expr)
        if sym is None:
            sym = _Sym(self, f"t{len(self.lines)}")
            self.lines.append(f"{sym.name} = {expr}")
            self._seen[expr] = sym
        return sym


def _operand(value) -> str:
    if isinstance(value, _Sym):
        return value.name
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return repr(float(value))
    raise TypeError(f"cannot trace an operand of type {type(value).__name__}")


class _Sym:
    """A traced float: arithmetic on it records the operation instead of computing it.

    Operations with the literals ``0.0`` and ``1.0`` are simplified as the tape is
    written (``1.0 * x -> x``, ``0.0 * x -> 0.0``, ``x + 0.0 -> x``, ...), and an
    operation whose operands are all constants is computed by Python, which is the
    same IEEE double operation. For finite operands the result has the value the
    unsimplified operation gives, up to the sign of an exact zero; the env only
    integrates finite states and inputs.
    """

    __slots__ = ("name", "tape")

    def __init__(self, tape: _Tape, name: str):
        self.tape, self.name = tape, name

    def _op(self, other, op: str, reflected: bool = False):
        _operand(other)  # type check
        simplified = _simplified(self, other, op, reflected)
        if simplified is not None:
            return simplified
        a, b = (_operand(other), self.name) if reflected else (self.name, _operand(other))
        return self.tape.emit(f"{a} {op} {b}")

    def __add__(self, o):
        return self._op(o, "+")

    def __radd__(self, o):
        return self._op(o, "+", True)

    def __sub__(self, o):
        return self._op(o, "-")

    def __rsub__(self, o):
        return self._op(o, "-", True)

    def __mul__(self, o):
        return self._op(o, "*")

    def __rmul__(self, o):
        return self._op(o, "*", True)

    def __truediv__(self, o):
        return self._op(o, "/")

    def __rtruediv__(self, o):
        return self._op(o, "/", True)

    def __neg__(self):
        return self.tape.emit(f"-{self.name}")

    def __bool__(self):
        raise TypeError("physics branches on a traced value; it cannot be traced")


def _simplified(sym: _Sym, const, op: str, reflected: bool):
    """``sym op const`` (or ``const op sym``) without an operation, if an identity gives it."""
    if isinstance(const, _Sym) or const not in (0.0, 1.0):
        return None
    if const == 1.0:
        return sym if op == "*" or (op == "/" and not reflected) else None
    if op == "*" or (op == "/" and reflected):
        return 0.0
    if op == "+" or (op == "-" and not reflected):
        return sym
    return -sym if op == "-" else None


class _TracingMath:
    """The ``xp`` namespace handed to ``physics`` while tracing."""

    def __init__(self, tape: _Tape):
        self._tape = tape

    def sin(self, a):
        return self._tape.emit(f"sin({_operand(a)})")

    def cos(self, a):
        return self._tape.emit(f"cos({_operand(a)})")

    def tanh(self, a):
        return self._tape.emit(f"tanh({_operand(a)})")


def _trace(build, arg_names, name: str, constants=None) -> str:
    """Trace ``build(xp, coefs, args)`` (``args`` a dict of symbols named ``arg_names``)
    into the source of ``name(*arg_names, [*coefs])``, returning its outputs as a tuple.

    ``coefs`` are the fields of :class:`~crane_gym.physics.Coefficients` in order,
    unless ``constants`` (a ``Coefficients`` of floats) bakes them into the code.
    """
    tape = _Tape()
    sym = {n: _Sym(tape, n) for n in arg_names}
    fields = physics.Coefficients._fields
    if constants is None:
        coefs = physics.Coefficients(*(_Sym(tape, f"c_{f}") for f in fields))
    else:  # plain floats: operations on constants only are folded by Python
        coefs = physics.Coefficients(*(float(v) for v in constants))
    out = build(_TracingMath(tape), coefs, sym)
    if not all(isinstance(o, _Sym) for o in out):
        raise TypeError("a traced output is a constant")
    lines = _live_lines(tape.lines, [o.name for o in out])
    args = list(arg_names) + ([f"c_{f}" for f in fields] if constants is None else [])
    body = "".join(f"    {line}\n" for line in lines)
    return f"def {name}({', '.join(args)}):\n{body}    return ({', '.join(o.name for o in out)},)\n"


def traced_source(wind: bool, name: str = "rk4", constants=None) -> str:
    """Source of ``name(x, v, th, wh, tp, wp, u, dt, D1, D2, D3, d0, dh, d1, [pf,] *coefs)``.

    ``d0, dh, d1`` are the matched force at ``t``, ``t + dt/2`` and ``t + dt``;
    ``pf`` is the held payload force (only when ``wind``); ``coefs`` as :func:`_trace`.
    """

    def build(xp, coefs, sym):
        matched_values = iter((sym["d0"], sym["dh"], sym["d1"]))
        return physics.rk4_step(
            xp,
            coefs,
            tuple(sym[n] for n in _STATE),
            sym["u"],
            sym["dt"],
            0.0,
            lambda t: next(matched_values),
            (sym["D1"], sym["D2"], sym["D3"]),
            *((sym["pf"],) if wind else ()),
        )

    return _trace(build, (*_STATE, *_INPUTS, *(("pf",) if wind else ())), name, constants)


def control_affine_source(name: str = "control_affine", constants=None) -> str:
    """Source of ``name(th, wh, tp, wp, [*coefs])`` returning ``physics.control_affine``'s
    ``(g1, g2, g3, b1, b2, b3)`` (``coefs`` as :func:`_trace`)."""

    def build(xp, coefs, sym):
        return physics.control_affine(xp, coefs, *(sym[n] for n in _ANGLES))

    return _trace(build, _ANGLES, name, constants)


def _live_lines(lines: list[str], outputs: list[str]) -> list[str]:
    """Drop operations whose results are never used (e.g. the stage times)."""
    live, kept = set(outputs), []
    for line in reversed(lines):
        target, expr = line.split(" = ", 1)
        if target in live:
            kept.append(line)
            live.update(re.findall(r"[A-Za-z_]\w*", expr))
    return kept[::-1]


def _python_stepper(c: physics.Coefficients, wind: bool) -> Callable:
    """The generated function with ``c`` baked in as constants."""
    src = traced_source(wind, "_rk4", constants=c)
    namespace = {"sin": math.sin, "cos": math.cos, "tanh": math.tanh}
    exec(compile(src, f"<crane_gym.straight_line rk4 wind={wind}>", "exec"), namespace)
    return namespace["_rk4"]


def _stepper(c: physics.Coefficients, wind: bool):
    last = _last_stepper.get(wind)
    if last is not None and last[0] is c:
        return last[1]  # the same env calls again: skip hashing the coefficients
    key = (wind, c)
    fn = _cache.get(key)
    if fn is None:
        if len(_cache) > _CACHE_SIZE:
            _cache.clear()  # e.g. many randomised plants: keep memory bounded
        try:
            fn = _python_stepper(c, wind)
        except TypeError:
            fn = False  # untraceable physics: use the reference
        _cache[key] = fn
    _last_stepper[wind] = (c, fn)
    return fn


def rk4_step(c, state, u, dt, t, matched, d_unmatched, payload_force=None):
    """``physics.rk4_step(math, ...)`` for float components, run as straight-line code."""
    fn = _stepper(c, payload_force is not None)
    if fn is False:
        return physics.rk4_step(math, c, state, u, dt, t, matched, d_unmatched, payload_force)
    if matched is None:
        d0 = dh = d1 = 0.0
    else:
        d0, dh, d1 = matched(t), matched(t + 0.5 * dt), matched(t + dt)
    extra = () if payload_force is None else (payload_force,)
    return fn(*state, u, dt, *d_unmatched, d0, dh, d1, *extra)


# The batched path: the same lines as NumPy ufunc calls into reused buffers ----------
_UFUNCS = {"+": "add", "-": "subtract", "*": "multiply", "/": "divide"}


def _buffered_source(src: str) -> tuple[str, int]:
    """Traced source rewritten as ``ufunc(a, b, out=B[k])`` calls, buffers reused once
    their value is dead, and the number of buffers. Only the outputs get fresh arrays."""
    head, *body, ret = src.splitlines()
    outputs = set(re.findall(r"\bt\d+\b", ret))
    parsed = [line.strip().split(" = ", 1) for line in body]
    last_use = {}
    for i, (_, expr) in enumerate(parsed):
        for name in re.findall(r"\bt\d+\b", expr):
            last_use[name] = i
    free: list[int] = []
    slot: dict[str, int] = {}
    n_slots, lines = 0, []
    for i, (target, expr) in enumerate(parsed):
        binary = re.fullmatch(r"(\S+) ([-+*/]) (\S+)", expr)
        if binary:
            call = f"{_UFUNCS[binary.group(2)]}({binary.group(1)}, {binary.group(3)}"
        elif expr.startswith("-"):
            call = f"negative({expr[1:]}"
        else:
            func, arg = re.fullmatch(r"(\w+)\((\S+)\)", expr).groups()
            call = f"{func}({arg}"
        for name in re.findall(r"\bt\d+\b", expr):  # freed first: out may alias an input
            if last_use[name] == i and name in slot:
                free.append(slot.pop(name))
        if target in outputs:
            lines.append(f"{target} = {call})")
            continue
        if free:
            k = free.pop()
        else:
            k, n_slots = n_slots, n_slots + 1
        slot[target] = k
        lines.append(f"{target} = {call}, out=B[{k}])")
    head = head.replace("):", ", B):")
    return head + "\n" + "".join(
        f"    {line}\n" for line in lines
    ) + f"    {ret.strip()}\n", n_slots


def _named_literals(src: str) -> tuple[str, dict[str, float]]:
    """Float literals in the ufunc calls replaced by names (bound to 0-d arrays, which
    NumPy takes without converting a Python float at every call)."""
    names: dict[float, str] = {}

    def name_of(match):
        name = names.setdefault(float(match.group(1)), f"K{len(names)}")
        return match.group(0)[0] + name

    number = r"[(\s](-?(?:\d+\.\d*|\d*\.\d+)(?:e[-+]?\d+)?|-?\d+e[-+]?\d+)(?=[,)])"
    src = re.sub(number, name_of, src)
    return src, {name: value for value, name in names.items()}


def _batched_function(kind: str, wind: bool, constants):
    """``(function, number of buffers)`` of the buffered ``kind`` ("rk4" or
    "control_affine") kernel, or ``False`` when the physics cannot be traced."""
    import numpy as np

    key = ("batched", kind, wind, constants)
    hit = _cache.get(key)
    if hit is None:
        if len(_cache) > _CACHE_SIZE:
            _cache.clear()
        try:
            if kind == "rk4":
                traced = traced_source(wind, "_kernel", constants=constants)
            else:
                traced = control_affine_source("_kernel", constants=constants)
            src, n_slots = _buffered_source(traced)
            src, literals = _named_literals(src)
            namespace = {name: np.array(value) for name, value in literals.items()}
            namespace.update({name: getattr(np, name) for name in (*_UFUNCS.values(), "negative")})
            namespace.update(sin=np.sin, cos=np.cos, tanh=np.tanh)
            label = f"<crane_gym.straight_line batched {kind} wind={wind}>"
            exec(compile(src, label, "exec"), namespace)
            hit = (namespace["_kernel"], n_slots)
        except TypeError:
            hit = False
        _cache[key] = hit
    return hit


class _BufferedKernel:
    """Shared machinery of the batched kernels: the plant's coefficients (baked in when
    they are floats, passed as ``(N,)`` arrays otherwise) and the buffers it owns."""

    def __init__(self, c: physics.Coefficients, num_envs: int):
        self.coefs = c
        self.num_envs = int(num_envs)
        shared = all(isinstance(v, float) for v in c)
        self._constants = c if shared else None
        self._extra = () if shared else tuple(c)
        self._buffers: dict = {}

    def _kernel(self, kind: str, wind: bool = False):
        """``(function, buffers)``, or ``None`` to use the reference (see the subclasses)."""
        import numpy as np

        compiled = _batched_function(kind, wind, self._constants) if self.num_envs > 1 else False
        if compiled is False:
            return None
        fn, n_slots = compiled
        buffers = self._buffers.get(wind)
        if buffers is None:
            buffers = self._buffers[wind] = [np.empty(self.num_envs) for _ in range(n_slots)]
        return fn, buffers


class BatchedControlAffine(_BufferedKernel):
    """``physics.control_affine(numpy, c, th, wh, tp, wp)`` for ``(N,)`` components, bit
    for bit, as buffered straight-line ufunc calls (the batched controllers' model
    evaluation; ``N = 1`` uses the reference, as :class:`BatchedRK4`). Not re-entrant."""

    def __call__(self, th, wh, tp, wp):
        import numpy as np

        kernel = self._kernel("control_affine")
        if kernel is None:
            return physics.control_affine(np, self.coefs, th, wh, tp, wp)
        fn, buffers = kernel
        return fn(th, wh, tp, wp, *self._extra, buffers)


def _stage_function(values: tuple) -> Callable:
    """A ``matched(t)`` callable returning the given stage values in RK4's call order."""
    stages = iter(values)
    return lambda t: next(stages)


class BatchedRK4(_BufferedKernel):
    """``physics.rk4_step(numpy, c, ...)`` for ``(N,)`` components, bit for bit, as
    straight-line ufunc calls writing into buffers this object owns (fewer Python calls
    and no allocation per operation). ``matched`` may also be the three stage values
    ``(d(t), d(t + dt/2), d(t + dt))`` already computed. For ``N = 1`` NumPy's ``out=`` path on
    one-element arrays is slower than the reference, which is then used. One per
    vector env; not re-entrant."""

    def __call__(self, state, u, dt, t, matched, d_unmatched, payload_force=None):
        import numpy as np

        kernel = self._kernel("rk4", payload_force is not None)
        if kernel is None:
            if isinstance(matched, tuple):
                matched = _stage_function(matched)
            c = self.coefs
            return physics.rk4_step(np, c, state, u, dt, t, matched, d_unmatched, payload_force)
        fn, buffers = kernel
        if matched is None:
            d0 = dh = d1 = 0.0
        elif isinstance(matched, tuple):
            d0, dh, d1 = matched
        else:
            d0, dh, d1 = matched(t), matched(t + 0.5 * dt), matched(t + dt)
        wind_arg = () if payload_force is None else (payload_force,)
        return fn(*state, u, dt, *d_unmatched, d0, dh, d1, *wind_arg, *self._extra, buffers)
