"""Closed-loop simulation of N cranes under one batched controller.

A thin driver over the native vector env: the controller runs inside
:class:`~crane_gym.vector.controller_loop.DPCraneResidualVectorEnv` (zero residual)
at ``control_period = dt``, and :class:`~crane_gym.recording.BatchRecorder` records
every substep. So the physics, the disturbances (seeded as ``env.reset(seed=)``
seeds them), saturation and the constraint checks are exactly the env's, with one
loop for all. The paper reproduction's sweeps and multi-seed checks use it.

A run ends at its first constraint violation (checked after every substep); its
later samples are NaN.
"""

from __future__ import annotations

import numpy as np

from crane_gym.actuator import DEFAULT_MAX_FORCE
from crane_gym.disturbances import NoUnmatchedDisturbance, UniformUnmatchedDisturbance
from crane_gym.params import TABLE2, CraneParams
from crane_gym.recording import INTERNALS, BatchRecord, run_batch
from crane_gym.vector.controller_loop import DPCraneResidualVectorEnv

__all__ = ["BatchRecord", "simulate"]


def simulate(
    controller,
    initial_states,
    *,
    target: float = 1.0,
    duration: float = 10.0,
    plant: CraneParams = TABLE2,
    perturbed: bool = True,
    unmatched: bool | None = None,
    seeds=0,
    max_force: float = DEFAULT_MAX_FORCE,
    rail_limits=(-2.0, 4.0),
    progress=None,
) -> BatchRecord:
    """Run ``controller`` on ``N`` plants from ``initial_states`` ``(N, 6)``.

    ``perturbed`` switches friction and both disturbances as in ``DPCraneEnv``;
    ``unmatched=False`` drops only the unmatched one (an ablation). ``seeds`` (an int
    or ``N`` ints) seed each instance like ``env.reset(seed=)``. ``progress`` is an
    optional callable ``(substeps_done)`` for a progress bar.
    """
    x0 = np.array(initial_states, dtype=np.float64, ndmin=2)
    n = x0.shape[0]
    use_unmatched = perturbed if unmatched is None else unmatched
    env = DPCraneResidualVectorEnv(
        n,
        controller=controller,
        params=plant,
        nominal_params=controller.nominal_params,
        perturbed=perturbed,
        unmatched_disturbance=(
            UniformUnmatchedDisturbance() if use_unmatched else NoUnmatchedDisturbance()
        ),
        max_force=max_force,
        rail_limits=rail_limits,
        dt=controller.dt,
        control_period=controller.dt,
        episode_duration=duration,
    )
    record, _ = run_batch(
        env,
        seeds,
        options={"initial_state": x0, "target": target},
        internals=lambda: {k: getattr(controller, k) for k in INTERNALS},
        progress=progress,
    )
    record.target = float(target)
    return record
