"""The ``rollover`` command line.

Degrees, km/h and other display units live only here; everything below is SI.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import click
import numpy as np
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from . import maneuvers as M
from .io import TableFormatError, write_table
from .maneuvers import ManeuverError
from .procedures import build
from .registry import MODELS
from .road import Road, RoadError
from .simulate import SimulationError, simulate
from .vehicle import DEFAULT_VEHICLE, VehicleError, load_vehicle, preset_names

DEG = math.pi / 180.0
USER_ERRORS = (VehicleError, ManeuverError, RoadError, SimulationError, TableFormatError, OSError, ValueError)

err_console = Console(stderr=True)


def _fail(exc: Exception) -> None:
    raise click.ClickException(str(exc)) from exc


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="rollover")
def main() -> None:
    """Vehicle rollover: simulate, estimate, predict and warn."""


# -- vehicles -------------------------------------------------------------------------------


@main.command("vehicles")
@click.option("--json", "as_json", is_flag=True, help="Emit the list as JSON.")
def vehicles_cmd(as_json: bool) -> None:
    """List the bundled vehicle presets."""
    rows = []
    for name in preset_names():
        v = load_vehicle(name)
        rows.append(
            {
                "name": name,
                "default": name == DEFAULT_VEHICLE,
                "description": v.description,
                "mass": v.body.mass,
                "track": v.track,
                "cg_height": v.body.cg_height,
                "static_stability_factor": v.static_stability_factor,
                "critical_roll_deg": math.degrees(v.critical_roll),
            }
        )
    if as_json:
        click.echo(json.dumps(rows, indent=2))
        return
    table = Table(title="vehicle presets (SSF = track / (2 x CG height))")
    for col in ("name", "mass [kg]", "track [m]", "CG h [m]", "SSF", "tip [deg]"):
        table.add_column(escape(col), no_wrap=True)
    for r in rows:
        table.add_row(
            r["name"] + (" (default)" if r["default"] else ""),
            f"{r['mass']:.0f}",
            f"{r['track']:.3f}",
            f"{r['cg_height']:.3f}",
            f"{r['static_stability_factor']:.3f}",
            f"{r['critical_roll_deg']:.1f}",
        )
    console = Console()
    console.print(table)
    for r in rows:
        console.print(f"  {r['name']}: {r['description']}")


@main.group("vehicle")
def vehicle_group() -> None:
    """Inspect one vehicle."""


@vehicle_group.command("show")
@click.argument("name", required=False, default=DEFAULT_VEHICLE)
@click.option("--toml", "as_toml", is_flag=True, help="Print exactly the TOML that --vehicle FILE loads.")
def vehicle_show(name: str, as_toml: bool) -> None:
    """Print a vehicle (a preset NAME or a TOML file; default: the default vehicle)."""
    try:
        v = load_vehicle(name)
    except USER_ERRORS as exc:
        _fail(exc)
    if as_toml:
        click.echo(v.to_toml(), nl=False)
        return
    console = Console()
    console.print(f"[bold]{v.name}[/bold]: {v.description}")
    console.print(
        f"wheelbase {v.wheelbase:.3f} m, track {v.track:.3f} m, CG height {v.body.cg_height:.3f} m, "
        f"SSF {v.static_stability_factor:.3f}, static tip angle {math.degrees(v.critical_roll):.1f} deg"
    )
    loads = ", ".join(f"{f:.0f}" for f in v.static_loads)
    comp = ", ".join(f"{h * 1000:.1f}" for h in v.static_compressions)
    console.print(f"static tire loads FL/FR/RR/RL [N]: {loads}; spring compressions [mm]: {comp}")
    for sec, values in v.to_dict().items():
        if not isinstance(values, dict):
            continue
        table = Table(title=sec, show_header=False, title_justify="left")
        for k, val in values.items():
            table.add_row(k, str(val))
        console.print(table)


# -- simulate and compare-models: shared run options ---------------------------------------


def _road(bank: float, grade: float, curvature: float, road_file: str | None) -> Road:
    if road_file:
        return Road.from_csv(road_file)
    return Road.constant(bank * DEG, grade * DEG, curvature)


_RUN_OPTIONS = [
    click.option(
        "--vehicle",
        "vehicle_name",
        default=DEFAULT_VEHICLE,
        show_default=True,
        help="Preset name or vehicle TOML file.",
    ),
    click.option(
        "--maneuver",
        default="fishhook",
        show_default=True,
        type=click.Choice([*M.MANEUVER_NAMES, "tilt-table"]),
        help="Driver input program.",
    ),
    click.option(
        "--amplitude",
        type=float,
        default=None,
        help="Handwheel amplitude [deg]; default a multiple of the 0.3 g reference angle.",
    ),
    click.option("--direction", type=click.Choice(["left", "right"]), default="left", show_default=True),
    click.option("--start", type=float, default=1.0, show_default=True, help="Start of steer [s]."),
    click.option(
        "--rate",
        type=float,
        default=None,
        help="Handwheel rate [deg/s] (ramp, step, J-turn, fishhook; tilt-table: tilt rate).",
    ),
    click.option(
        "--table",
        "table_file",
        type=click.Path(dir_okay=False),
        default=None,
        help="CSV steering table for --maneuver table.",
    ),
    click.option("--speed", type=float, default=80.0, show_default=True, help="Entry speed [km/h]."),
    click.option(
        "--bank",
        type=float,
        default=0.0,
        show_default=True,
        help="Road bank [deg], positive lowers the right edge.",
    ),
    click.option(
        "--grade", type=float, default=0.0, show_default=True, help="Road grade [deg], positive uphill."
    ),
    click.option("--curvature", type=float, default=0.0, show_default=True, help="Road curvature [1/m]."),
    click.option(
        "--road",
        "road_file",
        type=click.Path(exists=True, dir_okay=False),
        default=None,
        help="Road CSV (distance, bank/bank_deg, grade/grade_deg, curvature).",
    ),
    click.option("--duration", type=float, default=None, help="Simulated time [s]; default the maneuver's."),
    click.option("--dt", type=float, default=1e-3, show_default=True, help="Integration step [s]."),
]


def run_options(func):
    """Add the vehicle, maneuver and road options shared by the run commands."""
    for option in reversed(_RUN_OPTIONS):
        func = option(func)
    return func


def _run_inputs(
    vehicle_name,
    maneuver,
    amplitude,
    direction,
    start,
    rate,
    table_file,
    speed,
    bank,
    grade,
    curvature,
    road_file,
    duration,
    dt=None,
):
    """Vehicle, maneuver, speed [m/s] and road from the command-line options (degrees, km/h)."""
    vehicle = load_vehicle(vehicle_name)
    for name, value in (
        ("speed", speed),
        ("bank", bank),
        ("grade", grade),
        ("curvature", curvature),
        ("start", start),
    ):
        if not math.isfinite(value):
            raise SimulationError(f"--{name} must be finite, got {value}")
    if amplitude is not None and not (math.isfinite(amplitude) and 0 < amplitude <= 1080):
        raise ManeuverError(f"--amplitude must be in (0, 1080] deg of handwheel, got {amplitude}")
    v = speed / 3.6
    if maneuver == "tilt-table":
        road = Road.tilt_table(
            rate=(rate or 1.0) * DEG * (1 if direction == "right" else -1), max_bank=60 * DEG, start=start
        )
        man = M.Maneuver("tilt-table", duration=duration or 62.0, description="tilt table")
        return vehicle, man, 0.0, road
    road = _road(bank, grade, curvature, road_file)
    man = build(
        maneuver,
        vehicle,
        v,
        amplitude=None if amplitude is None else amplitude * DEG,
        direction=direction,
        start=start,
        rate=None if rate is None else rate * DEG,
        table=table_file,
    )
    return vehicle, man, v, road


@main.command("simulate")
@run_options
@click.option(
    "--model",
    "model_name",
    type=click.Choice(list(MODELS)),
    default="full",
    show_default=True,
    help="Vehicle model (docs/models.md).",
)
@click.option(
    "--scheme",
    type=click.Choice(["monolithic", "switching"]),
    default=None,
    help="Integration scheme; the separated models default to switching.",
)
@click.option("--tau", type=float, default=None, help="Switching interval [s]; default --dt.")
@click.option(
    "--method", type=click.Choice(["rk4", "rk3", "heun", "euler"]), default="rk4", show_default=True
)
@click.option("--adaptive", is_flag=True, help="Use the adaptive reference solver (LSODA) instead.")
@click.option("--record-every", type=int, default=1, show_default=True, help="Keep every n-th step.")
@click.option(
    "--rollover-angle",
    type=float,
    default=None,
    help="Roll angle counted as rollover [deg]; default atan(T/2h).",
)
@click.option(
    "--out", type=click.Path(dir_okay=False), default=None, help="Trajectory file (.csv or .parquet)."
)
@click.option(
    "--plot", type=click.Path(dir_okay=False), default=None, help="Response figure (.png, .pdf, .svg)."
)
@click.option("--sensors", is_flag=True, help="Add sensor columns meas_* (written at the sensors' rate).")
@click.option(
    "--sensor-config",
    type=click.Path(exists=True, dir_okay=False),
    default=None,
    help="TOML file overriding the sensor models (docs/estimation.md).",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the sensor noise.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as one JSON object.")
def simulate_cmd(
    model_name,
    scheme,
    tau,
    method,
    adaptive,
    record_every,
    rollover_angle,
    out,
    plot,
    sensors,
    sensor_config,
    seed,
    as_json,
    **run,
) -> None:
    """Simulate a vehicle model over a maneuver and summarise the rollover events."""
    try:
        vehicle, man, v, road = _run_inputs(**run)
        limit = None if rollover_angle is None else rollover_angle * DEG
        with err_console.status("simulating (the first run compiles the model, about 20 s)"):
            result = simulate(
                vehicle,
                man,
                v,
                road,
                duration=run["duration"],
                dt=run["dt"],
                method=method,
                record_every=record_every,
                adaptive=adaptive,
                rollover_roll=limit,
                model=model_name,
                scheme=scheme,
                tau=tau,
            )
        if out:
            table = result.table
            if sensors or sensor_config:
                if model_name != "full":
                    raise SimulationError("--sensors needs the full-car model's outputs (--model full)")
                from .sensors import load_sensor_config, with_measurements

                specs = load_sensor_config(sensor_config) if sensor_config else None
                table = with_measurements(table, specs, seed)
            write_table(table, out)
        elif sensors or sensor_config:
            raise SimulationError("--sensors writes sensor columns into --out FILE; give one")
        if plot:
            if model_name != "full":
                from .analysis.comparison import Comparison, comparison_figure

                comparison_figure(Comparison({model_name: result}, None, model_name), plot)
            else:
                from .plots import response_figure

                response_figure(result, plot)
    except USER_ERRORS as exc:
        _fail(exc)
    summary = result.summary()
    if result.events["two_wheel_lift"] is not None:
        t2 = result.events["two_wheel_lift"]
        row = result.table.iloc[(result.table["t"] - t2).abs().argmin()]
        summary["bank_deg_at_two_wheel_lift"] = math.degrees(row["bank"])
    if out:
        summary["out"] = str(Path(out))
    if plot:
        summary["plot"] = str(Path(plot))
    if as_json:
        click.echo(json.dumps(summary))
        return
    _print_summary(summary)


@main.command("compare-models")
@run_options
@click.option(
    "--models",
    default=",".join(MODELS),
    show_default=True,
    help="Comma-separated model names; the first is the reference.",
)
@click.option(
    "--plot", type=click.Path(dir_okay=False), default=None, help="Overlay figure (.png, .pdf, .svg)."
)
@click.option("--json", "as_json", is_flag=True, help="Print the error table as JSON.")
def compare_models_cmd(
    models,
    plot,
    as_json,
    **run,
) -> None:
    """Run several models on one maneuver, overlay them and tabulate their errors."""
    from .analysis.comparison import compare_models, comparison_figure

    names = [m.strip() for m in models.split(",") if m.strip()]
    unknown = [m for m in names if m not in MODELS]
    if unknown or len(names) < 2:
        raise click.ClickException(
            f"--models needs two or more of {', '.join(MODELS)}; got {models!r}"
            + (f" (unknown: {', '.join(unknown)})" if unknown else "")
        )
    try:
        vehicle, man, v, road = _run_inputs(**run)
        with err_console.status(f"running {len(names)} models (first runs compile them)"):
            comp = compare_models(vehicle, man, v, road, models=names, duration=run["duration"], dt=run["dt"])
        if plot:
            comparison_figure(comp, plot)
    except USER_ERRORS as exc:
        _fail(exc)
    if as_json:
        click.echo(comp.errors.to_json(orient="records"))
        return
    console = Console()
    title = f"{vehicle.name}: {man.description} at {run['speed']:.0f} km/h"
    title += f"\nRMS / peak error against {comp.reference}"
    table = Table(title=title)
    headers = (
        "model",
        "roll [deg]",
        "roll rate [deg/s]",
        "ay [m/s^2]",
        "yaw rate [deg/s]",
        "rollover",
        "agrees",
    )
    for col in headers:
        table.add_column(escape(col), justify="left" if col == "model" else "right", no_wrap=True)
    for _, row in comp.errors.iterrows():
        cells = [row["model"]]
        for sig in ("roll", "roll_rate", "ay", "yaw_rate"):
            rms = next(v for k, v in row.items() if k.startswith(f"rms_{sig} ["))
            peak = next(v for k, v in row.items() if k.startswith(f"peak_{sig} ["))
            cells.append(f"{rms:.3f} / {peak:.3f}")
        cells += ["yes" if row["rollover"] else "no", "yes" if row["verdict_agrees"] else "NO"]
        table.add_row(*cells)
    console.print(table)
    if plot:
        console.print(f"wrote {plot}")


# -- estimation ------------------------------------------------------------------------------

_MAP_OPTION = click.option(
    "--map",
    "mapping",
    multiple=True,
    metavar="COLUMN=NAME",
    help="Read our column COLUMN from the log's column NAME (repeatable).",
)
_UNIT_OPTION = click.option(
    "--unit",
    "units",
    multiple=True,
    metavar="COLUMN=UNIT",
    help="The log gives COLUMN in UNIT (deg, deg/s, g, km/h, mm ...; repeatable).",
)
_LOG_OPTIONS = [
    click.argument("log", type=click.Path(dir_okay=False)),
    click.option(
        "--vehicle",
        "vehicle_name",
        default=DEFAULT_VEHICLE,
        show_default=True,
        help="Preset name or vehicle TOML file.",
    ),
    _MAP_OPTION,
    _UNIT_OPTION,
    click.option("--bank", type=float, default=None, help="Known road bank [deg] (default: 0, unknown)."),
]


def log_options(func):
    """Add the log, vehicle, mapping and unit options of the estimation commands."""
    for option in reversed(_LOG_OPTIONS):
        func = option(func)
    return func


def _read_log(log, mapping, units):
    from .logs import parse_pairs, read_log

    return read_log(log, parse_pairs(mapping, "--map"), parse_pairs(units, "--unit"))


@main.command("estimate")
@log_options
@click.option(
    "--observer",
    type=click.Choice(["kinematic", "dynamic", "integrator", "ekf", "iekf", "ukf", "ekf-full", "thesis"]),
    default="ekf",
    show_default=True,
)
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="Estimates (.csv or .parquet).")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def estimate_cmd(log, vehicle_name, mapping, units, bank, observer, out, as_json) -> None:
    """Estimate roll angle and roll rate from a sensor LOG (read and written in chunks)."""
    from .estimation.runner import EstimationError, estimate_stream
    from .io import TableWriter
    from .logs import iter_log, parse_pairs

    rows, truth_rows, sq_err, peak_err = 0, 0, 0.0, 0.0
    try:
        vehicle = load_vehicle(vehicle_name)
        chunks = iter_log(log, mapping=parse_pairs(mapping, "--map"), units=parse_pairs(units, "--unit"))
        truth: list = []

        def keep_truth(stream):
            for chunk in stream:
                truth.append(chunk["roll"].to_numpy() if "roll" in chunk.columns else None)
                yield chunk

        known_bank = None if bank is None else bank * DEG
        with TableWriter(out) as writer, err_console.status("estimating") as status:
            for est in estimate_stream(keep_truth(chunks), observer, vehicle, bank=known_bank):
                writer.write(est)
                rows += len(est)
                ref = truth.pop(0)
                if ref is not None:
                    err = est["roll"].to_numpy() - ref
                    good = np.isfinite(err)
                    sq_err += float(np.sum(err[good] ** 2))
                    peak_err = max(peak_err, float(np.max(np.abs(err[good]), initial=0.0)))
                    truth_rows += int(good.sum())
                status.update(f"estimating with {observer}: {rows} samples (the first run compiles it)")
    except (*USER_ERRORS, EstimationError) as exc:
        _fail(exc)
    summary = {"observer": observer, "samples": rows, "out": out}
    if truth_rows:
        summary["rms_roll_error_deg"] = math.degrees(math.sqrt(sq_err / truth_rows))
        summary["peak_roll_error_deg"] = math.degrees(peak_err)
    if as_json:
        click.echo(json.dumps(summary))
        return
    console = Console()
    console.print(f"{observer}: {rows} samples -> {out}")
    if "rms_roll_error_deg" in summary:
        console.print(
            f"roll error against the log's truth column: RMS {summary['rms_roll_error_deg']:.3f} deg, "
            f"peak {summary['peak_roll_error_deg']:.3f} deg"
        )


@main.command("estimate-cg")
@log_options
@click.option(
    "--formulation",
    type=click.Choice(["1", "2"]),
    default="2",
    show_default=True,
    help="Rajamani formulation 1 (steady state) or 2 (with transients).",
)
@click.option("--forgetting", default="variable", show_default=True, help="0.995, 0.9 ... or 'variable'.")
@click.option(
    "--min-ay",
    type=float,
    default=0.5,
    show_default=True,
    help="Update only while |a_y| exceeds this [m/s^2].",
)
@click.option("--prior", type=float, default=0.5, show_default=True, help="Initial CG height [m].")
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="Estimates (.csv or .parquet).")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def estimate_cg_cmd(
    log, vehicle_name, mapping, units, bank, formulation, forgetting, min_ay, prior, out, as_json
) -> None:
    """Estimate the CG height online from a sensor LOG (Rajamani section V)."""
    from .estimation.cg_height import RlsSettings
    from .estimation.runner import EstimationError, estimate_cg_height

    try:
        lam = forgetting if forgetting == "variable" else float(forgetting)
        settings = RlsSettings(
            formulation=int(formulation), forgetting=lam, min_lateral_acceleration=min_ay, prior=prior
        )
        vehicle = load_vehicle(vehicle_name)
        data = _read_log(log, mapping, units)
        with err_console.status("estimating the CG height (the first run compiles the observers)"):
            est = estimate_cg_height(data, vehicle, settings, bank=None if bank is None else bank * DEG)
        write_table(est[["t", "cg_height"]], out)
    except (*USER_ERRORS, EstimationError) as exc:
        _fail(exc)
    final = float(est["cg_height"].iloc[-1])
    summary = {
        "final_cg_height": final,
        "updates": int(est["updating"].sum()),
        "vehicle_cg_height": vehicle.body.cg_height,
        "out": out,
    }
    if as_json:
        click.echo(json.dumps(summary))
        return
    Console().print(
        f"CG height {final:.3f} m after {summary['updates']} updates (vehicle file: "
        f"{vehicle.body.cg_height:.3f} m) -> {out}"
    )


def _fmt_time(t: float | None) -> str:
    return "-" if t is None else f"{t:.3f} s"


def _print_summary(s: dict) -> None:
    console = Console()
    table = Table(title=f"{s['vehicle']}: {s['description']} at {s['speed_kmh']:.0f} km/h", show_header=False)
    table.add_row("peak roll", f"{s['peak_roll_deg']:.2f} deg")
    table.add_row("peak |LTR|", f"{s['peak_abs_ltr']:.3f}")
    table.add_row("peak lateral acceleration", f"{s['peak_ay']:.2f} m/s^2 ({s['peak_ay_g']:.2f} g)")
    table.add_row("first wheel lift", _fmt_time(s["first_wheel_lift"]))
    table.add_row("two-wheel lift", _fmt_time(s["two_wheel_lift"]))
    table.add_row(f"rollover (|roll| > {s['rollover_threshold_deg']:.1f} deg)", _fmt_time(s["rollover"]))
    if s.get("countersteer") is not None:
        table.add_row("countersteer (fishhook)", _fmt_time(s["countersteer"]))
    if "bank_deg_at_two_wheel_lift" in s:
        table.add_row("road bank at two-wheel lift", f"{s['bank_deg_at_two_wheel_lift']:.2f} deg")
    if s.get("stopped"):
        table.add_row("run stopped", f"{s['stopped']} at {s['duration']:.3f} s")
    for key in ("out", "plot"):
        if key in s:
            table.add_row("wrote", s[key])
    console.print(table)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())


# -- the main job ----------------------------------------------------------------------------


def _monitor_settings(settings_file: str | None, bank_mode: str, horizon: float, model: str):
    import tomllib

    from .monitor import MonitorSettings

    data: dict = {}
    if settings_file:
        with open(settings_file, "rb") as fh:
            data = tomllib.load(fh)
        data = data.get("monitor", data)
    data.setdefault("horizon", horizon)
    data.setdefault("model", model)
    if bank_mode not in ("estimate", "none"):
        try:
            data["bank"] = float(bank_mode) * DEG
        except ValueError:
            raise click.BadParameter("--bank-mode takes estimate, none or a known bank in deg") from None
    else:
        data["bank"] = bank_mode
    return MonitorSettings.from_dict(data)


@main.command("run")
@click.argument("log", required=False, type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--vehicle",
    "vehicle_name",
    default=None,
    help="Preset name or vehicle TOML file [default: tall_suv for the sample log, else thesis].",
)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="out/run", show_default=True)
@click.option("--horizon", type=float, default=2.0, show_default=True, help="Prediction horizon [s].")
@click.option(
    "--model",
    type=click.Choice(["full", "yaw-roll"]),
    default="full",
    show_default=True,
    help="Predictor model: full car (ours) or the thesis's integrated yaw-roll model.",
)
@click.option(
    "--bank-mode",
    default="estimate",
    show_default=True,
    help="Road bank: 'estimate' (online), 'none' (flat) or a known bank [deg].",
)
@click.option(
    "--settings", "settings_file", type=click.Path(exists=True, dir_okay=False), help="Monitor settings TOML."
)
@_MAP_OPTION
@_UNIT_OPTION
@click.option("--no-plot", is_flag=True, help="Skip the figure.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def run_cmd(
    log, vehicle_name, out_dir, horizon, model, bank_mode, settings_file, mapping, units, no_plot, as_json
):
    """Run the rollover monitor over a sensor LOG (default: the bundled fishhook sample).

    Writes OUT/monitor.csv (one row a sample, SI units: roll in rad, ttr in s, inf when
    nothing is predicted within the horizon), OUT/summary.json and OUT/monitor.png.
    """
    from .logs import LogError, iter_log, parse_pairs
    from .mainjob import SAMPLE_VEHICLE, figure, run_log, sample_log_path
    from .monitor import MonitorError

    path = log or str(sample_log_path())
    name = vehicle_name or (SAMPLE_VEHICLE if log is None else DEFAULT_VEHICLE)
    try:
        vehicle = load_vehicle(name)
        settings = _monitor_settings(settings_file, bank_mode, horizon, model)
        chunks = iter_log(
            path, chunk_rows=5000, mapping=parse_pairs(mapping, "--map"), units=parse_pairs(units, "--unit")
        )
        with err_console.status("monitoring (the first run compiles the kernels)") as status:
            summary, series = run_log(
                chunks,
                vehicle,
                out_dir,
                settings,
                progress=lambda n: status.update(f"monitoring: {n} samples"),
            )
        if not no_plot:
            figure(series, summary, Path(out_dir) / "monitor.png")
    except (*USER_ERRORS, LogError, MonitorError) as exc:
        _fail(exc)
    if as_json:
        click.echo(json.dumps(summary))
        return
    console = Console()
    console.print(
        f"[bold]rollover monitor[/bold] on {escape(path)} ({vehicle.name}, {summary['samples']} samples)"
    )
    table = Table(show_header=True)
    table.add_column("event")
    table.add_column("time", justify="right")
    table.add_row("first caution", _fmt_time(summary["first_caution"]))
    table.add_row("first warning", _fmt_time(summary["first_warning"]))
    table.add_row("predicted two-wheel lift", _fmt_time(summary["predicted_two_wheel_lift"]))
    if "two_wheel_lift" in summary:
        table.add_row("actual two-wheel lift (log truth)", _fmt_time(summary["two_wheel_lift"]))
        table.add_row("actual rollover (log truth)", _fmt_time(summary.get("rollover")))
        table.add_row("lead time before two-wheel lift", _fmt_time(summary["lead_time"]))
    console.print(table)
    if summary["sensors_never_healthy"]:
        console.print(f"not in the log (or never healthy): {', '.join(summary['sensors_never_healthy'])}")
    if summary["samples_with_unhealthy_sensor"]:
        console.print(
            f"[yellow]{summary['samples_with_unhealthy_sensor']} samples had an unhealthy sensor[/yellow]"
        )
    console.print(
        f"wrote {escape(str(Path(out_dir) / 'monitor.csv'))}, summary.json"
        + ("" if no_plot else ", monitor.png")
    )


@main.command("evaluate")
@click.option("--battery", "battery_file", type=click.Path(exists=True, dir_okay=False), help="Battery TOML.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="out/evaluate", show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def evaluate_cmd(battery_file, out_dir, as_json) -> None:
    """Run a scenario battery and report detection, false alarms, lead time, prediction error.

    Writes OUT/runs.csv (one row a run), OUT/evaluation.json and OUT/evaluation.png.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from .evaluate import Battery, BatteryError, battery_figure, run_battery
    from .monitor import MonitorError

    try:
        battery = Battery.from_toml(battery_file) if battery_file else Battery()
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
        with Progress(*columns, console=err_console, transient=True) as progress:
            task = progress.add_task("finding critical speeds", total=battery.size)

            def report(message, done, total):
                progress.update(task, description=message, completed=done, total=total)

            table, summary = run_battery(battery, report)
        table.to_csv(out / "runs.csv", index=False)
        (out / "evaluation.json").write_text(json.dumps(summary, indent=2) + "\n")
        battery_figure(table, out / "evaluation.png")
    except (*USER_ERRORS, BatteryError, MonitorError) as exc:
        _fail(exc)
    if as_json:
        click.echo(json.dumps(summary))
        return
    console = Console()
    t = Table(title=f"battery: {summary['runs']} runs ({summary['rollover_runs']} with rollover)")
    t.add_column("figure")
    t.add_column("value", justify="right")
    for key, value in summary.items():
        if key == "threshold_sweep":
            continue
        if isinstance(value, list):
            value = ", ".join(value) or "none"
        t.add_row(key, "-" if value is None else (f"{value:.3f}" if isinstance(value, float) else str(value)))
    console.print(t)
    console.print(f"wrote {escape(str(out))}/runs.csv, evaluation.json, evaluation.png")


