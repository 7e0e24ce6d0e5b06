"""Sensor sets: which channels a car carries, picked from a log's columns.

``production`` is the ESC cluster every car with roll stability control has: the lateral
accelerometer, the yaw-rate and roll-rate gyros, the wheel speeds (the longitudinal speed
``vx``) and the steering-wheel angle; ``full`` adds the four suspension deflections and the
tilt sensor a test car may carry. The monitor needs the production channels
(:data:`NEEDED`); the others refine the roll estimate when fitted.
"""

from __future__ import annotations

from collections.abc import Iterable

from .status import SENSORS

NEEDED = ("vx", "ay", "yaw_rate", "roll_rate", "handwheel")
SENSOR_SETS = {"production": NEEDED, "full": SENSORS}


def channels_in(columns: Iterable[str]) -> list[str]:
    """The monitor channels (``SENSORS`` names) among a log's columns (``meas_*``).

    Parameters
    ----------
    columns : iterable of str
        The log's column names.

    Returns
    -------
    list of str
        In ``SENSORS`` order.
    """
    have = set(columns)
    return [s for s in SENSORS if f"meas_{s}" in have]


def pick_sensor_set(channels: Iterable[str]) -> str:
    """The sensor set a log's channels make up.

    Parameters
    ----------
    channels : iterable of str
        Channel names present (``SENSORS`` names).

    Returns
    -------
    str
        ``full`` (every channel), ``production`` (the ESC cluster, some or all of the
        suspension and tilt sensors absent) or ``degraded`` (a needed channel absent).
    """
    have = set(channels)
    if not set(NEEDED) <= have:
        return "degraded"
    return "full" if set(SENSORS) <= have else "production"


def not_fitted(channels: Iterable[str]) -> list[str]:
    """The channels of the full set a log does not carry.

    Parameters
    ----------
    channels : iterable of str
        Channel names present.

    Returns
    -------
    list of str
    """
    have = set(channels)
    return [s for s in SENSORS if s not in have]
