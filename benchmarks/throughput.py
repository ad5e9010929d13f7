"""Simulator throughput, every configuration measured side by side in one run.

    python -m benchmarks.throughput          # full run (minutes), writes docs/PERFORMANCE.md
    python -m benchmarks.throughput --quick    # tiny sizes: checks the script, not the speed

Rates are physics substeps per second (1 ms RK4 substeps; an env step is 10 of
them) on one process and one thread. Each rate is the best of a few interleaved rounds,
because the machines are shared: absolute numbers move with the load, the ratios
between rows of one run much less. The memory check runs the vector env for a
million instance-steps and reports RSS and traced (tracemalloc) growth.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import resource
import sys
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import crane_gym
from crane_gym import TABLE2, physics, straight_line
from crane_gym.disturbances import PaperMatchedDisturbance

COMMAND = "python -m benchmarks.throughput"
DEFAULT_OUTPUT = Path(__file__).resolve().parents[1] / "docs" / "PERFORMANCE.md"
SUBSTEPS_PER_STEP = 10
VECTOR_SIZES = (1, 16, 256, 1024)
#: Fractions of the memory run at which RSS and tracemalloc are read.
MEMORY_CHECKPOINTS = (0.1, 0.4, 0.7, 1.0)
#: Targets of issue 5 (checked as ratios of this run where they are ratios).
TARGET_VECTOR_NSSTC_RATE = 1e6
TARGET_VS_NAIVE = 100.0
TARGET_VS_SCALAR = 20.0
TARGET_SCALAR_STEPS = 5000.0


@dataclass
class Sizes:
    block_seconds: float = 0.5
    rounds: int = 8
    naive_instances: int = 16
    ppo_steps: int = 64  # rollout length per env
    ppo_iterations: int = 3
    memory_steps: int = 1000  # x 1024 instances = 1.02 M instance-steps
    memory_envs: int = 1024


QUICK = Sizes(
    block_seconds=0.02,
    rounds=1,
    naive_instances=2,
    ppo_steps=8,
    ppo_iterations=1,
    memory_steps=20,
    memory_envs=16,
)


@dataclass
class Row:
    name: str
    substeps_per_s: float
    note: str = ""

    @property
    def env_steps_per_s(self) -> float:
        return self.substeps_per_s / SUBSTEPS_PER_STEP


def timed_rate(run_block: Callable[[], int], seconds: float) -> float:
    """Substeps/s of repeated ``run_block()`` calls (each returns the substeps it did)."""
    done, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds or done == 0:
        done += run_block()
    return done / elapsed


# The naive reference ------------------------------------------------------------
def naive_rk4_step(p, state: np.ndarray, u: float, dt: float, t: float, d_matched, d_unmatched):
    """Textbook RK4 of the same EOM: build M, c + G per call and ``np.linalg.solve``."""

    def f(s, tt):
        x, v, th, wh, tp, wp = s
        M_hp = p.m_h + p.m_p
        M = np.array(
            [
                [p.m_c + M_hp, M_hp * p.L1 * np.cos(th), p.m_p * p.L2 * np.cos(tp)],
                [M_hp * p.L1 * np.cos(th), M_hp * p.L1**2, p.m_p * p.L1 * p.L2 * np.cos(th - tp)],
                [p.m_p * p.L2 * np.cos(tp), p.m_p * p.L1 * p.L2 * np.cos(th - tp), p.m_p * p.L2**2],
            ]
        )
        friction = (
            p.alpha1 * (np.tanh(p.beta1 * v) - np.tanh(p.beta2 * v))
            + p.alpha2 * np.tanh(p.beta3 * v)
            + p.alpha3 * v
        )
        rhs = np.array(
            [
                u - friction + d_matched(tt)
                + M_hp * p.L1 * np.sin(th) * wh**2 + p.m_p * p.L2 * np.sin(tp) * wp**2,
                -p.m_p * p.L1 * p.L2 * np.sin(th - tp) * wp**2 - M_hp * p.g * p.L1 * np.sin(th),
                p.m_p * p.L1 * p.L2 * np.sin(th - tp) * wh**2 - p.m_p * p.g * p.L2 * np.sin(tp),
            ]
        )  # fmt: skip
        acc = np.linalg.solve(M, rhs) + d_unmatched
        return np.array([v, acc[0], wh, acc[1], wp, acc[2]])

    k1 = f(state, t)
    k2 = f(state + 0.5 * dt * k1, t + 0.5 * dt)
    k3 = f(state + 0.5 * dt * k2, t + 0.5 * dt)
    k4 = f(state + dt * k3, t + dt)
    return state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def naive_agreement() -> float:
    """Max difference of one naive substep from ``physics.rk4_step`` (a sanity check)."""
    rng = np.random.default_rng(0)
    c = physics.coefficients(TABLE2)
    matched = PaperMatchedDisturbance().force
    worst = 0.0
    for _ in range(20):
        s = rng.normal(0, 0.3, 6)
        d = rng.uniform(-0.1, 0.1, 3)
        ref = physics.rk4_step(math, c, tuple(s), 30.0, 0.001, 0.5, matched, tuple(d))
        got = naive_rk4_step(TABLE2, s, 30.0, 0.001, 0.5, matched, d)
        worst = max(worst, float(np.max(np.abs(got - np.array(ref)))))
    return worst


def naive_runner(sizes: Sizes) -> Callable[[], int]:
    n = sizes.naive_instances
    rng = np.random.default_rng(0)
    states = [rng.uniform(-0.02, 0.02, 6) for _ in range(n)]
    matched = PaperMatchedDisturbance().force
    d = np.zeros(3)
    clock = [0.0]

    def block():
        t = clock[0]
        for i in range(n):  # per-instance Python loop
            states[i] = naive_rk4_step(TABLE2, states[i], 10.0, 0.001, t, matched, d)
        clock[0] = t + 0.001
        return n

    return block


# Envs -----------------------------------------------------------------------------
def scalar_runner(env_id: str, **kwargs) -> Callable[[], int]:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)

    def block():
        for _ in range(20):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        return 20 * SUBSTEPS_PER_STEP

    return block


def vector_runner(env_id: str, num_envs: int) -> Callable[[], int]:
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    actions = np.zeros(env.action_space.shape, dtype=np.float32)
    steps = max(1, 64 // num_envs)

    def block():
        for _ in range(steps):
            env.step(actions)
        return steps * num_envs * SUBSTEPS_PER_STEP

    return block


def measure_ppo(use_adapter: bool, sizes: Sizes, n_envs: int = 16) -> float:
    """End-to-end PPO (rollouts + updates) env steps/s x 10 substeps, one torch thread."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from crane_gym.sb3 import make_sb3_vec_env

    torch.set_num_threads(1)
    if use_adapter:
        env = make_sb3_vec_env("DPCrane-v0", n_envs=n_envs, seed=0)
    else:
        env = make_vec_env("DPCrane-v0", n_envs=n_envs, seed=0)
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=sizes.ppo_steps,
        batch_size=min(256, sizes.ppo_steps * n_envs),
        n_epochs=2,
        seed=0,
        device="cpu",
    )
    per_iteration = sizes.ppo_steps * n_envs
    model.learn(per_iteration)  # warm-up
    start = time.perf_counter()
    model.learn(per_iteration * sizes.ppo_iterations, reset_num_timesteps=False)
    elapsed = time.perf_counter() - start
    env.close()
    return per_iteration * sizes.ppo_iterations * SUBSTEPS_PER_STEP / elapsed


