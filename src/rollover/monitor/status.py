"""What the monitor reports: the alert levels, the lift side, the sensor channels, one sample's status."""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

from ..errors import RolloverError
from ..estimation import signals as S

LEVELS = ("none", "caution", "warning")
LIFT_SIDES = ("left", "right", "none")
SENSORS = tuple(name.removeprefix("meas_") for name in S.MEAS_NAMES)


class AlertLevel(enum.IntEnum):
    """An alert tier: ``NONE`` < ``CAUTION`` < ``WARNING`` (0, 1, 2), also equal to its name.

    An :class:`enum.IntEnum`, so a level orders and compares with the tiers' numbers
    (``level >= CAUTION``, ``level == 2``, an index into ``LEVELS``) and goes into a numpy
    array as its number; and it compares equal to its lowercase name (``level ==
    "warning"``), which is what the monitor's level was before (a string), so code that
    tests the name keeps working. ``str(level)`` and ``f"{level}"`` give the name, as the
    CSV outputs write it; ``AlertLevel("warning")`` parses one. A pandas column built from
    levels holds their numbers (pandas sees ints): the tables write ``str(level)``
    (:func:`rollover.monitor.status_table` does).

    Hashing follows the name, ``hash(level) == hash("warning")``: the readers that look a
    level up in a table key it by name (``{"warning": 2}[level]``); a table keyed by the
    number takes ``int(level)``. (A level equals both its number and its name, which are not
    equal to each other, so its hash can match only one of them: the name's, because every
    existing table keys the name.)
    """

    NONE = 0
    CAUTION = 1
    WARNING = 2

    @classmethod
    def _missing_(cls, value):
        # AlertLevel("warning"): the name, as the CSV writes it
        if isinstance(value, str):
            return cls.__members__.get(value.upper())
        return None

    @classmethod
    def _coerce(cls, other):
        """A name as its level; anything else as it is (None for an unknown name)."""
        if isinstance(other, str):
            return cls.__members__.get(other.upper()) if other.islower() else None
        return other

    def __str__(self) -> str:
        return self.name.lower()

    def __format__(self, spec: str) -> str:
        # the name by default (f"{level}"); a numeric format spec formats the number
        if spec and spec[-1] in "bcdoxXneEfFgG%":
            return format(int(self), spec)
        return format(str(self), spec)

    def __hash__(self) -> int:
        return hash(str(self))

    def __eq__(self, other) -> bool:
        if isinstance(other, str):
            return str(self) == other
        return int.__eq__(self, other)

    def __ne__(self, other) -> bool:
        equal = self.__eq__(other)
        return equal if equal is NotImplemented else not equal

    def __lt__(self, other) -> bool:
        other = self._coerce(other)
        return NotImplemented if other is None else int.__lt__(self, other)

    def __le__(self, other) -> bool:
        other = self._coerce(other)
        return NotImplemented if other is None else int.__le__(self, other)

    def __gt__(self, other) -> bool:
        other = self._coerce(other)
        return NotImplemented if other is None else int.__gt__(self, other)

    def __ge__(self, other) -> bool:
        other = self._coerce(other)
        return NotImplemented if other is None else int.__ge__(self, other)


NONE, CAUTION, WARNING = AlertLevel.NONE, AlertLevel.CAUTION, AlertLevel.WARNING


def side_of(ltr: float) -> str:
    """The side whose two wheels lift at a signed load-transfer ratio (or roll).

    The project's signs (docs/model.md): a positive LTR, (F_right - F_left) / (F_right +
    F_left), loads the right wheels and so lifts the left ones; a positive roll (right side
    down) lifts the left side too. ISO 8855 with y to the left: a left turn rolls the body
    right and lifts the left (inner) wheels.

    Parameters
    ----------
    ltr : float
        Signed load-transfer ratio (or roll angle).

    Returns
    -------
    str
        ``"left"`` for a positive value, ``"right"`` for a negative one, ``"none"`` for 0
        or NaN.
    """
    if not math.isfinite(ltr) or ltr == 0.0:
        return "none"
    return "left" if ltr > 0 else "right"


class MonitorError(RolloverError, ValueError):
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
    level : AlertLevel
        The alert: ``NONE``, ``CAUTION`` or ``WARNING`` (equal to ``"none"``, ``"caution"``,
        ``"warning"`` too), latched: once raised an alert holds past a lull of its raw
        condition (``MonitorSettings.alert_hold``, ``alert_lift_margin``).
    bank : float
        Road bank used [rad].
    cg_height : float
        CG height used by the predictor [m].
    healthy : tuple of bool
        Health of each sensor channel, in ``SENSORS`` order.
    dropout : bool
        The sample came after a gap longer than ``max_gap`` (the observer restarted).
    raw_level : AlertLevel
        The level this sample's predictions alone give, before the latch (what ``level``
        was before latching; for analysis). Defaults to ``level``.
    lift_side : str
        ``"left"`` or ``"right"``: the side whose two wheels the alert predicts will leave
        the road; ``"none"`` when no alert (:func:`side_of` gives the signs).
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
    level: AlertLevel
    bank: float
    cg_height: float
    healthy: tuple
    dropout: bool
    raw_level: AlertLevel | None = None
    lift_side: str = "none"

    def __post_init__(self):
        # a level given by name (the string statuses of before) becomes the enum
        if not isinstance(self.level, AlertLevel):
            object.__setattr__(self, "level", AlertLevel(self.level))
        if self.raw_level is None:
            object.__setattr__(self, "raw_level", self.level)
        elif not isinstance(self.raw_level, AlertLevel):
            object.__setattr__(self, "raw_level", AlertLevel(self.raw_level))
        if self.lift_side not in LIFT_SIDES:
            raise MonitorError(f"lift_side must be one of {', '.join(LIFT_SIDES)}, got {self.lift_side!r}")

    @property
    def unhealthy(self) -> list[str]:
        """Names of the channels flagged unhealthy."""
        return [name for name, ok in zip(SENSORS, self.healthy, strict=True) if not ok]
