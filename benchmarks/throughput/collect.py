"""The timings of docs/PERFORMANCE.md, as data: the naive reference, the scalar and
vector envs (with and without the in-loop NSSTC controller, N = 1 to 1024) in
interleaved rounds, SB3 PPO end to end (DummyVecEnv against the native adapter), the
traced kernels against the generic physics code, a million-instance-step memory
check, and the benchmark itself (``agents.benchmark``: episodes/s of its vector and
scalar paths). :func:`run` returns ``(rows, kernels, memory, episode_rates)``;
nothing here formats text."""

from __future__ import annotations

import math
import resource
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from agents import ZOO_DIR
from crane_gym import TABLE2, physics, straight_line
from crane_gym.disturbances import PaperMatchedDisturbance

from .headline import HEADLINE_ENVS, SUBSTEPS_PER_STEP, scalar_runner, timed_rate, vector_runner
from .naive import naive_runner

VECTOR_SIZES = (1, 16, 256, HEADLINE_ENVS)
#: Fractions of the memory run at which RSS and tracemalloc are read.
MEMORY_CHECKPOINTS = (0.1, 0.4, 0.7, 1.0)

NAIVE = "naive reference (per-instance loop, np.linalg.solve)"
SCALAR = "scalar env DPCrane-v0"
SCALAR_NSSTC = "scalar env + NSSTC (DPCraneResidual-v0)"
PPO_DUMMY = "SB3 PPO, DummyVecEnv of scalar envs, n_envs=16"
PPO_ADAPTER = "SB3 PPO, SB3VecEnv adapter, n_envs=16"


def vector_name(n: int, nsstc: bool) -> str:
    if nsstc:
        return f"vector env + NSSTC (DPCraneResidual-v0), N={n}"
    return f"vector env DPCrane-v0, N={n}"


@dataclass(frozen=True)
class Sizes:
    block_seconds: float = 0.5
    rounds: int = 8
    naive_instances: int = 16
    ppo_steps: int = 64  # rollout length per env
    ppo_iterations: int = 3
    memory_steps: int = 1000  # x 1024 instances = 1.02 M instance-steps
    memory_envs: int = 1024
    # The benchmark rows: episodes of the vector path (one batch, as the results preset)
    # and of the scalar path, in interleaved rounds; None: full-length episodes.
    benchmark_vector_episodes: int = 100
    benchmark_scalar_episodes: int = 2
    benchmark_rounds: int = 2
    benchmark_duration: float | None = None


QUICK = Sizes(
    block_seconds=0.02,
    rounds=1,
    naive_instances=2,
    ppo_steps=8,
    ppo_iterations=1,
    memory_steps=20,
    memory_envs=16,
    benchmark_vector_episodes=4,
    benchmark_scalar_episodes=1,
    benchmark_rounds=1,
    benchmark_duration=0.2,
)


@dataclass
class Row:
    name: str
    substeps_per_s: float
    note: str = ""

    @property
    def env_steps_per_s(self) -> float:
        return self.substeps_per_s / SUBSTEPS_PER_STEP


@dataclass
class KernelCost:
    name: str
    traced_us: float  # one call over the whole batch
    generic_us: float | None  # the same computation by the generic physics code


# Envs -----------------------------------------------------------------------------------
def simulator_plans(sizes: Sizes) -> list[tuple[str, Callable[[], Callable[[], int]], str]]:
    """``(row name, build the timing block, note)`` of every simulator row."""
    plans = [
        (NAIVE, partial(naive_runner, sizes.naive_instances), f"{sizes.naive_instances} instances"),
        (SCALAR, partial(scalar_runner, "DPCrane-v0"), "straight-line RK4"),
        (SCALAR_NSSTC, partial(scalar_runner, "DPCraneResidual-v0"), "controller at 1 kHz"),
    ]
    plans += [
        (vector_name(n, False), partial(vector_runner, "DPCrane-v0", n), "") for n in VECTOR_SIZES
    ]
    plans += [
        (
            vector_name(n, True),
            partial(vector_runner, "DPCraneResidual-v0", n),
            "controller at 1 kHz",
        )
        for n in VECTOR_SIZES
    ]
    return plans


def measure_simulators(sizes: Sizes) -> list[Row]:
    """Every simulator row in interleaved rounds (each once per round, best kept), so a
    burst of load from other jobs hits them all alike."""
    runners = []
    for name, build, note in tqdm(simulator_plans(sizes), desc="build + warm up", unit="config"):
        block = build()
        block()  # warm-up: first-call allocations
        runners.append((name, block, note))
    best = {name: 0.0 for name, _, _ in runners}
    for _ in tqdm(range(sizes.rounds), desc="timed rounds", unit="round"):
        for name, block, _ in runners:
            best[name] = max(best[name], timed_rate(block, sizes.block_seconds))
    return [Row(name, best[name], note) for name, _, note in runners]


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


