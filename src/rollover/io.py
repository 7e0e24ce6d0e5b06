"""Reading and writing tables: CSV or Parquet, chosen by the file suffix."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

TABLE_SUFFIXES = (".csv", ".parquet")


class TableFormatError(ValueError):
    """A table file has an unsupported suffix or cannot be written."""


def write_table(df: pd.DataFrame, path: str | Path) -> Path:
    """Write a table as CSV or Parquet by the suffix of ``path``; parents are created.

    Parameters
    ----------
    df : pandas.DataFrame
        The table.
    path : str or Path
        Destination ending in ``.csv`` or ``.parquet``.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    TableFormatError
        For another suffix.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise TableFormatError(f"{path}: output must end in .csv or .parquet, not {suffix or '(none)'!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".csv":
        df.to_csv(path, index=False, float_format="%.9g")
    else:
        df.to_parquet(path, index=False)
    return path
