"""Straight-line code generated from :mod:`crane_gym.physics`, for floats and batches.

Both simulators' cost is Python overhead, not arithmetic: ``physics.rk4_step`` on
floats spends much of its time in function calls, tuple building and attribute
look-ups, and on ``(N,)`` arrays in NumPy's per-call overhead and temporaries. This
module *traces* the physics once (running it on symbolic values that record every
``+ - * /``, ``sin``/``cos``/``tanh`` and ``abs``) and compiles the recorded operations:

* :func:`rk4_step`: one flat float function per plant, the scalar env's substep;
* :class:`BatchedRK4`: the accelerations of ``physics.derivatives`` as NumPy ufunc
  calls into buffers it owns, and the RK4 combinations on ``(6, N)`` arrays, one
  call per stage for all six components (the vector env's substep);
* :class:`BatchedFunction`: any function written over ``xp`` the same way (the
  batched controllers trace their nominal model, ``physics.control_affine``, so).

While tracing, operations on constants only are computed by Python (the same IEEE
operation), and ``1.0 * x``, ``0.0 * x``, ``x + 0.0`` and the like are simplified.
The remaining operations and their order are those of ``physics.py``, so for finite
inputs the results equal the reference's, up to the sign of an exact zero
(``tests/test_vector.py`` compares them with ``==``), and ``physics.py`` stays the
one place the model is written.

Each kernel is traced for one wind mode (:data:`WIND_MODES`): no wind, a held payload
force ``pf``, or a held air speed ``ws`` with drag gain ``kd`` whose drag on the
payload's relative speed is evaluated at every stage (``physics.relative_drag``).

The generated code can be read: :func:`traced_source` and :func:`acceleration_source`
return it for a plant, and every batched kernel's :meth:`~_BufferedKernel.sources`
returns what it compiled. It is compiled with ``exec``, the plant coefficients baked in as
constants (``repr`` of a float round-trips exactly; the batched kernels bind them to
0-d arrays, which NumPy takes without converting a Python float per call). The
float source also compiles with numba, but that did not double the scalar env's
end-to-end throughput, the bar for shipping a compiled backend, so there is none.

If ``physics.py`` ever branches on a state value, tracing fails and the callers fall
back to ``physics`` itself (the pin tests then fail loudly).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import numpy as np

from . import physics

__all__ = [
    "WIND_MODES",
    "BatchedFunction",
    "BatchedRK4",
    "acceleration_source",
    "rk4_step",
    "traced_source",
    "wind_mode",
]

_STATE = ("x", "v", "th", "wh", "tp", "wp")
_INPUTS = ("u", "dt", "D1", "D2", "D3", "d0", "dh", "d1")
#: The kernels' wind modes, and the arguments each adds: none, a held payload force
#: ``pf`` [N], or a held air speed ``ws`` [m/s] with the drag gain ``kd`` [kg/m].
WIND_MODES = {"none": (), "force": ("pf",), "air speed": ("ws", "kd")}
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

    def __abs__(self):  # physics calls the builtin abs, which serves floats and arrays too
        return self.tape.emit(f"abs({self.name})")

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


def wind_mode(payload_force=None, air_speed=None) -> str:
    """The :data:`WIND_MODES` key of a call's wind arguments."""
    if air_speed is not None:
        physics._only_air_speed(payload_force)
        return "air speed"
    return "none" if payload_force is None else "force"


def _held_wind(payload_force, air_speed, drag_gain) -> tuple[str, tuple]:
    """The wind mode of a call and the arguments its kernel takes for it."""
    mode = wind_mode(payload_force, air_speed)
    held = {"none": (), "force": (payload_force,), "air speed": (air_speed, drag_gain)}
    return mode, held[mode]


def _wind_names(wind: str) -> tuple[str, ...]:
    try:
        return WIND_MODES[wind]
    except KeyError:
        raise ValueError(f"wind must be one of {sorted(WIND_MODES)}, got {wind!r}") from None


def _wind_keywords(wind: str, sym) -> dict:
    """The wind keyword arguments of ``physics.derivatives``/``rk4_step`` for ``wind``."""
    if wind == "force":
        return {"payload_force": sym["pf"]}
    if wind == "air speed":
        return {"air_speed": sym["ws"], "drag_gain": sym["kd"]}
    return {}


