"""The vehicle report: one self-contained HTML page (``rollover report``).

The page holds the vehicle's parameters, its static stability factor, its tilt-table angle
(simulated), and each procedure's verdict, key figures and plots. Plots are PNGs embedded as
base64 ``data:`` URIs; the page loads nothing from the network.
"""

from __future__ import annotations

import base64
import html
import math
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


def _params(vehicle) -> str:
    rows = []
    for section, values in vehicle.to_dict().items():
        if not isinstance(values, dict):
            continue
        for k, v in values.items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                rows.append({"section": section, "parameter": k, "value": float(v)})
    return _table(rows, ["section", "parameter", "value"])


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


def write_report(vehicle, results: dict, out_dir: str | Path, tilt_angle: float | None) -> Path:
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

    Returns
    -------
    Path
        The HTML file.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ssf = vehicle.static_stability_factor
    tilt = "not reached by 60 deg" if tilt_angle is None else f"{tilt_angle:.1f} deg"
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
            extra = f"<p>Reference angle A = {d['reference_angle_deg']:.1f} deg. The model has no ESC.</p>"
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
<h1>Vehicle report: {html.escape(vehicle.name)}</h1>
<p>{html.escape(vehicle.description)}</p>
<p class="key">Static stability factor SSF = T/2h = <b id="ssf">{ssf:.3f}</b>;
tilt-table angle (simulated, both wheels of the lower side lifted) = <b id="tilt">{tilt}</b>.</p>
<h2>Verdicts</h2>{summary}
{"".join(sections)}
<h2>Parameters</h2>{_params(vehicle)}
<p>Written by <code>rollover report --vehicle {html.escape(vehicle.name)}</code>; every figure is simulated
with the full-car model (docs/procedures.md).</p>
</body></html>
"""
    path = out / "report.html"
    path.write_text(page, encoding="utf-8")
    return path
