"""Other loggers' files into the canonical log (docs/logs.md), chosen by the file type.

:func:`open_log` is the one interface: give it a path, a signal map (:mod:`.signal_map`)
and, for a CAN trace, a DBC; it returns a :class:`LogStream`, an iterable of normalised
chunks (``rollover.io.logs.normalise``: ``t`` and SI ``meas_*`` columns in ISO 8855) on one
clock (:mod:`.align`), read a piece at a time so memory stays bounded for long logs.

========================================  ============================================
file                                      reader
========================================  ============================================
``.csv``, ``.parquet``                    ours (``rollover.io.logs``), renamed by the map
``.mf4``, ``.mdf``, ``.dat``              MDF4 / MDF3 (``asammdf``)
``.asc``, ``.blf``, ``.log``, ``.trc``    CAN traces (``python-can``) + a DBC (``cantools``)
a bag directory, ``.db3``, ``.mcap``      ROS 2 bags (``rosbags``)
========================================  ============================================
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import pandas as pd

from ..logs import CheckedLog, LogError, _iter_chunks, normalise
from ..plausibility import Finding
from .align import Aligner
from .mounting import CALIBRATION_WINDOW_S, IMU_COLUMNS, Mounting
from .signal_map import ALIGN_METHODS, FRAMES, Signal, SignalMap, load_signal_map
from .sources import can_blocks, load_dbc, mdf_blocks, rosbag_blocks

TABLE_SUFFIXES = (".csv", ".parquet")
MDF_SUFFIXES = (".mf4", ".mdf", ".dat")
CAN_SUFFIXES = (".asc", ".blf", ".log", ".trc")
BAG_SUFFIXES = (".db3", ".mcap")

__all__ = [
    "ALIGN_METHODS",
    "FRAMES",
    "IMU_COLUMNS",
    "Aligner",
    "LogStream",
    "Mounting",
    "Signal",
    "SignalMap",
    "kind_of",
    "load_dbc",
    "load_signal_map",
    "open_log",
]


def kind_of(path: str | Path) -> str:
    """The reader a file takes: ``table``, ``mdf``, ``can`` or ``bag``.

    Parameters
    ----------
    path : str or Path
        The log.

    Returns
    -------
    str

    Raises
    ------
    LogError
        A missing file or one of no known type.
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file")
    if path.is_dir():
        if (path / "metadata.yaml").exists():
            return "bag"
        raise LogError(f"{path}: a directory, and not a ROS 2 bag (no metadata.yaml)")
    suffix = path.suffix.lower()
    for kind, suffixes in (
        ("table", TABLE_SUFFIXES),
        ("mdf", MDF_SUFFIXES),
        ("can", CAN_SUFFIXES),
        ("bag", BAG_SUFFIXES),
    ):
        if suffix in suffixes:
            return kind
    known = ", ".join((*TABLE_SUFFIXES, *MDF_SUFFIXES, *CAN_SUFFIXES, *BAG_SUFFIXES))
    raise LogError(f"{path}: unknown log type {suffix or '(no suffix)'!r}; known: {known} or a bag directory")


