"""Shared pieces of the command line: consoles, tables, JSON, errors and user-unit checks.

Conventions (README, "The command line"):

- results go to stdout, progress and warnings to stderr;
- a user error (bad option value, bad file) exits 1 with ``Error: ...`` naming the option or
  the file; click's own usage errors (unknown option, a value of the wrong type) exit 2;
  Ctrl-C exits 130;
- ``--json`` prints plain JSON (``json.dumps``: no ``\\/`` escapes), keys in snake_case with the
  unit as the suffix (:data:`KEY_PATTERN`, :data:`UNIT_SUFFIXES`); values that are not finite
  (no event, nothing predicted) are ``null``;
- tables fold their cells to the terminal width (or ``COLUMNS`` when piped) and fall back to
  one ``header: value`` block a row when even folded columns do not fit, so no header loses
  its unit and no cell is cut.
"""

from __future__ import annotations

import importlib
import math
import numbers
import os
import re
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

import click
from rich import box
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ..runtime.interrupts import safe_interrupts, startup_done

# This module, like every command module, imports nothing of the library at the top: the
# commands import what they run in their bodies, so ``--help`` loads neither numba nor pandas
# (tests/test_cli_startup.py).

# snake_case, lower-case words of letters and digits
KEY_PATTERN = re.compile(r"^[a-z][a-z0-9]*(_[a-z0-9]+)*$")
# a quantity with a unit ends in one of these (deg/s -> _deg_s, m/s^2 -> _m_s2, 1/m -> _per_m)
UNIT_SUFFIXES = (
    "_s",
    "_ms",
    "_deg",
    "_deg_s",
    "_deg_g",
    "_rad",
    "_m",
    "_mm",
    "_m_s",
    "_m_s2",
    "_kmh",
    "_mph",
    "_kg",
    "_n",
    "_nm",
    "_g",
    "_per_s",
    "_per_s2",
    "_per_m",
)
# header unit (as the tables print it) -> key suffix
_UNIT_KEYS = {
    "s": "s",
    "ms": "ms",
    "deg": "deg",
    "deg/s": "deg_s",
    "rad": "rad",
    "m": "m",
    "mm": "mm",
    "m/s": "m_s",
    "m/s^2": "m_s2",
    "km/h": "kmh",
    "mph": "mph",
    "deg/g": "deg_g",
    "kg": "kg",
    "n": "n",
    "n m": "nm",
    "g": "g",
    "1/s": "per_s",
    "1/s^2": "per_s2",
    "1/m": "per_m",
}

_SUFFIX_UNITS = {v: k for k, v in _UNIT_KEYS.items()} | {"n": "N", "nm": "N m"}

err_console = Console(stderr=True)


def unit_of(key: str) -> str:
    """The display unit a JSON key's suffix names (``lead_time_median_s`` -> ``s``), or ``""``."""
    for suffix in sorted(UNIT_SUFFIXES, key=len, reverse=True):
        if key.endswith(suffix):
            return _SUFFIX_UNITS[suffix[1:]]
    return ""


def console() -> Console:
    """The stdout console: the terminal's width, or ``COLUMNS`` (default 100) when piped."""
    if sys.stdout.isatty():
        return Console()
    try:
        width = int(os.environ.get("COLUMNS", "100"))
    except ValueError:
        width = 100
    return Console(width=max(width, 20), file=sys.stdout)


def json_key(name: str) -> str:
    """``"rms_roll [deg/s]"`` -> ``"rms_roll_deg_s"``: a table header as a JSON key."""
    m = re.match(r"^(.*?)\s*\[(.+)\]\s*$", name)
    base, unit = (m.group(1), m.group(2)) if m else (name, None)
    key = re.sub(r"[^a-z0-9]+", "_", base.strip().lower()).strip("_")
    if unit is not None:
        suffix = _UNIT_KEYS.get(unit.strip().lower())
        if suffix is None:
            suffix = re.sub(r"[^a-z0-9]+", "_", unit.lower().replace("^", "")).strip("_")
        key = f"{key}_{suffix}"
    return key


def echo_json(obj) -> None:
    """Print ``obj`` as one line of JSON on stdout (plain numbers, no ``\\/`` escapes)."""
    from ..io.tables import json_text

    click.echo(json_text(obj))


_NUMPY_REPR = re.compile(r"np\.(?:float|int|uint|bool_?)\d*\(([^()]*)\)")


