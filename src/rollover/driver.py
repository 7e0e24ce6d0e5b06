"""Driver inputs as the compiled models see them: packed profiles and their evaluation.

A maneuver is packed as a tuple of tables (see :class:`rollover.maneuvers.Maneuver`):

- ``steer``: handwheel angle [rad] against time, positive turning left;
- ``steer_after``: the profile that replaces ``steer`` once the switch has fired, against
  time since the switch (the fishhook's countersteer);
- ``brake`` and ``drive``: total brake and drive torque at the wheels [N m] against time;
- ``settings``: the speed target and the switch's trigger (below).

The switch (NHTSA fishhook) fires at the end of the first step after ``TRIGGER_ARMED``
at which the roll rate, signed by ``TRIGGER_SIGN``, has fallen to ``TRIGGER_RATE`` or
below, or at ``TRIGGER_LATEST`` at the latest.
"""

from __future__ import annotations

import math

import numpy as np

from ._interp import table_at
from ._jit import jit

# slots of the settings vector
SPEED_TARGET = 0  # m/s; NaN: no speed hold
TRIGGER_RATE = 1  # rad/s; NaN: no switch
TRIGGER_ARMED = 2  # s
TRIGGER_LATEST = 3  # s
TRIGGER_SIGN = 4  # +1 or -1
N_SETTINGS = 5


@jit(inline="always")
def handwheel_at(t: float, t_switch: float, steer: np.ndarray, steer_after: np.ndarray) -> float:
    """Handwheel angle at time t given the time the switch fired (inf if not yet)."""
    if t >= t_switch:
        return table_at(steer_after, t - t_switch)
    return table_at(steer, t)


@jit
def switch_fires(t: float, roll_rate: float, settings: np.ndarray) -> bool:
    """Whether the countersteer switch fires at the end of a step ending at t."""
    rate = settings[TRIGGER_RATE]
    if math.isnan(rate) or t < settings[TRIGGER_ARMED]:
        return False
    return settings[TRIGGER_SIGN] * roll_rate <= rate or t >= settings[TRIGGER_LATEST]
