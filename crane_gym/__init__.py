"""crane-gym: Gymnasium environments for the perturbed double-pendulum overhead crane."""

from gymnasium.envs.registration import register, registry

from .params import TABLE2, CraneParams

__version__ = "0.1.0"
__all__ = ["ENV_IDS", "TABLE2", "CraneParams", "__version__"]

_ENV = "crane_gym.envs.dp_crane:DPCraneEnv"
_VECTOR_ENV = "crane_gym.vector.dp_crane:make_dp_crane_vector"

#: Every id this package registers, with its constructor kwargs.
ENV_IDS = {
    "DPCrane-v0": {
        "entry_point": _ENV,
        "vector_entry_point": _VECTOR_ENV,
        "kwargs": {"perturbed": True},
    },
    "DPCraneNominal-v0": {
        "entry_point": _ENV,
        "vector_entry_point": _VECTOR_ENV,
        "kwargs": {"perturbed": False},
    },
    "DPCraneResidual-v0": {
        "entry_point": "crane_gym.wrappers:make_residual_env",
        "vector_entry_point": "crane_gym.vector.controller_loop:make_residual_vector",
        "kwargs": {},
    },
    "DPCraneTuning-v0": {
        "entry_point": "crane_gym.wrappers:make_tuning_env",
        "vector_entry_point": "crane_gym.vector.controller_loop:make_tuning_vector",
        "kwargs": {},
    },
}

for _id, _spec in ENV_IDS.items():
    if _id not in registry:
        register(id=_id, **_spec)
