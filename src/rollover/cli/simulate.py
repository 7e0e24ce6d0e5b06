"""``rollover simulate`` and ``rollover compare-models``."""

from __future__ import annotations

import math
from pathlib import Path

import click

from .. import names as builtin
from ._common import (
    RegistryChoice,
    check_outputs,
    echo_json,
    err_console,
    fail,
    fmt_time,
    json_key,
    print_pairs,
    print_table,
    unit_of,
    user_errors,
)
from ._inputs import in_range, run_inputs, run_options, table_path


@click.command("simulate")
@run_options
@click.option(
    "--model",
    "model_name",
    type=RegistryChoice("rollover.sim.model_specs:MODELS", builtin.MODELS),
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
@click.option(
    "--tau",
    type=float,
    default=None,
    callback=in_range(0.0, 1.0, "s", low_open=True),
    help="Switching interval [s]; default --dt.",
)
@click.option(
    "--method",
    type=click.Choice(["etdrk4", "rk4", "rk3", "heun", "euler"]),
    default=None,
    help="Fixed-step method; default etdrk4 (exponential RK4) for a monolithic full car, else rk4.",
)
@click.option("--adaptive", is_flag=True, help="Use the adaptive reference solver (LSODA) instead.")
@click.option(
    "--record-every", type=click.IntRange(min=1), default=1, show_default=True, help="Keep every n-th step."
)
@click.option(
    "--rollover-angle",
    type=float,
    default=None,
    callback=in_range(0.0, 90.0, "deg", low_open=True),
    help="Roll angle counted as rollover [deg], in (0, 90]; default atan(T/2h).",
)
@click.option(
    "--out",
    type=click.Path(dir_okay=False),
    default=None,
    callback=table_path,
    help="Trajectory file (.csv or .parquet).",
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
@click.option(
    "--controller",
    type=RegistryChoice("rollover.control.controllers:CONTROLLERS", builtin.CONTROLLERS),
    default="none",
    show_default=True,
    help="Stability controller in closed loop (docs/control.md): rsc (roll stability control on the "
    "monitor's prediction), reactive (an LTR threshold), esc (electronic stability control on the yaw "
    "rate and side slip) or esc+rsc (both, roll before yaw). Runs the actuators and sensors, and the "
    "monitor for a controller that reads it (not esc).",
)
@click.option(
    "--monitor-vehicle",
    default=None,
    help="Vehicle (preset or TOML) the monitor and controller believe in; default the simulated one.",
)
@click.option(
    "--hold-speed",
    is_flag=True,
    help="The driver holds the entry speed with the throttle (through the powertrain with a controller).",
)
@click.option(
    "--path-driver",
    is_flag=True,
    help="With --maneuver double-lane-change: the ISO 3888-2 procedure's path-following driver "
    "steers the course and holds the speed instead of the open-loop steering program; with a "
    "--controller, path_deviation_m is then measured from the intended path.",
)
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
    controller,
    monitor_vehicle,
    hold_speed,
    path_driver,
    as_json,
    **run,
) -> None:
    """Simulate a vehicle model over a maneuver and summarise the rollover events.

    --amplitude 0 drives straight ahead and --speed 0 starts at rest.
    """
    check_outputs(out=out, plot=plot)
    _check_simulate_options(
        model_name,
        scheme,
        adaptive,
        out,
        sensors,
        sensor_config,
        controller,
        monitor_vehicle,
        path_driver,
        run,
    )
    closed = None
    drivers = None
    try:
        vehicle, man, v, road = run_inputs(**run)
        if path_driver:
            drivers = _course_drivers(vehicle, v)
            man = drivers()[1]
            if run["duration"] is None:
                run = {**run, "duration": man.duration}
        if hold_speed:
            from dataclasses import replace

            man = replace(man, speed_hold=True)
        _warn_memory(model_name, run["duration"] or man.duration, run["dt"], record_every, method, scheme)
        if controller != "none":
            closed = _closed_loop(
                vehicle, man, v, road, run, controller, monitor_vehicle, seed, record_every, drivers
            )
            result = closed[0].result
        else:
            result = _open_loop(
                vehicle, man, v, road, run, model_name, scheme, tau, method, adaptive, record_every,
                rollover_angle, drivers,
            )  # fmt: skip
        _write_outputs(result, model_name, out, plot, sensors, sensor_config, seed)
    except user_errors() as exc:
        fail(exc)
    summary = closed[0].summary(closed[1]) if closed else result.summary()
    # the road's friction factor: its value, or the lowest along a road file that varies it
    summary["friction"] = road.uniform_friction if road.uniform_friction is not None else min(road.friction)
    if out:
        summary["out"] = str(Path(out))
    if plot:
        summary["plot"] = str(Path(plot))
    if as_json:
        echo_json(summary)
        return
    print_summary(summary)


def _check_simulate_options(
    model_name, scheme, adaptive, out, sensors, sensor_config, controller, monitor_vehicle, path_driver, run
) -> None:
    """Refuse (a usage error, exit 2) the option combinations simulate cannot run."""
    if (sensors or sensor_config) and not out:
        raise click.UsageError("--sensors writes sensor columns into --out FILE; give one")
    if (sensors or sensor_config) and model_name != "full":
        raise click.UsageError("--sensors needs the full-car model's outputs (--model full)")
    if controller != "none" and (model_name != "full" or adaptive or scheme == "switching"):
        raise click.UsageError("--controller runs the full-car model with the fixed-step monolithic scheme")
    if monitor_vehicle is not None and controller == "none":
        raise click.UsageError("--monitor-vehicle needs a --controller")
    if path_driver and run["maneuver"] != "double-lane-change":
        raise click.UsageError(
            "--path-driver drives the ISO 3888-2 course: give --maneuver double-lane-change"
        )
    if path_driver and (model_name != "full" or adaptive or scheme == "switching"):
        raise click.UsageError("--path-driver runs the full-car model with the fixed-step monolithic scheme")


def _course_drivers(vehicle, v):
    """A maker of the ISO 3888-2 course's (path-following driver, maneuver), a fresh driver a call."""
    from ..standards.iso3888_2 import course_driver

    def drivers():
        return course_driver(vehicle, v * 3.6)

    return drivers


def _open_loop(
    vehicle,
    man,
    v,
    road,
    run,
    model_name,
    scheme,
    tau,
    method,
    adaptive,
    record_every,
    rollover_angle,
    drivers,
):
    """The uncontrolled run (steered by the path-following driver from ``drivers()`` when one steers)."""
    from ..sim.simulate import simulate

    limit = None if rollover_angle is None else math.radians(rollover_angle)
    with err_console.status("simulating (the first run compiles the model, about 20 s)"):
        return simulate(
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
            **({"controller": drivers()[0], "control_dt": 0.01} if drivers else {}),
        )


def _write_outputs(result, model_name, out, plot, sensors, sensor_config, seed) -> None:
    """Write the trajectory (with the sensor columns when asked) to ``out`` and the figure to ``plot``."""
    from ..io.tables import atomic_write, write_table

    if out:
        table = result.table
        if sensors or sensor_config:
            from ..physics.sensors import load_sensor_config, with_measurements

            specs = load_sensor_config(sensor_config) if sensor_config else None
            table = with_measurements(table, specs, seed)
        write_table(table, out)
    if plot:
        if model_name != "full":
            from ..analysis.comparison import Comparison
            from ..plotting.analysis import comparison_figure

            with atomic_write(plot) as tmp:
                comparison_figure(Comparison({model_name: result}, None, model_name), tmp)
        else:
            from ..plotting.runs import response_figure

            with atomic_write(plot) as tmp:
                response_figure(result, tmp)


# a trajectory this large is worth a word before the run starts
MEMORY_WARNING_BYTES = 1e9


def _warn_memory(model, duration, dt, record_every, method, scheme) -> None:
    """Warn (stderr) when the trajectory will take more than :data:`MEMORY_WARNING_BYTES`."""
    from ..sim.simulate import estimated_memory

    try:
        need = estimated_memory(model, duration, dt, record_every, method, scheme)
    except Exception:  # an invalid combination: simulate's own check says what is wrong
        return
    if need > MEMORY_WARNING_BYTES:
        keep = max(2, math.ceil(need * record_every / (0.5 * MEMORY_WARNING_BYTES)))
        err_console.print(
            f"warning: a {duration:g} s run keeps its whole trajectory in memory, about "
            f"{need / 1e9:.1f} GB; --record-every {keep} keeps about 0.5 GB",
            highlight=False,
        )


def _closed_loop(vehicle, man, v, road, run, controller, monitor_vehicle, seed, record_every, drivers=None):
    """The controlled run and its uncontrolled reference, through the same actuators (each
    with a fresh path-following driver from ``drivers()`` when one steers)."""
    from ..control import run_closed_loop
    from ..vehicle.record import load_vehicle

    believed = load_vehicle(monitor_vehicle) if monitor_vehicle else vehicle
    if record_every not in (1, 2):
        raise click.UsageError("--controller records every 1 or 2 steps (the actuators' 2 ms step)")
    common = dict(duration=run["duration"], dt=run["dt"], seed=seed, record_every=record_every)

    def driver():
        return {"driver": drivers()[0]} if drivers else {}

    with err_console.status("closed loop: uncontrolled, then controlled (the monitor compiles once)"):
        ref = run_closed_loop(vehicle, man, v, road, controller="none", **common, **driver())
        run_ = run_closed_loop(
            vehicle, man, v, road, controller=controller, monitor_vehicle=believed, **common, **driver()
        )
    return run_, ref.result


def print_summary(s: dict) -> None:
    """Print a simulation summary (:meth:`SimulationResult.summary`) as a table with units.

    Parameters
    ----------
    s : dict
        The summary.
    """
    rows = [
        (
            "peak roll (absolute)",
            f"{s['peak_roll_deg']:.2f} deg"
            + (f" (lifting the {s['peak_roll_side']} side)" if s["peak_roll_side"] else ""),
        ),
        ("peak |LTR|", f"{s['peak_abs_ltr']:.3f}"),
        ("peak lateral acceleration", f"{s['peak_ay_m_s2']:.2f} m/s^2 ({s['peak_ay_g']:.2f} g)"),
        ("first wheel lift", fmt_time(s["first_wheel_lift_s"])),
        ("two-wheel lift", fmt_time(s["two_wheel_lift_s"])),
        (f"rollover (|roll| > {s['rollover_threshold_deg']:.1f} deg)", fmt_time(s["rollover_s"])),
    ]
    if s.get("countersteer_s") is not None:
        rows.append(("countersteer (fishhook)", fmt_time(s["countersteer_s"])))
    if s.get("friction") is not None and s["friction"] != 1.0:
        rows.append(("road friction factor", f"{s['friction']:.3g}"))
    if s.get("bank_at_two_wheel_lift_deg") is not None:
        rows.append(("road bank at two-wheel lift", f"{s['bank_at_two_wheel_lift_deg']:.2f} deg"))
    if s.get("controller"):
        rows.append(("controller", s["controller"]))
        rows.append(("intervention", fmt_time(s["intervention_start_s"])))
        rows.append(("largest brake torque", f"{s['max_brake_torque_nm']:.0f} N m"))
        if s.get("speed_loss_kmh") is not None:
            rows.append(("speed loss", f"{s['speed_loss_kmh']:.1f} km/h"))
            reference = s.get("path_reference", "uncontrolled")
            rows.append((f"path deviation (from the {reference} path)", f"{s['path_deviation_m']:.2f} m"))
            rows.append(("uncontrolled rollover", fmt_time(s["uncontrolled_rollover_s"])))
    if s.get("stopped"):
        rows.append(("run stopped", f"{s['stopped']} at {s['duration_s']:.3f} s"))
    for key in ("out", "plot"):
        if key in s:
            rows.append(("wrote", s[key]))
    print_pairs(rows, title=f"{s['vehicle']}: {s['description']} at {s['speed_kmh']:.0f} km/h")


@click.command("compare-models")
@run_options
@click.option(
    "--models",
    default=",".join(builtin.MODELS),
    show_default=True,
    help="Comma-separated model names; the first is the reference.",
)
@click.option(
    "--plot", type=click.Path(dir_okay=False), default=None, help="Overlay figure (.png, .pdf, .svg)."
)
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print the whole error table as JSON, one object a model (verdict, reason, unit-suffixed errors).",
)
def compare_models_cmd(models, plot, as_json, **run) -> None:
    """Run several models on one maneuver, overlay them and tabulate their errors."""
    from ..analysis.comparison import compare_models
    from ..plotting.analysis import comparison_figure
    from ..sim.model_specs import MODELS

    check_outputs(plot=plot)
    names = [m.strip() for m in models.split(",") if m.strip()]
    unknown = [m for m in names if m not in MODELS]
    if unknown or len(names) < 2:
        raise click.BadParameter(
            f"needs two or more of {', '.join(MODELS)}; got {models!r}"
            + (f" (unknown: {', '.join(unknown)})" if unknown else ""),
            param_hint="'--models'",
        )
    try:
        vehicle, man, v, road = run_inputs(**run)
        with err_console.status(f"running {len(names)} models (first runs compile them)"):
            dt = run["dt"] or 1e-3
            comp = compare_models(vehicle, man, v, road, models=names, duration=run["duration"], dt=dt)
        if plot:
            from ..io.tables import atomic_write

            with atomic_write(plot) as tmp:
                comparison_figure(comp, tmp)
    except user_errors() as exc:
        fail(exc)
    records = comp.errors.to_dict(orient="records")
    if as_json:
        echo_json([{json_key(k): val for k, val in r.items()} for r in records])
        return
    headers, cells = _summary_table(comp.summary())
    title = f"{vehicle.name}: {man.description} at {run['speed']:.0f} km/h"
    title += f"\nerrors against {comp.reference}; {comp.criterion.text}"
    print_table(headers, cells, title=title, right=[h not in ("model", "verdict", "reason") for h in headers])
    if plot:
        click.echo(f"wrote {plot}")


def _summary_table(summary) -> tuple[list[str], list[list[str]]]:
    """Headers (units in brackets, from the column's suffix) and cells of the comparison summary."""
    import numpy as np

    headers = []
    for col in summary.columns:
        unit = unit_of(col)
        suffix = json_key(f"x [{unit}]")[1:] if unit else ""  # "_deg" for "deg"
        base = col[: len(col) - len(suffix)].replace("_", " ")
        headers.append(f"{base} [{unit}]" if unit else base)
    cells = []
    for _, row in summary.iterrows():
        line = []
        for col in summary.columns:
            val = row[col]
            if val is None or (isinstance(val, (float, np.floating)) and math.isnan(val)):
                line.append("-")
            elif isinstance(val, (float, np.floating)):
                line.append(f"{val:.3f}")
            else:
                line.append(str(val))
        cells.append(line)
    return headers, cells
