"""Forward prediction of the roll motion from a current state, holding the driver's inputs.

The thesis's predictor (4.5, Fig. 4.4) integrates the integrated yaw-roll model from the
estimated state with the current steering held (coasting); here any model of ``rollover.models`` can
serve. :func:`predict` returns the predicted roll angle and load-transfer ratio over the
horizon, the time to rollover (the design notes: first time the predicted roll reaches the rollover
angle; infinite when the horizon ends first) and the time to two-wheel lift (|LTR| = 1).

The streaming monitor's compiled predictor is :mod:`rollover.sim.fast_predictor`.
:func:`full_state_from_separated` maps the observers' separated-model state onto the
21 full-car states.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..integration.loop import STATUS_NONFINITE
from ..integration.records import rhs_arguments
from ..integration.solvers import RK4
from ..maneuvers.record import Maneuver
from ..models import full_car as FC
from ..models import separated as SEP
from ..physics import params as P
from ..physics.indices import time_to_threshold
from ..physics.road import Road
from ..runtime.interp import crossing_time
from ..vehicle.record import Vehicle
from .model_specs import get_model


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
        The model's state now (its layout: ``rollover.sim.model_specs.MODELS[model].state_names``).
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
        raise InputError(f"horizon must be in (0, 30] s, got {horizon!r}")
    if not math.isfinite(handwheel):
        raise InputError("handwheel must be finite")
    if not (math.isfinite(dt) and 1e-6 <= dt <= 0.02):
        raise InputError(f"dt must be between 1e-6 and 0.02 s, got {dt!r}")
    spec = get_model(model)
    x0 = np.asarray(state, dtype=float).copy()
    if x0.shape != (spec.n_states,) or not np.all(np.isfinite(x0)):
        raise InputError(f"state must be {spec.n_states} finite numbers for model {model!r}")
    rollover_roll = vehicle.critical_roll if rollover_roll is None else float(rollover_roll)
    roll_stop = max(1.2, min(rollover_roll + 0.1, math.pi / 2))  # the simulator's stop rule
    man = Maneuver.held(handwheel, duration=horizon)
    args = rhs_arguments(P.pack(vehicle), road or Road.flat(), man, 0.0, spec.options(vehicle))
    t, states, outputs, status = spec.run_fixed(x0, 0.0, dt, int(round(horizon / dt)), RK4, args, roll_stop)
    if status == STATUS_NONFINITE:
        raise ValueError(f"the predicted state became non-finite at t = {t[-1]:.4f} s")
    roll = states[:, spec.roll_slot]
    ltr = outputs[:, spec.aux_names["ltr"]]
    left, right = spec.side_deflections({name: outputs[:, slot] for name, slot in spec.aux_names.items()})
    lifts = [c for c in (crossing_time(t, left), crossing_time(t, right)) if c is not None]
    return Prediction(
        t,
        roll,
        ltr,
        time_to_threshold(t, roll, rollover_roll),
        min(lifts) if lifts else math.inf,
        states,
    )


def full_state_from_separated(
    separated: np.ndarray, p: np.ndarray, corner_deflections: np.ndarray | None = None
) -> np.ndarray:
    """The 21 full-car states that correspond to a separated-model (observer) state.

    Planar states, heave, roll and wheel spin carry over (front and rear wheel speeds to
    both wheels of the axle); pitch and pitch rate are zero (the observers do not estimate
    them); each spring is at its static compression plus its measured deflection, or its
    side's estimated deflection where the corner's measurement is missing.

    Parameters
    ----------
    separated : numpy.ndarray
        At least the 15 separated-model states (``rollover.models.separated.STATE_NAMES``).
    p : numpy.ndarray
        Packed full-car parameters of the vehicle.
    corner_deflections : numpy.ndarray, optional
        Measured spring deflections beyond static, FL, FR, RR, RL [m]; NaN where missing.

    Returns
    -------
    numpy.ndarray
        The full-car state.
    """
    x = np.zeros(FC.N_STATES)
    for full_slot, sep_slot in (
        (FC.X, SEP.X),
        (FC.VX_ROAD, SEP.VX_ROAD),
        (FC.Y, SEP.Y),
        (FC.VY_ROAD, SEP.VY_ROAD),
        (FC.Z, SEP.Z),
        (FC.VZ, SEP.VZ),
        (FC.YAW, SEP.YAW),
        (FC.YAW_RATE, SEP.YAW_RATE),
        (FC.ROLL, SEP.ROLL),
        (FC.ROLL_RATE, SEP.ROLL_RATE),
        (FC.ROAD_YAW, SEP.ROAD_YAW),
    ):
        x[full_slot] = separated[sep_slot]
    front, rear = separated[SEP.WHEEL_SPEED_FRONT], separated[SEP.WHEEL_SPEED_REAR]
    side = (
        separated[SEP.SUSP_LEFT],
        separated[SEP.SUSP_RIGHT],
        separated[SEP.SUSP_RIGHT],
        separated[SEP.SUSP_LEFT],
    )
    for i, speed in enumerate((front, front, rear, rear)):  # wheels FL, FR, RR, RL
        x[FC.WHEEL_SPEED + i] = speed
        measured = math.nan if corner_deflections is None else corner_deflections[i]
        deflection = measured if math.isfinite(measured) else side[i]
        x[FC.SPRING + i] = p[P.STATIC_COMPRESSION + i] + deflection
    return x