# a temporary name of rollover.io.tables.temporary_name: DIR/.NAME.partial-XXXXXXXX.SUFFIX
_TEMPORARY = re.compile(r"\.([^/\\'\"\s]+?)\.partial-[0-9a-f]{8}(?:\.[A-Za-z0-9]+)?")


def _plain_message(text: str) -> str:
    # a library message that slipped a numpy repr through prints the number alone, and an
    # OS error on a temporary file names the file the user asked for
    return _TEMPORARY.sub(r"\1", _NUMPY_REPR.sub(r"\1", text))


def fail(exc: BaseException) -> None:
    """Raise a click error (exit 1) with the library error's message."""
    raise click.ClickException(_plain_message(str(exc))) from exc


def number(value: float) -> str:
    """A number as a user reads it: ``-50``, ``0.94``, ``inf``."""
    v = float(value)
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:g}"


def check_range(option: str, value: float | None, lo: float, hi: float, unit: str, *, low_open=False):
    """Refuse a value outside ``[lo, hi]`` (``(lo, hi]`` with ``low_open``), in the user's unit.

    The message names the option and echoes the value as typed, with its unit, and calls a
    non-finite value what it is.
    """
    if value is None:
        return
    shown = f"{number(value)} {unit}".rstrip()
    if not math.isfinite(value):
        raise click.ClickException(f"{option} must be finite, got {shown}")
    below = value <= lo if low_open else value < lo
    if below or value > hi:
        left = "(" if low_open else "["
        raise click.ClickException(
            f"{option} must be between {number(lo)} and {number(hi)} {unit} "
            f"(in {left}{number(lo)}, {number(hi)}]), got {shown}"
        )


def fmt_time(t: float | None) -> str:
    """An event time for a table: ``1.234 s`` or ``-``."""
    return "-" if t is None or not math.isfinite(t) else f"{t:.3f} s"


def fmt_s(t: float | None) -> str:
    """An event time for a column headed ``[s]``: ``1.234`` or ``-``."""
    return "-" if t is None or not math.isfinite(t) else f"{t:.3f}"


