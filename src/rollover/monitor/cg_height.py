"""The online CG height the predictors take (Rajamani's recursive least squares on the
roll-plane model, shifted to the full car's CG)."""

from __future__ import annotations

import math

from ..estimation.cg_height import CgHeightEstimator, RlsSettings
from ..models.roll_plane import RollPlaneParams
from ..vehicle import Vehicle
from .observer import Observer
from .settings import CgHeightSettings


class CgHeightTracker:
    """The online CG-height estimate, clamped, and whether the predictors need a rebuild.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (its nominal CG height).
    settings : CgHeightSettings
        Gate, bounds and rebuild step.
    """

    def __init__(self, vehicle: Vehicle, settings: CgHeightSettings):
        rp = RollPlaneParams.from_vehicle(vehicle)
        self.nominal = vehicle.body.cg_height
        self.floor = settings.floor(vehicle)
        self.roll_plane_height = rp.cg_height
        self.settings = settings
        # the monitor's RLS is the paper's (variable forgetting, |a_y| > 0.5 m/s^2) without the
        # log estimator's excitation gates and bounds: it is fed the EKF's roll, and the monitor
        # bounds its estimate itself (the suspension mounts' floor)
        self.estimator = CgHeightEstimator(
            rp,
            RlsSettings(
                prior=rp.cg_height,
                forgetting="variable",
                min_lateral_acceleration=0.5,
                min_roll=0.0,
                max_lateral_acceleration=math.inf,
                max_roll_rate=math.inf,
                max_roll_acceleration=math.inf,
                min_height=-math.inf,
                max_height=math.inf,
            ),
        )

    def step(self, t: float, obs: Observer, current: float) -> float | None:
        """Take one sample; the new CG height [m] when it moved enough to rebuild, else None.

        Parameters
        ----------
        t : float
            Time [s].
        obs : Observer
            The observer, after this sample (roll, roll rate, lateral acceleration).
        current : float
            The CG height the predictors take now [m].

        Returns
        -------
        float or None
        """
        s = self.settings
        h_rp = self.estimator.step(t, obs.roll, obs.roll_rate, obs.lateral_acceleration)
        if self.estimator.updates < s.min_updates:
            return None
        h = self.nominal + (h_rp - self.roll_plane_height)
        h = min(max(h, self.floor), s.max_height)
        return h if abs(h - current) > s.rebuild_step else None