# Kernels ------------------------------------------------------------------------------------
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


def microseconds_per_call(call: Callable[[], object], seconds: float) -> float:
    calls, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds:
        call()
        calls += 1
    return 1e6 * elapsed / max(calls, 1)


def measure_kernels(sizes: Sizes, n: int) -> list[KernelCost]:
    """Microseconds per call, best of ``sizes.rounds`` interleaved rounds."""
    plans = kernel_runners(n)
    best: dict[tuple[int, int], float] = {}
    for _ in range(sizes.rounds):
        for i, (_, *calls) in enumerate(plans):
            for j, call in enumerate(calls):
                if call is not None:
                    us = microseconds_per_call(call, sizes.block_seconds / 4)
                    best[i, j] = min(best.get((i, j), math.inf), us)
    return [KernelCost(name, best[i, 0], best.get((i, 1))) for i, (name, *_) in enumerate(plans)]


# Memory -------------------------------------------------------------------------------------
def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 2**20


def measure_memory(sizes: Sizes) -> dict[str, float]:
    """Vector env over ``memory_steps x memory_envs`` instance-steps, random actions with
    terminations and autoresets; RSS and tracemalloc at :data:`MEMORY_CHECKPOINTS`."""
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


# The benchmark itself ------------------------------------------------------------------------
#: ``(row label, policy spec)`` of the benchmark rows: a paper controller and a shipped agent.
BENCHMARK_POLICIES = (
    ("NSSTC (paper controller)", "nsstc"),
    ("shipped tuning agent", str(ZOO_DIR / "DPCraneTuning-v0")),
)
#: The scenario of the benchmark rows (one of the results preset's).
BENCHMARK_SCENARIO = "paper-zero"
BENCHMARK_PATHS = ("vector", "scalar")


@dataclass
class EpisodeRate:
    """Episodes/s of ``agents.benchmark.run_plan`` on one path (policy loading and the
    metrics included)."""

    policy: str
    path: str  # "vector" (one batch) or "scalar" (one episode at a time)
    episodes: int
    episodes_per_s: float


def _benchmark_plan(policy: str, path: str, sizes: Sizes):
    from agents.benchmark import plan_benchmark
    from agents.policies import load_policy_spec

    vector = path == "vector"
    episodes = sizes.benchmark_vector_episodes if vector else sizes.benchmark_scalar_episodes
    return plan_benchmark([load_policy_spec(policy)], [BENCHMARK_SCENARIO], episodes,
                          duration=sizes.benchmark_duration, scalar=not vector)  # fmt: skip


def measure_benchmark(sizes: Sizes) -> list[EpisodeRate]:
    """Episodes/s of the benchmark's vector and scalar paths for each of
    :data:`BENCHMARK_POLICIES`, in interleaved rounds (best kept), one torch thread as
    ``agents.benchmark`` uses by default."""
    import torch

    from agents.benchmark import run_plan

    torch.set_num_threads(1)
    plans = {
        (label, path): _benchmark_plan(policy, path, sizes)
        for label, policy in BENCHMARK_POLICIES
        for path in BENCHMARK_PATHS
    }
    for plan in plans.values():
        plan.specs[0].build()  # warm-up: first imports (torch, SB3) and file caches
    best = dict.fromkeys(plans, 0.0)
    for _ in tqdm(range(sizes.benchmark_rounds), desc="benchmark rounds", unit="round"):
        for key, plan in plans.items():
            start = time.perf_counter()
            run_plan(plan, progress=False)
            best[key] = max(best[key], len(plan.seeds) / (time.perf_counter() - start))
    return [EpisodeRate(label, path, len(plans[label, path].seeds), best[label, path])
            for label, path in plans]  # fmt: skip


# The run --------------------------------------------------------------------------------------
def run(sizes: Sizes, with_ppo: bool = True, with_memory: bool = True):
    """All timings of one run: the simulator rows, then PPO end to end, the kernels,
    the memory check and the benchmark rows."""
    rows = measure_simulators(sizes)
    if with_ppo:
        for use_adapter, name in ((False, PPO_DUMMY), (True, PPO_ADAPTER)):
            rows.append(Row(name, measure_ppo(use_adapter, sizes), "end to end"))
    kernels = measure_kernels(sizes, VECTOR_SIZES[-1])
    memory = measure_memory(sizes) if with_memory else None
    return rows, kernels, memory, measure_benchmark(sizes)