class LogStream:
    """A log read a chunk at a time: iterate it once for normalised chunks.

    Parameters
    ----------
    path : str or Path
        The log.
    signals : SignalMap, optional
        The signal map (needed for every type but our own CSV/Parquet).
    dbc : str or Path, optional
        DBC for a CAN trace.
    chunk_rows : int
        Rows a chunk holds at most.
    accept_implausible : bool
        Read a log that fails the plausibility checks anyway, flagged in ``report``.

    Attributes
    ----------
    kind : str
        The reader (:func:`kind_of`).
    report : dict
        Filled while reading: ``channels`` (per column: samples, dropped, gaps, jitter,
        from :attr:`Aligner.report`), ``rate_hz`` of the clock, ``skipped_ticks`` (every
        channel in a gap: no row), for a CAN trace ``frames`` and ``skipped_frames``, and
        the plausibility keys of :class:`rollover.io.logs.CheckedLog` (``plausibility_warnings``,
        ``plausibility_overridden``, ``clock_start_s``, ``clock_start_utc``).
    """

    def __init__(
        self,
        path,
        signals: SignalMap | None = None,
        dbc=None,
        chunk_rows: int = 20000,
        accept_implausible: bool = False,
    ):
        self.path = Path(path)
        self.kind = kind_of(self.path)
        self.signals = signals
        self.dbc = dbc
        self.chunk_rows = chunk_rows
        self.accept_implausible = accept_implausible
        self.report: dict = {}
        if self.kind != "table" and signals is None:
            raise LogError(f"{self.path}: a {self.kind.upper()} log needs a signal map (--signals MAP.toml)")
        if self.kind == "can" and dbc is None:
            raise LogError(f"{self.path}: a CAN trace needs a DBC to decode it (--dbc CAR.dbc)")
        if dbc is not None:
            load_dbc(dbc)  # a broken DBC is an error before anything else happens

    def __iter__(self) -> Iterator[pd.DataFrame]:
        units = None
        if self.signals is not None:
            units = {c: s.unit for c, s in self.signals.signals.items()}
        self._checked = CheckedLog(
            self._chunks(), str(self.path), units, self.accept_implausible, report=self.report
        )
        return self._checked

    def _chunks(self) -> Iterator[pd.DataFrame]:
        if self.kind == "table":
            yield from self._table()
            return
        if self.kind == "mdf":
            blocks = mdf_blocks(self.path, self.signals)
        elif self.kind == "can":
            blocks = can_blocks(self.path, self.signals, self.dbc, self.report)
        else:
            blocks = rosbag_blocks(self.path, self.signals)
        aligner = Aligner(self.signals.signals.values(), self.signals.rate_hz, self.chunk_rows)
        mounting = self.signals.mounting
        held: list[pd.DataFrame] = []  # the log's beginning, while the mounting is calibrated
        rows = 0

        def aligned():
            for block, watermark in blocks:
                for column, (t, v) in block.items():
                    if t.size:
                        aligner.push(column, t, v)
                if watermark == math.inf:
                    aligner.finish()
                yield from aligner.emit(watermark)
            aligner.finish()
            yield from aligner.emit(math.inf, final=True)

        def mounted(chunks):
            if mounting is None:
                yield from chunks
                return
            for chunk in chunks:
                if mounting.rot is None:
                    held.append(chunk)
                    if chunk["t"].iloc[-1] - held[0]["t"].iloc[0] < CALIBRATION_WINDOW_S:
                        continue
                    mounting.find(pd.concat(held, ignore_index=True))
                    yield from (mounting.apply(c) for c in held)
                    held.clear()
                    continue
                yield mounting.apply(chunk)
            if held:  # a log shorter than the calibration window
                mounting.find(pd.concat(held, ignore_index=True))
                yield from (mounting.apply(c) for c in held)

        rates_checked = False
        for chunk in mounted(aligned()):
            rows += len(chunk)
            if not rates_checked:
                rates_checked = True
                self._checked._take(self._declared_rates(aligner))
            yield self._check(chunk, rows - len(chunk))
        if mounting is not None:
            self.report["mounting"] = dict(mounting.report)
        self.report["channels"] = aligner.report
        self.report["rate_hz"] = aligner.rate_hz
        self.report["skipped_ticks"] = aligner.skipped
        empty = [c for c, r in aligner.report.items() if r["samples"] == 0]
        if rows == 0 or len(empty) == len(aligner.channels):
            raise LogError(f"{self.path}: the log has no samples of the mapped channels")
        self.report["empty_channels"] = empty

    def _declared_rates(self, aligner: Aligner) -> list[Finding]:
        """A channel sampled at another rate than its map declares: a stretched clock (or a
        wrong rate_hz), judged on its first samples."""
        found = []
        for column, ch in aligner.channels.items():
            rate, dt = ch.signal.rate_hz, ch.median_dt
            if not rate or not dt or ch.samples < 20:
                continue
            factor = dt * rate
            if not 1 / 1.5 <= factor <= 1.5:
                found.append(
                    Finding(
                        "error",
                        column,
                        "clock",
                        f"its samples come every {dt:.3g} s, {factor:.3g} times the period of its "
                        f"declared rate_hz = {rate:g} (a stretched clock, or a wrong rate)",
                        f"check the clock of {ch.signal.channel!r} or its rate_hz in {self.signals.source}",
                    )
                )
        return found

    def _check(self, chunk: pd.DataFrame, first_row: int) -> pd.DataFrame:
        return normalise(chunk, source=str(self.path), min_rows=1, first_line=first_row + 1)

    def _table(self) -> Iterator[pd.DataFrame]:
        mapping, units, signs = {}, {}, {}
        if self.signals is not None:
            for column, s in self.signals.signals.items():
                mapping[column] = s.channel
                units[column] = s.unit
                signs[column] = s.sign
        for chunk in _iter_chunks(self.path, self.chunk_rows, mapping=mapping, units=units):
            for column, sign in signs.items():
                if sign != 1.0:
                    chunk[column] = -chunk[column]
            yield chunk


def open_log(
    path, signals=None, dbc=None, chunk_rows: int = 20000, accept_implausible: bool = False
) -> LogStream:
    """Open any supported log for chunked reading (the reader chosen by the file type).

    Parameters
    ----------
    path : str or Path
        The log: CSV/Parquet, MDF4/MDF3, a CAN trace or a ROS 2 bag.
    signals : SignalMap or str or Path, optional
        The signal map, or its TOML file.
    dbc : str or Path, optional
        DBC for a CAN trace.
    chunk_rows : int
        Rows a chunk holds at most.
    accept_implausible : bool
        Read a log that fails the plausibility checks (:mod:`rollover.io.plausibility`) anyway;
        its errors become warnings and ``report["plausibility_overridden"]`` is True.

    Returns
    -------
    LogStream
    """
    if signals is not None and not isinstance(signals, SignalMap):
        signals = load_signal_map(signals)
    return LogStream(path, signals, dbc, chunk_rows, accept_implausible)
