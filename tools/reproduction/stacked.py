"""Several batched controllers side by side in one vector env.

A batched run costs about the same for 2 instances as for 100 (the per-substep
overhead dominates), so the reproduction runs every added controller in one batch:
:class:`StackedController` follows :class:`crane_gym.protocols.Controller` and hands
each of its parts its own block of consecutive instances. Each part computes exactly
what it computes alone (the baselines' batched arithmetic gives the same bits for a
row whatever the batch size); the stack only splits the inputs and joins the outputs.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

__all__ = ["StackedController", "StackedEvaluation"]


class StackedEvaluation(NamedTuple):
    """What :meth:`StackedController.evaluate` gives: the joined ``(N,)`` signals the
    envs read and the parts' own evaluations, for :meth:`StackedController.compute`."""

    xi: np.ndarray
    w: np.ndarray
    u_eq: np.ndarray
    u_sw: np.ndarray
    force: np.ndarray
    parts: tuple


class StackedController:
    """``parts`` (batched controllers on the same ``dt`` and nominal model) on
    consecutive blocks of instances, in order: part ``k`` owns ``parts[k].num_envs``
    rows. No tunables of its own: set the parts' before stacking them."""

    NAME = "stacked"
    TUNABLES = ()
    params = None
    _SIGNALS = ("xi", "w", "u_eq", "u_sw", "force")

    def __init__(self, parts):
        self.parts = tuple(parts)
        if not self.parts:
            raise ValueError("StackedController needs at least one controller")
        first = self.parts[0]
        for p in self.parts[1:]:
            if abs(p.dt - first.dt) > 1e-15 or p.nominal_params != first.nominal_params:
                raise ValueError(
                    f"stacked controllers must share dt and nominal_params: {first!r} vs {p!r}"
                )
        self.dt = first.dt
        self.nominal_params = first.nominal_params
        edges = np.cumsum([0, *(p.num_envs for p in self.parts)])
        self.blocks = tuple(slice(int(a), int(b)) for a, b in itertools.pairwise(edges))
        self.num_envs = int(edges[-1])

    # What the envs read ----------------------------------------------------------------------
    @property
    def generation(self) -> int:
        return sum(p.generation for p in self.parts)  # each only grows

    @property
    def trig(self):
        return None  # the integrator computes its own

    def _joined(self, name: str) -> np.ndarray:
        return np.concatenate([getattr(p, name) for p in self.parts])

    xi = property(lambda self: self._joined("xi"))
    w = property(lambda self: self._joined("w"))
    u_eq = property(lambda self: self._joined("u_eq"))
    u_sw = property(lambda self: self._joined("u_sw"))
    force = property(lambda self: self._joined("force"))

    # The protocol ---------------------------------------------------------------------------------
    def _split(self, array, block):
        return None if array is None else np.asarray(array)[block]

    def reset(self, state, reference, mask=None) -> None:
        for p, block in zip(self.parts, self.blocks):
            sub_mask = None if mask is None else np.asarray(mask, dtype=bool)[block]
            if sub_mask is None or sub_mask.any():
                p.reset(self._split(state, block), self._split(reference, block), sub_mask)

    def evaluate(self, state, reference, reference_rate=None) -> StackedEvaluation:
        parts = tuple(
            p.evaluate(*(self._split(a, block) for a in (state, reference, reference_rate)))
            for p, block in zip(self.parts, self.blocks)
        )
        joined = (np.concatenate([getattr(ev, n) for ev in parts]) for n in self._SIGNALS)
        return StackedEvaluation(*joined, parts)

    def compute(self, state, reference, reference_rate=None, *, evaluation=None) -> np.ndarray:
        forces = []
        for k, (p, block) in enumerate(zip(self.parts, self.blocks)):
            part_eval = None if evaluation is None else evaluation.parts[k]
            args = (self._split(a, block) for a in (state, reference, reference_rate))
            forces.append(p.compute(*args, evaluation=part_eval))
        return np.concatenate(forces)

    def set_tunables(self, mask=None, **values) -> None:
        if values:
            raise ValueError(
                f"StackedController has no tunables; set the parts' before stacking: "
                f"{sorted(values)}"
            )

    def __repr__(self) -> str:
        return f"StackedController({', '.join(repr(p) for p in self.parts)})"