# Memory -----------------------------------------------------------------------------
def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20


# Kernels ------------------------------------------------------------------------------
@dataclass
class KernelCost:
    name: str
    traced_us: float  # one call over the whole batch
    generic_us: float | None  # the same computation by the generic physics code


def kernel_runners(n: int) -> list[tuple[str, Callable[[], object], Callable[[], object] | None]]:
    """``(name, traced call, generic call)`` on one batch of ``n`` cranes near rest."""
    from baselines import make_controller

    rng = np.random.default_rng(0)
    state = rng.uniform(-0.02, 0.02, (6, n))
    u, t = np.full(n, 10.0), np.zeros(n)
    d = rng.uniform(-0.1, 0.1, (3, n))
    matched = PaperMatchedDisturbance().force
    c = physics.coefficients(TABLE2)
    stepper = straight_line.BatchedRK4(c, n)
    controller = make_controller("nsstc", num_envs=n)
    reference = np.zeros((n, 6))
    reference[:, 0] = 1.0
    controller.reset(state.T, reference)
    model, components = controller.model, tuple(state[1:])
    return [
        (
            "RK4 substep (`BatchedRK4.step_array`)",
            lambda: stepper.step_array(state, u, 0.001, t, matched, d),
            lambda: physics.rk4_step(np, c, tuple(state), u, 0.001, t, matched, tuple(d)),
        ),
        (
            "controller model, Gamma B(X) and Gamma f(X) (`BatchedFunction`)",
            lambda: model(*components),
            lambda: model.fn(np, model.coefs, *components),
        ),
        (
            "NSSTC control step (`NSSTC.compute`, model included)",
            lambda: controller.compute(state.T, reference),
            None,
        ),
    ]


