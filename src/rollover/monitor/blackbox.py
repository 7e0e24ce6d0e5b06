"""The black box: the statuses a monitor recorded, as a table, drained in chunks."""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from dataclasses import fields

import numpy as np
import pandas as pd

from .status import SENSORS, MonitorStatus

TEXT = ("level", "raw_level", "lift_side")  # the table's text columns


def status_table(statuses: Iterable[MonitorStatus]) -> pd.DataFrame:
    """Statuses as a table: ``t, roll, roll_rate, ay, ltr, ttr, time_to_lift, peak_ltr,
    probability, probability_lift, reachable_time_to_lift, level, bank, cg_height, dropout,
    raw_level, lift_side`` and one ``ok_<sensor>`` column a channel.

    Angles are in radians; ``ttr`` and ``time_to_lift`` are inf when nothing is predicted
    within the horizon. ``level`` (latched) and ``raw_level`` are the names (``none``,
    ``caution``, ``warning``), as the CSV outputs have always written the level;
    ``lift_side`` is ``left``, ``right`` or ``none``.

    Parameters
    ----------
    statuses : iterable of MonitorStatus
        The statuses.

    Returns
    -------
    pandas.DataFrame
    """
    names = [f.name for f in fields(MonitorStatus)]
    columns = [n for n in names if n != "healthy"]
    # the instance dicts directly: dataclasses.asdict deep-copies every field (slow at 100 Hz)
    rows = [s.__dict__ for s in statuses]
    if not rows:
        df = pd.DataFrame({c: pd.Series(dtype=object if c in TEXT else float) for c in columns})
        for name in SENSORS:
            df[f"ok_{name}"] = pd.Series(dtype=bool)
        return df.rename(columns={"lateral_acceleration": "ay"})
    # the levels as their names: an IntEnum column would otherwise become numbers
    df = pd.DataFrame({c: [str(r[c]) for r in rows] if c in TEXT else [r[c] for r in rows] for c in columns})
    healthy = np.array([r["healthy"] for r in rows], dtype=bool).reshape(len(rows), len(SENSORS))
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


class BlackBoxFile:
    """The black box on disk: an append-only CSV of every status, flushed as it goes.

    Rows are appended and handed to the operating system (``flush``) at every
    :meth:`append`; the caller appends at least once a second of samples (``rollover run``
    does), so a process killed outright (SIGKILL, power kept) loses at most the statuses
    since the last append. The file is never rewritten: what was flushed stays readable by
    :func:`read_black_box`, which drops a last line cut short by the kill.

    Parameters
    ----------
    path : str or Path
        The file; created (truncated when it exists) with the header on the first append.
    fsync : bool
        Also ask the disk to persist every append (survives a power cut; slower).
    """

    def __init__(self, path, fsync: bool = False):
        from pathlib import Path

        self.path = Path(path)
        self.fsync = fsync
        self._fh = None
        self._columns: list[str] | None = None
        self.rows = 0

    def append(self, table: pd.DataFrame) -> None:
        """Append statuses (a :func:`status_table`, the same columns every time) and flush.

        Parameters
        ----------
        table : pandas.DataFrame
            The statuses.
        """
        import os

        if self._fh is None:
            self._columns = list(table.columns)
            self._fh = open(self.path, "w", encoding="utf-8", newline="")  # noqa: SIM115 (kept open)
            self._fh.write(",".join(self._columns) + "\n")
        if len(table):
            self._fh.write(table[self._columns].to_csv(header=False, index=False, float_format="%.9g"))
        self._fh.flush()
        if self.fsync:
            os.fsync(self._fh.fileno())
        self.rows += len(table)

    def close(self) -> None:
        """Close the file."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def __enter__(self) -> BlackBoxFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_black_box(path) -> pd.DataFrame:
    """Read a black box file back, also one whose writer was killed mid-line.

    Parameters
    ----------
    path : str or Path
        The file :class:`BlackBoxFile` wrote.

    Returns
    -------
    pandas.DataFrame
        Every complete row (a last line without its newline is dropped).
    """
    import io
    from pathlib import Path

    text = Path(path).read_text(encoding="utf-8")
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    if not text:
        return pd.DataFrame()
    return pd.read_csv(io.StringIO(text))
