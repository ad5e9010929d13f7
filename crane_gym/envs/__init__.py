"""The crane envs: :class:`DPCraneEnv` (``DPCrane-v0``, ``DPCraneNominal-v0``) and the
controller-loop envs :class:`DPCraneResidualEnv` (``DPCraneResidual-v0``) and
:class:`DPCraneTuningEnv` (``DPCraneTuning-v0``). Their native vector versions are
in :mod:`crane_gym.vector`."""

from ..episodes import OBSERVATION_NAMES
from ..scenarios import PAPER_NONZERO_STATE, PAPER_ZERO_STATE
from .controller_loop import ControllerLoopEnv, DPCraneResidualEnv, DPCraneTuningEnv
from .dp_crane import DPCraneEnv

__all__ = [
    "OBSERVATION_NAMES",
    "PAPER_NONZERO_STATE",
    "PAPER_ZERO_STATE",
    "ControllerLoopEnv",
    "DPCraneEnv",
    "DPCraneResidualEnv",
    "DPCraneTuningEnv",
]
