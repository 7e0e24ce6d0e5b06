"""Reading and writing tables (CSV or Parquet, chosen by the file suffix), and writing any
output atomically.

Nothing half-written: every output goes to a temporary name beside its destination and is
renamed onto it only when complete (:func:`atomic_write`, :class:`OutputDir`,
:class:`TableWriter`); on an error or Ctrl-C the temporary file is removed and so is every
directory the write created, so a failed command leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import RolloverError
from ..runtime.optional import require

TABLE_SUFFIXES = (".csv", ".parquet")
_TEMP_MARK = ".partial-"


class TableFormatError(RolloverError, ValueError):
    """A table file has an unsupported suffix or cannot be written."""


# Significant digits a JSON float keeps: far below any quantity's resolution here (a
# millisecond in an hour, a micro-degree), far above a double's noise (2.2800000000000002).
JSON_DIGITS = 12


def plain(value):
    """A JSON-ready copy: numpy scalars and arrays as Python, floats to :data:`JSON_DIGITS`
    significant digits, non-finite floats as None.

    Parameters
    ----------
    value : object
        Dicts, lists, tuples, arrays and scalars, nested.

    Returns
    -------
    object
    """
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        # the shortest repr of the rounded value: 2.28, not 2.2800000000000002
        return float(f"{v:.{JSON_DIGITS}g}") if math.isfinite(v) else None
    return value


def json_text(obj, indent: int | None = None) -> str:
    """``obj`` as the project's JSON: :func:`plain` values, no NaN, no ``\\/`` escapes.

    The one JSON writer: ``--json`` output, summary.json, evaluation.json, the procedures' and
    the report's files all go through it.

    Parameters
    ----------
    obj : object
        The document.
    indent : int, optional
        Pretty-print with this indent (one line by default).

    Returns
    -------
    str
    """
    return json.dumps(plain(obj), allow_nan=False, ensure_ascii=False, indent=indent)


class OutputError(RolloverError, OSError):
    """An output cannot be written where it was asked (found before any work starts)."""


def check_writable(path: str | Path, directory: bool = False) -> None:
    """Refuse an output path that cannot be written, creating nothing.

    The path's nearest existing ancestor must be a folder in which this process can create a
    file: it is probed with one (created exclusively, removed again), since permission bits
    alone do not tell (root, read-only mounts, full quotas).

    Parameters
    ----------
    path : str or Path
        The output: a file, or with ``directory`` a folder (created later by the command).
    directory : bool
        The path is a folder.

    Raises
    ------
    OutputError
        Naming the path and why, in words (no temporary name).
    """
    path = Path(path)
    if directory and path.exists() and not path.is_dir():
        raise OutputError(f"{path}: is a file, not a directory")
    if not directory and path.is_dir():
        raise OutputError(f"{path}: is a directory, not a file")
    folder = path if directory else path.parent
    existing = folder
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        raise OutputError(f"{path}: {existing} is a file, not a directory")
    probe = existing / f".rollover-write-check-{secrets.token_hex(4)}"
    try:
        fd = os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except OSError as exc:
        reason = os.strerror(exc.errno) if exc.errno else str(exc)
        raise OutputError(f"{path}: cannot write in {existing} ({reason.lower()})") from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)


def temporary_name(path: str | Path) -> Path:
    """A hidden temporary name beside ``path`` keeping its suffix (figures pick their format by it).

    Parameters
    ----------
    path : str or Path
        The destination.

    Returns
    -------
    Path
        ``DIR/.NAME.partial-XXXXXXXX.SUFFIX``.
    """
    path = Path(path)
    return path.with_name(f".{path.name}{_TEMP_MARK}{secrets.token_hex(4)}{path.suffix}")


def make_parents(path: Path) -> list[Path]:
    """Create the missing parents of ``path``; returns the ones created, deepest last.

    Parameters
    ----------
    path : Path
        A file path.

    Returns
    -------
    list of Path
    """
    missing = []
    parent = path.parent
    while not parent.exists():
        missing.append(parent)
        if parent.parent == parent:
            break
        parent = parent.parent
    missing.reverse()
    for d in missing:
        d.mkdir(exist_ok=True)
    return missing


def remove_empty(dirs: list[Path]) -> None:
    """Remove the directories a failed write created, deepest first, if they are empty.

    Parameters
    ----------
    dirs : list of Path
        From :func:`make_parents` (shallowest first).
    """
    for d in reversed(dirs):
        with contextlib.suppress(OSError):
            d.rmdir()


@contextlib.contextmanager
def atomic_write(path: str | Path) -> Iterator[Path]:
    """Write a file under a temporary name and rename it onto ``path`` on success.

    The body receives the temporary path and writes the whole file there. On any exception
    (Ctrl-C included) the temporary file and the directories created for it are removed and
    the exception propagates; an existing file at ``path`` is left as it was.

    Parameters
    ----------
    path : str or Path
        The destination.

    Yields
    ------
    Path
        The temporary path to write.
    """
    path = Path(path)
    created = make_parents(path)
    tmp = temporary_name(path)
    try:
        yield tmp
        if not tmp.exists():
            raise TableFormatError(f"{path}: nothing was written")
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        remove_empty(created)
        raise


class OutputDir:
    """An output directory whose files appear together, complete, or not at all.

    Use as a context manager: :meth:`stage` hands out temporary names inside the directory
    (created on entry, with its missing parents); a clean exit renames every staged file onto
    its name, an exception removes them, and the directories created, when empty. Files
    written straight into the directory (the black box, :meth:`direct`) are kept either way.

    Parameters
    ----------
    path : str or Path
        The directory.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.created: list[Path] = []
        self.staged: dict[Path, Path] = {}

    def __enter__(self) -> OutputDir:
        if self.path.exists() and not self.path.is_dir():
            raise TableFormatError(f"{self.path}: --out must be a directory, and this is a file")
        self.created = make_parents(self.path / "x")
        return self

    def stage(self, name: str) -> Path:
        """A temporary path for the output ``name``, renamed onto it at a clean exit.

        Parameters
        ----------
        name : str
            File name inside the directory.

        Returns
        -------
        Path
        """
        final = self.path / name
        tmp = temporary_name(final)
        self.staged[final] = tmp
        return tmp

    def direct(self, name: str) -> Path:
        """The path of a file written in place (append-only records that must survive a crash).

        Parameters
        ----------
        name : str
            File name inside the directory.

        Returns
        -------
        Path
        """
        return self.path / name

    def commit(self) -> None:
        """Rename every staged file that was written onto its name."""
        for final, tmp in self.staged.items():
            if tmp.exists():
                os.replace(tmp, final)
        self.staged.clear()

    def discard(self) -> None:
        """Remove the staged files and the directories created, when empty."""
        for tmp in self.staged.values():
            with contextlib.suppress(OSError):
                tmp.unlink()
        self.staged.clear()
        remove_empty(self.created)

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()