def fmt_value(value) -> str:
    """A summary value for a table cell (floats to 4 significant digits, None as ``-``)."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    # a float or a numpy floating scalar (both Real, neither Integral), without importing numpy
    if isinstance(value, numbers.Real) and not isinstance(value, numbers.Integral):
        return number(value) if not math.isfinite(value) else f"{float(value):.4g}"
    if isinstance(value, (list, tuple)):
        return ", ".join(str(v) for v in value) or "none"
    return str(value)


def print_table(
    headers: Sequence[str],
    rows: Iterable[Sequence[str]],
    title: str | None = None,
    right: Sequence[bool] | None = None,
    out: Console | None = None,
    show_header: bool = True,
) -> None:
    """Print a table that stays readable at any width.

    Cells fold (never an ellipsis); when even folded columns cannot fit the width (a header
    would split inside its unit), each row prints as a block of ``header: value`` lines.

    Parameters
    ----------
    headers : sequence of str
        Column headers, units in brackets.
    rows : iterable of sequence of str
        Cells, already formatted.
    title : str, optional
        Table title.
    right : sequence of bool, optional
        Right-justify the column.
    out : rich.console.Console, optional
        Where to print; :func:`console` by default.
    show_header : bool
        Print the header row.
    """
    out = out or console()
    rows = [list(r) for r in rows]
    right = right or [False] * len(headers)
    shown = headers if show_header else [""] * len(headers)
    compact = False
    widths = _column_widths(shown, rows, out.width, _overhead(len(headers), False))
    if widths is None:  # try without the outer frame
        compact = True
        widths = _column_widths(shown, rows, out.width, _overhead(len(headers), True))
    if widths is None:
        # even one word a line does not fit: one block of "header: value" lines a row
        if title:
            out.print(escape(title))
        for r in rows:
            out.print("")
            for h, c in zip(headers, r, strict=True):
                out.print(f"  {escape(h)}: {escape(c)}" if h else f"  {escape(c)}", highlight=False)
        return
    style = {"box": box.MINIMAL, "show_edge": False, "padding": (0, 0)} if compact else {}
    table = Table(title=None if title is None else escape(title), show_header=show_header, **style)
    for i, (h, r) in enumerate(zip(headers, right, strict=True)):
        table.add_column(
            escape(h),
            justify="right" if r else "left",
            overflow="fold",
            width=None if widths == "natural" else widths[i],
        )
    for r in rows:
        table.add_row(*[escape(c) for c in r])
    out.print(table, highlight=False)


def _overhead(n: int, compact: bool) -> int:
    """Characters a table of ``n`` columns spends on rules and padding."""
    # framed: a rule left, right and between columns, one space of padding a side;
    # compact: a rule between columns only, no padding
    return n - 1 if compact else (n + 1) + 2 * n


def _column_widths(headers: Sequence[str], rows: list[list[str]], width: int, overhead: int):
    """Column widths that never split a word, "natural" when everything fits, None if impossible.

    rich shrinks the widest columns first, below their longest word (a header's unit would
    split); here every column keeps its longest word and shares out the rest.
    """
    available = width - overhead
    cells = [[h, *(r[i] for r in rows)] for i, h in enumerate(headers)]
    longest = [max(max((len(x) for x in c.splitlines()), default=0) for c in col) for col in cells]
    if sum(longest) <= available:
        return "natural"
    least = [max(max(_longest_word(c) for c in col), 1) for col in cells]
    spare = available - sum(least)
    if spare < 0:
        return None
    want = [lg - ls for lg, ls in zip(longest, least, strict=True)]
    total = sum(want) or 1
    return [ls + (spare * w) // total for ls, w in zip(least, want, strict=True)]


def _longest_word(text: str) -> int:
    return max((len(w) for w in text.split()), default=0)


def print_pairs(pairs: Iterable[tuple[str, str]], title: str | None = None, out: Console | None = None):
    """Print ``(name, value)`` rows as a two-column table without a header.

    Parameters
    ----------
    pairs : iterable of (str, str)
        Names (with units in brackets where the value has none) and formatted values.
    title : str, optional
        Table title.
    out : rich.console.Console, optional
        Where to print.
    """
    print_table(("", ""), pairs, title=title, out=out, show_header=False, right=(False, True))


class RolloverGroup(click.Group):
    """The command group: Ctrl-C exits 130 with one line, ``interrupted``, and no traceback.

    Commands run under :func:`rollover.runtime.interrupts.safe_interrupts`: a Ctrl-C that arrives while
    a compiled kernel runs is delivered where Python can unwind, not inside numba's boxing of
    the kernel's arrays (where it crashed the interpreter).
    """

    def invoke(self, ctx: click.Context):
        startup_done()  # the imports are over: Ctrl-C is KeyboardInterrupt again
        try:
            with safe_interrupts():
                return super().invoke(ctx)
        except KeyboardInterrupt as exc:
            # a command may say what it kept (finished runs for --resume), on the same line
            note = str(exc)
            click.echo(f"interrupted: {note}" if note else "interrupted", err=True)
            ctx.exit(130)


def user_errors() -> tuple[type[BaseException], ...]:
    """The errors a user can cause: :class:`rollover.errors.RolloverError` and :class:`OSError`.

    A command prints these as one ``Error: ...`` line (exit 1); anything else is a bug and
    propagates with its traceback.
    """
    from ..errors import RolloverError

    return (RolloverError, OSError)


class RegistryChoice(click.Choice):
    """A choice among a registry's names (:class:`rollover.registries.Registry`), in its order.

    ``--help`` lists the names without importing the registry's module (the modules of the
    models and the maneuvers import numba): while that module is not loaded the choices are
    its built-in names, declared in :mod:`rollover.names`; once it is loaded they are the
    registry's own, so an entry registered later (a plug-in, a test's
    ``with REG.registered(...)``) is a choice too. A value given on the command line is
    checked against the registry itself, its module loaded first (the command is about to
    load it anyway).

    Parameters
    ----------
    registry : str
        ``"module:name"`` of the registry, ``"rollover.standards.procedures:MANEUVERS"``.
    names : sequence of str
        Its built-in names (:mod:`rollover.names`), shown while its module is not loaded.
    extra : sequence of str
        Choices the command handles itself, after the registry's (``tilt-table``).
    """

    def __init__(self, registry: str, names: Sequence[str], extra: Sequence[str] = ()) -> None:
        self._module, _, self._attribute = registry.partition(":")
        self.builtin = tuple(names)
        self.extra = tuple(extra)
        super().__init__((), case_sensitive=True)

    @property
    def registry(self):
        """The registry the names come from (its module imported on first use)."""
        return getattr(importlib.import_module(self._module), self._attribute)

    @property
    def choices(self) -> tuple[str, ...]:
        """The registry's names (the built-in ones while its module is not loaded), then ``extra``."""
        names = self.registry.names() if self._module in sys.modules else self.builtin
        return (*names, *self.extra)

    @choices.setter
    def choices(self, value) -> None:
        pass  # click's __init__ sets them; the registry holds them

    def convert(self, value, param, ctx):
        """The value, checked against the registry's names (its module loaded first).

        Parameters
        ----------
        value : str
            What the command line gave.
        param : click.Parameter
            The option or argument.
        ctx : click.Context
            The click context.

        Returns
        -------
        str
        """
        if value not in self.extra:
            self.registry  # noqa: B018 - loads the module: the registry's names are the choices
        return super().convert(value, param, ctx)


