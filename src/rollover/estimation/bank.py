"""Road bank from what the sensors disagree on.

The inertial sensors see the body's attitude to gravity: at quasi-steady state the tilt
``asin((a_y - v_x r) / g)`` of the lateral accelerometer is the roll relative to the road
plus the road bank. The suspension sensors see only the roll relative to the road (thesis
4.1: the reason they were chosen). Their difference is the bank, wrong during transients
(the sideslip acceleration enters the tilt), so it is low-passed and held while the body
rolls fast. Thesis Case IV fails for want of this estimate.
"""

from __future__ import annotations

import math

from ..errors import InputError
from ..units import GRAVITY


class BankEstimator:
    """Online road-bank estimate: low-passed (inertial tilt - suspension roll).

    Parameters
    ----------
    time_constant : float
        Low-pass time constant [s].
    max_roll_rate : float
        Above this roll rate [rad/s] the estimate is held (the tilt is a transient then).
    limit : float
        Bound on the estimate [rad].
    max_step : float
        Longest time the filter advances in one sample [s]: a sample after a long hold
        counts as one step of this length, not the whole gap.
    """

    def __init__(
        self,
        time_constant: float = 1.0,
        max_roll_rate: float = 0.1,
        limit: float = math.radians(45),
        max_step: float = 0.05,
    ):
        for name, value in (
            ("time_constant", time_constant),
            ("max_roll_rate", max_roll_rate),
            ("limit", limit),
            ("max_step", max_step),
        ):
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be positive, got {value!r}")
        self.time_constant = float(time_constant)
        self.max_roll_rate = float(max_roll_rate)
        self.limit = float(limit)
        self.max_step = float(max_step)
        self.bank = 0.0
        self.t_last: float | None = None
        self.updates = 0

    @staticmethod
    def tilt(lateral_acceleration: float, speed: float, yaw_rate: float) -> float:
        """Static tilt of the body from the lateral accelerometer [rad] (NaN if unknown).

        Parameters
        ----------
        lateral_acceleration : float
            Body-fixed lateral accelerometer [m/s^2].
        speed : float
            Longitudinal speed [m/s].
        yaw_rate : float
            Yaw rate [rad/s].

        Returns
        -------
        float
        """
        s = (lateral_acceleration - speed * yaw_rate) / GRAVITY
        return math.asin(min(max(s, -1.0), 1.0)) if math.isfinite(s) else math.nan

    def step(self, t: float, tilt: float, roll_relative: float, roll_rate: float) -> float:
        """Take one sample; returns the bank estimate [rad].

        Parameters
        ----------
        t : float
            Time [s].
        tilt : float
            Inertial tilt (roll to gravity) [rad]; NaN holds the estimate.
        roll_relative : float
            Roll relative to the road, from the suspension-based observer [rad].
        roll_rate : float
            Roll rate [rad/s] (gates the update).

        Returns
        -------
        float
        """
        # held samples do not count: the filter advances by at most one max_step a sample
        dt = 0.0 if self.t_last is None else min(t - self.t_last, self.max_step)
        self.t_last = t
        if not (math.isfinite(tilt) and math.isfinite(roll_relative)):
            return self.bank
        if not (math.isfinite(roll_rate) and abs(roll_rate) <= self.max_roll_rate):
            return self.bank
        raw = min(max(tilt - roll_relative, -self.limit), self.limit)
        if self.updates == 0:
            self.bank = raw
        else:
            self.bank += min(dt / self.time_constant, 1.0) * (raw - self.bank)
        self.bank = min(max(self.bank, -self.limit), self.limit)
        self.updates += 1
        return self.bank
