"""Stability controllers: the roll stability controllers, and the registry of every controller.

The interface (:class:`ControlRequest`, :class:`Controller`) is :mod:`.request`'s: a
controller is called once a sensor sample with that sample (the ``meas_*`` readings a log
would carry, nothing else) and the monitor's status after it; it returns four brake torque
requests and a cap on the engine torque, which the closed loop (``rollover.control.loop``)
applies from the next sample on (one sample of delay: the computation and the bus) through
the brake hydraulics and the engine of ``rollover.physics.actuators``.

- :class:`Rsc`, roll stability control: acts on the prediction. It engages when the monitor
  warns, or cautions with a predicted two-wheel lift or rollover within ``trigger_time``;
  it brakes the outer front wheel (and, by ``rear_share``, the outer rear), with a torque
  sized from the predicted peak load-transfer ratio, and cuts the engine torque to zero. It
  lets go once the prediction has been clear for ``release_time``.
- :class:`Reactive`, the baseline: the same actuation, engaged only when the estimated
  load-transfer ratio now crosses ``threshold`` (no prediction).
- ``esc`` (:class:`rollover.control.esc.Esc`): electronic stability control on the yaw rate
  and the side slip, one wheel braked; it needs no monitor.
- ``esc+rsc`` (:class:`rollover.control.arbitration.RollBeforeYaw`): both, one request per
  wheel, roll before yaw when the monitor predicts a lift.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping

import numpy as np

from ..errors import InputError
from ..monitor.status import MonitorStatus
from ..registries import Registry
from ..vehicle.record import Vehicle
from .arbitration import RollBeforeYaw
from .esc import Esc
from .request import FL, FR, RELEASED, RL, RR, Controller, ControlRequest

__all__ = [
    "CONTROLLERS",
    "FL",
    "FR",
    "RELEASED",
    "RL",
    "RR",
    "ControlRequest",
    "Controller",
    "NoControl",
    "Reactive",
    "Rsc",
    "make_controller",
]


class NoControl:
    """A controller that never acts (the uncontrolled run)."""

    name = "none"
    needs_monitor = False
    esc_fitted = False

    def step(self, t: float, sample: Mapping[str, float], status: MonitorStatus | None) -> ControlRequest:
        """Release everything.

        Parameters
        ----------
        t : float
            Time [s].
        sample : Mapping
            Sensor readings (unused).
        status : MonitorStatus or None
            Monitor status (unused).

        Returns
        -------
        ControlRequest
        """
        return RELEASED


def _outer_side(status: MonitorStatus, sample: Mapping[str, float], lead: float) -> int:
    """+1 when the right wheels are the outer ones (the body rolls toward the right: positive
    roll, ISO 8855), -1 for the left; from the estimated roll a little ahead, the lateral
    acceleration when the roll says nothing."""
    ahead = status.roll + lead * status.roll_rate
    if abs(ahead) > 1e-3:
        return 1 if ahead > 0 else -1
    ay = sample.get("meas_ay", math.nan)
    return 1 if not (ay < 0) else -1


def _brakes(side: int, front: float, rear: float) -> np.ndarray:
    brake = np.zeros(4)
    if side > 0:
        brake[FR], brake[RR] = front, rear
    else:
        brake[FL], brake[RL] = front, rear
    return brake


class _Latched:
    """Engage / hold / release logic shared by the controllers."""

    name = "latched"
    needs_monitor = True
    esc_fitted = False

    def __init__(self, max_front: float, rear_share: float, release_time: float, side_lead: float):
        if not (max_front > 0 and 0.0 <= rear_share <= 1.0 and release_time >= 0 and side_lead >= 0):
            raise InputError(
                "controller: max_front must be > 0, rear_share in [0, 1], release_time and side_lead >= 0"
            )
        self.max_front = float(max_front)
        self.rear_share = float(rear_share)
        self.release_time = float(release_time)
        self.side_lead = float(side_lead)
        self.engaged = False
        self.clear_since: float | None = None

    def _engage(self, status: MonitorStatus) -> bool:
        raise NotImplementedError

    def _clear(self, status: MonitorStatus) -> bool:
        raise NotImplementedError

    def _severity(self, status: MonitorStatus) -> float:
        raise NotImplementedError

    def step(self, t: float, sample: Mapping[str, float], status: MonitorStatus | None) -> ControlRequest:
        """One sample's request (see the class).

        Parameters
        ----------
        t : float
            Time [s].
        sample : Mapping
            Sensor readings (``meas_*``).
        status : MonitorStatus or None
            The monitor's status; without one the controller never acts.

        Returns
        -------
        ControlRequest
        """
        if status is None:
            return RELEASED
        if self._engage(status):
            self.engaged = True
            self.clear_since = None
        elif self.engaged and self._clear(status):
            if self.clear_since is None:
                self.clear_since = t
            if t - self.clear_since >= self.release_time:
                self.engaged = False
                self.clear_since = None
        elif self.engaged:
            self.clear_since = None
        if not self.engaged:
            return RELEASED
        front = self.max_front * self._severity(status)
        side = _outer_side(status, sample, self.side_lead)
        return ControlRequest(_brakes(side, front, self.rear_share * front), 0.0)


class Rsc(_Latched):
    """Roll stability control on the monitor's prediction.

    Parameters
    ----------
    max_front : float
        Outer front brake torque at full severity [N m].
    rear_share : float
        Outer rear torque as a share of the front's (0: front only).
    trigger_time : float
        A caution engages when the predicted two-wheel lift or rollover is this close [s].
    onset_ltr : float
        Predicted peak |LTR| at which the severity starts to rise above ``min_severity``.
    min_severity : float
        Share of ``max_front`` applied as soon as the controller engages.
    release_ltr : float
        The prediction counts as clear when no alert stands, nothing lifts within the
        horizon and the predicted peak |LTR| is below this.
    release_time : float
        Time the prediction must stay clear before the brakes let go [s].
    side_lead : float
        Look-ahead of the estimated roll that picks the outer side [s].
    """

    name = "rsc"

    def __init__(
        self,
        max_front: float = 2500.0,
        rear_share: float = 0.4,
        trigger_time: float = 1.0,
        onset_ltr: float = 0.8,
        min_severity: float = 0.5,
        release_ltr: float = 0.85,
        release_time: float = 0.3,
        side_lead: float = 0.3,
    ):
        super().__init__(max_front, rear_share, release_time, side_lead)
        self.trigger_time = float(trigger_time)
        self.onset_ltr = float(onset_ltr)
        self.min_severity = float(min_severity)
        self.release_ltr = float(release_ltr)

    def _engage(self, status: MonitorStatus) -> bool:
        if status.level == "warning":
            return True
        soon = min(status.time_to_lift, status.ttr) <= self.trigger_time
        return status.level == "caution" and soon

    def _clear(self, status: MonitorStatus) -> bool:
        return (
            status.level == "none"
            and not math.isfinite(status.time_to_lift)
            and status.peak_ltr < self.release_ltr
        )

    def _severity(self, status: MonitorStatus) -> float:
        rise = (status.peak_ltr - self.onset_ltr) / max(1.0 - self.onset_ltr, 1e-6)
        return float(min(max(self.min_severity + (1.0 - self.min_severity) * rise, self.min_severity), 1.0))


class Reactive(_Latched):
    """The baseline: the same actuation on the estimated load-transfer ratio now.

    Parameters
    ----------
    threshold : float
        |LTR| (the monitor's estimate of the present) that engages.
    release_ltr : float
        |LTR| below which it counts as clear.
    max_front : float
        Outer front brake torque [N m] (applied in full).
    rear_share : float
        Outer rear torque as a share of the front's.
    release_time : float
        Time below ``release_ltr`` before the brakes let go [s].
    side_lead : float
        Look-ahead of the estimated roll that picks the outer side [s].
    """

    name = "reactive"

    def __init__(
        self,
        threshold: float = 0.8,
        release_ltr: float = 0.6,
        max_front: float = 2500.0,
        rear_share: float = 0.4,
        release_time: float = 0.3,
        side_lead: float = 0.3,
    ):
        super().__init__(max_front, rear_share, release_time, side_lead)
        self.threshold = float(threshold)
        self.release_ltr = float(release_ltr)

    def _engage(self, status: MonitorStatus) -> bool:
        return abs(status.ltr) >= self.threshold

    def _clear(self, status: MonitorStatus) -> bool:
        return abs(status.ltr) < self.release_ltr

    def _severity(self, status: MonitorStatus) -> float:
        return 1.0


CONTROLLERS: Registry[Callable[..., Controller]] = Registry("controller", InputError)
"""The controllers by command-line name: a factory of a fresh controller each (called with
``vehicle=`` when it takes a ``vehicle`` parameter: the vehicle the controller believes in)."""


def _esc(vehicle: Vehicle) -> Esc:
    return Esc(vehicle)


def _esc_rsc(vehicle: Vehicle) -> RollBeforeYaw:
    return RollBeforeYaw(Rsc(), Esc(vehicle), name="esc+rsc")


CONTROLLERS.register("none", NoControl)
CONTROLLERS.register("rsc", Rsc)
CONTROLLERS.register("reactive", Reactive)
CONTROLLERS.register("esc", _esc)
CONTROLLERS.register("esc+rsc", _esc_rsc)


def _takes_vehicle(factory: Callable[..., Controller]) -> bool:
    try:
        return "vehicle" in inspect.signature(factory).parameters
    except (TypeError, ValueError):  # a builtin without a signature takes none
        return False


def make_controller(name: str, vehicle: Vehicle | None = None) -> Controller:
    """A fresh controller by name.

    Parameters
    ----------
    name : str
        A registered controller (``CONTROLLERS``).
    vehicle : Vehicle, optional
        The vehicle the controller believes in (the monitor's: the nominal one), for a
        controller that needs one (``esc``, ``esc+rsc``: the bicycle model's references).

    Returns
    -------
    Controller

    Raises
    ------
    rollover.errors.InputError
        A ``ValueError``: for an unknown name, naming the known ones; for a controller that
        needs a vehicle when none is given.
    """
    factory = CONTROLLERS[name]
    if _takes_vehicle(factory):
        if vehicle is None:
            raise InputError(f"controller {name!r} needs the vehicle it controls")
        return factory(vehicle=vehicle)
    return factory()