def measure_kernels(sizes: Sizes, n: int) -> list[KernelCost]:
    """Microseconds per call, best of ``sizes.rounds`` interleaved rounds."""
    plans = kernel_runners(n)
    best: dict[tuple[int, int], float] = {}
    for _ in range(sizes.rounds):
        for i, (_, *calls) in enumerate(plans):
            for j, call in enumerate(calls):
                if call is None:
                    continue
                calls_done, start = 0, time.perf_counter()
                while (elapsed := time.perf_counter() - start) < sizes.block_seconds / 4:
                    call()
                    calls_done += 1
                us = 1e6 * elapsed / max(calls_done, 1)
                best[i, j] = min(best.get((i, j), math.inf), us)
    return [KernelCost(name, best[i, 0], best.get((i, 1))) for i, (name, *_) in enumerate(plans)]


def measure_memory(sizes: Sizes) -> dict[str, float]:
    """Vector env over ``memory_steps x memory_envs`` instance-steps, random actions with
    terminations and autoresets; RSS and tracemalloc at a tenth of the way and at the end."""
    env = gym.make_vec(
        "DPCrane-v0",
        num_envs=sizes.memory_envs,
        vectorization_mode="vector_entry_point",
        episode_duration=0.5,  # frequent autoresets
    )
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    marks = sorted({max(1, round(f * sizes.memory_steps)) for f in MEMORY_CHECKPOINTS})
    tracemalloc.start()
    checkpoints = []
    for step in range(sizes.memory_steps):
        env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
        if step + 1 in marks:
            traced = tracemalloc.get_traced_memory()[0] / 2**20
            checkpoints.append((step + 1, rss_mib(), traced))
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    env.close()
    return {
        "instance_steps": sizes.memory_steps * sizes.memory_envs,
        "envs": sizes.memory_envs,
        "checkpoints": checkpoints,
        "rss_start": checkpoints[0][1],
        "rss_end": checkpoints[-1][1],
        "traced_start": checkpoints[0][2],
        "traced_end": checkpoints[-1][2],
        "traced_peak": peak,
    }


