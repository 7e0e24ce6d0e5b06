"""What the monitor reports: the alert levels, the sensor channels, one sample's status."""

from __future__ import annotations

from dataclasses import dataclass

from ..estimation import signals as S

LEVELS = ("none", "caution", "warning")
NONE, CAUTION, WARNING = 0, 1, 2
SENSORS = tuple(name.removeprefix("meas_") for name in S.MEAS_NAMES)


class MonitorError(ValueError):
    """Invalid monitor settings or input."""


@dataclass(frozen=True)
class MonitorStatus:
    """What the monitor knows after one sample.

    Attributes
    ----------
    t : float
        Time [s].
    roll, roll_rate : float
        Estimated roll relative to the road [rad] and roll rate [rad/s].
    lateral_acceleration : float
        Lateral acceleration used [m/s^2] (the last healthy reading).
    ltr : float
        Load-transfer ratio of the current estimate.
    ttr : float
        Predicted time to rollover [s]; inf when none within the horizon.
    time_to_lift : float
        Predicted time to two-wheel lift [s]; inf when none within the horizon.
    peak_ltr : float
        Peak predicted |LTR| over the horizon.
    probability : float
        Probability of rollover within the horizon.
    probability_lift : float
        Probability of two-wheel lift within the horizon.
    reachable_time_to_lift : float
        Reachable-set bound: the earliest two-wheel lift any admissible steering could
        cause [s]; inf when none within ``reachable.horizon`` or the bound is off.
    level : str
        ``none``, ``caution`` or ``warning``.
    bank : float
        Road bank used [rad].
    cg_height : float
        CG height used by the predictor [m].
    healthy : tuple of bool
        Health of each sensor channel, in ``SENSORS`` order.
    dropout : bool
        The sample came after a gap longer than ``max_gap`` (the observer restarted).
    """

    t: float
    roll: float
    roll_rate: float
    lateral_acceleration: float
    ltr: float
    ttr: float
    time_to_lift: float
    peak_ltr: float
    probability: float
    probability_lift: float
    reachable_time_to_lift: float
    level: str
    bank: float
    cg_height: float
    healthy: tuple
    dropout: bool

    @property
    def unhealthy(self) -> list[str]:
        """Names of the channels flagged unhealthy."""
        return [name for name, ok in zip(SENSORS, self.healthy, strict=True) if not ok]
