"""crane-gym: Gymnasium environments for the perturbed double-pendulum overhead crane.

The house, from the ground up (each layer imports only the ones below it):

* parts: :mod:`.params`, :mod:`.physics` (and its traced fast path
  :mod:`.straight_line`), :mod:`.actuator`, :mod:`.disturbances`, :mod:`.sensors`,
  :mod:`.reference`, :mod:`.reward`, :mod:`.constraints`, :mod:`.metrics` (frozen),
  :mod:`.scenarios` (data), and :mod:`.protocols` (what a replaceable part provides);
* :mod:`.config` (the env keywords turned into parts, once) and :mod:`.episodes`
  (the batched bookkeeping every env shares);
* :mod:`.envs` (scalar envs) and :mod:`.vector` (their native vector versions),
  :mod:`.wrappers` (composable ``gym.Wrapper``s), :mod:`.sb3` (the SB3 adapter),
  :mod:`.rendering`.

The paper's controllers live in the top-level ``baselines`` package; the
controller-loop ids name its factories (``baselines.envs``) as string entry points.
"""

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
        "entry_point": "baselines.envs:make_residual_env",
        "vector_entry_point": "baselines.envs:make_residual_vector",
        "kwargs": {},
    },
    "DPCraneTuning-v0": {
        "entry_point": "baselines.envs:make_tuning_env",
        "vector_entry_point": "baselines.envs:make_tuning_vector",
        "kwargs": {},
    },
    # The extended tuner: every NSSTC gain and the state-feedback schedule, on tracking by
    # default (its shipped agent trains on reward="positioning").
    "DPCraneGainSchedule-v0": {
        "entry_point": "baselines.envs:make_tuning_env",
        "vector_entry_point": "baselines.envs:make_tuning_vector",
        "kwargs": {
            "tunables": (
                "theta", "gamma", "lambda1", "lambda2", "lambda3", "lambda4", "surface_blend",
            ),
            "ranges": "safe",
            "reward": "tracking",
        },
    },
}

for _id, _spec in ENV_IDS.items():
    if _id not in registry:
        register(id=_id, **_spec)
