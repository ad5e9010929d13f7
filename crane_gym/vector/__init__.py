"""Native (batched) vector versions of the crane envs, for ``gym.make_vec(...,
vectorization_mode="vector_entry_point")``.

* :class:`DPCraneVectorEnv` (``DPCrane-v0``, ``DPCraneNominal-v0``): ``N`` cranes on
  one batched RK4, with the episode bookkeeping of :mod:`crane_gym.episodes`.
* :class:`DPCraneResidualVectorEnv`, :class:`DPCraneTuningVectorEnv`
  (:mod:`.controller_loop`): a batched controller at every substep; the registered
  ids build them by name through ``baselines.envs``.

Each is pinned equal to ``N`` scalar envs by ``tests/test_vector.py``.
"""

from .controller_loop import (
    ControllerLoopVectorEnv,
    DPCraneResidualVectorEnv,
    DPCraneTuningVectorEnv,
)
from .dp_crane import DPCraneVectorEnv, make_dp_crane_vector

__all__ = [
    "ControllerLoopVectorEnv",
    "DPCraneResidualVectorEnv",
    "DPCraneTuningVectorEnv",
    "DPCraneVectorEnv",
    "make_dp_crane_vector",
]
