"""What a steering robot can turn: the handwheel rate limit and the limiter that keeps a table
within it.

The standard maneuvers are driven by a steering robot in the test; a table that asks for a
faster handwheel than a robot turns (a course's curvature jump, a stepped table) is limited
by :func:`rate_limited`, centred on the asked input.
"""

from __future__ import annotations

import math

import numpy as np

from ..units import DEG

# What a steering robot turns the handwheel at, at most [rad/s]: test robots reach 1000-1500
# deg/s; 1200 deg/s keeps every standard input as written (the fishhook's 720 deg/s, the
# J-turn's 1000 deg/s, FMVSS 126's sine up to 270 deg at 0.7 Hz, 1190 deg/s) and limits only
# tables that ask for more (the double lane change stepped 250 deg in 15 ms, 29 000 deg/s).
HANDWHEEL_RATE_LIMIT = 1200 * DEG
_LIMIT_STEP = 1e-3  # [s] the grid a limited table is sampled on


def rate_limited(times, values, max_rate: float = HANDWHEEL_RATE_LIMIT) -> tuple[np.ndarray, np.ndarray]:
    """A piecewise-linear handwheel table whose rate never exceeds ``max_rate``.

    A table within the limit comes back as it was, bit for bit. Otherwise it is sampled every
    millisecond and limited twice, forward and backward in time, and the two are averaged:
    each has its rate within the limit, so their mean does, and the mean starts a fast
    change as early as it ends it late, so the limited input is centred on the asked one
    (a forward limiter alone would delay every step).

    Parameters
    ----------
    times : array_like
        Increasing times [s].
    values : array_like
        Handwheel angles [rad].
    max_rate : float
        The largest handwheel rate [rad/s].

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Times [s] and angles [rad].
    """
    t = np.asarray(times, dtype=float)
    v = np.asarray(values, dtype=float)
    if t.size < 2 or np.max(np.abs(np.diff(v)) / np.diff(t)) <= max_rate:
        return t, v
    n = int(math.ceil((t[-1] - t[0]) / _LIMIT_STEP))
    grid = t[0] + _LIMIT_STEP * np.arange(n + 1)
    grid[-1] = t[-1]
    asked = np.interp(grid, t, v)

    def forward(u: np.ndarray, steps: np.ndarray) -> np.ndarray:
        out = np.empty_like(u)
        out[0] = u[0]
        for k in range(1, u.size):
            most = max_rate * steps[k - 1]
            out[k] = out[k - 1] + min(max(u[k] - out[k - 1], -most), most)
        return out

    steps = np.diff(grid)
    ahead = forward(asked, steps)
    behind = forward(asked[::-1], steps[::-1])[::-1]
    return grid, 0.5 * (ahead + behind)
