"""The runs beyond the paper's three controllers with Table 3's ``F``: the classical
baselines (``lqr``, ``lqi``, ``pd``, ``zvd``) and the paper's family on the designed
surface (``surface="designed"``: ``F`` by LQR on ``(A_lin, B0)``).

Every :class:`Variant` runs in two stacked batches (``baselines.simulate`` with a
:class:`~tools.reproduction.stacked.StackedController`), one with the paper's
disturbances and one with the unmatched disturbance ablated, each holding seed 0
and the other seeds of both cases; seed 0 is the table and figure run (the batched
simulator agrees with ``DPCraneEnv``: :func:`env_states` runs the env for that
check). The first batch also holds the other seeds of the paper's three with Table
3's F; NSSTC's ablated runs, on either surface, also hold seed-0 runs with its four
lambdas scaled by :data:`LAMBDA_SCALES`: the switching gains barely move the motion,
``F`` does. :func:`jobs` lists the runs, :func:`assemble` files their results into the
:class:`~tools.reproduction.results.Results`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from baselines import CLASSICAL_CONTROLLERS, PAPER_CONTROLLERS, TABLE3_NSSTC, make_controller
from baselines.design import designed_surface
from baselines.simulate import BatchRecord, simulate
from crane_gym import physics
from crane_gym.params import TABLE2

from .jobs import Job
from .runs import (
    CASES,
    LABELS,
    NAMES,
    TARGET,
    measure,
    min_gamma_b,
    one_run,
    run_env,
)
from .stacked import StackedController

if TYPE_CHECKING:
    from .results import Results, Settings

#: NSSTC's switching gains, scaled together in the ablated batches.
LAMBDAS = ("lambda1", "lambda2", "lambda3", "lambda4")
LAMBDA_SCALES = (0.5, 2.0)
#: Duration [s] of the env runs the batched seed-0 runs are checked against.
AGREEMENT_DURATION = 2.0


@dataclass(frozen=True)
class Variant:
    """A controller by name, on Table 3's surface or a named preset of
    ``make_controller(..., surface=)`` (the paper's family only)."""

    controller: str
    surface: str = "table3"

    @property
    def key(self) -> str:
        return self.controller if self.surface == "table3" else f"{self.controller}-{self.surface}"

    @property
    def label(self) -> str:
        base = LABELS.get(self.controller, self.controller.upper())
        return base if self.surface == "table3" else f"{base} ({self.surface} F)"

    @property
    def has_xi(self) -> bool:
        """Whether the controller has a sliding variable (the classical ones do not)."""
        return self.controller in PAPER_CONTROLLERS

    @property
    def controller_kwargs(self) -> dict:
        return {} if self.surface == "table3" else {"surface": self.surface}


CLASSICAL = tuple(Variant(n) for n in CLASSICAL_CONTROLLERS)
DESIGNED = tuple(Variant(n, "designed") for n in NAMES)
#: The paper's three with Table 3's F: their other seeds (the claims' counts) run in
#: the stacked batch with the paper's disturbances; NSSTC's ablated batch carries the
#: lambda-scaled runs.
TABLE3 = tuple(Variant(n) for n in NAMES)
TABLE3_NSSTC_VARIANT = Variant("nsstc")
#: What the comparison adds next to the paper's three: NSSTC on the designed surface
#: and the classical baselines.
COMPARED = (Variant("nsstc", "designed"), *CLASSICAL)
#: Every variant with its own batches and env check.
VARIANTS = (*DESIGNED, *CLASSICAL)


@dataclass
class VariantBatch:
    """The metrics of one batch, keyed ``(case, seed, lambda scale)``, and the seed-0
    runs as one-run records keyed ``(case, lambda scale)``."""

    variant: Variant
    unmatched: bool
    seeds: tuple[int, ...]  # the other seeds (seed 0 is in every batch)
    metrics: dict
    records: dict[tuple[str, float], BatchRecord]

    def seed0(self, case: str, scale: float = 1.0) -> dict:
        return self.metrics[(case, 0, scale)]

    def others(self, case: str) -> list[dict]:
        """The metrics of the other seeds, in ``seeds`` order."""
        return [self.metrics[(case, seed, 1.0)] for seed in self.seeds]


@dataclass(frozen=True)
class Block:
    """One variant's part of a stacked batch: both cases on seed 0 and ``seeds``, plus
    seed 0 with the lambdas scaled by each of ``lambda_scales``."""

    variant: Variant
    seeds: tuple[int, ...]
    lambda_scales: tuple[float, ...] = ()

    @property
    def instances(self) -> list[tuple[str, int, float]]:
        """``(case, seed, lambda scale)`` of each row, in order."""
        rows = [(case, seed, 1.0) for case in CASES for seed in (0, *self.seeds)]
        return rows + [(case, 0, scale) for case in CASES for scale in self.lambda_scales]

    def controller(self):
        v, instances = self.variant, self.instances
        ctrl = make_controller(v.controller, num_envs=len(instances), **v.controller_kwargs)
        if self.lambda_scales:
            scales = np.array([scale for *_, scale in instances])
            ctrl.set_tunables(**{lam: getattr(ctrl.params, lam) * scales for lam in LAMBDAS})
        return ctrl


def run_stack(blocks: tuple[Block, ...], unmatched: bool, duration: float) -> list[VariantBatch]:
    """Every block in one batch (:class:`~tools.reproduction.stacked.StackedController`);
    one :class:`VariantBatch` per block."""
    instances = [inst for block in blocks for inst in block.instances]
    stack = StackedController([block.controller() for block in blocks])
    rec = simulate(
        stack,
        [CASES[case] for case, _, _ in instances],
        target=TARGET,
        duration=duration,
        seeds=[seed for _, seed, _ in instances],
        unmatched=unmatched,
    )
    out = []
    for block, rows in zip(blocks, stack.blocks):
        found, records = {}, {}
        for i, (case, seed, scale) in enumerate(block.instances, start=rows.start):
            u_sw = rec.u_sw[i] if block.variant.has_xi else None
            found[(case, seed, scale)] = measure(rec.trajectory(i), u_sw)
            if seed == 0:
                records[(case, scale)] = one_run(rec, i)
        out.append(VariantBatch(block.variant, unmatched, block.seeds, found, records))
    return out


def env_states(variant: Variant, duration: float) -> dict[str, np.ndarray]:
    """``case -> (T, 6)`` states of ``variant`` in ``DPCraneEnv`` (seed 0)."""
    return {
        case: run_env(
            variant.controller, x0, duration=duration, controller_kwargs=variant.controller_kwargs
        ).state[0]
        for case, x0 in CASES.items()
    }


def blocks(s: Settings, unmatched: bool) -> tuple[Block, ...]:
    """The blocks of one stacked batch: every variant; with the paper's disturbances
    also the paper's three with Table 3's F; without the unmatched disturbance NSSTC
    (either surface) also with scaled lambdas."""

    def scales(v):
        return () if unmatched or v.controller != "nsstc" else LAMBDA_SCALES

    extra = TABLE3 if unmatched else (TABLE3_NSSTC_VARIANT,)
    return tuple(Block(v, tuple(s.seeds), scales(v)) for v in (*VARIANTS, *extra))


def jobs(s: Settings) -> dict:
    """The two stacked batches (longest first) and the env checks."""
    out = {
        ("stack", unmatched): Job(run_stack, (blocks(s, unmatched), unmatched, s.duration))
        for unmatched in (True, False)
    }
    duration = min(AGREEMENT_DURATION, s.duration)
    for v in VARIANTS:
        out[("variant-env", v.key)] = Job(env_states, (v, duration))
    return out


def agreement(batches: dict, done: dict) -> float:
    """Max state difference of the batched seed-0 runs from the env runs."""
    worst = 0.0
    for v in VARIANTS:
        for case, env_state in done[("variant-env", v.key)].items():
            batch_state = batches[(v.key, True)].records[(case, 1.0)].state[0, : len(env_state)]
            worst = max(worst, float(np.max(np.abs(batch_state - env_state))))
    return worst


def surface_eigs() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``surface -> (F, eig(A_lin - B0 F))`` for Table 3's ``F`` and the designed one,
    on the nominal Table 2 model."""
    A_lin, B0 = physics.linearize(TABLE2)
    gains = {
        "table3": np.array(TABLE3_NSSTC.surface.F),
        "designed": np.array(designed_surface(TABLE2).F),
    }
    return {k: (F, np.linalg.eigvals(A_lin - np.outer(B0, F))) for k, F in gains.items()}


def facts(out: Results) -> dict:
    """The designs and derived numbers the new sections quote, computed here."""
    classical = {v.key: make_controller(v.controller) for v in CLASSICAL}
    designed_runs = [
        batch.records[(case, 1.0)]
        for (key, _), batch in out.variants.items()
        if key in {v.key for v in DESIGNED}
        for case in CASES
    ]
    any_run = next(iter(out.runs.values()))
    return {
        "surfaces": surface_eigs(),
        "K": {k: np.array(c.K) for k, c in classical.items()},
        "poles": {k: np.array(c.poles) for k, c in classical.items()},
        "integral_gain": classical["lqi"].integral_gain,
        "shaper_span": float(classical["zvd"].impulse_times[-1]),
        "shaper_modes": classical["zvd"].modes,
        "matched_mean": float(np.mean(any_run.matched)),
        "designed_min_gamma_b": min_gamma_b(designed_runs),
        "designed_gamma_b0": make_controller("nsstc", surface="designed").gamma_b0,
    }


def assemble(out: Results, done: dict) -> None:
    """File the batches into ``out.variants``; the env check and the facts."""
    out.variants = {
        (batch.variant.key, batch.unmatched): batch
        for key, batches in done.items()
        if key[0] == "stack"
        for batch in batches
    }
    out.variant_agreement = agreement(out.variants, done)
    out.variant_facts = facts(out)
