"""The black box: the statuses a monitor recorded, as a table, drained in chunks."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import asdict, fields

import numpy as np
import pandas as pd

from .status import SENSORS, MonitorStatus


def status_table(statuses: Iterable[MonitorStatus]) -> pd.DataFrame:
    """Statuses as a table: ``t, roll, roll_rate, ay, ltr, ttr, time_to_lift, peak_ltr,
    probability, level, bank, cg_height, dropout`` and one ``ok_<sensor>`` column a channel.

    Angles are in radians; ``ttr`` and ``time_to_lift`` are inf when nothing is predicted
    within the horizon.

    Parameters
    ----------
    statuses : iterable of MonitorStatus
        The statuses.

    Returns
    -------
    pandas.DataFrame
    """
    rows = [asdict(s) for s in statuses]
    columns = [f.name for f in fields(MonitorStatus) if f.name != "healthy"]
    if not rows:
        df = pd.DataFrame({c: pd.Series(dtype=object if c == "level" else float) for c in columns})
        for name in SENSORS:
            df[f"ok_{name}"] = pd.Series(dtype=bool)
        return df.rename(columns={"lateral_acceleration": "ay"})
    df = pd.DataFrame(rows, columns=[*columns, "healthy"])
    healthy = np.array([r["healthy"] for r in rows], dtype=bool)
    df = df.drop(columns="healthy")
    for i, name in enumerate(SENSORS):
        df[f"ok_{name}"] = healthy[:, i]
    return df.rename(columns={"lateral_acceleration": "ay"})


class BlackBox:
    """The most recent statuses, kept for the table.

    Parameters
    ----------
    size : int
        Statuses kept; 0 keeps none.
    """

    def __init__(self, size: int):
        self.size = size
        self.records: deque = deque(maxlen=size if size > 0 else 1)

    def record(self, status: MonitorStatus) -> None:
        """Keep a status (unless the box keeps none).

        Parameters
        ----------
        status : MonitorStatus
            The status.
        """
        if self.size > 0:
            self.records.append(status)

    def table(self) -> pd.DataFrame:
        """The recorded statuses (``status_table`` columns).

        Returns
        -------
        pandas.DataFrame
        """
        return status_table(self.records)

    def drain(self) -> pd.DataFrame:
        """The recorded statuses, emptying the box (for chunked writing).

        Returns
        -------
        pandas.DataFrame
        """
        out = status_table(self.records)
        self.records.clear()
        return out