def traced_source(wind: str = "none", name: str = "rk4", constants=None) -> str:
    """Source of ``name(x, v, th, wh, tp, wp, u, dt, D1, D2, D3, d0, dh, d1, [*wind,] *coefs)``.

    ``d0, dh, d1`` are the matched force at ``t``, ``t + dt/2`` and ``t + dt``;
    ``wind`` is a :data:`WIND_MODES` key, which names the held wind arguments;
    ``coefs`` as :func:`_trace`.
    """
    wind_names = _wind_names(wind)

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
            **_wind_keywords(wind, sym),
        )

    return _trace(build, (*_STATE, *_INPUTS, *wind_names), name, constants)


def acceleration_source(
    wind: str = "none", name: str = "accelerations", constants=None, given_trig: bool = False
) -> str:
    """Source of ``name(x, v, th, wh, tp, wp, u, D1, D2, D3, d, [*wind,] [*trig,] *coefs)``
    returning the three accelerations of ``physics.derivatives`` (the other three
    derivatives are the velocities themselves); ``d`` is the matched force at the
    stage time, ``wind`` as :func:`traced_source`; with ``given_trig`` the six fields
    of ``physics.Trig`` of the state are arguments instead of being computed."""
    wind_names = _wind_names(wind)
    trig_names = physics.Trig._fields if given_trig else ()

    def build(xp, coefs, sym):
        state = tuple(sym[n] for n in _STATE)
        unmatched = (sym["D1"], sym["D2"], sym["D3"])
        tr = physics.Trig(*(sym[n] for n in trig_names)) if given_trig else None
        k = physics.derivatives(
            xp, coefs, state, sym["u"], sym["d"], unmatched, tr=tr, **_wind_keywords(wind, sym)
        )
        return k[1], k[3], k[5]

    args = (*_STATE, "u", "D1", "D2", "D3", "d", *wind_names, *trig_names)
    return _trace(build, args, name, constants)


def _live_lines(lines: list[str], outputs: list[str]) -> list[str]:
    """Drop operations whose results are never used (e.g. the stage times)."""
    live, kept = set(outputs), []
    for line in reversed(lines):
        target, expr = line.split(" = ", 1)
        if target in live:
            kept.append(line)
            live.update(re.findall(r"[A-Za-z_]\w*", expr))
    return kept[::-1]


def _python_stepper(c: physics.Coefficients, wind: str) -> Callable:
    """The generated function with ``c`` baked in as constants."""
    src = traced_source(wind, "_rk4", constants=c)
    namespace = {"sin": math.sin, "cos": math.cos, "tanh": math.tanh, "abs": abs}
    exec(compile(src, f"<crane_gym.straight_line rk4 wind={wind}>", "exec"), namespace)
    return namespace["_rk4"]


def _stepper(c: physics.Coefficients, wind: str):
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


def rk4_step(
    c, state, u, dt, t, matched, d_unmatched, payload_force=None, air_speed=None, drag_gain=None
):
    """``physics.rk4_step(math, ...)`` for float components, run as straight-line code."""
    if payload_force is None and air_speed is None:  # the hot path: no wind
        wind, extra = "none", ()
    else:
        wind, extra = _held_wind(payload_force, air_speed, drag_gain)
    fn = _stepper(c, wind)
    if fn is False:
        return physics.rk4_step(
            math, c, state, u, dt, t, matched, d_unmatched, payload_force, air_speed, drag_gain
        )
    if matched is None:
        d0 = dh = d1 = 0.0
    else:
        d0, dh, d1 = matched(t), matched(t + 0.5 * dt), matched(t + dt)
    return fn(*state, u, dt, *d_unmatched, d0, dh, d1, *extra)


# The batched path: the same lines as NumPy ufunc calls into reused buffers ----------
_UFUNCS = {"+": "add", "-": "subtract", "*": "multiply", "/": "divide"}
#: The traced functions whose NumPy ufunc has another name.
_UFUNC_OF_FUNCTION = {"abs": "absolute"}


