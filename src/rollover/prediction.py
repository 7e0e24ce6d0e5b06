"""Forward prediction of the roll motion from a current state, holding the driver's inputs.

The thesis's predictor (4.5, Fig. 4.4) integrates the integrated yaw-roll model from the
estimated state with the current steering held (coasting); here any model of ``rollover.models`` can
serve. :func:`predict` returns the predicted roll angle and load-transfer ratio over the
horizon, the time to rollover (DESIGN.md: first time the predicted roll reaches the rollover
angle; infinite when the horizon ends first) and the time to two-wheel lift (|LTR| = 1).
The streaming monitor and the probability of rollover build on it (issue 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import maneuvers as M
from .indices import time_to_threshold
from .road import Road
from .simulate import simulate
from .vehicle import Vehicle


@dataclass(frozen=True)
class Prediction:
    """A predicted trajectory.

    Attributes
    ----------
    t : numpy.ndarray
        Time since the prediction started [s].
    roll : numpy.ndarray
        Predicted roll relative to the road [rad].
    ltr : numpy.ndarray
        Predicted load-transfer ratio.
    time_to_rollover : float
        Time until |roll| reaches the rollover angle [s]; inf if not within the horizon.
    time_to_two_wheel_lift : float
        Time until |LTR| reaches 1 [s]; inf if not within the horizon.
    state : numpy.ndarray
        The predicted states, one row a step.
    """

    t: np.ndarray
    roll: np.ndarray
    ltr: np.ndarray
    time_to_rollover: float
    time_to_two_wheel_lift: float
    state: np.ndarray


def predict(
    vehicle: Vehicle,
    state,
    handwheel: float,
    horizon: float = 2.0,
    *,
    model: str = "yaw-roll",
    road: Road | None = None,
    dt: float = 2e-3,
    rollover_roll: float | None = None,
) -> Prediction:
    """Integrate ``model`` from ``state`` over ``horizon`` with the handwheel held.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (use one with the online CG-height estimate when there is one).
    state : array_like
        The model's state now (its layout: ``rollover.models.MODELS[model].state_names``).
    handwheel : float
        Handwheel angle held over the horizon [rad].
    horizon : float
        Prediction horizon [s].
    model : str
        Predictor model; the thesis's is the integrated yaw-roll model.
    road : Road, optional
        Road ahead (bank as estimated, or known); flat by default.
    dt : float
        Step [s].
    rollover_roll : float, optional
        Rollover angle [rad]; the vehicle's static tip angle by default.

    Returns
    -------
    Prediction
    """
    if not (math.isfinite(horizon) and 0 < horizon <= 30):
        raise ValueError(f"horizon must be in (0, 30] s, got {horizon!r}")
    if not math.isfinite(handwheel):
        raise ValueError("handwheel must be finite")
    man = M.Maneuver("held", steer=M._table([0.0], [float(handwheel)]), duration=horizon, speed_hold=False)
    res = simulate(
        vehicle,
        man,
        0.0,
        road,
        duration=horizon,
        dt=dt,
        model=model,
        x0=np.asarray(state, dtype=float),
        rollover_roll=rollover_roll,
        scheme="monolithic",
    )
    df = res.table
    t = df["t"].to_numpy()
    roll = df["roll"].to_numpy()
    ltr = df["ltr"].to_numpy()
    ttr = time_to_threshold(t, roll, res.rollover_roll)
    lift = res.events["two_wheel_lift"]
    return Prediction(
        t,
        roll,
        ltr,
        ttr,
        math.inf if lift is None else float(lift),
        df[list(res.table.columns[1 : 1 + len(state)])].to_numpy(),
    )


class FastPredictor:
    """Allocation-light predictor for the streaming monitor: the separated yaw-roll model
    (the observers' state layout) integrated with RK4 from the current estimate, handwheel
    held, returning only the times to rollover and to two-wheel lift.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle (with the online CG height when there is one).
    horizon : float
        Prediction horizon [s].
    dt : float
        RK4 step [s]; 5 ms keeps the wheel-spin mode stable above walking speed.
    rollover_roll : float, optional
        Rollover angle [rad]; the static tip angle by default.
    """

    def __init__(
        self, vehicle: Vehicle, horizon: float = 2.0, dt: float = 5e-3, rollover_roll: float | None = None
    ):
        from . import params as P
        from .integrate import RK4
        from .models import separated as SEP

        if not (math.isfinite(horizon) and 0 < horizon <= 30):
            raise ValueError(f"horizon must be in (0, 30] s, got {horizon!r}")
        self.vehicle = vehicle
        self.horizon = float(horizon)
        self.dt = float(dt)
        self.n_steps = int(round(horizon / dt))
        self.rollover_roll = vehicle.critical_roll if rollover_roll is None else float(rollover_roll)
        self._sep = SEP
        self._tab = RK4
        self.p = P.pack(vehicle, pitch_locked=True)
        self.steer = np.zeros((2, 1))
        self.man = M.Maneuver("held", steer=self.steer, duration=self.horizon)
        self.road = Road.flat()

    def predict(
        self, state: np.ndarray, handwheel: float, bank: float = 0.0
    ) -> tuple[float, float, np.ndarray]:
        """Times to rollover and to two-wheel lift from a separated-model state.

        Parameters
        ----------
        state : numpy.ndarray
            The 15 separated-model states now.
        handwheel : float
            Handwheel angle held over the horizon [rad].
        bank : float
            Road bank ahead [rad].

        Returns
        -------
        (float, float, numpy.ndarray)
            Time to rollover [s] (inf if none), time to two-wheel lift [s] (inf if none), and
            the predicted roll angles, one a step.
        """
        from .runners import separated_fixed
        from .simulate import rhs_arguments

        sep = self._sep
        if bank != self.road.bank[0]:
            self.road = Road.constant(bank=bank)
        self.steer[1, 0] = handwheel
        args, settings, switch = rhs_arguments(self.p, self.road, self.man, 0.0)
        tab = self._tab
        t, x, out, rows, _ = separated_fixed(
            np.asarray(state, dtype=float),
            0.0,
            self.dt,
            self.n_steps,
            tab.a,
            tab.b,
            tab.c,
            args,
            switch,
            settings,
            sep.N_AUX,
            sep.ROLL,
            sep.ROLL_RATE,
            min(self.rollover_roll + 0.1, math.pi / 2),
            1,
        )
        t, roll = t[:rows], x[:rows, sep.ROLL]
        ttr = time_to_threshold(t, roll, self.rollover_roll)
        side = np.minimum(out[:rows, sep.AUX_TIRE_DEFL_LEFT], out[:rows, sep.AUX_TIRE_DEFL_RIGHT])
        lift = np.flatnonzero(side <= 0.0)
        t_lift = float(t[lift[0]]) if lift.size else math.inf
        return ttr, t_lift, roll
