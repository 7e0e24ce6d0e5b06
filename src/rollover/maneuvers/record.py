"""Driver inputs: the :class:`Maneuver` record, its packed profiles and their evaluation.

A :class:`Maneuver` is tables of handwheel angle, brake and drive torque against time, a
speed hold and an optional countersteer switch; the standard test maneuvers that build one
are in :mod:`rollover.maneuvers.standard`. The compiled models see it as tables:

- ``steer``: handwheel angle [rad] against time, positive turning left;
- ``steer_after``: the profile that replaces ``steer`` once the switch has fired, against
  time since the switch (the fishhook's countersteer);
- ``brake`` and ``drive``: total brake and drive torque at the wheels [N m] against time;
- ``settings``: the speed target and the switch's trigger (below).

The switch (NHTSA fishhook) fires when, after ``TRIGGER_ARMED``, the roll rate signed by
``TRIGGER_SIGN`` has fallen to ``TRIGGER_RATE`` or below, or at ``TRIGGER_LATEST`` at the
latest. The run loop (:func:`rollover.integration.loop.run_loop`) tests it at the end of a step
(:func:`switch_fires`, on the roll rate the model's ``switch_signal`` reads from its state) and
locates it inside that step (:func:`switch_time`, the trigger taken as linear over the step),
then redoes the step with the switch there; an adaptive run makes it a solver event.

No NaN or infinity serves as a sentinel here: the model kernels are compiled with full
fast-math, which assumes finite values, so "off" is a flag and "never" is ``NEVER``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import RolloverError
from ..runtime.interp import table_at
from ..runtime.jit import jit

NEVER = 1e300  # time of a switch that has not fired

# slots of the settings vector
SPEED_TARGET = 0  # m/s, used when SPEED_HOLD is 1
TRIGGER_RATE = 1  # rad/s, used when TRIGGER_ENABLED is 1
TRIGGER_ARMED = 2  # s
TRIGGER_LATEST = 3  # s
TRIGGER_SIGN = 4  # +1 or -1
SPEED_HOLD = 5  # 1.0: hold SPEED_TARGET with the drive torque
TRIGGER_ENABLED = 6  # 1.0: the maneuver has a countersteer switch
N_SETTINGS = 7


@jit(inline="always")
def handwheel_at(t: float, t_switch: float, steer: np.ndarray, steer_after: np.ndarray) -> float:
    """Handwheel angle at time t given the time the switch fired (``NEVER`` if not yet)."""
    if t >= t_switch:
        return table_at(steer_after, t - t_switch)
    return table_at(steer, t)


@jit
def switch_fires(t: float, roll_rate: float, settings: np.ndarray) -> bool:
    """Whether the countersteer switch has fired by time t (checked at the end of a step)."""
    if settings[TRIGGER_ENABLED] < 0.5 or t < settings[TRIGGER_ARMED]:
        return False
    return settings[TRIGGER_SIGN] * roll_rate <= settings[TRIGGER_RATE] or t >= settings[TRIGGER_LATEST]


@jit(inline="always")
def switch_time(
    t: float, h: float, roll_rate_start: float, roll_rate_end: float, settings: np.ndarray
) -> float:
    """When inside the step [t, t + h] the countersteer switch fires (it fired by t + h).

    The trigger ``sign * roll_rate - rate`` is taken as linear over the step; its zero is
    clipped to the armed window. The run loop redoes the step with the switch there, so the
    switch time does not depend on the step (else it lags by up to a step: at 1 ms that
    alone is a 0.006 deg RMS roll error in a fishhook).
    """
    g0 = settings[TRIGGER_SIGN] * roll_rate_start - settings[TRIGGER_RATE]
    g1 = settings[TRIGGER_SIGN] * roll_rate_end - settings[TRIGGER_RATE]
    t_sw = t + h
    if g1 <= 0.0:
        t_sw = t + h * g0 / (g0 - g1) if g0 > 0.0 else t
    t_sw = max(t_sw, settings[TRIGGER_ARMED])
    return min(max(t_sw, t), settings[TRIGGER_LATEST], t + h)


class ManeuverError(RolloverError, ValueError):
    """A maneuver description is invalid."""


def profile(times, values) -> np.ndarray:
    """A read-only (2, n) breakpoint table [times; values] of a driver input.

    Parameters
    ----------
    times : array_like
        Strictly increasing times [s] (at least one).
    values : array_like
        Values at those times, as many as times.

    Returns
    -------
    numpy.ndarray
        The table, not writeable; beyond its ends the value is held.

    Raises
    ------
    ManeuverError
        For mismatched lengths, non-finite entries or non-increasing times.
    """
    t = np.asarray(times, dtype=np.float64)
    v = np.asarray(values, dtype=np.float64)
    if t.shape != v.shape or t.ndim != 1 or t.size == 0:
        raise ManeuverError("a profile needs equally many times and values (at least one)")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise ManeuverError("a profile contains NaN or infinite values")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise ManeuverError("profile times must be strictly increasing")
    out = np.vstack([t, v])
    out.setflags(write=False)
    return out


_ZERO = profile([0.0], [0.0])


@dataclass(frozen=True)
class Maneuver:
    """A driver input program.

    Parameters
    ----------
    name : str
        Label used in reports.
    steer : numpy.ndarray
        (2, n) table: time [s], handwheel angle [rad].
    steer_after : numpy.ndarray
        (2, n) table used once the switch fires: time since the switch [s], handwheel [rad].
    brake : numpy.ndarray
        (2, n) table: time [s], total brake torque at the wheels [N m].
    drive : numpy.ndarray
        (2, n) table: time [s], total drive torque [N m].
    speed_hold : bool
        Hold the entry speed with the drive torque (never brakes).
    trigger_rate : float
        Roll rate [rad/s] at or below which the switch fires; NaN for no switch.
    trigger_armed : float
        Earliest time the switch may fire [s].
    trigger_latest : float
        Time the switch fires at the latest [s].
    trigger_sign : float
        Sign applied to the roll rate before comparing (+1 for a first steer to the left).
    duration : float
        Suggested simulation length [s].
    description : str
        Human-readable summary with the amplitudes used.
    """

    name: str
    steer: np.ndarray = field(default_factory=lambda: _ZERO)
    steer_after: np.ndarray = field(default_factory=lambda: _ZERO)
    brake: np.ndarray = field(default_factory=lambda: _ZERO)
    drive: np.ndarray = field(default_factory=lambda: _ZERO)
    speed_hold: bool = False
    trigger_rate: float = math.nan
    trigger_armed: float = 0.0
    trigger_latest: float = math.inf
    trigger_sign: float = 1.0
    duration: float = 10.0
    description: str = ""

    @classmethod
    def held(
        cls, handwheel: float, duration: float = 10.0, speed_hold: bool = False, name: str = "held"
    ) -> Maneuver:
        """The handwheel held at one angle from the start; no brake, no drive, no switch.

        Parameters
        ----------
        handwheel : float
            Handwheel angle [rad], positive turning left.
        duration : float
            Suggested run length [s].
        speed_hold : bool
            Hold the entry speed with the drive torque.
        name : str
            Label used in reports.

        Returns
        -------
        Maneuver
        """
        return cls(name, steer=profile([0.0], [float(handwheel)]), duration=duration, speed_hold=speed_hold)

    def settings(self, speed: float) -> np.ndarray:
        """The packed settings vector for an entry speed [m/s].

        Parameters
        ----------
        speed : float
            Entry speed, the speed-hold target [m/s].

        Returns
        -------
        numpy.ndarray
        """
        s = np.zeros(N_SETTINGS)
        s[SPEED_TARGET] = speed
        s[SPEED_HOLD] = 1.0 if self.speed_hold else 0.0
        enabled = not math.isnan(self.trigger_rate)
        s[TRIGGER_ENABLED] = 1.0 if enabled else 0.0
        s[TRIGGER_RATE] = self.trigger_rate if enabled else 0.0
        s[TRIGGER_ARMED] = self.trigger_armed
        s[TRIGGER_LATEST] = min(self.trigger_latest, NEVER)
        s[TRIGGER_SIGN] = self.trigger_sign
        return s

    def handwheel(self, t, t_switch: float | None = None) -> np.ndarray:
        """Handwheel angle [rad] at times ``t`` given the switch time.

        Parameters
        ----------
        t : array_like
            Times [s].
        t_switch : float, optional
            Time the switch fired (None if it did not).

        Returns
        -------
        numpy.ndarray
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ts = NEVER if t_switch is None else float(t_switch)
        return np.array([handwheel_at(ti, ts, self.steer, self.steer_after) for ti in t])

    def mirrored(self) -> Maneuver:
        """The same maneuver to the other side (handwheel negated).

        Returns
        -------
        Maneuver
        """
        return replace(
            self,
            steer=profile(self.steer[0], -self.steer[1]),
            steer_after=profile(self.steer_after[0], -self.steer_after[1]),
            trigger_sign=-self.trigger_sign,
        )