# The run ------------------------------------------------------------------------------
def run(sizes: Sizes, with_ppo: bool = True, with_memory: bool = True):
    """All rates of one run. The simulator rows are measured in interleaved rounds
    (every configuration once per round, best round kept), so a burst of load from
    other jobs hits them all alike; then PPO end to end and the memory check."""
    plans: list[tuple[str, Callable[[], Callable[[], int]], str]] = [
        (NAIVE, lambda: naive_runner(sizes), f"{sizes.naive_instances} instances"),
        (SCALAR, lambda: scalar_runner("DPCrane-v0"), "straight-line RK4"),
        (SCALAR_NSSTC, lambda: scalar_runner("DPCraneResidual-v0"), "controller at 1 kHz"),
    ]
    for n in VECTOR_SIZES:
        plans.append((vector_name(n, False), lambda n=n: vector_runner("DPCrane-v0", n), ""))
    for n in VECTOR_SIZES:
        plans.append(
            (
                vector_name(n, True),
                lambda n=n: vector_runner("DPCraneResidual-v0", n),
                "controller at 1 kHz",
            )
        )
    runners = []
    for name, build, note in tqdm(plans, desc="build + warm up", unit="config"):
        block = build()
        block()  # warm-up: first-call allocations
        runners.append((name, block, note))
    best = {name: 0.0 for name, _, _ in runners}
    for _ in tqdm(range(sizes.rounds), desc="timed rounds", unit="round"):
        for name, block, _ in runners:
            best[name] = max(best[name], timed_rate(block, sizes.block_seconds))
    rows = [Row(name, best[name], note) for name, _, note in runners]
    if with_ppo:
        for use_adapter, name in ((False, PPO_DUMMY), (True, PPO_ADAPTER)):
            rows.append(Row(name, measure_ppo(use_adapter, sizes), "end to end"))
    kernels = measure_kernels(sizes, VECTOR_SIZES[-1])
    memory = measure_memory(sizes) if with_memory else None
    return rows, kernels, memory


NAIVE = "naive reference (per-instance loop, np.linalg.solve)"
SCALAR = "scalar env DPCrane-v0"
SCALAR_NSSTC = "scalar env + NSSTC (DPCraneResidual-v0)"
PPO_DUMMY = "SB3 PPO, DummyVecEnv of scalar envs, n_envs=16"
PPO_ADAPTER = "SB3 PPO, SB3VecEnv adapter, n_envs=16"


def vector_name(n: int, nsstc: bool) -> str:
    if nsstc:
        return f"vector env + NSSTC (DPCraneResidual-v0), N={n}"
    return f"vector env DPCrane-v0, N={n}"


def ratios(rows: list[Row]) -> list[tuple[str, float, float | None]]:
    """(description, value, target or None) for the issue's targets."""
    by = {r.name: r.substeps_per_s for r in rows}
    naive, scalar, scalar_nsstc = by[NAIVE], by[SCALAR], by[SCALAR_NSSTC]
    big = by[vector_name(VECTOR_SIZES[-1], True)]
    big_plain = by[vector_name(VECTOR_SIZES[-1], False)]
    out = [
        (f"vector + NSSTC N={VECTOR_SIZES[-1]}: substeps/s", big, TARGET_VECTOR_NSSTC_RATE),
        ("  / naive reference", big / naive, TARGET_VS_NAIVE),
        ("  / scalar env", big / scalar, TARGET_VS_SCALAR),
        ("  / scalar env + NSSTC", big / scalar_nsstc, None),
        (f"vector N={VECTOR_SIZES[-1]} (no controller) / scalar env", big_plain / scalar, None),
        ("scalar env: env steps/s", scalar / SUBSTEPS_PER_STEP, TARGET_SCALAR_STEPS),
        ("scalar env / naive reference", scalar / naive, None),
    ]
    if PPO_ADAPTER in by and PPO_DUMMY in by:
        out.append(("PPO training: adapter / DummyVecEnv", by[PPO_ADAPTER] / by[PPO_DUMMY], None))
    return out


