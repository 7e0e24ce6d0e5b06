"""What the procedures share: the slowly-increasing-steer reference angle as tasks and wheel
lift from the tire deflections."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import InputError
from ..units import DEG
from .procedures import reference_angle_one_side
from .tasks import run_tasks


def sis_angles(vehicle, speed: float, repeats: int = 3, runner=run_tasks, dt: float = 1e-3) -> list[dict]:
    """The slowly-increasing-steer runs: ``repeats`` to the left, then to the right.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float
        Test speed [m/s].
    repeats : int
        Runs each side (the standards ask for three; the simulation repeats itself exactly).
    runner : callable
        Task runner.
    dt : float
        Integration step [s].

    Returns
    -------
    list of dict
        ``direction`` and ``angle_deg`` of each run.
    """
    if not (isinstance(repeats, int) and repeats >= 1):
        raise InputError(f"repeats must be a positive integer, got {repeats!r}")
    directions = ["left"] * repeats + ["right"] * repeats
    angles = runner(reference_angle_one_side, [(vehicle, d, speed, 13.5 * DEG, dt) for d in directions])
    return [
        {"direction": d, "angle_deg": float(np.degrees(a))} for d, a in zip(directions, angles, strict=True)
    ]


def reference_steer(vehicle, speed: float, repeats: int = 3, runner=run_tasks, dt: float = 1e-3):
    """The slowly-increasing-steer runs and the reference handwheel angle: their mean.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    speed : float
        Test speed [m/s].
    repeats : int
        Runs each side.
    runner : callable
        Task runner.
    dt : float
        Integration step [s].

    Returns
    -------
    runs : list of dict
        ``direction`` and ``angle_deg`` of each run (:func:`sis_angles`).
    angle : float
        The mean of their angles [rad], which the procedures scale their steering by.
    """
    runs = sis_angles(vehicle, speed, repeats, runner, dt)
    return runs, float(np.mean([r["angle_deg"] for r in runs])) * DEG


def wheel_lift(table: pd.DataFrame) -> dict[str, np.ndarray]:
    """Height of each tire above the ground [m]: minus the tire deflection where it is negative.

    The full-car model's tire deflection is the static deflection less the corner's rise
    (models/full_car.py); below zero the tire has left the road by that much.

    Parameters
    ----------
    table : pandas.DataFrame
        A full-car trajectory (``tire_defl_fl`` ... ``tire_defl_rl``).

    Returns
    -------
    dict
        Wheel (``fl``, ``fr``, ``rr``, ``rl``) to lift [m], never negative.
    """
    return {w: np.maximum(-table[f"tire_defl_{w}"].to_numpy(), 0.0) for w in ("fl", "fr", "rr", "rl")}


def two_wheel_lift_height(table: pd.DataFrame) -> np.ndarray:
    """The height both wheels of one side are off the ground together [m], over time.

    Parameters
    ----------
    table : pandas.DataFrame
        A full-car trajectory.

    Returns
    -------
    numpy.ndarray
        ``max(min(left front, left rear), min(right front, right rear))`` at each row.
    """
    lift = wheel_lift(table)
    return np.maximum(np.minimum(lift["fl"], lift["rl"]), np.minimum(lift["fr"], lift["rr"]))


def value_at(table: pd.DataFrame, column: str, t: float) -> float:
    """``column`` interpolated at time ``t`` (NaN past the end of a run that stopped).

    Parameters
    ----------
    table : pandas.DataFrame
        A trajectory.
    column : str
        Column name.
    t : float
        Time [s].

    Returns
    -------
    float
    """
    times = table["t"].to_numpy()
    if t > times[-1] + 1e-9:
        return float("nan")
    return float(np.interp(t, times, table[column].to_numpy()))