class Forgetting(click.ParamType):
    """A forgetting factor in (0, 1] or the word ``variable``."""

    name = "LAMBDA|variable"

    def convert(self, value, param, ctx):
        if isinstance(value, float) or value == "variable":
            return value
        try:
            lam = float(value)
        except ValueError:
            self.fail(f"takes a number in (0, 1] or 'variable', got {value!r}", param, ctx)
        if not (math.isfinite(lam) and 0.0 < lam <= 1.0):
            self.fail(f"must be in (0, 1] or 'variable', got {number(lam)}", param, ctx)
        return lam


def check_outputs(**paths) -> None:
    """Refuse, before any work, an output the command could not write.

    Each keyword is an option name without dashes (``out_dir="..."`` is ``--out-dir``) and its
    value the path given, or None; a name ending in ``_dir`` (or ``dir``) is a directory, the
    others files. Nothing is created: the nearest existing folder is probed with a file of
    its own, which is removed again (:func:`rollover.io.tables.check_writable`).

    Parameters
    ----------
    **paths : str or Path or None
        The outputs.

    Raises
    ------
    click.BadParameter
        Exit 2, naming the option and the path.
    """
    from ..io.tables import OutputError, check_writable

    for name, value in paths.items():
        if value is None:
            continue
        directory = name == "dir" or name.endswith("_dir")
        option = "--" + name.removesuffix("_dir").replace("_", "-") if name != "dir" else "--dir"
        try:
            check_writable(value, directory=directory)
        except OutputError as exc:
            raise click.BadParameter(str(exc), param_hint=f"'{option}'") from None


class RunFolder:
    """OUT/runs/ of a resumable command (sweep, battery): created, and tidied when it fails.

    On entry the folder (and OUT) is created and, unless resuming, emptied of earlier results.
    On Ctrl-C a folder holding finished runs is kept (``--resume`` continues from it) and the
    interrupt says so; an empty one is removed, with OUT if this command created it empty. On
    any other failure the folders this command created are removed with what they hold (a
    half-done, unresumable run of a failed command); a folder that was already there is kept.

    Parameters
    ----------
    out : Path
        The command's output folder.
    resume : bool
        Keep the results the folder already holds.
    """

    def __init__(self, out: Path | str, resume: bool) -> None:
        self.out = Path(out)
        self.path = self.out / "runs"
        self.resume = resume
        self._created: list = []

    def __enter__(self) -> Path:
        from ..io.tables import make_parents

        self._created = make_parents(self.path / "x")
        if not self.resume:
            for old in self.path.glob("*.pkl"):
                old.unlink()
        return self.path

    def __exit__(self, kind, exc, tb) -> bool:
        import shutil

        if kind is None:
            return False
        finished = sorted(self.path.glob("*.pkl")) if self.path.is_dir() else []
        if issubclass(kind, KeyboardInterrupt) and finished:
            raise KeyboardInterrupt(
                f"{len(finished)} finished runs kept in {self.path}/ (--resume continues)"
            ) from None
        if self.path in self._created:
            shutil.rmtree(self.path, ignore_errors=True)  # ours: a failed, unresumable start
        elif self.path.is_dir() and not any(self.path.iterdir()):
            _rmdir_empty(self.path)
        for d in reversed(self._created):  # OUT and its parents, if this command made them
            _rmdir_empty(d)
        return False


def _rmdir_empty(path) -> None:
    try:
        path.rmdir()
    except OSError:
        pass
