"""Sensor logs: reading, column mapping, unit conversion and validation (docs/log-format.md).

A log is a CSV or Parquet table with a time column ``t`` [s] and named signals in SI units
(``meas_vx``, ``meas_ay``, ``meas_roll_rate`` ...). Logs that use other names or units are
read with a column mapping (``{"meas_ay": "LatAcc"}``) and unit declarations
(``{"meas_roll_rate": "deg/s"}``, of the column's kind). Bad logs get a :class:`LogError`
naming the problem; NaN in a signal is allowed (a missing sample), NaN or disorder in time is
not. :func:`read_log` and :func:`iter_log` (and ``rollover.io.readers.open_log``) pass the
chunks through :class:`CheckedLog`: the plausibility checks of :mod:`rollover.io.plausibility`
(a clock or unit slip is a :class:`PlausibilityError` before any result) and a wall clock
made relative to the first sample.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..runtime.optional import require
from ..units import DEG, GRAVITY, KMH, MPH
from .plausibility import ABSOLUTE_CLOCK_S, Finding, PlausibilityCheck
from .unit_kinds import COLUMN_KINDS, allowed_units, kind_article, unit_kind_problem

# unit name -> factor to SI
UNITS = {
    "si": 1.0,
    "m": 1.0,
    "m/s": 1.0,
    "m/s^2": 1.0,
    "rad": 1.0,
    "rad/s": 1.0,
    "s": 1.0,
    "n": 1.0,
    "deg": DEG,
    "deg/s": DEG,
    "mm": 1e-3,
    "km/h": 1 * KMH,
    "mph": MPH,
    "g": GRAVITY,
    "ms": 1e-3,
    "us": 1e-6,
    "ns": 1e-9,
    "kn": 1e3,
}

SIGNALS = {
    "meas_vx": "longitudinal speed [m/s]",
    "meas_ay": "lateral acceleration of the body [m/s^2]",
    "meas_yaw_rate": "yaw rate [rad/s]",
    "meas_roll_rate": "roll rate [rad/s]",
    "meas_susp_fl": "suspension deflection front left [m]",
    "meas_susp_fr": "suspension deflection front right [m]",
    "meas_susp_rr": "suspension deflection rear right [m]",
    "meas_susp_rl": "suspension deflection rear left [m]",
    "meas_tilt": "tilt angle [rad]",
    "meas_handwheel": "steering-wheel angle [rad]",
}

# plausible magnitudes in SI: a value beyond these almost always means a unit slip
_PLAUSIBLE = {
    "meas_vx": 120.0,
    "meas_ay": 60.0,
    "meas_yaw_rate": 10.0,
    "meas_roll_rate": 10.0,
    "meas_tilt": 1.6,
    "meas_handwheel": 20.0,
}


# our column names a log may carry besides the measurements: known road inputs (the
# model-based observers take them) and truth columns (a simulated log: summaries compare with them)
EXTRA_COLUMNS = {
    "road_bank": "known road bank [rad]",
    "road_grade": "known road grade [rad]",
    "roll": "true roll angle [rad] (simulated logs)",
    "ltr": "true load transfer ratio [-] (simulated logs)",
}
COLUMNS = ("t", *SIGNALS, *EXTRA_COLUMNS)


# what a checked log's report (CheckedLog.report, a DataFrame's attrs) tells the outputs
PLAUSIBILITY_KEYS = ("plausibility_warnings", "plausibility_overridden", "clock_start_s", "clock_start_utc")


class LogError(RolloverError, ValueError):
    """A log cannot be used as given; the message names the problem."""


class PlausibilityError(LogError):
    """A log whose channels contradict each other or their kind (a unit or clock slip).

    The message names the file, the channel, the evidence in numbers and the likely fix;
    ``accept_implausible`` (``--accept-implausible``) reads the log anyway, flagged.

    Parameters
    ----------
    message : str
        The one-line message.
    findings : list of Finding
        The error findings (:class:`rollover.io.plausibility.Finding`).
    """

    def __init__(self, message: str, findings: list[Finding]):
        super().__init__(message)
        self.findings = findings


def _read(path: Path) -> pd.DataFrame:
    if not path.exists():
        raise LogError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".parquet":
        _parquet()  # without the extra: one line saying how to install it, not a read error
    try:
        if suffix == ".csv":
            return pd.read_csv(path)
        if suffix == ".parquet":
            return pd.read_parquet(path)
    except pd.errors.EmptyDataError as exc:
        raise LogError(f"{path}: the file is empty (no header line)") from exc
    except Exception as exc:  # pandas and pyarrow raise many types for a broken file
        raise LogError(f"{path}: cannot read the table: {_first_line(exc)}") from exc
    raise LogError(f"{path}: a log must be .csv or .parquet, not {suffix or '(no suffix)'!r}")


def _parquet():
    """``pyarrow.parquet``, or :class:`~rollover.errors.MissingExtraError` without the extra."""
    return require("pyarrow.parquet", extra="parquet", purpose="reading Parquet logs")


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _num(value) -> str:
    """A number as the user wrote it, never a numpy repr."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return repr(value)
    return "inf" if v == math.inf else "-inf" if v == -math.inf else f"{v:g}"


