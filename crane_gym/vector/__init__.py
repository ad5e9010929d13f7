"""Native (batched) vector versions of the crane envs; see :mod:`crane_gym.vector.dp_crane`."""

from .dp_crane import DPCraneVectorEnv, make_dp_crane_vector

__all__ = [
    "DPCraneVectorEnv",
    "GainTuningVectorEnv",
    "ResidualActionVectorEnv",
    "make_dp_crane_vector",
]


def __getattr__(name):
    # The controller-loop envs need baselines/; import them only when asked for.
    if name in ("GainTuningVectorEnv", "ResidualActionVectorEnv"):
        from . import controller_loop

        return getattr(controller_loop, name)
    raise AttributeError(name)
