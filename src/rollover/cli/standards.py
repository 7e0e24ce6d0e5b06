"""``rollover test PROCEDURE`` and ``rollover report``: the standard procedures and the vehicle report."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import click

from .. import names as builtin
from ._common import RegistryChoice, check_outputs, echo_json, err_console, fail, print_pairs, user_errors
from ._inputs import in_range, vehicle_option


def _engine_options(command):
    """``--workers`` and ``--scheduler``, as ``rollover evaluate`` has them."""
    command = click.option(
        "--scheduler",
        default=None,
        metavar="ADDRESS|local",
        help="Run on a Dask cluster: a scheduler's address (tcp://host:8786) or 'local' for a "
        "LocalCluster of --workers processes (needs dask[distributed]).",
    )(command)
    return click.option(
        "--workers",
        type=click.IntRange(1, 256),
        default=None,
        help="Processes running the procedure's runs (default: every core). Results do not depend on it.",
    )(command)


@contextmanager
def _runner(workers, scheduler):
    """A task runner on the engine with a progress bar (finished/total, time left) on stderr."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from ..standards.tasks import engine_runner

    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=err_console, transient=True) as bar:
        job = bar.add_task("runs", total=None)

        def report(done: int, total: int, eta: float) -> None:
            bar.update(job, completed=done, total=total)

        def describe(text: str) -> None:
            bar.update(job, description=text, completed=0, total=None)

        yield engine_runner(workers, scheduler, report), describe


def _write(out: Path, name: str, result) -> None:
    from ..io.tables import json_text

    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json_text(result.as_dict()), encoding="utf-8")
    from ..plotting.standards import png_bytes, procedure_figure

    (out / f"{name}.png").write_bytes(png_bytes(procedure_figure(result)))


@click.command("test")
@click.argument("procedure", type=RegistryChoice("rollover.standards:PROCEDURES", builtin.PROCEDURES))
@vehicle_option()
@click.option(
    "--out", type=click.Path(file_okay=False), required=True, help="Directory for PROCEDURE.json and .png."
)
@click.option(
    "--speed",
    type=float,
    default=None,
    callback=in_range(1.0, 250.0, "km/h"),
    help="iso3888-2: entry speed [km/h], in [1, 250] (default 60); with --search, ignored.",
)
@click.option(
    "--search", is_flag=True, help="iso3888-2: the highest clearing speed by bisection (40-120 km/h)."
)
@click.option(
    "--repeats",
    type=click.IntRange(min=1, max=10),
    default=3,
    show_default=True,
    help="Slowly-increasing-steer runs each side (ncap-fishhook, fmvss126).",
)
@click.option(
    "--controller",
    type=RegistryChoice("rollover.control.controllers:CONTROLLERS", builtin.CONTROLLERS),
    default="none",
    show_default=True,
    help="fmvss126: the stability controller every sine-with-dwell run is driven with in closed "
    "loop (docs/control.md); with esc or esc+rsc the verdict is a pass or a fail, with none (the "
    "bare vehicle, open loop) not applicable.",
)
@_engine_options
@click.option("--json", "as_json", is_flag=True, help="Print the result as one JSON object.")
def test_cmd(
    procedure, vehicle_name, out, speed, search, repeats, controller, workers, scheduler, as_json
) -> None:
    """Run a standard test procedure on a vehicle (docs/procedures.md).

    ncap-fishhook: NHTSA's fishhook ladder and tip-up; fmvss126: sine with dwell against the
    ESC limits (--controller esc: with the ESC in closed loop); iso3888-2: the obstacle-avoidance
    lane change with the path-following driver; iso4138: steady-state circular driving
    (understeer and roll gradients).
    """
    from ..standards import run_procedure
    from ..vehicle.record import load_vehicle

    check_outputs(out_dir=out)

    options: dict = {}
    if procedure in ("ncap-fishhook", "fmvss126"):
        options["repeats"] = repeats
    if procedure == "iso3888-2":
        options["speed_kmh"] = None if search else (60.0 if speed is None else speed)
    elif speed is not None or search:
        raise click.UsageError("--speed and --search apply to iso3888-2 only")
    if procedure == "fmvss126":
        options["controller"] = controller
    elif controller != "none":
        raise click.UsageError("--controller applies to fmvss126 only")
    try:
        vehicle = load_vehicle(vehicle_name)
        with _runner(workers, scheduler) as (runner, describe):
            describe(
                f"{procedure} on {vehicle.name}" + (f" with {controller}" if controller != "none" else "")
            )
            result = run_procedure(procedure, vehicle, runner=runner, **options)
        _write(Path(out), procedure, result)
    except user_errors() as exc:
        fail(exc)
    if as_json:
        echo_json(result.as_dict())
        return
    print_pairs(
        [("vehicle", vehicle.name), ("verdict", result.verdict()), ("written", str(Path(out)))], procedure
    )


@click.command("report")
@vehicle_option()
@click.option("--out", type=click.Path(file_okay=False), required=True, help="Directory for report.html.")
@click.option("--quick", is_flag=True, help="Fewer runs (one reference run a side, six ISO 4138 speeds).")
@_engine_options
@click.option("--json", "as_json", is_flag=True, help="Print the report's figures as one JSON object.")
def report_cmd(vehicle_name, out, quick, workers, scheduler, as_json) -> None:
    """Run the four procedures and write one self-contained HTML page (figures embedded)."""
    from ..io.tables import json_text
    from ..plotting.report import write_report
    from ..standards.report import run_all, tilt_table_angle
    from ..vehicle.record import load_vehicle

    check_outputs(out_dir=out)

    try:
        vehicle = load_vehicle(vehicle_name)
        with _runner(workers, scheduler) as (runner, describe):
            describe(f"report on {vehicle.name}")
            results = run_all(vehicle, runner=runner, quick=quick)
            tilt = tilt_table_angle(vehicle)
        from ..standards.report import provenance, vehicle_source

        about = provenance()
        page = write_report(vehicle, results, out, tilt, source=vehicle_name, quick=quick, about=about)
        doc = {
            "vehicle": vehicle.name,
            "vehicle_source": vehicle_source(vehicle_name, vehicle),
            **about,
            "quick": bool(quick),
            "ssf": vehicle.static_stability_factor,
            "tilt_table_angle_deg": tilt,
            "report": str(page),
            "procedures": {n.replace("-", "_"): r.as_dict() for n, r in results.items()},
        }
        (Path(out) / "report.json").write_text(json_text(doc), encoding="utf-8")
    except user_errors() as exc:
        fail(exc)
    if as_json:
        echo_json(doc)
        return
    print_pairs(
        [("vehicle", vehicle.name), *((n, r.verdict()) for n, r in results.items()), ("page", str(page))]
    )
