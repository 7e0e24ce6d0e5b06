"""Sensor logs: reading, column mapping, unit conversion and validation (docs/log-format.md).

A log is a CSV or Parquet table with a time column ``t`` [s] and named signals in SI units
(``meas_vx``, ``meas_ay``, ``meas_roll_rate`` ...). Logs that use other names or units are
read with a column mapping (``{"meas_ay": "LatAcc"}``) and unit declarations
(``{"meas_roll_rate": "deg/s"}``). Bad logs get a :class:`LogError` naming the problem; NaN
in a signal is allowed (a missing sample), NaN or disorder in time is not.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

DEG = math.pi / 180.0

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
    "km/h": 1 / 3.6,
    "mph": 0.44704,
    "g": 9.81,
    "ms": 1e-3,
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


class LogError(ValueError):
    """A log cannot be used as given; the message names the problem."""


def _read(path: Path) -> pd.DataFrame:
    if not path.exists():
        raise LogError(f"{path}: no such file")
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            return pd.read_csv(path)
        if suffix == ".parquet":
            return pd.read_parquet(path)
    except Exception as exc:  # pandas and pyarrow raise many types for a broken file
        raise LogError(f"{path}: cannot read the table: {exc}") from exc
    raise LogError(f"{path}: a log must be .csv or .parquet, not {suffix or '(no suffix)'!r}")


def normalise(
    df: pd.DataFrame,
    mapping: dict[str, str] | None = None,
    units: dict[str, str] | None = None,
    required: tuple[str, ...] = (),
    source: str = "log",
    min_rows: int = 2,
) -> pd.DataFrame:
    """Rename, convert and validate a log table.

    Parameters
    ----------
    df : pandas.DataFrame
        The raw table.
    mapping : dict, optional
        Our column name to the log's (``{"t": "Time", "meas_ay": "LatAcc"}``).
    units : dict, optional
        Our column name to its unit in the log (``"deg/s"``, ``"g"``, ``"km/h"``, ``"mm"`` ...).
    required : tuple of str
        Columns that must be present.
    source : str
        Name used in messages.
    min_rows : int
        Fewest samples accepted.

    Returns
    -------
    pandas.DataFrame
        SI columns under our names, time strictly increasing; other columns kept.

    Raises
    ------
    LogError
        Missing or non-numeric columns, NaN or disorder in time, unknown units, values that
        look like a unit slip.
    """
    mapping = mapping or {}
    units = units or {}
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
                f"{source}: column {col} has a non-numeric value {out[col].iloc[row]!r} at row {row + 2}"
            )
        out[col] = values.astype(float)
    for col, unit in units.items():
        key = unit.strip().lower()
        if key not in UNITS:
            raise LogError(f"{source}: unknown unit {unit!r} for {col}; known: {', '.join(sorted(UNITS))}")
        if col not in out.columns:
            raise LogError(f"{source}: unit given for {col}, which is not in the log")
        out[col] = out[col] * UNITS[key]
    t = out["t"].to_numpy()
    if len(t) < min_rows:
        raise LogError(f"{source}: needs at least {min_rows} samples, has {len(t)}")
    if not np.all(np.isfinite(t)):
        row = int(np.flatnonzero(~np.isfinite(t))[0])
        raise LogError(f"{source}: time is missing or not finite at row {row + 2}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        row = int(np.flatnonzero(dt <= 0)[0])
        raise LogError(
            f"{source}: time is not strictly increasing at row {row + 3} "
            f"(t = {t[row + 1]!r} after {t[row]!r})"
        )
    for col, limit in _PLAUSIBLE.items():
        if col in out.columns and np.nanmax(np.abs(out[col].to_numpy()), initial=0.0) > limit:
            raise LogError(
                f"{source}: {col} reaches {np.nanmax(np.abs(out[col])):.3g}, beyond {limit:g} in SI "
                f"units: declare its unit (--unit {col}=deg/s, g, km/h ...)"
            )
    return out.reset_index(drop=True)


def read_log(
    path: str | Path,
    mapping: dict[str, str] | None = None,
    units: dict[str, str] | None = None,
    required: tuple[str, ...] = (),
) -> pd.DataFrame:
    """Read and validate a whole log.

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

    Returns
    -------
    pandas.DataFrame
    """
    path = Path(path)
    return normalise(_read(path), mapping, units, required, source=str(path))


def iter_log(
    path: str | Path,
    chunk_rows: int = 20000,
    mapping: dict[str, str] | None = None,
    units: dict[str, str] | None = None,
    required: tuple[str, ...] = (),
) -> Iterator[pd.DataFrame]:
    """Read a log in chunks of ``chunk_rows`` rows (bounded memory for long logs).

    Time must increase across chunk boundaries too.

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

    Yields
    ------
    pandas.DataFrame
        Validated chunks.
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        chunks = pd.read_csv(path, chunksize=chunk_rows)
    elif suffix == ".parquet":
        import pyarrow.parquet as pq

        chunks = (b.to_pandas() for b in pq.ParquetFile(path).iter_batches(batch_size=chunk_rows))
    else:
        raise LogError(f"{path}: a log must be .csv or .parquet, not {suffix or '(no suffix)'!r}")
    last_t = -math.inf
    first_row = 0
    for raw in chunks:
        if len(raw) == 0:
            continue
        chunk = normalise(raw, mapping, units, required, source=f"{path} (rows {first_row + 2}-)", min_rows=1)
        if chunk["t"].iloc[0] <= last_t:
            raise LogError(f"{path}: time is not strictly increasing at row {first_row + 2}")
        last_t = float(chunk["t"].iloc[-1])
        first_row += len(raw)
        yield chunk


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
