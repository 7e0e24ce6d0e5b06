"""The vehicle report: one self-contained HTML page (``rollover report``).

The page holds the vehicle's parameters, its static stability factor, its tilt-table angle
(simulated), and each procedure's verdict, key figures and plots. Plots are PNGs embedded as
base64 ``data:`` URIs; the page loads nothing from the network.
"""

from __future__ import annotations

import base64
import datetime
import hashlib
import html
import inspect
import math
import re
import subprocess
from pathlib import Path

from .common import png_bytes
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
    from ..driver import Maneuver
    from ..road import Road
    from ..simulate import simulate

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


def _img(fig) -> str:
    data = base64.b64encode(png_bytes(fig)).decode("ascii")
    return f'<img alt="figure" src="data:image/png;base64,{data}">'


def _table(rows: list[dict], keys: list[str]) -> str:
    head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
    body = ""
    for r in rows:
        cells = ""
        for k in keys:
            v = r.get(k)
            if isinstance(v, float):
                v = f"{v:.3g}" if abs(v) < 1000 else f"{v:.0f}"
            cells += f"<td>{html.escape('' if v is None else str(v))}</td>"
        body += f"<tr>{cells}</tr>"
    return f"<table><tr>{head}</tr>{body}</table>"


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


def _params(vehicle) -> str:
    return _table(parameter_rows(vehicle), ["section", "parameter", "value", "unit"])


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


def write_report(
    vehicle,
    results: dict,
    out_dir: str | Path,
    tilt_angle: float | None,
    *,
    source: str | Path | None = None,
    quick: bool = False,
    about: dict | None = None,
) -> Path:
    """Write ``report.html`` into ``out_dir``.

    Parameters
    ----------
    vehicle : Vehicle
        The vehicle.
    results : dict
        Procedure name to result (:func:`run_all`).
    out_dir : str or Path
        Output directory (created).
    tilt_angle : float or None
        Tilt-table angle [deg].
    source : str or Path, optional
        What ``--vehicle`` was given (a preset or a TOML file): the page names it, its file
        and the file's SHA-256.
    quick : bool
        The results are ``run_all(..., quick=True)``'s: the page says so.
    about : dict, optional
        :func:`provenance` (version, commit, date); found here when not given.

    Returns
    -------
    Path
        The HTML file.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ssf = vehicle.static_stability_factor
    about = provenance() if about is None else about
    origin = vehicle_source(source, vehicle)
    tilt = (
        "no tip by 60 deg, where the table stops"
        if tilt_angle is None
        else f"{tilt_angle:.1f} deg (quasi-static prediction "
        f"{tilt_table_prediction(vehicle, 0.0):.1f} deg for the rigid car, lower with the "
        "body's roll on its springs)"
    )
    shown = f"{tilt_angle:.1f} deg" if tilt_angle is not None else "no tip by 60 deg"
    sections = []
    for name, result in results.items():
        d = result.as_dict()
        if name == "ncap-fishhook":
            rows = _table(
                d["runs"], ["speed_mph", "direction", "tip_up", "max_roll_deg", "max_two_wheel_lift_mm"]
            )
            extra = (
                f"<p>Reference angle A = {d['reference_angle_deg']:.1f} deg, "
                f"fishhook amplitude {d['amplitude_deg']:.0f} deg.</p>"
            )
        elif name == "fmvss126":
            rows = _table(
                d["runs"],
                [
                    "amplitude_deg",
                    "direction",
                    "yaw_ratio_1s",
                    "yaw_ratio_1_75s",
                    "lateral_displacement_m",
                    "pass",
                    "reason",
                ],
            )
            extra = (
                f"<p>Reference angle A = {d['reference_angle_deg']:.1f} deg. FMVSS 126 tests an "
                "electronic stability control; the vehicle has none fitted (the model has no ESC "
                "yet), so the runs below show the vehicle without one and are not a pass or a "
                "fail.</p>"
            )
        elif name == "iso3888-2":
            keys = [
                "speed_kmh",
                "cleared",
                "cones_hit",
                "gates_missed",
                "peak_ay_g",
                "peak_roll_deg",
                "peak_abs_ltr",
                "exit_speed_kmh",
            ]
            rows = _table([d], keys)
            extra = f"<p>Vehicle width b = {d['vehicle_width_m']:.2f} m.</p>"
        else:
            rows = _table(
                d["points"], ["speed_kmh", "ay_g", "road_wheel_deg", "roll_deg", "sideslip_deg", "held"]
            )
            extra = (
                f"<p>Understeer gradient {d['understeer_gradient_deg_g']:.2f} deg/g, roll gradient "
                f"{d['roll_gradient_deg_g']:.2f} deg/g, lateral acceleration limit "
                f"{d['lateral_acceleration_limit_g']:.2f} g.</p>"
            )
        sections.append(
            f'<section id="{name}"><h2>{html.escape(name)}</h2>'
            f'<p class="verdict">{html.escape(result.verdict())}</p>{extra}{_img(result.figure())}'
            f"<details><summary>runs</summary>{rows}</details></section>"
        )
    summary = _table(
        [{"procedure": n, "verdict": r.verdict()} for n, r in results.items()], ["procedure", "verdict"]
    )
    command = f"rollover report --vehicle {origin['given']}" + (" --quick" if quick else "")
    quick_note = (
        '<p class="quick" id="quick"><b>Quick run (--quick):</b> one reference run a side and a '
        "shorter ISO 4138 ladder; the figures are indicative, not the full procedures.</p>"
        if quick
        else ""
    )
    facts = [
        ("rollover version", about.get("version")),
        ("commit", about.get("commit") or "unknown (not run from a git checkout)"),
        ("date", about.get("date")),
        ("vehicle given", origin["given"]),
        ("vehicle file", origin["path"] or "none (built in code)"),
        ("vehicle file SHA-256", origin["sha256"] or "-"),
    ]
    provenance_rows = "".join(
        f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in facts
    )
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>rollover report: {html.escape(vehicle.name)}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; max-width: 1100px; color: #222; background: #fff; }}
table {{ border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }}
td, th {{ border: 1px solid #bbb; padding: 2px 6px; text-align: left; }}
.verdict {{ font-weight: bold; background: #eef3fb; padding: 0.4em; }}
img {{ max-width: 100%; }}
.key {{ font-size: 1.2em; }}
</style></head><body>
<h1>Vehicle report: {html.escape(vehicle.name)}{" (quick run)" if quick else ""}</h1>
{quick_note}
<p>{html.escape(vehicle.description)}</p>
<table id="provenance">{provenance_rows}</table>
<p class="key">Static stability factor SSF = T/2h = <b id="ssf">{ssf:.3f}</b>;
tilt-table angle (simulated, SAE J2180 table with its lip, tilted 2 deg/s until both wheels of the
lower side lift) = <b id="tilt">{html.escape(shown)}</b>.</p>
<p>{html.escape(tilt)}.</p>
<h2>Verdicts</h2>{summary}
{"".join(sections)}
<h2>Parameters</h2>{_params(vehicle)}
<p>Written by <code>{html.escape(command)}</code>; every figure is simulated with the full-car model
(docs/procedures.md).</p>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
