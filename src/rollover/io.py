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


class TableWriter:
    """Write a table chunk by chunk to CSV or Parquet (bounded memory for long outputs).

    Parameters
    ----------
    path : str or Path
        Destination ending in ``.csv`` or ``.parquet``; parents are created.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.suffix = self.path.suffix.lower()
        if self.suffix not in TABLE_SUFFIXES:
            raise TableFormatError(
                f"{self.path}: output must end in .csv or .parquet, not {self.suffix or '(none)'!r}"
            )
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._parquet = None
        self._started = False

    def write(self, df: pd.DataFrame) -> None:
        """Append a chunk (the same columns every time).

        Parameters
        ----------
        df : pandas.DataFrame
            The chunk.
        """
        if self.suffix == ".csv":
            mode = "a" if self._started else "w"
            df.to_csv(self.path, mode=mode, header=not self._started, index=False, float_format="%.9g")
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.Table.from_pandas(df, preserve_index=False)
            if self._parquet is None:
                self._parquet = pq.ParquetWriter(self.path, table.schema)
            self._parquet.write_table(table)
        self._started = True

    def close(self) -> None:
        """Finish the file."""
        if self._parquet is not None:
            self._parquet.close()
            self._parquet = None

    def __enter__(self) -> TableWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