def where_time_goes(rows: list[Row], kernels: list[KernelCost]) -> list[str]:
    """Generated sentences and a table on per-substep costs (no number typed by hand)."""
    by = {r.name: r.substeps_per_s for r in rows}
    n = VECTOR_SIZES[-1]
    plain, nsstc = by[vector_name(n, False)], by[vector_name(n, True)]
    per_plain, per_nsstc = 1e6 / plain, 1e6 / nsstc  # microseconds per instance-substep
    small = by[vector_name(VECTOR_SIZES[0], False)]
    batch_us = n * per_nsstc
    rk4, _, control = (k.traced_us for k in kernels)
    lines = [
        f"At N={n} one instance-substep costs {per_plain:.2f} us without a controller and "
        f"{per_nsstc:.2f} us with NSSTC. Every cost is NumPy calls over (N,) arrays, paid "
        f"once per substep for all instances: at N={VECTOR_SIZES[0]} a substep costs "
        f"{1e6 / small:.0f} us, almost all of it per-call overhead, which N={n} amortises. "
        f"The naive reference spends {1e6 / by[NAIVE]:.0f} us per substep, the scalar env "
        f"{1e6 / by[SCALAR]:.1f} us (straight-line RK4 traced from `physics.py`, see "
        "`crane_gym/straight_line.py`).",
        "",
        f"The pieces of one substep of the N={n} NSSTC row ({batch_us:.0f} us for the whole "
        f"batch), timed alone in the same run: the RK4 substep {rk4:.0f} us "
        f"({100 * rk4 / batch_us:.0f}%), the controller step {control:.0f} us "
        f"({100 * control / batch_us:.0f}%); the rest "
        f"({100 * max(batch_us - rk4 - control, 0.0) / batch_us:.0f}%) is the disturbances, "
        "the input and finiteness checks and, once per env step, the observation, reward "
        "and info. The traced kernels against the same computation written generically "
        "in `physics.py` (one NumPy call per operation, fresh temporaries):",
        "",
        f"| kernel, N={n} | traced [us/call] | generic [us/call] | speed-up |",
        "|---|---:|---:|---:|",
    ]
    for k in kernels:
        generic = "-" if k.generic_us is None else f"{k.generic_us:.0f}"
        ratio = "-" if k.generic_us is None else f"{k.generic_us / k.traced_us:.2f}"
        lines.append(f"| {k.name} | {k.traced_us:.0f} | {generic} | {ratio} |")
    return lines


def fmt_rate(x: float) -> str:
    return f"{x:,.0f}"


def render_markdown(rows, kernels, memory, checks, meta) -> str:
    lines = [
        "# Performance",
        "",
        f"Generated by `{COMMAND}` ({meta['mode']} run, {meta['date']}); do not edit by hand.",
        "",
        f"Machine: {meta['cpu']}, {meta['cores']} cores shared with other jobs "
        f"(load average {meta['load_start']} at the start, {meta['load_end']} at the end); "
        f"Python {meta['python']}, NumPy {np.__version__}, crane-gym {crane_gym.__version__}. "
        "Everything runs in one process on one thread. The simulator rows are timed in "
        f"{meta['rounds']} interleaved rounds (each configuration once per round, the best "
        "round kept), so a burst of load from other jobs hits all rows alike. On a shared "
        "machine the absolute rates move with the load; compare the ratios, which come "
        "from the same run.",
        "",
        "A substep is one 1 ms RK4 step of one crane; an env step is "
        f'{SUBSTEPS_PER_STEP} substeps. "+ NSSTC" runs the batched NSSTC-ISM controller '
        "at every substep (`DPCraneResidual-v0` with zero residual). PPO rows are "
        "end-to-end training (rollouts and gradient updates) with SB3 defaults except "
        "`n_steps`, `n_epochs=2`.",
        "",
        "| configuration | substeps/s | env steps/s | note |",
        "|---|---:|---:|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.name} | {fmt_rate(r.substeps_per_s)} | "
            f"{fmt_rate(r.env_steps_per_s)} | {r.note} |"
        )
    lines += [
        "",
        "## Ratios and targets",
        "",
        "| quantity | value | target | met |",
        "|---|---:|---:|---|",
    ]
    for name, value, target in checks:
        shown = fmt_rate(value) if value >= 1000 else f"{value:.2f}"
        if target is None:
            lines.append(f"| {name.strip()} | {shown} | - | - |")
        else:
            tshown = fmt_rate(target) if target >= 1000 else f"{target:g}"
            lines.append(
                f"| {name.strip()} | {shown} | {tshown} | {'yes' if value >= target else 'no'} |"
            )
    lines += [
        "",
        f"The naive reference agrees with `physics.rk4_step` to {meta['naive_agreement']:.1e} "
        "per substep (it is the same model, written the textbook way).",
        "",
        "## Where the time goes",
        "",
        *where_time_goes(rows, kernels),
    ]
    if memory is not None:
        lines += [
            "",
            "## Memory",
            "",
            f"The vector env ran {memory['instance_steps']:,} instance-steps (random actions, "
            "0.5 s episodes, so many autoresets). Memory at steps of the run (RSS is the "
            "whole process's, everything loaded before included):",
            "",
            *_memory_table(memory),
            "",
            f"tracemalloc peak: {memory['traced_peak']:.2f} MiB. From step "
            f"{memory['checkpoints'][1][0]:,} to the end RSS changed by "
            f"{memory['checkpoints'][-1][1] - memory['checkpoints'][1][1]:+.2f} MiB and "
            f"tracemalloc by {memory['checkpoints'][-1][2] - memory['checkpoints'][1][2]:+.3f} "
            "MiB; what grows before that is warm-up (allocator pools, first autoresets).",
        ]
    return "\n".join(lines) + "\n"