def _check_suffix(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in TABLE_SUFFIXES:
        raise TableFormatError(f"{path}: output must end in .csv or .parquet, not {suffix or '(none)'!r}")
    if suffix == ".parquet":
        parquet()  # refused before any work without the parquet extra
    return suffix


def parquet():
    """``pyarrow.parquet``, or the one-line refusal without the ``parquet`` extra.

    Returns
    -------
    module

    Raises
    ------
    MissingExtraError
        pyarrow is not installed.
    """
    return require("pyarrow.parquet", extra="parquet", purpose="reading and writing Parquet files")


def write_table(df: pd.DataFrame, path: str | Path) -> Path:
    """Write a table as CSV or Parquet by the suffix of ``path``, atomically; parents are created.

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
    suffix = _check_suffix(path)
    with atomic_write(path) as tmp:
        if suffix == ".csv":
            df.to_csv(tmp, index=False, float_format="%.9g")
        else:
            df.to_parquet(tmp, index=False)
    return path


class TableWriter:
    """Write a table chunk by chunk to CSV or Parquet (bounded memory for long outputs).

    The chunks go to a temporary name; :meth:`close` renames the finished file onto
    ``path``. Leaving a ``with`` block on an exception removes the temporary file instead.

    Parameters
    ----------
    path : str or Path
        Destination ending in ``.csv`` or ``.parquet``; parents are created.
    tmp : str or Path, optional
        The temporary name to write (an :meth:`OutputDir.stage` path, renamed by its
        directory); by default one beside ``path``, renamed by :meth:`close`.
    """

    def __init__(self, path: str | Path, tmp: str | Path | None = None):
        self.path = Path(path)
        self.suffix = _check_suffix(self.path)
        self._owns_rename = tmp is None
        self.created = make_parents(self.path) if tmp is None else []
        self.tmp = temporary_name(self.path) if tmp is None else Path(tmp)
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
            df.to_csv(self.tmp, mode=mode, header=not self._started, index=False, float_format="%.9g")
        else:
            pa = require("pyarrow", extra="parquet", purpose="writing Parquet files")
            pq = parquet()
            table = pa.Table.from_pandas(df, preserve_index=False)
            if self._parquet is None:
                self._parquet = pq.ParquetWriter(self.tmp, table.schema)
            self._parquet.write_table(table)
        self._started = True

    def close(self) -> None:
        """Finish the file (and rename it onto its name unless an :class:`OutputDir` does)."""
        if self._parquet is not None:
            self._parquet.close()
            self._parquet = None
        if self._owns_rename and self.tmp.exists():
            os.replace(self.tmp, self.path)

    def abort(self) -> None:
        """Drop the unfinished file."""
        if self._parquet is not None:
            with contextlib.suppress(Exception):
                self._parquet.close()
            self._parquet = None
        with contextlib.suppress(OSError):
            self.tmp.unlink()
        remove_empty(self.created)

    def __enter__(self) -> TableWriter:
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if kind is None:
            self.close()
        else:
            self.abort()
