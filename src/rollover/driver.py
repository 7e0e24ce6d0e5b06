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

No NaN or infinity serves as a sentinel here: the model kernels are compiled with full
fast-math, which assumes finite values, so "off" is a flag and "never" is ``NEVER``.
"""

from __future__ import annotations

import numpy as np

from ._interp import table_at
from ._jit import jit

NEVER = 1e300  # time of a switch that has not fired

# slots of the settings vector
SPEED_TARGET = 0  # m/s, used when SPEED_HOLD is 1
TRIGGER_RATE = 1  # rad/s, used when TRIGGER_ENABLED is 1
TRIGGER_ARMED = 2  # s
TRIGGER_LATEST = 3  # s
TRIGGER_SIGN = 4  # +1 or -1
SPEED_HOLD = 5  # 1.0: hold SPEED_TARGET with the drive torque
TRIGGER_ENABLED = 6  # 1.0: the maneuver has a countersteer switch
FREE_ROLLING = 7  # 1.0: wheel spin quasi-static, no slip (the coasting predictor's setting)
N_SETTINGS = 8


@jit(inline="always")
def handwheel_at(t: float, t_switch: float, steer: np.ndarray, steer_after: np.ndarray) -> float:
    """Handwheel angle at time t given the time the switch fired (``NEVER`` if not yet)."""
    if t >= t_switch:
        return table_at(steer_after, t - t_switch)
    return table_at(steer, t)


@jit
def switch_fires(t: float, roll_rate: float, settings: np.ndarray) -> bool:
    """Whether the countersteer switch fires at the end of a step ending at t."""
    if settings[TRIGGER_ENABLED] < 0.5 or t < settings[TRIGGER_ARMED]:
        return False
    return settings[TRIGGER_SIGN] * roll_rate <= settings[TRIGGER_RATE] or t >= settings[TRIGGER_LATEST]
