"""Reader of Magic Formula tire property files (``.tir``, MF 5.2 / 6.1 / 6.2 layout).

A ``.tir`` file is plain text in sections (``[MODEL]``, ``[UNITS]``, ``[VERTICAL]``,
``[LONGITUDINAL_COEFFICIENTS]`` ...) of ``NAME = value`` lines. ``$`` and ``!`` start a
comment (a whole line or the rest of one); values are numbers or quoted strings; a few
sections hold tables (``{...}`` header lines and rows of numbers), which are skipped.

The ``[UNITS]`` block says the units of the dimensional parameters; :func:`read_tir`
converts them to SI (m, N, Pa, kg, s) so that the evaluator (:mod:`rollover.physics.mf61`) never
sees a unit. Magic Formula coefficients themselves are dimensionless, fitted to slip
angles in radians: a file that declares ``ANGLE = 'degree'`` is refused rather than
silently misread.

Errors name the file, the line and the problem (:class:`TirError`, a ``ValueError``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import RolloverError

# The coefficient names the MF 5.2 and 6.1 equations read (MF 6.2 files carry these too).
# 5.2 and 6.1 share most; the 6.1-only ones are the pressure terms (PPX*, PPY*, PPZ*,
# QPZ*), PKY4-PKY7, PEY5, QDZ10-11 and a few more. A name outside the list is kept in the
# sections (for provenance) but not used.
LONGITUDINAL = (
    "PCX1 PDX1 PDX2 PDX3 PEX1 PEX2 PEX3 PEX4 PKX1 PKX2 PKX3 PHX1 PHX2 PVX1 PVX2 "
    "PPX1 PPX2 PPX3 PPX4 RBX1 RBX2 RBX3 RCX1 REX1 REX2 RHX1"
).split()
LATERAL = (
    "PCY1 PDY1 PDY2 PDY3 PEY1 PEY2 PEY3 PEY4 PEY5 PKY1 PKY2 PKY3 PKY4 PKY5 PKY6 PKY7 "
    "PHY1 PHY2 PHY3 PVY1 PVY2 PVY3 PVY4 PPY1 PPY2 PPY3 PPY4 PPY5 RBY1 RBY2 RBY3 RBY4 "
    "RCY1 REY1 REY2 RHY1 RHY2 RVY1 RVY2 RVY3 RVY4 RVY5 RVY6"
).split()
ALIGNING = (
    "QBZ1 QBZ2 QBZ3 QBZ4 QBZ5 QBZ9 QBZ10 QCZ1 QDZ1 QDZ2 QDZ3 QDZ4 QDZ6 QDZ7 QDZ8 QDZ9 "
    "QDZ10 QDZ11 QEZ1 QEZ2 QEZ3 QEZ4 QEZ5 QHZ1 QHZ2 QHZ3 QHZ4 PPZ1 PPZ2 SSZ1 SSZ2 SSZ3 SSZ4"
).split()
SCALING = (
    "LFZO LCX LMUX LEX LKX LHX LVX LCY LMUY LEY LKY LKYC LKZC LHY LVY LTR LRES LXAL LYKA LVYKA LS"
).split()

# dimensional parameters and their kind (for the unit conversion)
DIMENSIONAL = {
    "FNOMIN": "force",
    "UNLOADED_RADIUS": "length",
    "WIDTH": "length",
    "RIM_RADIUS": "length",
    "RIM_WIDTH": "length",
    "VERTICAL_STIFFNESS": "force/length",
    "VERTICAL_DAMPING": "force*time/length",
    "LONGVL": "length/time",
    "NOMPRES": "pressure",
    "INFLPRES": "pressure",
    "MASS": "mass",
}

_UNIT_FACTORS = {
    "LENGTH": {
        "meter": 1.0,
        "metre": 1.0,
        "m": 1.0,
        "mm": 1e-3,
        "millimeter": 1e-3,
        "cm": 1e-2,
        "centimeter": 1e-2,
        "km": 1e3,
        "inch": 0.0254,
        "in": 0.0254,
        "foot": 0.3048,
        "ft": 0.3048,
    },
    "FORCE": {
        "newton": 1.0,
        "n": 1.0,
        "kn": 1e3,
        "kilonewton": 1e3,
        "pound_force": 4.4482216152605,
        "lbf": 4.4482216152605,
        "kilogram_force": 9.80665,
        "kgf": 9.80665,
    },
    "ANGLE": {"radian": 1.0, "radians": 1.0, "rad": 1.0},
    "MASS": {
        "kg": 1.0,
        "kilogram": 1.0,
        "gram": 1e-3,
        "g": 1e-3,
        "pound_mass": 0.45359237,
        "lbm": 0.45359237,
        "tonne": 1e3,
    },
    "TIME": {
        "second": 1.0,
        "sec": 1.0,
        "s": 1.0,
        "millisecond": 1e-3,
        "ms": 1e-3,
        "minute": 60.0,
        "hour": 3600.0,
    },
    "PRESSURE": {
        "pascal": 1.0,
        "pa": 1.0,
        "kpa": 1e3,
        "kilopascal": 1e3,
        "bar": 1e5,
        "mbar": 1e2,
        "psi": 6894.757293168,
        "mpa": 1e6,
    },
}
_DEFAULT_UNITS = {
    "LENGTH": "meter",
    "FORCE": "newton",
    "ANGLE": "radian",
    "MASS": "kg",
    "TIME": "second",
    "PRESSURE": "pascal",
}

_SECTION = re.compile(r"^\[([A-Za-z0-9_]+)\]$")
_ASSIGN = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(.*)$")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eEdD][+-]?\d+)?$")


class TirError(RolloverError, ValueError):
    """A tire property file is malformed or cannot be evaluated; the message names why."""


@dataclass(frozen=True)
class TirFile:
    """A parsed tire property file, dimensional values in SI.

    ``sections`` maps each section name to its ``NAME -> value`` entries (numbers as float,
    strings without their quotes), as converted to SI; ``units`` the declared unit of each
    kind (lower case); ``source`` the file it came from.
    """

    sections: dict[str, dict[str, float | str]]
    units: dict[str, str]
    source: str = ""
    numbers: dict[str, float] = field(default_factory=dict)

    @property
    def fittyp(self) -> int:
        """The ``FITTYP`` of ``[MODEL]`` (6 or 21: MF 5.2, 61: MF 6.1, 62: MF 6.2), 0 if absent."""
        value = self.sections.get("MODEL", {}).get("FITTYP", 0)
        return int(value) if isinstance(value, float) else 0

    def value(self, name: str, default: float | None = None) -> float:
        """A numeric parameter by name from any section (SI).

        Parameters
        ----------
        name : str
            Parameter name, upper case (``FNOMIN``, ``PKY1`` ...).
        default : float, optional
            Returned when the file lacks the name; without it a missing name raises.

        Returns
        -------
        float

        Raises
        ------
        TirError
            If the name is missing and no default is given.
        """
        if name in self.numbers:
            return self.numbers[name]
        if default is None:
            raise TirError(f"{self.source or 'tire file'}: missing parameter {name}")
        return float(default)


def _parse_value(text: str, where: str) -> float | str:
    text = text.strip()
    if not text:
        raise TirError(f"{where}: a value is missing after '='")
    if text[0] in "'\"":
        quote = text[0]
        end = text.find(quote, 1)
        if end < 0:
            raise TirError(f"{where}: unterminated string {text!r}")
        if text[end + 1 :].strip():
            raise TirError(f"{where}: unexpected text after the string: {text[end + 1 :].strip()!r}")
        return text[1:end]
    if _NUMBER.match(text):
        value = float(text.replace("d", "e").replace("D", "e"))
        if not math.isfinite(value):
            raise TirError(f"{where}: value {text!r} is not finite")
        return value
    raise TirError(f"{where}: {text!r} is neither a number nor a quoted string")


def _strip_comment(line: str) -> str:
    # '$' and '!' start a comment unless inside a quoted string
    quote = ""
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "'\"":
            quote = ch
        elif ch in "$!":
            return line[:i]
    return line


def parse_tir(text: str, source: str = "") -> TirFile:
    """Parse the text of a tire property file.

    Parameters
    ----------
    text : str
        The file's contents.
    source : str
        Name of the file for error messages.

    Returns
    -------
    TirFile
        Sections and their values, dimensional values converted to SI.

    Raises
    ------
    TirError
        On a line that is neither a section header, an assignment, a comment nor a table
        row; a value that is neither a number nor a quoted string; a duplicate name in a
        section (also across the parts of a section opened twice); an assignment before the
        first section; an unknown unit.
    """
    label = source or "tire file"
    sections: dict[str, dict[str, float | str]] = {}
    current: str | None = None
    in_table = False
    for number, raw in enumerate(text.splitlines(), start=1):
        where = f"{label}, line {number}"
        line = _strip_comment(raw).strip()
        if not line:
            continue
        if line.startswith("["):
            match = _SECTION.match(line)
            if not match:
                raise TirError(f"{where}: malformed section header {line!r}")
            current = match.group(1).upper()
            # a section may be split over several headers (some published files open [MODEL]
            # twice, for the file format and for the fit); the parts merge, a name still once
            sections.setdefault(current, {})
            in_table = False
            continue
        if line.startswith("{"):
            # table header of a tabular section (e.g. [SHAPE]): its rows follow
            if current is None:
                raise TirError(f"{where}: table before the first [SECTION]")
            in_table = True
            continue
        match = _ASSIGN.match(line)
        if match is None:
            if in_table and all(_NUMBER.match(tok) for tok in line.split()):
                continue  # a table row
            raise TirError(f"{where}: expected NAME = value, got {line!r}")
        if current is None:
            raise TirError(f"{where}: {match.group(1)} appears before the first [SECTION]")
        name = match.group(1).upper()
        if name in sections[current]:
            raise TirError(f"{where}: {name} appears twice in [{current}]")
        sections[current][name] = _parse_value(match.group(2), where)
        in_table = False
    if not sections:
        raise TirError(f"{label}: no [SECTION] found; not a tire property file")
    units = dict(_DEFAULT_UNITS)
    for kind, unit in sections.get("UNITS", {}).items():
        if kind not in _UNIT_FACTORS:
            continue
        if not isinstance(unit, str):
            raise TirError(f"{label}: [UNITS] {kind} must be a quoted unit name, got {unit!r}")
        key = unit.strip().lower()
        if key in ("degree", "degrees", "deg") and kind == "ANGLE":
            raise TirError(
                f"{label}: [UNITS] ANGLE = {unit!r}: only radians are supported (Magic Formula "
                "coefficients are fitted to slip angles in radians)"
            )
        if key not in _UNIT_FACTORS[kind]:
            raise TirError(
                f"{label}: [UNITS] {kind} = {unit!r} is not a known unit "
                f"(known: {', '.join(sorted(_UNIT_FACTORS[kind]))})"
            )
        units[kind] = key
    factor = {kind: _UNIT_FACTORS[kind][u] for kind, u in units.items()}
    derived = {
        "force": factor["FORCE"],
        "length": factor["LENGTH"],
        "force/length": factor["FORCE"] / factor["LENGTH"],
        "force*time/length": factor["FORCE"] * factor["TIME"] / factor["LENGTH"],
        "length/time": factor["LENGTH"] / factor["TIME"],
        "pressure": factor["PRESSURE"],
        "mass": factor["MASS"],
    }
    numbers: dict[str, float] = {}
    for sec_name, entries in sections.items():
        if sec_name == "UNITS":
            continue
        for name, value in entries.items():
            if name in DIMENSIONAL and isinstance(value, float):
                value = value * derived[DIMENSIONAL[name]]
                entries[name] = value
            if isinstance(value, float):
                numbers.setdefault(name, value)
    return TirFile(sections=sections, units=units, source=label, numbers=numbers)


def read_tir(path: str | Path) -> TirFile:
    """Read a tire property file.

    Parameters
    ----------
    path : str or Path
        The ``.tir`` file.

    Returns
    -------
    TirFile

    Raises
    ------
    TirError
        If the file is missing, not text, or malformed (see :func:`parse_tir`).
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8", errors="strict")
    except FileNotFoundError:
        raise TirError(f"tire file {str(p)!r} not found") from None
    except UnicodeDecodeError:
        try:
            text = p.read_text(encoding="latin-1")
        except OSError as exc:
            raise TirError(f"tire file {str(p)!r}: {exc}") from None
    except OSError as exc:
        raise TirError(f"tire file {str(p)!r}: {exc}") from None
    return parse_tir(text, source=str(p))


