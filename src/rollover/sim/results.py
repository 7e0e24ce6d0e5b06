"""The result of a run: its trajectory table, its events and its summary.

:class:`SimulationResult` holds the trajectory as a DataFrame (SI units, columns documented
in ``docs/model.md``), the events (wheel lift of each tire, two-wheel lift, rollover) and a
JSON-ready summary; :func:`find_events` reads the events from a table and
:func:`trajectory_table` builds the table from a run's records.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..maneuvers.record import Maneuver
from ..physics.road import Road
from ..runtime.interp import crossing_time
from ..units import GRAVITY, KMH
from ..vehicle.record import Vehicle
from .model_specs import MODELS, ModelSpec

WHEELS = ("fl", "fr", "rr", "rl")


@dataclass
class SimulationResult:
    """Trajectory, events and summary of one run.

    Attributes
    ----------
    table : pandas.DataFrame
        One row a recorded step; SI units.
    events : dict
        Times [s] or None: ``wheel_lift_fl`` ... ``wheel_lift_rl``, ``first_wheel_lift``,
        ``two_wheel_lift``, ``rollover``, and ``countersteer`` (fishhook switch).
    vehicle : Vehicle
    maneuver : Maneuver
    speed : float
        Entry speed [m/s].
    stopped : str or None
        Why the run ended early (``"roll limit"``), else None.
    """

    table: pd.DataFrame
    events: dict
    vehicle: Vehicle
    maneuver: Maneuver
    speed: float
    rollover_roll: float
    stopped: str | None = None
    road: Road = field(default_factory=Road.flat)
    model: str = "full"

    def summary(self) -> dict:
        """Peak values and event times, JSON-ready (times in s, null when absent).

        Keys are snake_case with the unit as the suffix (``_s``, ``_deg``, ``_m_s2`` ...);
        dimensionless figures (LTR) carry none. ``peak_roll_deg`` is the peak |roll| (as in
        ``rollover sweep``, ``evaluate`` and the standard tests), ``peak_roll_side`` the side
        that roll lifts.

        Returns
        -------
        dict
        """
        df = self.table
        peak = df.loc[df["roll"].abs().idxmax()]
        lift = self.events["two_wheel_lift"]
        bank_at_lift = None
        if lift is not None and "bank" in df:
            bank_at_lift = math.degrees(float(df["bank"].iloc[(df["t"] - lift).abs().argmin()]))
        return {
            "vehicle": self.vehicle.name,
            "model": self.model,
            "maneuver": self.maneuver.name,
            "description": self.maneuver.description,
            "speed_kmh": round(self.speed / KMH, 3),
            "duration_s": float(df["t"].iloc[-1]),
            "peak_roll_deg": float(np.degrees(abs(peak["roll"]))),
            "peak_roll_side": roll_side(float(peak["roll"])),
            "peak_abs_ltr": float(df["ltr"].abs().max()),
            "peak_ay_m_s2": float(df["ay"].abs().max()),
            "peak_ay_g": float(df["ay"].abs().max() / GRAVITY),
            "first_wheel_lift_s": self.events["first_wheel_lift"],
            "two_wheel_lift_s": lift,
            "rollover_s": self.events["rollover"],
            "countersteer_s": self.events["countersteer"],
            "rollover_threshold_deg": math.degrees(self.rollover_roll),
            "bank_at_two_wheel_lift_deg": bank_at_lift,
            "stopped": self.stopped,
        }


def roll_side(roll: float) -> str | None:
    """The side a roll angle lifts: positive roll lifts the left wheels.

    Parameters
    ----------
    roll : float
        Roll angle relative to the road [rad].

    Returns
    -------
    str or None
        ``"left"``, ``"right"``, or None for zero roll.
    """
    if roll > 0:
        return "left"
    if roll < 0:
        return "right"
    return None


def find_events(table: pd.DataFrame, rollover_roll: float, spec: ModelSpec | None = None) -> dict:
    """Wheel-lift, two-wheel-lift and rollover times of a trajectory.

    Parameters
    ----------
    table : pandas.DataFrame
        Trajectory with ``t``, ``roll`` and the model's tire-deflection columns.
    rollover_roll : float
        Roll angle relative to the road that counts as rollover [rad].
    spec : ModelSpec, optional
        The model that made the table (default the full car).

    Returns
    -------
    dict
        Times [s] or None. Reduced models have no single wheels: their first wheel lift is
        the lift of a side.
    """
    spec = spec or MODELS["full"]
    t = table["t"].to_numpy()
    ev: dict = {}
    # both wheels of one side off the ground: the later of the two lifts, per side
    left, right = spec.side_deflections(table)
    times = [c for c in (crossing_time(t, left), crossing_time(t, right)) if c is not None]
    ev["two_wheel_lift"] = min(times) if times else None
    if "tire_defl_fl" in table:
        for w in WHEELS:
            ev[f"wheel_lift_{w}"] = crossing_time(t, table[f"tire_defl_{w}"].to_numpy())
        lifts = [ev[f"wheel_lift_{w}"] for w in WHEELS if ev[f"wheel_lift_{w}"] is not None]
        ev["first_wheel_lift"] = min(lifts) if lifts else None
    else:
        ev["first_wheel_lift"] = ev["two_wheel_lift"]
    ev["rollover"] = crossing_time(t, rollover_roll - table["roll"].abs().to_numpy())
    return ev


def trajectory_table(
    spec: ModelSpec, times: np.ndarray, states: np.ndarray, outputs: np.ndarray
) -> pd.DataFrame:
    """A run's records as its trajectory table, with the wheel-lift and two-wheel-lift flags.

    Parameters
    ----------
    spec : ModelSpec
        The model that made the records.
    times : numpy.ndarray
        Recorded times [s].
    states : numpy.ndarray
        Recorded states, one row a time (``spec.state_names``).
    outputs : numpy.ndarray
        Recorded outputs, one row a time (``spec.aux_names`` slots).

    Returns
    -------
    pandas.DataFrame
        ``t``, the states, the outputs, ``wheel_lift_fl`` ... ``wheel_lift_rl`` (full car only)
        and ``two_wheel_lift``.
    """
    # every column made before the frame: inserting columns one by one costs more than the run
    cols: dict[str, np.ndarray] = {"t": times}
    for i, name in enumerate(spec.state_names):
        cols[name] = states[:, i]
    for name, slot in spec.aux_names.items():
        cols[name] = outputs[:, slot]
    if "fz_fl" not in cols:
        left, right = spec.side_deflections(cols)
        cols["two_wheel_lift"] = (left <= 0.0) | (right <= 0.0)
        return pd.DataFrame(cols)
    for w in WHEELS:
        cols[f"wheel_lift_{w}"] = cols[f"fz_{w}"] <= 0.0
    cols["two_wheel_lift"] = (cols["wheel_lift_fl"] & cols["wheel_lift_rl"]) | (
        cols["wheel_lift_fr"] & cols["wheel_lift_rr"]
    )
    return pd.DataFrame(cols)
