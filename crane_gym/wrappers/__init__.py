"""Composable ``gymnasium.Wrapper``s for any crane env (stack them in any order).

* :class:`ObservationNoise` and :class:`ObservationDelay` (:mod:`.observation`):
  what the agent sees, once per env step.
* :class:`ActionRateLimit` (:mod:`.action`): a slew limit on the agent's action.

The envs that run a controller inside the step are envs, not wrappers: see
:mod:`crane_gym.envs.controller_loop`. Sensor and actuator models acting at the
1 ms substep rate are :mod:`crane_gym.sensors` and :mod:`crane_gym.actuator`.
"""

from __future__ import annotations

from .action import ActionRateLimit
from .observation import ObservationDelay, ObservationNoise

__all__ = ["ActionRateLimit", "ObservationDelay", "ObservationNoise"]