def _check_targets(mapping: dict, units: dict, source: str) -> None:
    """--map and --unit name our columns: refuse a name we do not know, listing ours."""
    for what, names in (("--map", mapping), ("--unit", units)):
        unknown = [c for c in names if c not in COLUMNS]
        if unknown:
            hint = ""
            if what == "--unit" and any(c in mapping.values() for c in unknown):
                hint = " (--unit takes our name of a mapped column, not the log's)"
            raise LogError(
                f"{source}: {what} names unknown column(s) {', '.join(map(repr, unknown))}{hint}; "
                f"our columns: {', '.join(COLUMNS)}"
            )


def normalise(
    df: pd.DataFrame,
    mapping: dict[str, str] | None = None,
    units: dict[str, str] | None = None,
    required: tuple[str, ...] = (),
    source: str = "log",
    min_rows: int = 2,
    first_line: int = 2,
) -> pd.DataFrame:
    """Rename, convert and validate a log table.

    Parameters
    ----------
    df : pandas.DataFrame
        The raw table.
    mapping : dict, optional
        Our column name (``t``, ``meas_*``, ``road_bank``, ``road_grade``, ``roll``, ``ltr``:
        :data:`COLUMNS`) to the log's (``{"t": "Time", "meas_ay": "LatAcc"}``).
    units : dict, optional
        Our column name (the same names as ``mapping``'s keys) to its unit in the log
        (``"deg/s"``, ``"g"``, ``"km/h"``, ``"mm"`` ...).
    required : tuple of str
        Columns that must be present.
    source : str
        Name used in messages (the file's path).
    min_rows : int
        Fewest samples accepted.
    first_line : int
        File line of the table's first row, for messages (2: a CSV's first data line under
        its header, which is line 1).

    Returns
    -------
    pandas.DataFrame
        SI columns under our names, time strictly increasing; other columns kept.

    Raises
    ------
    LogError
        Unknown target columns, missing or non-numeric columns, NaN or disorder in time,
        unknown units, infinite values, values that look like a unit slip; the message
        names the file, the line (header = line 1) and the column.
    """
    mapping = mapping or {}
    units = units or {}

    def line(row: int) -> str:
        return f"line {first_line + row}"

    for col, unit in units.items():
        if unit.strip().lower() not in UNITS:
            raise LogError(f"{source}: unknown unit {unit!r} for {col}; known: {', '.join(sorted(UNITS))}")
        wrong = unit_kind_problem(col, unit)
        if wrong:
            raise LogError(f"{source}: --unit {col}={unit}: {wrong}")
    _check_targets(mapping, units, source)
    rename = {}
    for ours, theirs in mapping.items():
        if theirs not in df.columns:
            raise LogError(
                f"{source}: mapped column {theirs!r} (for {ours}) not found; columns: {', '.join(df.columns)}"
            )
        rename[theirs] = ours
    df = df.rename(columns=rename)
    if "t" not in df.columns:
        if "time" in df.columns:
            df = df.rename(columns={"time": "t"})
        else:
            raise LogError(
                f"{source}: no time column 't' (map one with --map t=NAME); columns: {', '.join(df.columns)}"
            )
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise LogError(f"{source}: missing column(s) {', '.join(missing)} (map them with --map COLUMN=NAME)")
    out = df.copy()
    for col in [c for c in out.columns if c == "t" or c.startswith("meas_") or c in units]:
        values = pd.to_numeric(out[col], errors="coerce")
        bad = values.isna() & out[col].notna()
        if bad.any():
            row = int(np.flatnonzero(bad.to_numpy())[0])
            raise LogError(
                f"{source}: {line(row)}: column {col} has a non-numeric value {out[col].iloc[row]!r}"
            )
        out[col] = values.astype(float)
    for col, unit in units.items():
        if col not in out.columns:
            raise LogError(f"{source}: unit given for {col}, which is not in the log")
        out[col] = out[col] * UNITS[unit.strip().lower()]
    t = out["t"].to_numpy()
    if len(t) < min_rows:
        raise LogError(f"{source}: needs at least {min_rows} samples, has {len(t)}")
    if not np.all(np.isfinite(t)):
        row = int(np.flatnonzero(~np.isfinite(t))[0])
        what = "missing" if np.isnan(t[row]) else "infinite"
        raise LogError(f"{source}: {line(row)}: time is {what}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        row = int(np.flatnonzero(dt <= 0)[0])
        raise LogError(
            f"{source}: time is not strictly increasing at {line(row + 1)} "
            f"(t = {_num(t[row + 1])} after {_num(t[row])})"
        )
    for col in [c for c in out.columns if c.startswith("meas_") or c in units]:
        values = out[col].to_numpy(dtype=float)
        infinite = np.isinf(values)
        if infinite.any():
            row = int(np.flatnonzero(infinite)[0])
            raise LogError(f"{source}: {line(row)}: column {col} is {_num(values[row])} (infinite)")
    for col, limit in _PLAUSIBLE.items():
        if col in out.columns and np.nanmax(np.abs(out[col].to_numpy()), initial=0.0) > limit:
            values = np.abs(out[col].to_numpy())
            row = int(np.nanargmax(values))
            kind = COLUMN_KINDS.get(col, "")
            raise LogError(
                f"{source}: {line(row)}: {col} reaches {_num(values[row])}, beyond {limit:g} in SI "
                f"units: declare its unit (--unit {col}=UNIT; {col} is {kind_article(kind)} {kind}: "
                f"{', '.join(u for u in allowed_units(kind) if u != 'si')})"
            )
    return out.reset_index(drop=True)


def read_log(
    path: str | Path,
    mapping: dict[str, str] | None = None,
    units: dict[str, str] | None = None,
    required: tuple[str, ...] = (),
    accept_implausible: bool = False,
) -> pd.DataFrame:
    """Read, validate and check the plausibility of a whole log.

    A log whose clock is absolute (its first time beyond :data:`ABSOLUTE_CLOCK_S`, a wall
    clock) comes back on a clock relative to its first sample; ``attrs`` keep the start
    (:class:`CheckedLog`'s ``report``: ``clock_start_s``, ``clock_start_utc``,
    ``plausibility_warnings``, ``plausibility_overridden``).

    Parameters
    ----------
    path : str or Path
        CSV or Parquet file.
    mapping : dict, optional
        Our column name to the log's.
    units : dict, optional
        Our column name to its unit in the log.
    required : tuple of str
        Columns that must be present.
    accept_implausible : bool
        Read a log that fails the plausibility checks anyway; its errors become warnings and
        ``attrs["plausibility_overridden"]`` is True.

    Returns
    -------
    pandas.DataFrame

    Raises
    ------
    PlausibilityError
        The channels contradict each other or their kind (unless ``accept_implausible``).
    """
    path = Path(path)
    # a CSV's header is line 1; a Parquet file's rows count from 1
    first = 2 if path.suffix.lower() == ".csv" else 1
    df = normalise(_read(path), mapping, units, required, source=str(path), first_line=first)
    checked = CheckedLog([df], str(path), units, accept_implausible)
    out = pd.concat(list(checked), ignore_index=True) if len(df) else df
    out.attrs.update(checked.report)
    return out


def iter_log(
    path: str | Path,
    chunk_rows: int = 20000,
    mapping: dict[str, str] | None = None,
    units: dict[str, str] | None = None,
    required: tuple[str, ...] = (),
    accept_implausible: bool = False,
) -> CheckedLog:
    """Read a log in chunks of ``chunk_rows`` rows (bounded memory for long logs), checked.

    Time must increase across chunk boundaries too. The chunks pass the plausibility checks
    (:class:`CheckedLog`: the first samples are held until the clock and magnitudes are
    judged) and an absolute clock is made relative to the first sample.

    Parameters
    ----------
    path : str or Path
        CSV or Parquet file.
    chunk_rows : int
        Rows a chunk.
    mapping : dict, optional
        Our column name to the log's.
    units : dict, optional
        Our column name to its unit in the log.
    required : tuple of str
        Columns that must be present.
    accept_implausible : bool
        Read a log that fails the plausibility checks anyway (flagged in ``report``).

    Returns
    -------
    CheckedLog
        An iterator of validated chunks, with its ``report``.
    """
    return CheckedLog(
        _iter_chunks(path, chunk_rows, mapping, units, required), str(path), units, accept_implausible
    )


def _iter_chunks(
    path: str | Path,
    chunk_rows: int = 20000,
    mapping: dict[str, str] | None = None,
    units: dict[str, str] | None = None,
    required: tuple[str, ...] = (),
) -> Iterator[pd.DataFrame]:
    """:func:`iter_log`'s chunks before the plausibility checks (the readers add signs first)."""
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        try:
            chunks = pd.read_csv(path, chunksize=chunk_rows)
        except pd.errors.EmptyDataError as exc:
            raise LogError(f"{path}: the file is empty (no header line)") from exc
        except (pd.errors.ParserError, UnicodeDecodeError, ValueError) as exc:
            raise LogError(f"{path}: not a readable table (its header): {_first_line(exc)}") from exc
    elif suffix == ".parquet":
        pq = _parquet()
        try:
            batches = pq.ParquetFile(path).iter_batches(batch_size=chunk_rows)
        except Exception as exc:  # pyarrow raises several types for a broken file
            raise LogError(f"{path}: cannot read the table: {exc}") from exc
        chunks = (b.to_pandas() for b in batches)
    else:
        raise LogError(f"{path}: a log must be .csv or .parquet, not {suffix or '(no suffix)'!r}")
    last_t = -math.inf
    first_row = 0
    # a CSV's header is line 1, its first sample line 2; a Parquet file has no header line
    header = 1 if suffix == ".csv" else 0
    try:
        for raw in chunks:
            if len(raw) == 0:
                continue
            chunk = normalise(
                raw, mapping, units, required, source=str(path), min_rows=1, first_line=header + 1 + first_row
            )
            if chunk["t"].iloc[0] <= last_t:
                raise LogError(
                    f"{path}: time is not strictly increasing at line {header + 1 + first_row} "
                    f"(t = {_num(chunk['t'].iloc[0])} after {_num(last_t)})"
                )
            last_t = float(chunk["t"].iloc[-1])
            first_row += len(raw)
            yield chunk
    except pd.errors.EmptyDataError as exc:
        raise LogError(f"{path}: the file is empty (no header line)") from exc
    except LogError:
        raise
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise LogError(
            f"{path}: not a readable table after line {header + first_row}: {_first_line(exc)}"
        ) from exc
    except Exception as exc:  # pyarrow raises OSError and its own types for a damaged file
        raise LogError(f"{path}: cannot read the table after row {first_row}: {_first_line(exc)}") from exc
    if first_row == 0:
        raise LogError(f"{path}: the log has no samples")


def parse_pairs(items: tuple[str, ...], what: str) -> dict[str, str]:
    """Parse command-line ``KEY=VALUE`` pairs.

    Parameters
    ----------
    items : tuple of str
        The pairs.
    what : str
        Option name for messages.

    Returns
    -------
    dict
    """
    out = {}
    for item in items:
        if "=" not in item:
            raise LogError(f"{what} takes COLUMN=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        out[key.strip()] = value.strip()
    return out


class CheckedLog:
    """Normalised chunks through the plausibility checks, on a clock relative to an absolute start.

    An iterator over ``chunks``: the first chunks are held (about
    :data:`rollover.io.plausibility.WINDOW_ROWS` samples, or one chunk if longer) until the clock
    and magnitude checks decide, so that nothing is given out before a clock or unit slip
    is refused; later chunks pass on as they come while the relations between channels keep
    being checked (a refusal may then come mid-log: the commands write their outputs whole
    or not at all).

    A first time beyond :data:`rollover.io.plausibility.ABSOLUTE_CLOCK_S` (a wall clock: CAN
    traces, ROS 2 bags, a CSV of Unix times) is subtracted from every time, so times start
    at 0; ``report["clock_start_s"]`` and ``report["clock_start_utc"]`` keep it.

    Parameters
    ----------
    chunks : iterable of pandas.DataFrame
        Normalised chunks in time order.
    source : str
        The log's name, for messages.
    units : dict, optional
        The units the user declared, to word the fixes.
    accept_implausible : bool
        Pass a log that fails the checks: its errors become warnings and
        ``report["plausibility_overridden"]`` is True.

    Attributes
    ----------
    report : dict
        ``plausibility_warnings`` (one line each), ``plausibility_overridden``, and for an
        absolute clock ``clock_start_s`` and ``clock_start_utc``: the keys a run's summary
        carries. A :class:`rollover.io.readers.LogStream` adds its own.
    """

    def __init__(self, chunks, source: str, units=None, accept_implausible: bool = False, report=None):
        self.source = source
        self.accept = accept_implausible
        self.check = PlausibilityCheck(units)
        self.report: dict = report if report is not None else {}
        self.report.setdefault("plausibility_warnings", [])
        self.report.setdefault("plausibility_overridden", False)
        self._it = self._run(iter(chunks))
        self._peeked: pd.DataFrame | None = None

    def __iter__(self) -> CheckedLog:
        return self

    def __next__(self) -> pd.DataFrame:
        if self._peeked is not None:
            chunk, self._peeked = self._peeked, None
            return chunk
        return next(self._it)

    def peek(self) -> pd.DataFrame | None:
        """The first chunk still to come, read (and its start checked) but not consumed.

        A command peeks before anything else so that a bad file is refused (exit 1) before
        its options are judged further.

        Returns
        -------
        pandas.DataFrame or None
            None at the end of the log.
        """
        if self._peeked is None:
            self._peeked = next(self._it, None)
        return self._peeked

    def _take(self, findings: list[Finding]) -> None:
        errors = [f for f in findings if f.severity == "error"]
        if errors and not self.accept:
            raise PlausibilityError(
                f"{self.source}: implausible log: "
                + "; ".join(f.message for f in errors)
                + " (or read it anyway with --accept-implausible)",
                errors,
            )
        for f in findings:
            if f.severity == "error":
                self.report["plausibility_overridden"] = True
                self.report["plausibility_warnings"].append(f"overridden (--accept-implausible): {f.message}")
            else:
                self.report["plausibility_warnings"].append(f.message)

    def _shift(self, chunk: pd.DataFrame) -> pd.DataFrame:
        start = self.report.get("clock_start_s")
        if start is None:
            return chunk
        chunk = chunk.copy()
        chunk["t"] = chunk["t"].to_numpy(dtype=float) - start
        return chunk

    def _run(self, chunks) -> Iterator[pd.DataFrame]:
        held: list[pd.DataFrame] = []
        first = True
        for chunk in chunks:
            if not len(chunk):
                continue
            if first:  # only the first sample says whether the clock is a wall clock
                first = False
                t0 = float(chunk["t"].iloc[0])
                if abs(t0) >= ABSOLUTE_CLOCK_S:
                    self._absolute(t0)
            chunk = self._shift(chunk)
            self._take(self.check.feed(chunk))
            if not self.check.window_done:
                held.append(chunk)
                continue
            yield from held
            held.clear()
            yield chunk
        self._take(self.check.finish())
        yield from held

    def _absolute(self, t0: float) -> None:
        import datetime

        self.report["clock_start_s"] = t0
        try:
            stamp = datetime.datetime.fromtimestamp(t0, tz=datetime.UTC)
            self.report["clock_start_utc"] = stamp.isoformat(timespec="milliseconds").replace("+00:00", "Z")
        except (OverflowError, OSError, ValueError):  # beyond the calendar: keep the number only
            self.report["clock_start_utc"] = None
