"""What a gain study searches: per controller, its parameters and their ranges.

:data:`SEARCH_SPACES` maps a controller name of :data:`baselines.CONTROLLERS` to a
:class:`SearchSpace`. A space declares its dimensions generically: each
:class:`Dimension` is one searchable value with a range, and ``build`` turns the
sampled values into the controller's ``controller_kwargs`` (the identity by default,
so a dimension named like a parameter field sets that field). A controller whose
parameters are not flat numbers (a weight matrix, a designed surface) registers a
space with its own ``build`` via :func:`register_search_space`.

The sliding-mode controllers' spaces come from their per-instance gains
(``TUNABLES``) with the ranges of :data:`crane_gym.envs.features.DEFAULT_RANGES`
(the online tuning env's ranges), so an offline study and an online tuner search the
same box:

* ``theta`` in [2, 10] (linear): the NSSTC smoothness factor, >= 2 (ERRATA 6);
* ``gamma`` in [1, 100] 1/s (log): the decay rate of ``exp(-|gamma| t)``, a rate, so
  searched on a log scale; Table 3's 50 lies inside;
* ``lambda1``..``lambda4``, ISMC's ``k`` and ``eta``: [0, 2 x Table 3 / default].

A dimension whose name is one of the controller's ``TUNABLES`` is set per instance,
so many trials share one batched run (:mod:`agents.tuning.evaluate`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

from baselines import CONTROLLERS
from crane_gym.envs.features import DEFAULT_RANGES

__all__ = [
    "DEFAULT_PARAMS",
    "LOG_SCALED",
    "SEARCH_SPACES",
    "Dimension",
    "SearchSpace",
    "register_search_space",
    "search_space",
]

#: Dimensions searched on a log scale (rates spanning decades).
LOG_SCALED = ("gamma",)


@dataclass(frozen=True)
class Dimension:
    """One searchable value: a float in ``[low, high]`` (``log``: log-uniform)."""

    name: str
    low: float
    high: float
    log: bool = False

    def __post_init__(self) -> None:
        if not (self.low < self.high):
            raise ValueError(
                f"Dimension {self.name!r}: low must be < high, got {self.low}, {self.high}"
            )
        if self.log and self.low <= 0:
            raise ValueError(f"Dimension {self.name!r}: a log scale needs low > 0, got {self.low}")

    def suggest(self, trial) -> float:
        return trial.suggest_float(self.name, self.low, self.high, log=self.log)


def _identity(values: Mapping[str, float]) -> dict:
    return dict(values)


@dataclass(frozen=True)
class SearchSpace:
    """The dimensions of one controller, in the order ``--params`` lists them."""

    controller: str
    dimensions: tuple[Dimension, ...]
    default: tuple[str, ...]  # the dimensions searched when none are named
    build: Callable[[Mapping[str, float]], dict] = field(default=_identity, compare=False)

    def __post_init__(self) -> None:
        names = [d.name for d in self.dimensions]
        if len(set(names)) != len(names):
            raise ValueError(f"search space of {self.controller!r} repeats a dimension: {names}")
        unknown = sorted(set(self.default) - set(names))
        if unknown:
            raise ValueError(
                f"search space of {self.controller!r}: default names {unknown} are not dimensions"
            )

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.dimensions)

    def select(self, params: Sequence[str] | None) -> SearchSpace:
        """The subspace of ``params`` (``None``/empty: the default ones)."""
        chosen = tuple(params) if params else self.default
        unknown = [p for p in chosen if p not in self.names]
        if unknown:
            raise ValueError(
                f"--params: {unknown} are not searchable for {self.controller!r}; "
                f"choose from {list(self.names)}"
            )
        if len(set(chosen)) != len(chosen):
            raise ValueError(f"--params lists a parameter twice: {list(chosen)}")
        dims = tuple(d for d in self.dimensions if d.name in chosen)
        return SearchSpace(self.controller, dims, tuple(d.name for d in dims), self.build)

    def suggest(self, trial) -> dict:
        """Sample every dimension on an Optuna trial; returns the controller kwargs."""
        return self.build({d.name: d.suggest(trial) for d in self.dimensions})

    def kwargs_of(self, params: Mapping[str, float]) -> dict:
        """The controller kwargs of a trial's ``params`` (e.g. ``study.best_params``)."""
        return self.build({d.name: float(params[d.name]) for d in self.dimensions})


def _gain_space(name: str, default: tuple[str, ...] | None = None) -> SearchSpace:
    tunables = CONTROLLERS[name].TUNABLES
    dims = tuple(
        Dimension(g, *DEFAULT_RANGES[g], log=g in LOG_SCALED)
        for g in tunables
        if g in DEFAULT_RANGES
    )
    return SearchSpace(name, dims, default or tuple(d.name for d in dims))


#: Controller name -> its search space.
SEARCH_SPACES: dict[str, SearchSpace] = {
    "nsstc": _gain_space("nsstc", default=("theta", "gamma")),
    "mstc": _gain_space("mstc"),
    "ismc": _gain_space("ismc"),
}
#: The dimensions a study searches when ``--params`` is not given.
DEFAULT_PARAMS = {name: space.default for name, space in SEARCH_SPACES.items()}


def register_search_space(space: SearchSpace) -> None:
    """Add (or replace) the search space of ``space.controller``."""
    if space.controller not in CONTROLLERS:
        raise ValueError(f"unknown controller {space.controller!r}; allowed: {sorted(CONTROLLERS)}")
    SEARCH_SPACES[space.controller] = space
    DEFAULT_PARAMS[space.controller] = space.default


def search_space(baseline: str, params: Sequence[str] | None = None) -> SearchSpace:
    """The search space of ``baseline`` restricted to ``params``."""
    if baseline not in SEARCH_SPACES:
        raise ValueError(
            f"no search space for baseline {baseline!r}; "
            f"controllers with one: {sorted(SEARCH_SPACES)}"
        )
    return SEARCH_SPACES[baseline].select(params)
