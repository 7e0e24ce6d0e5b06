"""The online CG height the predictors take: the log estimator's RLS (docs/estimation.md) run
sample by sample in the monitor.

The roll comes from the suspension-deflection sensors where all four read (it holds in
transients), else from the monitor's observer; the lateral acceleration is the body
accelerometer's with its gravity share removed; the mass is the vehicle file's (the monitor
does not know the drive and brake torques the mass estimator needs). The estimate is the CG
height above the ground with a calibrated sigma; the predictors and the ensemble's CG members
take both (:meth:`rollover.monitor.ensemble.Ensemble.rebuild`).
"""

from __future__ import annotations

import math

import numpy as np

from ..estimation import signals as S
from ..estimation.cg_height import CgHeightEstimator, RlsSettings
from ..estimation.runner import (
    cg_height_bounds,
    effective_roll_damping,
    roll_axis_height,
    suspension_roll_gains,
)
from ..models.roll_plane import RollPlaneParams
from ..units import GRAVITY
from ..vehicle import Vehicle
from .observer import Observer
from .settings import CgHeightSettings

_SUSPENSION = (S.SUSP_FL, S.SUSP_FR, S.SUSP_RR, S.SUSP_RL)


class CgHeightTracker:
    """The online CG-height estimate and its sigma, clamped, and whether the predictors need a rebuild.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its nominal CG height, suspension geometry and mass).
    settings : CgHeightSettings
        Gate, bounds and rebuild step.
    """

    def __init__(self, vehicle: Vehicle, settings: CgHeightSettings):
        rp = RollPlaneParams.from_vehicle(vehicle)
        self.vehicle = vehicle
        self.nominal = vehicle.body.cg_height
        self.floor = settings.floor(vehicle)
        self.settings = settings
        self.axis = roll_axis_height(vehicle)
        low, high = cg_height_bounds(vehicle)
        rls = RlsSettings(
            prior=self.nominal - self.axis,
            prior_covariance=0.1**2,
            min_height=max(low - self.axis, 0.0),
            max_height=high - self.axis,
        )
        self.estimator = CgHeightEstimator(rp, rls)
        self.roll_damping = effective_roll_damping(vehicle)
        self.gains = suspension_roll_gains(vehicle)
        b, s = vehicle.body, vehicle.suspension
        self.tracks = (b.track_front, b.track_rear)
        self.stops = (rls.max_travel_share * s.bump_travel, rls.max_travel_share * s.rebound_travel)
        self.sigma = math.inf

    def suspension_roll(self, z: np.ndarray) -> float:
        """Body roll from the four suspension deflections (NaN when one is missing).

        Parameters
        ----------
        z : numpy.ndarray
            The measurement vector (``rollover.estimation.signals`` slots).

        Returns
        -------
        float
            Roll [rad], as :func:`rollover.estimation.runner.suspension_roll`.
        """
        fl, fr, rr, rl = (z[i] for i in _SUSPENSION)
        if not all(math.isfinite(v) for v in (fl, fr, rr, rl)):
            return math.nan
        front = -math.asin(max(min((fl - fr) / self.tracks[0], 1.0), -1.0)) * self.gains[0]
        rear = -math.asin(max(min((rl - rr) / self.tracks[1], 1.0), -1.0)) * self.gains[1]
        return 0.5 * (front + rear)

    def step(self, t: float, obs: Observer, current: float, z: np.ndarray | None = None, bank: float = 0.0):
        """Take one sample; the new CG height [m] and its sigma [m] when a rebuild is due, else None.

        Parameters
        ----------
        t : float
            Time [s].
        obs : Observer
            The observer, after this sample (roll, roll rate, lateral acceleration: used where
            the measurements lack the suspension deflections or the gyro).
        current : float
            The CG height the predictors take now [m].
        z : numpy.ndarray, optional
            The sample's healthy measurements (``rollover.estimation.signals`` slots).
        bank : float
            The road bank estimate [rad].

        Returns
        -------
        tuple of float or None
            ``(cg_height, cg_height_sigma)`` when the estimate moved more than the rebuild step
            (or its sigma did), else None.
        """
        s = self.settings
        roll, rate, a_y = obs.roll, obs.roll_rate, obs.lateral_acceleration
        near_stops = False
        if z is not None:
            roll_susp = self.suspension_roll(z)
            if math.isfinite(roll_susp):
                roll = roll_susp
                d = [z[i] for i in _SUSPENSION]
                near_stops = any(v > self.stops[0] or v < -self.stops[1] for v in d)
            if math.isfinite(z[S.ROLL_RATE]):
                rate = z[S.ROLL_RATE]
            if math.isfinite(z[S.AY]):
                a_y = z[S.AY]
        if near_stops or not (math.isfinite(a_y) and math.isfinite(roll)):
            a_y = math.nan
        else:  # the body accelerometer's gravity share removed: the road-plane lateral force
            a_y = (a_y - GRAVITY * math.cos(bank) * math.sin(roll)) / math.cos(roll)
        self.estimator.step(t, roll, rate, a_y, roll_damping=self.roll_damping)
        if self.estimator.updates < s.min_updates:
            return None
        h = self.estimator.cg_height + self.axis
        h = min(max(h, self.floor), s.max_height)
        sigma = self.estimator.sigma
        moved = abs(h - current) > s.rebuild_step or abs(sigma - self.sigma) > s.rebuild_step
        if not moved:
            return None
        self.sigma = sigma
        return h, sigma