def _memory_table(memory) -> list[str]:
    steps = [f"step {k:,}" for k, _, _ in memory["checkpoints"]]
    rss = [f"{r:.1f}" for _, r, _ in memory["checkpoints"]]
    traced = [f"{t:.2f}" for _, _, t in memory["checkpoints"]]
    return [
        f"| measure ({memory['envs']} envs) | " + " | ".join(steps) + " |",
        "|---|" + "---:|" * len(steps),
        "| RSS [MiB] | " + " | ".join(rss) + " |",
        "| tracemalloc current [MiB] | " + " | ".join(traced) + " |",
    ]


def print_table(rows, checks, kernels, memory) -> None:
    width = max(len(r.name) for r in rows)
    print(f"\n{'configuration':<{width}}  {'substeps/s':>14}  {'env steps/s':>12}")
    for r in rows:
        print(
            f"{r.name:<{width}}  {fmt_rate(r.substeps_per_s):>14}  "
            f"{fmt_rate(r.env_steps_per_s):>12}"
        )
    print("\nratios and targets:")
    for name, value, target in checks:
        verdict = "met" if target is not None and value >= target else "NOT met"
        mark = "" if target is None else f" (target {target:g}: {verdict})"
        print(f"  {name:<48} {value:,.2f}{mark}")
    print(f"\nkernels at N={VECTOR_SIZES[-1]} [us/call]: traced (generic)")
    for k in kernels:
        generic = "" if k.generic_us is None else f" ({k.generic_us:.0f})"
        print(f"  {k.name:<64} {k.traced_us:.0f}{generic}")
    if memory is not None:
        print(
            f"\nmemory over {memory['instance_steps']:,} instance-steps: RSS "
            f"{memory['rss_start']:.1f} -> {memory['rss_end']:.1f} MiB, traced "
            f"{memory['traced_start']:.2f} -> {memory['traced_end']:.2f} MiB"
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes (checks the script only)")
    parser.add_argument(
        "--output",
        type=Path,
        default=None,
        help=f"markdown file (default {DEFAULT_OUTPUT}; quick: none)",
    )
    parser.add_argument("--no-ppo", action="store_true", help="skip the PPO rows")
    parser.add_argument("--no-memory", action="store_true", help="skip the memory check")
    args = parser.parse_args(argv)
    sizes = QUICK if args.quick else Sizes()
    output = args.output if args.output is not None else (None if args.quick else DEFAULT_OUTPUT)
    load_start = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    rows, kernels, memory = run(sizes, with_ppo=not args.no_ppo, with_memory=not args.no_memory)
    checks = ratios(rows)
    print_table(rows, checks, kernels, memory)
    meta = {
        "mode": "quick" if args.quick else "full",
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": platform.processor() or _cpu_model(),
        "cores": os.cpu_count(),
        "load_start": load_start,
        "load_end": ", ".join(f"{x:.2f}" for x in os.getloadavg()),
        "python": platform.python_version(),
        "rounds": sizes.rounds,
        "naive_agreement": naive_agreement(),
    }
    if output is not None:
        output.parent.mkdir(parents=True, exist_ok=True)
        output.write_text(render_markdown(rows, kernels, memory, checks, meta))
        print(f"\nwrote {output}")
    return 0


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


if __name__ == "__main__":
    sys.exit(main())
