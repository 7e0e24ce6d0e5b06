"""A maneuver from the user's own table: a CSV file of handwheel (or road-wheel) angle against
time, with optional brake and drive torques.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..units import DEG
from .record import Maneuver, ManeuverError, profile


def from_csv(path: str | Path, steering_ratio: float | None = None) -> Maneuver:
    """A user table: column ``t`` (or ``time``) and one of ``handwheel`` [rad],
    ``handwheel_deg``, ``steer`` (road wheel, rad) or ``steer_deg``; optional
    ``brake_torque`` and ``drive_torque`` [N m].

    Parameters
    ----------
    path : str or Path
        CSV file.
    steering_ratio : float, optional
        Needed when the table gives road-wheel angles.

    Returns
    -------
    Maneuver
    """
    try:
        df = pd.read_csv(path)
    except Exception as exc:  # pandas raises many types for a malformed file
        raise ManeuverError(f"{path}: cannot read CSV: {exc}") from exc
    tcol = "t" if "t" in df else "time" if "time" in df else None
    if tcol is None:
        raise ManeuverError(f"{path}: needs a 't' or 'time' column; found {', '.join(df.columns)}")
    t = pd.to_numeric(df[tcol], errors="coerce").to_numpy(float)
    if "handwheel" in df:
        hw = pd.to_numeric(df["handwheel"], errors="coerce").to_numpy(float)
    elif "handwheel_deg" in df:
        hw = pd.to_numeric(df["handwheel_deg"], errors="coerce").to_numpy(float) * DEG
    elif "steer" in df or "steer_deg" in df:
        if steering_ratio is None:
            raise ManeuverError(f"{path}: road-wheel 'steer' needs the vehicle's steering ratio")
        col = "steer" if "steer" in df else "steer_deg"
        hw = pd.to_numeric(df[col], errors="coerce").to_numpy(float) * steering_ratio
        if col == "steer_deg":
            hw *= DEG
    else:
        raise ManeuverError(f"{path}: needs a handwheel, handwheel_deg, steer or steer_deg column")
    bad = ~(np.isfinite(t) & np.isfinite(hw))
    if bad.any():
        raise ManeuverError(
            f"{path}: {bad.sum()} row(s) with missing or non-numeric values "
            f"(first at row {int(np.argmax(bad)) + 2})"
        )
    if np.any(np.diff(t) <= 0):
        raise ManeuverError(
            f"{path}: time must be strictly increasing (row {int(np.argmax(np.diff(t) <= 0)) + 3})"
        )
    kwargs = {}
    for col, key in (("brake_torque", "brake"), ("drive_torque", "drive")):
        if col in df:
            vals = pd.to_numeric(df[col], errors="coerce").to_numpy(float)
            if not np.all(np.isfinite(vals)):
                raise ManeuverError(f"{path}: column {col} has missing or non-numeric values")
            kwargs[key] = profile(t, vals)
    return Maneuver(
        "table", steer=profile(t, hw), duration=float(t[-1]), description=f"table {Path(path).name}", **kwargs
    )