# -- observability, sensors, stability ------------------------------------------------------


@main.command("observability")
@click.option(
    "--vehicle", "vehicle_name", default=DEFAULT_VEHICLE, show_default=True, help="Preset or TOML file."
)
@click.option(
    "--model",
    type=click.Choice(["yaw", "full"]),
    default="yaw",
    show_default=True,
    help="The yaw model of thesis 4.1 or the 21-state full car.",
)
@click.option(
    "--outputs",
    default="ay",
    show_default=True,
    help="Comma-separated outputs: ay, vx (yaw model); also yaw_rate, roll_rate, susp_fl ... (full car); "
    "'states' with --trajectory for thesis Table 3.1.",
)
@click.option("--speed", type=float, default=90.0, show_default=True, help="Speed [km/h].")
@click.option(
    "--handwheel", type=float, default=20.0, show_default=True, help="Handwheel of the steady turn [deg]."
)
@click.option("--horizon", type=float, default=2.0, show_default=True, help="Gramian horizon [s].")
@click.option("--trajectory", default=None, help="Empirical gramian of the full car along this maneuver.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def observability_cmd(vehicle_name, model, outputs, speed, handwheel, horizon, trajectory, as_json) -> None:
    """Observability gramian and its modes, linear about a steady turn or empirical along a maneuver."""
    from .analysis.observability import normalised
    from .analysis.vehicle_observability import full_car_modes, trajectory_gramian, yaw_model_modes
    from .models import full_car as FC

    names = [o.strip() for o in outputs.split(",") if o.strip()]
    try:
        vehicle = load_vehicle(vehicle_name)
        if trajectory:
            man = build(trajectory, vehicle, speed / 3.6)
            channels = None if names == ["states"] else names
            tg = trajectory_gramian(vehicle, man, speed / 3.6, channels)
            w = normalised(tg.total)
            cols = [FC.YAW, FC.YAW_RATE, FC.PITCH, FC.PITCH_RATE, FC.ROLL, FC.ROLL_RATE]
            if as_json:
                click.echo(
                    json.dumps(
                        {
                            "states": list(tg.names),
                            "columns": [tg.names[c] for c in cols],
                            "table": w[:, cols].tolist(),
                        }
                    )
                )
                return
            t = Table(
                title=f"normalised empirical observability gramian along {trajectory} (thesis Table 3.1)"
            )
            t.add_column("state")
            for c in cols:
                t.add_column(tg.names[c], justify="right")
            for i, name in enumerate(tg.names):
                t.add_row(name, *[f"{w[i, c]:.3f}" for c in cols])
            Console().print(t)
            return
        fn = yaw_model_modes if model == "yaw" else full_car_modes
        m = fn(vehicle, names, speed=speed / 3.6, handwheel=handwheel * DEG, horizon=horizon)
    except USER_ERRORS as exc:
        _fail(exc)
    if as_json:
        click.echo(
            json.dumps(
                {
                    "states": list(m.names),
                    "eigenvalues": m.values.tolist(),
                    "eigenvectors": m.vectors.tolist(),
                    "observable_modes": m.observable(),
                }
            )
        )
        return
    t = Table(
        title=f"{model} model, outputs {', '.join(names)}: "
        f"{m.observable()} of {len(m.values)} modes above 1e-9 of the largest"
    )
    t.add_column("state")
    for j in range(len(m.values)):
        t.add_column(f"{m.values[j]:.2e}", justify="right")
    for i, name in enumerate(m.names):
        t.add_row(name, *[f"{m.vectors[i, j]:.3f}" for j in range(len(m.values))])
    Console().print(t)
    Console().print(
        "columns: the gramian's eigenvalues (output energy of a unit initial state along the mode)"
    )


@main.group("sensors")
def sensors_group() -> None:
    """Sensor selection (thesis 6.2)."""


@sensors_group.command("rank")
@click.option(
    "--vehicle", "vehicle_name", default=DEFAULT_VEHICLE, show_default=True, help="Preset or TOML file."
)
@click.option(
    "--check", is_flag=True, help="Also run the EKF with each set and report the roll error it reaches."
)
@click.option("--json", "as_json", is_flag=True, help="Print the ranking as JSON.")
def sensors_rank_cmd(vehicle_name, check, as_json) -> None:
    """Rank candidate sensor sets by the roll and LTR information of their outputs, with cost."""
    from .analysis.vehicle_observability import achieved_roll_error, rank_sensor_sets, ranking_maneuvers

    try:
        vehicle = load_vehicle(vehicle_name)
        maneuvers = ranking_maneuvers(vehicle)
        with err_console.status("ranking sensor sets"):
            ranking = rank_sensor_sets(vehicle, maneuvers)
            if check:
                for row in ranking:
                    row["achieved_roll_rms_deg"] = achieved_roll_error(vehicle, maneuvers, row["channels"])
    except USER_ERRORS as exc:
        _fail(exc)
    if as_json:
        click.echo(json.dumps(ranking))
        return
    t = Table(title=f"sensor sets for {vehicle.name}, best roll bound first")
    for col in (
        "set",
        "cost",
        "roll bound [deg]",
        "LTR bound",
        *(["achieved roll RMS [deg]"] if check else []),
    ):
        t.add_column(col)
    for r in ranking:
        extra = [f"{r['achieved_roll_rms_deg']:.3f}"] if check else []
        t.add_row(
            r["name"], f"{r['cost']:.1f}", f"{r['roll_bound_deg']:.4f}", f"{r['ltr_bound']:.3f}", *extra
        )
    Console().print(t)


@main.command("lyapunov")
@click.option(
    "--vehicle",
    "vehicle_name",
    default="table-i",
    show_default=True,
    help="'table-i' (Rajamani Table I as printed), a preset or a TOML file.",
)
@click.option("--strip", type=float, default=None, help="Check this roll strip [deg] only.")
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="Fig. 9 as a PNG.")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def lyapunov_cmd(vehicle_name, strip, plot, as_json) -> None:
    """Rajamani's Lyapunov check (19)-(24), corrected: a certificate and its roll range."""
    from .analysis.lyapunov import RollCoefficients, certified_range, lyapunov_figure, search
    from .models.roll_plane import RollPlaneParams

    try:
        if vehicle_name == "table-i":
            rp, label = RollPlaneParams.table_i(), "Rajamani Table I as printed"
        else:
            vehicle = load_vehicle(vehicle_name)
            rp, label = RollPlaneParams.from_vehicle(vehicle), vehicle.name
        coef = RollCoefficients.from_roll_plane(rp)
        cert = search(coef, strip * DEG) if strip else certified_range(coef)
        if plot:
            lyapunov_figure(coef, cert, plot, title=f"{label}: both sides of (24)")
    except USER_ERRORS as exc:
        _fail(exc)
    result = {"model": label, "a": coef.a, "b": coef.b, "certificate": None}
    if cert is not None:
        result["certificate"] = {
            "p1": cert.p1,
            "p2": cert.p2,
            "p3": cert.p3,
            "strip_deg": math.degrees(cert.strip),
            "region_deg": math.degrees(cert.region),
        }
    if as_json:
        click.echo(json.dumps(result))
        return
    console = Console()
    console.print(
        f"{escape(label)}: phi'' = -a sin(phi) - b phi' cos(phi), "
        f"a = {coef.a:.4g} 1/s^2, b = {coef.b:.4g} 1/s"
    )
    if cert is None:
        console.print(
            "[red]no certificate[/red]: "
            + ("a <= 0, the roll dynamics are unstable" if coef.a <= 0 else "none on this strip")
        )
    else:
        console.print(
            f"V = {cert.p1:.4g} phi^2 + phi'^2 + 2 x {cert.p3:.4g} phi phi': "
            f"V' < 0 for |phi| <= {math.degrees(cert.strip):.1f} deg; "
            f"certified region of attraction reaches {math.degrees(cert.region):.1f} deg at zero roll rate"
        )
