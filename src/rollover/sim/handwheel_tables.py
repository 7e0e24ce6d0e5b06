"""The predictor's handwheel tables: a held or extrapolated angle, or a piecewise-linear profile.

The compiled predictor reads the handwheel from a table of breakpoint times and angles
(2 x n) that its record holds; these functions write a table in place, so a prediction
allocates nothing for its input. A held angle (or one extrapolated at the current rate, then
held) is the two-breakpoint table of the thesis's predictor; a profile (the driver model's
continuations, the reachable set's bang-bang family) has ``N_STEER_BREAKS`` breakpoints.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

# breakpoints of the predictor's handwheel table: enough for hold, a ramp to an angle and a
# reversal with its hold (the continuations and the reachable set's bang-bang family)
N_STEER_BREAKS = 6
FAR = 1.0e3  # [s] keys of unused breakpoints: past any horizon, the last angle is held


def profile_table(times, angles, steer: np.ndarray) -> None:
    """Write a piecewise-linear handwheel profile into a (2, ``N_STEER_BREAKS``) table.

    The unused breakpoints go ``FAR`` apart past the last and hold its angle, so the kernel
    reads the same table whatever the number of breakpoints.

    Parameters
    ----------
    times : sequence of float
        Strictly increasing breakpoint times from now [s], the first 0.
    angles : sequence of float
        Handwheel angles at those times [rad].
    steer : numpy.ndarray
        The (2, ``N_STEER_BREAKS``) table, written in place.

    Raises
    ------
    rollover.errors.InputError
        For more than ``N_STEER_BREAKS`` breakpoints, a missing angle or times that do not
        increase.
    """
    m = len(times)
    if not (1 <= m <= N_STEER_BREAKS and len(angles) == m):
        raise InputError(f"a handwheel profile has 1 to {N_STEER_BREAKS} breakpoints with an angle each")
    last_t = 0.0
    for i in range(m):
        ti = float(times[i])
        if i and not ti > last_t:
            raise InputError(f"profile times must increase, got {list(times)!r}")
        steer[0, i], steer[1, i] = ti, float(angles[i])
        last_t = ti
    for i in range(m, N_STEER_BREAKS):
        steer[0, i], steer[1, i] = last_t + FAR * i, steer[1, m - 1]
    steer[0, 0] = 0.0


def hold_table(handwheel: float, handwheel_rate: float, rate_time: float, steer: np.ndarray) -> None:
    """Write a held (or extrapolated, then held) handwheel into a (2, 2) table.

    Parameters
    ----------
    handwheel : float
        Handwheel angle now [rad].
    handwheel_rate : float
        Handwheel rate now [rad/s].
    rate_time : float
        How long the rate is extrapolated [s]; 0 holds the angle.
    steer : numpy.ndarray
        The (2, 2) table, written in place (its first key stays 0).
    """
    steer[0, 1] = max(rate_time, 1e-6)
    steer[1, 0] = handwheel
    steer[1, 1] = handwheel + handwheel_rate * rate_time
