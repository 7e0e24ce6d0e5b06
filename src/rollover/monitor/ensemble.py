"""The prediction ensemble: the nominal prediction, the sigma-point members over the
estimate's uncertainty and the CG height, the probability of rollover and the fan.

When the nominal prediction comes near lift (peak |LTR| above
``MonitorSettings.probability_gate_ltr``), 8 symmetric sigma points (n = 4, equal weights):
+-2 sigma (sqrt(n)) along the Cholesky columns of the (roll, roll rate, lateral velocity)
covariance, floored for model error, and the CG height +-2 ``cg_height_std``. The
probability is the share of members that reach the rollover angle within the horizon.
Members are refreshed ``sigma_per_update`` a sample (all of them when the gate opens), so
the figure is at most a few samples old.
"""

from __future__ import annotations

import math

import numpy as np

from ..models import full_car as FC
from ..prediction import FastPredictor
from ..vehicle import Vehicle
from .observer import Observer
from .settings import MonitorSettings

N_UNCERTAIN = 4  # roll, roll rate, lateral velocity, CG height
SPREAD = math.sqrt(N_UNCERTAIN)  # symmetric sigma points with equal weights sit at sqrt(n) sigma
N_MEMBERS = 2 * N_UNCERTAIN


class Ensemble:
    """The predictors at the monitor's CG height and the ensemble's members.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    settings : MonitorSettings
        The monitor's settings (horizon, step, method, model, the ensemble's fields).
    cg_height : float
        CG height the predictors take [m].
    """

    def __init__(self, vehicle: Vehicle, settings: MonitorSettings, cg_height: float):
        self.vehicle = vehicle
        self.settings = settings
        self.n_members = N_MEMBERS
        self.member_rolls = np.zeros(N_MEMBERS, dtype=bool)
        self.member_fresh = False
        self.next_member = 0
        self.rebuild(cg_height)

    def rebuild(self, cg_height: float) -> None:
        """Build the predictors at a CG height.

        Parameters
        ----------
        cg_height : float
            CG height [m].
        """
        s = self.settings
        args = {
            "horizon": s.horizon,
            "dt": s.dt,
            "method": s.method,
            "model": s.model,
            "rollover_roll": self.vehicle.critical_roll,
        }

        def at(h):
            v = (
                self.vehicle
                if h == self.vehicle.body.cg_height
                else self.vehicle.with_changes(body={"cg_height": h})
            )
            return FastPredictor(v, **args)

        self.nominal = at(cg_height)
        # the state members run on their own predictor, so that the nominal trajectory
        # stays in ``self.nominal`` after the sample (the fan figure, the evaluation)
        self.members_predictor = at(cg_height)
        spread = SPREAD * s.cg_height_std
        self.high = at(cg_height + spread)
        self.low = at(max(cg_height - spread, s.cg_height_estimate.floor(self.vehicle)))
        self.cg_height = cg_height

    def members(self, obs: Observer, x_full: np.ndarray) -> list[tuple[FastPredictor, np.ndarray]]:
        """The 8 sigma points, each with the predictor to run it on.

        Parameters
        ----------
        obs : Observer
            The observer (its roll covariance).
        x_full : numpy.ndarray
            The estimate as full-car states.

        Returns
        -------
        list of (FastPredictor, numpy.ndarray)
        """
        s = self.settings
        cov = obs.roll_covariance()
        floors = (s.roll_std_floor, s.roll_rate_std_floor, s.lateral_velocity_std_floor)
        for i, f in enumerate(floors):
            cov[i, i] += f * f
        try:
            chol = np.linalg.cholesky(cov)
        except np.linalg.LinAlgError:
            chol = np.diag(np.sqrt(np.maximum(np.diag(cov), 0.0)))
        rel_yaw = x_full[FC.YAW] - x_full[FC.ROAD_YAW]
        across = (-math.sin(rel_yaw), math.cos(rel_yaw))  # the heading frame's y in road axes
        out = []
        for j in range(3):
            for sign in (1.0, -1.0):
                x = x_full.copy()
                x[FC.ROLL] += sign * SPREAD * chol[0, j]
                x[FC.ROLL_RATE] += sign * SPREAD * chol[1, j]
                x[FC.VX_ROAD] += sign * SPREAD * chol[2, j] * across[0]
                x[FC.VY_ROAD] += sign * SPREAD * chol[2, j] * across[1]
                out.append((self.members_predictor, x))
        out.append((self.high, x_full))
        out.append((self.low, x_full))
        return out

    def probability(self, obs: Observer, x_full: np.ndarray, inputs: tuple, peak_ltr: float) -> float:
        """Probability of rollover within the horizon (0 while the gate is shut).

        Parameters
        ----------
        obs : Observer
            The observer.
        x_full : numpy.ndarray
            The estimate as full-car states.
        inputs : tuple
            The predictor's driver inputs (handwheel, bank, handwheel rate, extrapolation).
        peak_ltr : float
            Peak |LTR| of the nominal prediction.

        Returns
        -------
        float
        """
        s = self.settings
        if peak_ltr < s.probability_gate_ltr:
            self.member_fresh = False
            self.member_rolls[:] = False
            return 0.0
        members = self.members(obs, x_full)
        if not self.member_fresh:  # the gate just opened: run every member once
            todo = range(self.n_members)
            self.member_fresh = True
        else:
            todo = [(self.next_member + k) % self.n_members for k in range(s.sigma_per_update)]
            self.next_member = (self.next_member + s.sigma_per_update) % self.n_members
        for i in todo:
            pred, x = members[i]
            ttr, _, _ = pred.predict(x, *inputs)
            self.member_rolls[i] = math.isfinite(ttr)
        return float(np.mean(self.member_rolls))

    def fan(self, t: float, obs: Observer, x_full: np.ndarray, inputs: tuple) -> dict:
        """Every member's predicted roll, and the nominal's (for the fan figure).

        Parameters
        ----------
        t : float
            Time of the sample [s].
        obs : Observer
            The observer.
        x_full : numpy.ndarray
            The estimate as full-car states.
        inputs : tuple
            The predictor's driver inputs.

        Returns
        -------
        dict
            ``t0``, ``nominal`` (t, roll) and ``members`` (a list of (t, roll)).
        """
        nominal = self.nominal  # holds this sample's nominal prediction
        fan = {
            "t0": float(t),
            "nominal": (nominal.t.copy(), nominal.roll[: nominal.rows].copy()),
            "members": [],
        }
        for pred, x in self.members(obs, x_full):
            pred.predict(x, *inputs)
            fan["members"].append((pred.t.copy(), pred.roll[: pred.rows].copy()))
        return fan