def _buffered_source(src: str, into_outputs: bool = False) -> tuple[str, int]:
    """Traced source rewritten as ``ufunc(a, b, B[k])`` calls (``B[k]`` is ``out``),
    buffers reused once their value is dead, and the number of buffers. The outputs
    get fresh arrays, or with ``into_outputs`` are written into the arrays of an extra
    argument ``O``."""
    head, *body, ret = src.splitlines()
    returned = re.findall(r"\b\w+\b", ret)[1:]
    outputs = {name: k for k, name in enumerate(returned)}
    if into_outputs and not (
        len(outputs) == len(returned) and all(re.fullmatch(r"t\d+", n) for n in outputs)
    ):
        raise TypeError("outputs written in place must be distinct traced values")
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
            call = f"{_UFUNC_OF_FUNCTION.get(func, func)}({arg}"
        for name in re.findall(r"\bt\d+\b", expr):  # freed first: out may alias an input
            if last_use[name] == i and name in slot:
                free.append(slot.pop(name))
        if target in outputs:
            into = f", O[{outputs[target]}]" if into_outputs else ""
            lines.append(f"{target} = {call}{into})")
            continue
        if free:
            k = free.pop()
        else:
            k, n_slots = n_slots, n_slots + 1
        slot[target] = k
        lines.append(f"{target} = {call}, B[{k}])")  # out= as a positional: faster
    head = head.replace("):", ", B, O):" if into_outputs else ", B):")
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


def _batched_function(key, make_source: Callable, into_outputs: bool):
    """``(function, number of buffers, source)`` of a buffered kernel (cached under
    ``key``) whose traced source ``make_source()`` gives, or ``False`` when it cannot
    be traced."""
    key = ("batched", *key)
    hit = _cache.get(key)
    if hit is None:
        if len(_cache) > _CACHE_SIZE:
            _cache.clear()
        try:
            src, n_slots = _buffered_source(make_source(), into_outputs=into_outputs)
            src, literals = _named_literals(src)
            namespace = {name: np.array(value) for name, value in literals.items()}
            namespace.update({name: getattr(np, name) for name in (*_UFUNCS.values(), "negative")})
            namespace.update(sin=np.sin, cos=np.cos, tanh=np.tanh, absolute=np.absolute)
            exec(compile(src, f"<crane_gym.straight_line batched {key[1]}>", "exec"), namespace)
            hit = (namespace["_kernel"], n_slots, src)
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
        self._resolved: dict = {}  # key -> (function, buffers), or None for the reference
        self._sources: dict = {}  # key -> generated source of the compiled kernels

    def _kernel(self, key: tuple, make_source: Callable, into_outputs: bool = False):
        """``(function, buffers)``, or ``None`` to use the reference: for ``N = 1``
        NumPy's ``out=`` path on one-element arrays is slower than plain calls."""
        if key in self._resolved:  # the hot path: no hashing of the coefficients
            return self._resolved[key]
        kernel = None
        compiled = False
        if self.num_envs > 1:
            compiled = _batched_function((*key, self._constants), make_source, into_outputs)
        if compiled is not False:
            fn, n_slots, self._sources[key] = compiled
            self._buffers[key] = [np.empty(self.num_envs) for _ in range(n_slots)]
            kernel = (fn, self._buffers[key])
        self._resolved[key] = kernel
        return kernel

    def __getstate__(self) -> dict:
        # Compiled kernels are not picklable: a copy compiles its own on first use.
        state = dict(self.__dict__)
        state.update(_buffers={}, _resolved={}, _sources={})
        return state

    def sources(self) -> dict[str, str]:
        """The generated Python source of every kernel compiled so far, by name: what
        runs, for reading or diffing (``print(env._rk4.sources()[name])``)."""
        return {" ".join(map(str, key)): src for key, src in self._sources.items()}


class BatchedFunction(_BufferedKernel):
    """``fn(numpy, c, *components)`` for ``(N,)`` components, as buffered straight-line
    ufunc calls traced from ``fn`` (equal values, see the module docs); ``fn`` must be
    written generically over ``xp`` like :mod:`crane_gym.physics` and return a tuple.

    ``key`` names ``fn`` together with any constants it closes over (it is the cache
    key of the compiled kernel). The batched controllers evaluate their nominal
    model this way. Not re-entrant.
    """

    def __init__(self, fn: Callable, arg_names, c: physics.Coefficients, num_envs: int, key):
        super().__init__(c, num_envs)
        self.fn, self.arg_names, self.key = fn, tuple(arg_names), ("function", *key)

    def _source(self) -> str:
        def build(xp, coefs, sym):
            return self.fn(xp, coefs, *(sym[n] for n in self.arg_names))

        return _trace(build, self.arg_names, "_kernel", self._constants)

    def __call__(self, *components):
        kernel = self._kernel(self.key, self._source)
        if kernel is None:
            return self.fn(np, self.coefs, *components)
        fn, buffers = kernel
        return fn(*components, *self._extra, buffers)


