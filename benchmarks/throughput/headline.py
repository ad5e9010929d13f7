"""The timing loops of the env rows, self-contained so that one file times any revision.

It imports only Gymnasium, NumPy and ``crane_gym`` (for its registered ids) and uses
only ``gym.make``, ``gym.make_vec(..., vectorization_mode="vector_entry_point")`` and
``env.step``: APIs every revision with the native vector env has. ``collect`` builds
its scalar and vector rows from :func:`scalar_runner` and :func:`vector_runner`;
``python -m benchmarks.throughput --against REV`` runs this file as a child process
per side (``PYTHONPATH`` set to that side's tree), which builds and warms up the
:data:`HEADLINES`, prints a ``ready`` line, and then answers each JSON request
``{"seconds": s}`` on stdin with one line of substeps/s per headline (``{"quit": true}``
ends it). Protocol lines on stdout start with :data:`PREFIX`.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import crane_gym  # registers the ids

#: Substeps per env step (1 ms RK4 substeps, 10 ms control period) in every row.
SUBSTEPS_PER_STEP = 10
#: The batch size of the headline vector row.
HEADLINE_ENVS = 1024
#: Marks the child's protocol lines (anything else on stdout is ignored).
PREFIX = "HEADLINE "


def timed_rate(run_block: Callable[[], int], seconds: float) -> float:
    """Substeps/s of repeated ``run_block()`` calls (each returns the substeps it did)."""
    done, start = 0, time.perf_counter()
    while (elapsed := time.perf_counter() - start) < seconds or done == 0:
        done += run_block()
    return done / elapsed


def scalar_runner(env_id: str, **kwargs) -> Callable[[], int]:
    """A timing block: 20 steps of one scalar env at zero action (reset when done)."""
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
    """A timing block: about 64 instance-steps of the native vector env at zero action."""
    env = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    actions = np.zeros(env.action_space.shape, dtype=np.float32)
    steps = max(1, 64 // num_envs)

    def block():
        for _ in range(steps):
            env.step(actions)
        return steps * num_envs * SUBSTEPS_PER_STEP

    return block


#: The rows ``--against`` compares: name -> how to build its timing block.
HEADLINES: dict[str, Callable[[], Callable[[], int]]] = {
    "scalar": lambda: scalar_runner("DPCrane-v0"),
    "vector_nsstc": lambda: vector_runner("DPCraneResidual-v0", HEADLINE_ENVS),
}


def _say(message: dict) -> None:
    print(PREFIX + json.dumps(message), flush=True)


def serve(requests=sys.stdin) -> None:
    """The child side of ``--against`` (see the module docstring)."""
    blocks = {name: build() for name, build in HEADLINES.items()}
    for block in blocks.values():
        block()  # warm-up: first-call allocations
    _say({"ready": True, "crane_gym": crane_gym.__file__})
    for line in iter(requests.readline, ""):
        request = json.loads(line)
        if request.get("quit"):
            return
        seconds = float(request["seconds"])
        _say({name: timed_rate(block, seconds) for name, block in blocks.items()})


if __name__ == "__main__":
    serve()
