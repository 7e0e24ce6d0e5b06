"""What a model right-hand side is called with, built from the user's objects.

Every model right-hand side has the signature ``rhs(t, x, *args, aux, dx)``; this module
builds ``args`` from the packed vehicle parameters, the road and the driver's maneuver.
"""

from __future__ import annotations

import numpy as np

from .driver import NEVER, Maneuver
from .road import Road


def rhs_arguments(p: np.ndarray, road: Road, maneuver: Maneuver, speed: float) -> tuple:
    """The argument tuple every model right-hand side takes after (t, x), and its parts.

    Parameters
    ----------
    p : numpy.ndarray
        Packed parameters.
    road : Road
        The road.
    maneuver : Maneuver
        Driver inputs.
    speed : float
        Entry speed, the speed-hold target [m/s].

    Returns
    -------
    tuple
        (args, settings, switch): the rhs arguments, the maneuver settings vector and the
        one-element switch-time array inside them (``NEVER`` until the switch fires).
    """
    switch = np.array([NEVER])
    settings = maneuver.settings(speed)
    args = (
        p,
        road.table(),
        road.by_time,
        maneuver.steer,
        maneuver.steer_after,
        maneuver.brake,
        maneuver.drive,
        settings,
        switch,
    )
    return args, settings, switch
