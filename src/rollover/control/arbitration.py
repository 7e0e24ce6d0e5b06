"""Roll stability control and ESC together: one request, one torque a wheel, roll before yaw.

:class:`RollBeforeYaw` steps both controllers every sample (each keeps its own state) and
hands the loop one request made by :func:`arbitrate`:

- **Roll priority** holds while the roll controller's request acts, or while the monitor
  predicts a lift (its alert stands: caution or warning). Then every wheel the roll
  controller brakes gets the roll controller's torque; the yaw controller keeps a wheel only
  on the *outer* side (the side the roll controller brakes, or else the side opposite the
  monitor's predicted lift side, or else the side the estimated roll leans to): a brake there
  lowers the yaw rate and with it the lateral acceleration that lifts the car. On the inner
  side its brake (an understeer correction: more yaw, more lateral acceleration) is dropped.
- Otherwise the yaw controller's request is the request (the roll controller asks nothing).
- The engine cap is the lower of the two.

So no wheel ever gets two torques (neither their sum nor a blend): each wheel's torque is
one controller's request for it, or zero.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..monitor.status import MonitorStatus
from .request import FL, FR, RL, RR, Controller, ControlRequest

LEFT_WHEELS = (FL, RL)
RIGHT_WHEELS = (FR, RR)


def outer_side(roll_request: ControlRequest, status: MonitorStatus | None) -> int:
    """The outer side of the turn in hand: +1 right, -1 left, 0 unknown.

    From the wheels the roll controller brakes; else the side opposite the monitor's
    predicted lift (the lifting wheels are the inner ones); else the side the estimated roll
    leans to (positive roll, ISO 8855: right side down, the right wheels outer).

    Parameters
    ----------
    roll_request : ControlRequest
        The roll controller's request.
    status : MonitorStatus or None
        The monitor's status.

    Returns
    -------
    int
    """
    brake = roll_request.brake
    right, left = float(brake[FR] + brake[RR]), float(brake[FL] + brake[RL])
    if right > left:
        return 1
    if left > right:
        return -1
    if status is None:
        return 0
    if status.lift_side == "left":
        return 1
    if status.lift_side == "right":
        return -1
    if math.isfinite(status.roll) and status.roll != 0.0:
        return 1 if status.roll > 0 else -1
    return 0


def roll_priority(roll_request: ControlRequest, status: MonitorStatus | None) -> bool:
    """Whether roll comes before yaw: the roll controller acts, or the monitor's alert stands.

    Parameters
    ----------
    roll_request : ControlRequest
        The roll controller's request.
    status : MonitorStatus or None
        The monitor's status.

    Returns
    -------
    bool
    """
    return roll_request.active or (status is not None and status.level >= 1)


def arbitrate(roll: ControlRequest, yaw: ControlRequest, priority: bool, side: int) -> ControlRequest:
    """One request from the roll and the yaw controllers' (see the module).

    Parameters
    ----------
    roll : ControlRequest
        The roll controller's request.
    yaw : ControlRequest
        The yaw controller's (ESC's) request.
    priority : bool
        Roll priority (:func:`roll_priority`).
    side : int
        The outer side, +1 right, -1 left, 0 unknown (:func:`outer_side`); with roll priority
        and an unknown side the yaw controller keeps no wheel the roll controller leaves.

    Returns
    -------
    ControlRequest
        Each wheel's torque is one of the two requests' for that wheel, or zero.
    """
    limit = min(roll.engine_limit, yaw.engine_limit)
    if not priority:
        return ControlRequest(np.array(yaw.brake, dtype=float), limit)
    brake = np.array(roll.brake, dtype=float)
    outer = RIGHT_WHEELS if side > 0 else LEFT_WHEELS if side < 0 else ()
    for wheel in outer:
        if brake[wheel] <= 0.0 and yaw.brake[wheel] > 0.0:
            brake[wheel] = yaw.brake[wheel]
    return ControlRequest(brake, limit)


class RollBeforeYaw:
    """A roll controller and a yaw controller, arbitrated by :func:`arbitrate`.

    Parameters
    ----------
    roll : Controller
        The roll stability controller (``rsc``); it reads the monitor.
    yaw : Controller
        The yaw controller (``esc``).
    name : str
        The combined controller's name.

    Attributes
    ----------
    last_roll, last_yaw : ControlRequest
        The two controllers' own requests of the last sample.
    roll_priority : bool
        Whether the last sample's request was made with roll priority.
    """

    needs_monitor = True

    def __init__(self, roll: Controller, yaw: Controller, name: str = "esc+rsc"):
        self.roll = roll
        self.yaw = yaw
        self.name = name
        self.esc_fitted = bool(getattr(yaw, "esc_fitted", False) or getattr(roll, "esc_fitted", False))
        self.last_roll = self.last_yaw = ControlRequest()
        self.roll_priority = False

    def step(self, t: float, sample: Mapping[str, float], status: MonitorStatus | None) -> ControlRequest:
        """Step both controllers and arbitrate.

        Parameters
        ----------
        t : float
            Time [s].
        sample : Mapping
            Sensor readings (``meas_*``).
        status : MonitorStatus or None
            The monitor's status.

        Returns
        -------
        ControlRequest
        """
        roll = self.roll.step(t, sample, status)
        yaw = self.yaw.step(t, sample, status)
        self.last_roll, self.last_yaw = roll, yaw
        self.roll_priority = roll_priority(roll, status)
        side = outer_side(roll, status) if self.roll_priority else 0
        return arbitrate(roll, yaw, self.roll_priority, side)
