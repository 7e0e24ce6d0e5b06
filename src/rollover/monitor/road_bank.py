"""The road bank the monitor feeds to its observer and predictor: a known bank, a flat road,
or the online estimate (inertial tilt minus suspension roll) updated at quasi-steady state."""

from __future__ import annotations

import math

import numpy as np

from ..estimation import signals as S
from ..estimation.bank import BankEstimator
from ..models import full_car as FC
from .observer import Observer
from .settings import MonitorSettings


def heading_velocity(full: np.ndarray) -> tuple[float, float]:
    """Forward and lateral velocity in the heading frame from a full-car state.

    Parameters
    ----------
    full : numpy.ndarray
        Full-car state (road-frame velocities, yaw, road yaw).

    Returns
    -------
    (float, float)
        u, v [m/s].
    """
    rel = full[FC.YAW] - full[FC.ROAD_YAW]
    c, s = math.cos(rel), math.sin(rel)
    vx, vy = full[FC.VX_ROAD], full[FC.VY_ROAD]
    return float(vx * c + vy * s), float(-vx * s + vy * c)


class BankTracker:
    """The bank a sample: ``MonitorSettings.bank`` known, none, or estimated online.

    The estimate takes the accelerometer's tilt with the gyro's own yaw rate (the EKF's would
    have absorbed the bank into its gyro-bias state) and the EKF's speed, and is updated only
    at quasi-steady state, where the sideslip acceleration that the tilt cannot tell from
    gravity is small (yaw and sideslip accelerations low-passed, ``BankSettings``).

    Parameters
    ----------
    settings : MonitorSettings
        The monitor's settings (``bank``, ``bank_time_constant`` and ``bank_estimate``).
    """

    def __init__(self, settings: MonitorSettings):
        b = settings.bank_estimate
        self.mode = settings.bank
        self.limits = b
        self.estimator = BankEstimator(
            settings.bank_time_constant, max_roll_rate=b.max_roll_rate, limit=b.limit, max_step=b.max_step
        )
        self._t: float | None = None
        self._vy_last = self._r_last = self._vy_dot = self._yaw_accel = 0.0

    @property
    def bank(self) -> float:
        """The current bank estimate [rad]."""
        return self.estimator.bank

    def step(self, t: float, z: np.ndarray, obs: Observer) -> float:
        """The bank for this sample [rad], before the observer takes it.

        Parameters
        ----------
        t : float
            Time [s].
        z : numpy.ndarray
            This sample's healthy readings (``MEAS_NAMES`` order, NaN elsewhere).
        obs : Observer
            The observer, at the previous sample.

        Returns
        -------
        float
        """
        if self.mode == "none":
            return 0.0
        if not isinstance(self.mode, str):
            return float(self.mode)
        if obs.t_last is None:
            return self.estimator.bank
        b = self.limits
        full = obs.full_state(z)
        u, vy = heading_velocity(full)
        r = float(full[FC.YAW_RATE])
        dt = t - self._t if self._t is not None else 0.0
        if dt > 0:
            w = min(dt / b.steady_time_constant, 1.0)
            self._vy_dot += w * ((vy - self._vy_last) / dt - self._vy_dot)
            self._yaw_accel += w * ((r - self._r_last) / dt - self._yaw_accel)
        self._t, self._vy_last, self._r_last = t, vy, r
        steady = (
            abs(self._vy_dot) < b.steady_lateral_acceleration
            and abs(self._yaw_accel) < b.steady_yaw_acceleration
            and abs(obs.roll_rate) < b.steady_roll_rate
        )
        if not steady:
            return self.estimator.bank
        yaw_rate = z[S.YAW_RATE] if math.isfinite(z[S.YAW_RATE]) else r
        tilt = BankEstimator.tilt(z[S.AY], u, yaw_rate)
        if not math.isfinite(tilt):
            return self.estimator.bank
        return self.estimator.step(t, tilt, obs.roll, obs.roll_rate)
