"""What the vehicle report (``rollover report``) holds: the four procedures' results, the
tilt-table angle (simulated and predicted), the vehicle's parameters with their units, where
the vehicle came from and which version wrote it. The page itself (HTML, the figures
embedded) is drawn by rollover.plotting.report.
"""

from __future__ import annotations

import datetime
import hashlib
import inspect
import math
import re
import subprocess
from pathlib import Path

from .tasks import run_tasks


def tilt_table_angle(vehicle, rate_deg_s: float = 2.0, dt: float = 1e-3) -> float | None:
    """The table angle at which both wheels of the lower side lift [deg] (simulated).

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    rate_deg_s : float
        Tilt rate [deg/s] (quasi-static when slow against the roll mode).
    dt : float
        Integration step [s].

    Returns
    -------
    float or None
        The angle [deg], None when the table reached 60 deg first.
    """
    from ..maneuvers.record import Maneuver
    from ..physics.road import Road
    from ..sim.simulate import simulate

    road = Road.tilt_table(rate=math.radians(rate_deg_s), max_bank=math.radians(60), start=0.5)
    run = simulate(
        vehicle, Maneuver("tilt-table", duration=0.5 + 60 / rate_deg_s), 0.0, road, dt=dt, record_every=20
    )
    return run.summary()["bank_at_two_wheel_lift_deg"]


def tilt_table_prediction(vehicle, compliance_roll: float = 0.0) -> float:
    """The quasi-static tilt-table angle [deg]: the rigid ``atan(T / 2h)``, corrected for the
    body's compliance roll toward the low side (docs/procedures.md, "Tilt table").

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    compliance_roll : float
        The body's roll relative to the table when the first high-side wheel lifts [rad]
        (0: the rigid car).

    Returns
    -------
    float
        ``atan((T/2 - h sin phi_c) / (h cos phi_c))`` [deg].
    """
    h = vehicle.body.cg_height
    phi = abs(float(compliance_roll))
    return math.degrees(math.atan2(0.5 * vehicle.track - h * math.sin(phi), h * math.cos(phi)))


_UNIT = re.compile(r"\[([^\]]+)\]")


def _field_units(cls) -> dict[str, list[str]]:
    """The units the vehicle module's dataclass ``cls`` states for its fields, in the field's
    comment (``mass: float  # ... [kg]``; a tuple names one unit an element)."""
    try:
        source = inspect.getsource(cls)
    except (OSError, TypeError):
        return {}
    units = {}
    for line in source.splitlines():
        m = re.match(r"^\s+(\w+):[^#]*#(.*)$", line)
        if m:
            units[m.group(1)] = _UNIT.findall(m.group(2))
    return units


# the tire's load polynomials c0 + c1 Fz + c2 Fz^2 (docs/tires.md): a coefficient's unit is
# the quantity's over N^i
_POWER_UNITS = {1: "N", 0: "-", -1: "1/N", -2: "1/N^2"}


def parameter_rows(vehicle) -> list[dict]:
    """Every parameter of the vehicle with its unit: numbers, springs' coefficients, tire sets.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.

    Returns
    -------
    list of dict
        ``section``, ``parameter``, ``value`` (text) and ``unit`` (``-`` for a pure number,
        ``""`` for a word).
    """
    rows = []
    for section, values in vehicle.to_dict().items():
        if not isinstance(values, dict):
            continue
        units = _field_units(type(getattr(vehicle, section, None)))
        for key, value in values.items():
            # a rear field states no unit of its own: it has the front one's
            stated = units.get(key) or units.get(key.replace("_rear", "_front"), [])
            if isinstance(value, bool) or isinstance(value, str):
                rows.append({"section": section, "parameter": key, "value": str(value), "unit": ""})
            elif isinstance(value, (int, float)):
                unit = stated[0] if stated else "-"
                rows.append({"section": section, "parameter": key, "value": _fmt(value), "unit": unit})
            elif isinstance(value, (list, tuple)) and all(isinstance(v, (int, float)) for v in value):
                poly = re.match(r"^(lateral|tracking|braking)_([bcde])$", key)
                for i, v in enumerate(value):
                    if len(stated) == len(value):
                        name, unit = f"{key} C_{i + 1}", stated[i]
                    elif poly:  # c0 + c1 Fz + c2 Fz^2: D is a force [N], B, C, E numbers
                        power = (1 - i) if poly.group(2) == "d" else -i
                        name, unit = f"{key} c{i}", _POWER_UNITS[power]
                    else:
                        name, unit = f"{key}[{i}]", "-"
                    rows.append({"section": section, "parameter": name, "value": _fmt(v), "unit": unit})
            elif isinstance(value, dict):  # a nested set (a second tire, an imported table)
                for sub, v in value.items():
                    shown = _fmt(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)
                    rows.append({"section": section, "parameter": f"{key}.{sub}", "value": shown, "unit": ""})
    return rows


