"""A whole log through a monitor: :func:`run_over` feeds it, :func:`replay` returns the black box."""

from __future__ import annotations

import pandas as pd

from ..estimation import signals as S
from ..vehicle.record import Vehicle
from .core import RolloverMonitor
from .inputs import log_inputs
from .settings import MonitorSettings
from .status import MonitorError


def replay(log: pd.DataFrame, vehicle: Vehicle, settings: MonitorSettings | None = None) -> pd.DataFrame:
    """Run a fresh monitor over a whole (normalised) log and return its black box.

    Deterministic: the same log, vehicle and settings give the same table.

    Parameters
    ----------
    log : pandas.DataFrame
        Log with ``t`` and ``meas_*`` columns (``rollover.io.logs.normalise``).
    vehicle : Vehicle
        The vehicle.
    settings : MonitorSettings, optional
        Monitor settings.

    Returns
    -------
    pandas.DataFrame
        One row a sample (:func:`status_table`).
    """
    monitor = RolloverMonitor(vehicle, settings)
    run_over(monitor, log)
    return monitor.black_box()


def run_over(monitor: RolloverMonitor, log: pd.DataFrame) -> None:
    """Feed every row of ``log`` to ``monitor``.

    Parameters
    ----------
    monitor : RolloverMonitor
        The monitor (its black box receives the statuses).
    log : pandas.DataFrame
        Log with ``t`` and ``meas_*`` columns; ``drive_torque`` and ``brake_torque`` [N m],
        where the log has both, go in as the monitor's inputs.
    """
    if "t" not in log.columns:
        raise MonitorError("the log has no 't' column")
    z_all = S.measurement_matrix(log)
    rows = zip(log["t"].to_numpy(dtype=float), z_all, log_inputs(log), strict=True)
    for t, z, inputs in rows:
        monitor.update(float(t), z, inputs)