# the coefficients without which the Magic Formula has no force
REQUIRED = ("FNOMIN", "UNLOADED_RADIUS", "PCX1", "PDX1", "PKX1", "PCY1", "PDY1", "PKY1", "PKY2")


def check_magic_formula(tire: TirFile) -> None:
    """Check that a parsed file can drive the MF 5.2 / 6.1 evaluator.

    Parameters
    ----------
    tire : TirFile
        The parsed file.

    Raises
    ------
    TirError
        If its FITTYP is not MF 5.2 (6, 21) or MF 6.x (61, 62), a required coefficient is
        missing, or FNOMIN, UNLOADED_RADIUS or PKY2 is not positive / zero.
    """
    if tire.fittyp not in (0, 5, 6, 21, 61, 62):
        raise TirError(f"{tire.source}: FITTYP {tire.fittyp} is not MF 5.2 (6 or 21) or MF 6.1/6.2 (61, 62)")
    for name in REQUIRED:
        if name not in tire.numbers:
            raise TirError(f"{tire.source}: missing coefficient {name} (the Magic Formula needs it)")
    for name in ("FNOMIN", "UNLOADED_RADIUS"):
        if not tire.numbers[name] > 0.0:
            raise TirError(f"{tire.source}: {name} must be positive, got {tire.numbers[name]:g}")
    if tire.numbers["PKY2"] == 0.0:
        raise TirError(f"{tire.source}: PKY2 must not be zero (it divides the load in K_y alpha)")
    nominal = tire.numbers.get("NOMPRES", 0.0)
    if nominal < 0.0 or tire.numbers.get("INFLPRES", 1.0) <= 0.0:
        raise TirError(f"{tire.source}: NOMPRES and INFLPRES must be positive")


_CACHE: dict[tuple[str, int, int], TirFile] = {}


def read_tir_cached(path: str | Path) -> TirFile:
    """:func:`read_tir`, kept while the file's size and modification time stay the same.

    Parameters
    ----------
    path : str or Path
        The ``.tir`` file.

    Returns
    -------
    TirFile
    """
    p = Path(path)
    try:
        st = p.stat()
    except OSError:
        return read_tir(p)  # raises the clear error
    key = (str(p.resolve()), st.st_mtime_ns, st.st_size)
    if key not in _CACHE:
        _CACHE[key] = read_tir(p)
    return _CACHE[key]