def _fmt(value) -> str:
    v = float(value)
    return f"{v:.6g}"


def vehicle_source(source: str | Path | None, vehicle) -> dict:
    """Where the vehicle came from: its file and the file's SHA-256, or the preset.

    Parameters
    ----------
    source : str or Path or None
        What ``--vehicle`` was given (a preset's name or a TOML file).
    vehicle : Vehicle
        The vehicle loaded from it.

    Returns
    -------
    dict
        ``given`` (as typed), ``path`` (absolute; None for a preset without a file) and
        ``sha256`` (of that file, or None).
    """
    given = vehicle.name if source is None else str(source)
    path = Path(given)
    if not (path.suffix.lower() == ".toml" and path.is_file()):
        try:  # a preset: its bundled file
            from importlib import resources

            bundled = resources.files("rollover.data.vehicles") / f"{given}.toml"
            path = Path(str(bundled)) if bundled.is_file() else None
        except (ModuleNotFoundError, TypeError, ValueError):
            path = None
    if path is None or not path.is_file():
        return {"given": given, "path": None, "sha256": None}
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    return {"given": given, "path": str(path.resolve()), "sha256": digest}


def provenance() -> dict:
    """The version, the git commit (when the package runs from a checkout) and the date.

    Returns
    -------
    dict
        ``version``, ``commit`` (None when unknown) and ``date`` (UTC, ISO 8601).
    """
    try:
        from importlib.metadata import version

        ver = version("rollover")
    except Exception:  # not installed: the package's own number
        from .. import __version__ as ver
    commit = None
    try:
        here = Path(__file__).resolve().parent
        done = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        if done.returncode == 0 and done.stdout.strip():
            commit = done.stdout.strip()
            dirty = subprocess.run(
                ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                capture_output=True,
                text=True,
                timeout=5,
                check=False,
            )
            if dirty.returncode == 0 and dirty.stdout.strip():
                commit += " (with uncommitted changes)"
    except (OSError, subprocess.SubprocessError):
        pass
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return {"version": ver, "commit": commit, "date": date}


def run_all(vehicle, runner=run_tasks, quick: bool = False) -> dict:
    """Run the four procedures.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    runner : callable
        Task runner.
    quick : bool
        Fewer runs (one reference run a side, a shorter ISO 4138 ladder): for tests.

    Returns
    -------
    dict
        Procedure name to result.
    """
    from . import fmvss126, iso3888_2, iso4138, ncap_fishhook

    repeats = 1 if quick else 3
    ladder = (0.1, 0.2, 0.3, 0.4, 0.6, 0.8) if quick else iso4138.ACCELERATIONS_G
    return {
        "ncap-fishhook": ncap_fishhook.run(vehicle, runner=runner, repeats=repeats),
        "fmvss126": fmvss126.run(vehicle, runner=runner, repeats=repeats),
        "iso3888-2": iso3888_2.run(vehicle, runner=runner, speed_kmh=60.0),
        "iso4138": iso4138.run(vehicle, runner=runner, accelerations_g=ladder),
    }
