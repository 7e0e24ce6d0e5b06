"""``rollover test PROCEDURE`` and ``rollover report``: the standard procedures and the vehicle report."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..standards import PROCEDURES
from ._common import echo_json, err_console, fail, plain, print_pairs, user_errors
from ._inputs import vehicle_option


def _write(out: Path, name: str, result) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{name}.json").write_text(json.dumps(plain(result.as_dict()), allow_nan=False), encoding="utf-8")
    from ..standards.common import png_bytes

    (out / f"{name}.png").write_bytes(png_bytes(result.figure()))


@click.command("test")
@click.argument("procedure", type=click.Choice(list(PROCEDURES)))
@vehicle_option()
@click.option(
    "--out", type=click.Path(file_okay=False), required=True, help="Directory for PROCEDURE.json and .png."
)
@click.option(
    "--speed",
    type=click.FloatRange(min=1.0, max=250.0),
    default=None,
    help="iso3888-2: entry speed [km/h] (default 60); with --search, ignored.",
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
@click.option("--json", "as_json", is_flag=True, help="Print the result as one JSON object.")
def test_cmd(procedure, vehicle_name, out, speed, search, repeats, as_json) -> None:
    """Run a standard test procedure on a vehicle (docs/procedures.md).

    ncap-fishhook: NHTSA's fishhook ladder and tip-up; fmvss126: sine with dwell against the
    ESC limits; iso3888-2: the obstacle-avoidance lane change with the path-following driver;
    iso4138: steady-state circular driving (understeer and roll gradients).
    """
    from ..standards import run_procedure
    from ..vehicle import load_vehicle

    options: dict = {}
    if procedure in ("ncap-fishhook", "fmvss126"):
        options["repeats"] = repeats
    if procedure == "iso3888-2":
        options["speed_kmh"] = None if search else (60.0 if speed is None else speed)
    elif speed is not None or search:
        raise click.UsageError("--speed and --search apply to iso3888-2 only")
    try:
        vehicle = load_vehicle(vehicle_name)
        with err_console.status(f"{procedure} on {vehicle.name}"):
            result = run_procedure(procedure, vehicle, **options)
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
@click.option("--json", "as_json", is_flag=True, help="Print the report's figures as one JSON object.")
def report_cmd(vehicle_name, out, quick, as_json) -> None:
    """Run the four procedures and write one self-contained HTML page (figures embedded)."""
    from ..standards.report import run_all, tilt_table_angle, write_report
    from ..vehicle import load_vehicle

    try:
        vehicle = load_vehicle(vehicle_name)
        with err_console.status(f"report on {vehicle.name}"):
            results = run_all(vehicle, quick=quick)
            tilt = tilt_table_angle(vehicle)
        page = write_report(vehicle, results, out, tilt)
        doc = {
            "vehicle": vehicle.name,
            "ssf": vehicle.static_stability_factor,
            "tilt_table_angle_deg": tilt,
            "report": str(page),
            "procedures": {n.replace("-", "_"): r.as_dict() for n, r in results.items()},
        }
        (Path(out) / "report.json").write_text(json.dumps(plain(doc), allow_nan=False), encoding="utf-8")
    except user_errors() as exc:
        fail(exc)
    if as_json:
        echo_json(doc)
        return
    print_pairs(
        [("vehicle", vehicle.name), *((n, r.verdict()) for n, r in results.items()), ("page", str(page))]
    )
