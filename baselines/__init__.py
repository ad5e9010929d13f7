"""The paper's controllers as batched baselines: ISMC, MSTC-ISM and NSSTC-ISM.

``make_controller("nsstc")`` builds one with the Table 3 preset; every ERRATA 4-9
choice is a documented field of its parameter dataclass (``baselines.params``).
``ControllerPolicy`` runs any of them as an SB3-style policy.
"""

from .base import Evaluation, SlidingModeController
from .ismc import ISMC
from .mstc import MSTC
from .nsstc import NSSTC
from .params import (
    FORMULATIONS,
    TABLE3_GAMMA,
    TABLE3_ISMC,
    TABLE3_MSTC,
    TABLE3_NSSTC,
    TABLE3_STATE_FEEDBACK,
    TABLE3_SURFACE,
    ISMCParams,
    MSTCParams,
    NSSTCParams,
    SurfaceParams,
)
from .policy import ControllerPolicy
from .registry import CONTROLLERS, make_controller

__all__ = [
    "CONTROLLERS",
    "FORMULATIONS",
    "ISMC",
    "MSTC",
    "NSSTC",
    "TABLE3_GAMMA",
    "TABLE3_ISMC",
    "TABLE3_MSTC",
    "TABLE3_NSSTC",
    "TABLE3_STATE_FEEDBACK",
    "TABLE3_SURFACE",
    "ControllerPolicy",
    "Evaluation",
    "ISMCParams",
    "MSTCParams",
    "NSSTCParams",
    "SlidingModeController",
    "SurfaceParams",
    "make_controller",
]
