"""The measurement vector every observer takes: names and slots, defined once."""

from __future__ import annotations

import numpy as np
import pandas as pd

MEAS_NAMES = (
    "meas_vx",
    "meas_ay",
    "meas_yaw_rate",
    "meas_roll_rate",
    "meas_susp_fl",
    "meas_susp_fr",
    "meas_susp_rr",
    "meas_susp_rl",
    "meas_tilt",
    "meas_handwheel",
)
VX, AY, YAW_RATE, ROLL_RATE, SUSP_FL, SUSP_FR, SUSP_RR, SUSP_RL, TILT, HANDWHEEL = range(10)
N_MEAS = 10


def measurement_matrix(log: pd.DataFrame) -> np.ndarray:
    """The log's measurements as an (n, N_MEAS) array, NaN where a column is absent.

    Parameters
    ----------
    log : pandas.DataFrame
        Normalised log (``rollover.io.logs.normalise``).

    Returns
    -------
    numpy.ndarray
    """
    out = np.full((len(log), N_MEAS), np.nan)
    for i, name in enumerate(MEAS_NAMES):
        if name in log.columns:
            out[:, i] = log[name].to_numpy(dtype=float)
    return out
