"""Baseline controllers, batched over N cranes.

* The paper's: ISMC, MSTC-ISM and NSSTC-ISM. ``make_controller("nsstc")`` builds one
  with the Table 3 preset; every ERRATA 4-9 choice is a documented field of its
  parameter dataclass (``baselines.params``); ``surface="designed"`` swaps Table 3's
  ``F`` for an LQR gain (``baselines.design``).
* Classical references: ``lqr``, ``lqi`` (integral action, anti-windup), ``pd``
  (cart only) and ``zvd`` (two-mode ZVD input shaping + cart PD), designed once on
  the nominal linearisation (``baselines.classical_params``).

All derive from :class:`~baselines.base.BatchedController`. ``ControllerPolicy`` runs any
of them as an SB3-style policy.
"""

from .base import BatchedController, Evaluation
from .classical_params import (
    DEFAULT_LQI,
    DEFAULT_LQR,
    DEFAULT_PD,
    DEFAULT_ZVD,
    DESIGNED_SURFACE_WEIGHTS,
    LQIParams,
    LQRParams,
    PDParams,
    ZVDParams,
)
from .design import SURFACES, designed_surface
from .ismc import ISMC
from .lqr import LQI, LQR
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
from .pd import PD
from .policy import ControllerPolicy
from .registry import CLASSICAL_CONTROLLERS, CONTROLLERS, PAPER_CONTROLLERS, make_controller
from .sliding_mode import SlidingModeController
from .zvd import ZVD

__all__ = [
    "CLASSICAL_CONTROLLERS",
    "CONTROLLERS",
    "DEFAULT_LQI",
    "DEFAULT_LQR",
    "DEFAULT_PD",
    "DEFAULT_ZVD",
    "DESIGNED_SURFACE_WEIGHTS",
    "FORMULATIONS",
    "ISMC",
    "LQI",
    "LQR",
    "MSTC",
    "NSSTC",
    "PAPER_CONTROLLERS",
    "PD",
    "SURFACES",
    "TABLE3_GAMMA",
    "TABLE3_ISMC",
    "TABLE3_MSTC",
    "TABLE3_NSSTC",
    "TABLE3_STATE_FEEDBACK",
    "TABLE3_SURFACE",
    "ZVD",
    "BatchedController",
    "ControllerPolicy",
    "Evaluation",
    "ISMCParams",
    "LQIParams",
    "LQRParams",
    "MSTCParams",
    "NSSTCParams",
    "PDParams",
    "SlidingModeController",
    "SurfaceParams",
    "ZVDParams",
    "designed_surface",
    "make_controller",
]
