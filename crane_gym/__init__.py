"""crane-gym: Gymnasium environments for the perturbed double-pendulum overhead crane."""

from gymnasium.envs.registration import register, registry

from .params import TABLE2, CraneParams

__version__ = "0.1.0"
__all__ = ["ENV_IDS", "TABLE2", "CraneParams", "__version__"]

_ENV = "crane_gym.envs.dp_crane:DPCraneEnv"

#: Every id this package registers, with its constructor kwargs.
ENV_IDS = {
    "DPCrane-v0": {"entry_point": _ENV, "kwargs": {"perturbed": True}},
    "DPCraneNominal-v0": {"entry_point": _ENV, "kwargs": {"perturbed": False}},
}

for _id, _spec in ENV_IDS.items():
    if _id not in registry:
        register(id=_id, **_spec)
