"""The vehicle report's page (``rollover report``): one self-contained HTML file.

The page holds the vehicle's parameters, its static stability factor, its tilt-table angle
(simulated), and each procedure's verdict, key figures and plots (rollover.standards.report
gathers them). Plots are PNGs embedded as base64 ``data:`` URIs; the page loads nothing from
the network.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

from matplotlib.figure import Figure

from ..standards.report import parameter_rows, provenance, tilt_table_prediction, vehicle_source
from .standards import png_bytes, procedure_figure


def _img(fig: Figure) -> str:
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


def _params(vehicle) -> str:
    return _table(parameter_rows(vehicle), ["section", "parameter", "value", "unit"])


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
        Procedure name to result (:func:`rollover.standards.report.run_all`).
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
        :func:`rollover.standards.report.provenance` (version, commit, date); found here when not given.

    Returns
    -------
    Path
        The HTML file.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    about = provenance() if about is None else about
    origin = vehicle_source(source, vehicle)
    sections = "".join(_section(name, result) for name, result in results.items())
    summary = _table(
        [{"procedure": n, "verdict": r.verdict()} for n, r in results.items()], ["procedure", "verdict"]
    )
    command = f"rollover report --vehicle {origin['given']}" + (" --quick" if quick else "")
    page = _page(vehicle, tilt_angle, quick, _provenance_rows(about, origin), summary, sections, command)
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path


# the run tables' columns, by procedure (the steady-state procedures' points otherwise)
_FMVSS126_KEYS = [
    "amplitude_deg",
    "direction",
    "yaw_ratio_1s",
    "yaw_ratio_1_75s",
    "lateral_displacement_m",
    "pass",
    "reason",
]
_ISO3888_KEYS = [
    "speed_kmh",
    "cleared",
    "cones_hit",
    "gates_missed",
    "peak_ay_g",
    "peak_roll_deg",
    "peak_abs_ltr",
    "exit_speed_kmh",
]


def _section(name: str, result) -> str:
    """One procedure's section: its verdict, key figures, plot and runs."""
    rows, extra = _runs_and_figures(name, result.as_dict())
    return (
        f'<section id="{name}"><h2>{html.escape(name)}</h2>'
        f'<p class="verdict">{html.escape(result.verdict())}</p>{extra}{_img(procedure_figure(result))}'
        f"<details><summary>runs</summary>{rows}</details></section>"
    )


def _runs_and_figures(name: str, d: dict) -> tuple[str, str]:
    """A procedure's runs table and the paragraph of its key figures."""
    if name == "ncap-fishhook":
        rows = _table(
            d["runs"], ["speed_mph", "direction", "tip_up", "max_roll_deg", "max_two_wheel_lift_mm"]
        )
        extra = (
            f"<p>Reference angle A = {d['reference_angle_deg']:.1f} deg, "
            f"fishhook amplitude {d['amplitude_deg']:.0f} deg.</p>"
        )
    elif name == "fmvss126":
        rows = _table(d["runs"], _FMVSS126_KEYS)
        extra = (
            f"<p>Reference angle A = {d['reference_angle_deg']:.1f} deg. FMVSS 126 tests an "
            "electronic stability control; the vehicle has none fitted (the model has no ESC "
            "yet), so the runs below show the vehicle without one and are not a pass or a "
            "fail.</p>"
        )
    elif name == "iso3888-2":
        rows = _table([d], _ISO3888_KEYS)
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
    return rows, extra


def _provenance_rows(about: dict, origin: dict) -> str:
    """The provenance table's rows: the package's version, commit and date, the vehicle's source."""
    facts = [
        ("rollover version", about.get("version")),
        ("commit", about.get("commit") or "unknown (not run from a git checkout)"),
        ("date", about.get("date")),
        ("vehicle given", origin["given"]),
        ("vehicle file", origin["path"] or "none (built in code)"),
        ("vehicle file SHA-256", origin["sha256"] or "-"),
    ]
    return "".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(str(v))}</td></tr>" for k, v in facts)


def _page(
    vehicle, tilt_angle, quick: bool, provenance_rows: str, summary: str, sections: str, command: str
) -> str:
    """The whole HTML page around the tables and sections."""
    ssf = vehicle.static_stability_factor
    tilt = (
        "no tip by 60 deg, where the table stops"
        if tilt_angle is None
        else f"{tilt_angle:.1f} deg (quasi-static prediction "
        f"{tilt_table_prediction(vehicle, 0.0):.1f} deg for the rigid car, lower with the "
        "body's roll on its springs)"
    )
    shown = f"{tilt_angle:.1f} deg" if tilt_angle is not None else "no tip by 60 deg"
    quick_note = (
        '<p class="quick" id="quick"><b>Quick run (--quick):</b> one reference run a side and a '
        "shorter ISO 4138 ladder; the figures are indicative, not the full procedures.</p>"
        if quick
        else ""
    )
    return f"""<!DOCTYPE html>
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
{sections}
<h2>Parameters</h2>{_params(vehicle)}
<p>Written by <code>{html.escape(command)}</code>; every figure is simulated with the full-car model
(docs/procedures.md).</p>
</body></html>
"""