def _stage_function(values: tuple) -> Callable:
    """A ``matched(t)`` callable returning the given stage values in RK4's call order."""
    stages = iter(values)
    return lambda t: next(stages)


class BatchedRK4(_BufferedKernel):
    """``physics.rk4_step(numpy, c, ...)`` for ``(N,)`` components (equal values, see
    the module docs).

    The accelerations of each stage are the traced :func:`acceleration_source` as
    buffered ufunc calls, written into rows of ``(6, N)`` stage-derivative arrays;
    the RK4 combinations (``s + dt/2 k``, ...) then take one call per stage for all
    six components, in ``physics.rk4_step``'s order of operations. ``matched`` may
    also be the three stage values ``(d(t), d(t + dt/2), d(t + dt))`` already
    computed. For ``N = 1`` NumPy's ``out=`` path on one-element arrays is slower
    than the reference, which is then used. One per vector env; not re-entrant.
    """

    def __call__(self, state, u, dt, t, matched, d_unmatched, payload_force=None, **air):
        """The six new ``(N,)`` components from a tuple of six; ``air`` as :meth:`step_array`."""
        args = (u, dt, t, matched, d_unmatched, payload_force)
        return tuple(self.step_array(np.stack(state), *args, **air))

    def step_array(
        self,
        state,
        u,
        dt,
        t,
        matched,
        d_unmatched,
        payload_force=None,
        trig=None,
        air_speed=None,
        drag_gain=None,
    ):
        """The new ``(6, N)`` state from a ``(6, N)`` one (a fresh array). The wind is
        ``payload_force`` or ``air_speed`` with ``drag_gain`` (``physics.rk4_step``'s).
        ``trig`` is ``physics.trig`` of ``state`` if the caller has it (a controller
        evaluated at the same state): the first stage then reuses it."""
        if payload_force is None and air_speed is None:  # the hot path: no wind
            wind, held = "none", ()
        else:
            wind, held = _held_wind(payload_force, air_speed, drag_gain)
        kernel = self._kernel(
            ("accelerations", wind),
            lambda: acceleration_source(wind, "_kernel", constants=self._constants),
            into_outputs=True,
        )
        first = None
        if trig is not None and kernel is not None:
            first = self._kernel(
                ("accelerations", wind, "given trig"),
                lambda: acceleration_source(wind, "_kernel", self._constants, given_trig=True),
                into_outputs=True,
            )
        if matched is None:
            stages = (0.0, 0.0, 0.0)
        elif isinstance(matched, tuple):
            stages = matched
        else:
            stages = (matched(t), matched(t + 0.5 * dt), matched(t + dt))
        if kernel is None:
            args = (tuple(state), u, dt, t, _stage_function(stages), d_unmatched, payload_force)
            return np.stack(physics.rk4_step(np, self.coefs, *args, air_speed, drag_gain))
        fn, buffers = kernel
        k = self._stage_arrays()
        half = 0.5 * dt
        inputs = (u, *d_unmatched)
        extra = held + self._extra
        stage, scratch = state, k[4]
        plan = ((None, stages[0]), (half, stages[1]), (half, stages[1]), (dt, stages[2]))
        for j, (step, d) in enumerate(plan):
            if step is not None:  # s + step * k_prev, as physics.rk4_step
                np.multiply(step, k[j - 1], out=scratch)
                stage = np.add(state, scratch, out=k[5])
            k[j][0::2] = stage[1::2]  # x' = v, th' = wh, tp' = wp
            rows = (k[j][1], k[j][3], k[j][5])
            if j == 0 and first is not None:
                given = (*held, *trig, *self._extra)
                first[0](*stage, *inputs, d, *given, first[1], rows)
            else:
                fn(*stage, *inputs, d, *extra, buffers, rows)
        total = np.multiply(2.0, k[1], out=scratch)  # s + dt/6 (k1 + 2 k2 + 2 k3 + k4)
        np.add(k[0], total, out=total)
        np.add(total, np.multiply(2.0, k[2], out=k[5]), out=total)
        np.add(total, k[3], out=total)
        np.multiply(dt / 6.0, total, out=total)
        return np.add(state, total)

    def _stage_arrays(self) -> list:
        """Four stage derivatives, a scratch and a stage-state array, ``(6, N)`` each."""
        arrays = self._buffers.get("stages")
        if arrays is None:
            arrays = self._buffers["stages"] = [np.empty((6, self.num_envs)) for _ in range(6)]
        return arrays
