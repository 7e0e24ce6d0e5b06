"""``rollover run``: the main job, the monitor over a sensor log."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ._common import console, echo_json, err_console, fail, fmt_s, number, print_table, user_errors
from ._inputs import (
    ACCEPT_IMPLAUSIBLE_OPTION,
    DBC_OPTION,
    MAP_OPTION,
    SIGNALS_OPTION,
    UNIT_OPTION,
    in_range,
    log_vehicle,
    open_any,
)


class BankMode(click.ParamType):
    """``estimate``, ``none`` or a known road bank in degrees (returned in rad)."""

    name = "estimate|none|DEG"

    def convert(self, value, param, ctx):
        if value in ("estimate", "none") or isinstance(value, float):
            return value
        try:
            deg = float(value)
        except ValueError:
            self.fail(f"takes estimate, none or a known bank in deg, got {value!r}", param, ctx)
        if not (math.isfinite(deg) and abs(deg) <= 60.0):
            self.fail(f"a known bank must be within +-60 deg, got {number(deg)} deg", param, ctx)
        return math.radians(deg)


@click.command("run")
@click.argument("log", required=False, type=click.Path(exists=True))
@click.option(
    "--vehicle",
    "vehicle_name",
    default=None,
    help="Preset name or vehicle TOML file; required with a LOG (unless its signal map names the "
    "vehicle): never guessed [default: tall_suv for the bundled sample].",
)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="out/run", show_default=True)
@click.option(
    "--horizon",
    type=float,
    default=2.0,
    show_default=True,
    callback=in_range(0.0, 10.0, "s", low_open=True),
    help="Prediction horizon [s].",
)
@click.option(
    "--model",
    type=click.Choice(["full", "yaw-roll"]),
    default="full",
    show_default=True,
    help="Predictor model: full car (ours) or the thesis's integrated yaw-roll model.",
)
@click.option(
    "--bank-mode",
    type=BankMode(),
    default="estimate",
    show_default=True,
    help="Road bank: 'estimate' (online), 'none' (flat) or a known bank [deg].",
)
@click.option(
    "--settings",
    "settings_file",
    type=click.Path(exists=True, dir_okay=False),
    help=(
        "Monitor settings TOML: rollover.monitor.MonitorSettings fields, top level or under [monitor], "
        "nested tables [noise], [bank_estimate], [handwheel], [cg_height_estimate], [health] "
        "(an example in the rollover.monitor.settings docstring)."
    ),
)
@MAP_OPTION
@UNIT_OPTION
@SIGNALS_OPTION
@DBC_OPTION
@click.option(
    "--allow-degraded",
    is_flag=True,
    help="Run even when channels the monitor needs are absent or never healthy; every row and the "
    "summary say degraded.",
)
@ACCEPT_IMPLAUSIBLE_OPTION
@click.option(
    "--no-black-box",
    is_flag=True,
    help="Skip OUT/blackbox.csv (append-only while the run goes on, flushed every second; removed "
    "when the run finishes, so it is only ever found after a run that stopped early).",
)
@click.option("--no-plot", is_flag=True, help="Skip the figure.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def run_cmd(
    log,
    vehicle_name,
    out_dir,
    horizon,
    model,
    bank_mode,
    settings_file,
    mapping,
    units,
    signals,
    dbc,
    allow_degraded,
    accept_implausible,
    no_black_box,
    no_plot,
    as_json,
):
    """Run the rollover monitor over a sensor LOG (default: the bundled fishhook sample).

    Writes OUT/monitor.csv (one row a sample, SI units: roll in rad, ttr in s, inf when
    nothing is predicted within the horizon), OUT/summary.json (the --json summary) and
    OUT/monitor.png, all complete or not at all (an error or Ctrl-C leaves none of them),
    and, while it runs, the black box OUT/blackbox.csv (every status, append-only, flushed every
    second of samples: it survives a kill; a run that finishes removes it, monitor.csv then
    holding the same rows). A log lacking a channel the monitor needs (meas_vx,
    meas_ay, meas_yaw_rate, meas_roll_rate, meas_handwheel), or one never healthy, is
    refused unless --allow-degraded. A LOG needs --vehicle (or a signal map naming the
    vehicle): it is never guessed. A log whose channels contradict each other (a clock or
    unit slip) is refused before any result, unless --accept-implausible; times of a log
    with an absolute clock start at its first sample (summary: clock_start_s). The log
    format: docs/log-format.md; other loggers' files: docs/logs.md.
    """
    from ..jobs.log_run import SAMPLE_VEHICLE, monitor_settings, run_log, sample_log_path
    from ..vehicle.record import load_vehicle

    path = log or str(sample_log_path())
    try:
        chunks = iter(
            open_any(
                path, signals, dbc, mapping, units, chunk_rows=5000, accept_implausible=accept_implausible
            )
        )
        chunks.peek()  # a bad or implausible log is refused (exit 1) before the vehicle is asked for
        # the bundled sample is the tall_suv's; any other log names its vehicle (never a guess)
        name = SAMPLE_VEHICLE if log is None and not vehicle_name else log_vehicle(vehicle_name, signals)
        vehicle = load_vehicle(name)
        settings = monitor_settings(settings_file, bank_mode, horizon, model)
        with err_console.status("monitoring (the first run compiles the kernels)") as status:
            summary, series = run_log(
                chunks,
                vehicle,
                out_dir,
                settings,
                progress=lambda n: status.update(f"monitoring: {n} samples"),
                allow_degraded=allow_degraded,
                plot=not no_plot,
                black_box=not no_black_box,
                warn=lambda message: click.echo(f"warning: {message}", err=True),
            )
    except user_errors() as exc:
        fail(exc)
    if as_json:
        echo_json(summary)
        return
    con = console()
    con.print(f"rollover monitor on {path} ({vehicle.name}, {summary['samples']} samples)", markup=False)
    _print_timeline(summary, con)
    if summary["sensors_never_healthy"]:
        con.print(
            f"not in the log (or never healthy): {', '.join(summary['sensors_never_healthy'])}", markup=False
        )
    if summary["degraded"]:
        con.print(f"DEGRADED: {summary['degraded_samples']} of {summary['samples']} samples", markup=False)
    con.print(
        f"wrote {Path(out_dir) / 'monitor.csv'}, summary.json" + ("" if no_plot else ", monitor.png"),
        markup=False,
        highlight=False,
    )


_EVIDENCE = {
    "truth": "actual two-wheel lift (log truth)",
    "suspension": "two-wheel lift (suspension deflections)",
}


def _side(side) -> str:
    return "-" if side in (None, "none") else str(side)


def _print_timeline(summary: dict, con) -> None:
    """The run's answer: the timeline with each alert's side, the alert episodes, and how
    close the run came (``rollover.jobs.log_run.summarise`` names every key)."""
    episodes = summary.get("alert_episodes", [])
    print_table(
        ("event", "time [s]", "lift side"), _timeline_rows(summary), right=(False, True, False), out=con
    )
    if episodes:
        print_table(
            ("alert episode", "from [s]", "to [s]", "lift side"),
            [(e["level"], fmt_s(e["start_s"]), fmt_s(e["end_s"]), _side(e["side"])) for e in episodes],
            right=(False, True, True, False),
            out=con,
        )
    print_table(
        ("how close it came", "value", "at [s]", "lift side"),
        _closeness_rows(summary),
        right=(False, True, True, False),
        out=con,
    )


def _timeline_rows(summary: dict) -> list[tuple]:
    """The events in order: the first alert and warning, the predicted and the actual lift, the leads."""
    episodes = summary.get("alert_episodes", [])
    warning_side = next((e["side"] for e in episodes if e["level"] == "warning"), None)
    rows = [
        (
            "first alert (caution)",
            fmt_s(summary.get("first_alert_s")),
            _side(summary.get("first_alert_side")),
        ),
        ("first warning", fmt_s(summary["first_warning_s"]), _side(warning_side)),
        ("predicted two-wheel lift (held input)", fmt_s(summary["predicted_two_wheel_lift_s"]), "-"),
    ]
    evidence = summary.get("lift_evidence", "none")
    if evidence in _EVIDENCE:
        rows.append(
            (_EVIDENCE[evidence], fmt_s(summary["two_wheel_lift_s"]), _side(summary["two_wheel_lift_side"]))
        )
    else:
        rows.append(("two-wheel lift: unknown (no truth or suspension columns)", "-", "-"))
    if "rollover_s" in summary:
        rows.append(("actual rollover (log truth)", fmt_s(summary["rollover_s"]), "-"))
    if evidence in _EVIDENCE:
        rows += [
            ("lead before two-wheel lift, caution", fmt_s(summary["lead_time_caution_s"]), "-"),
            ("lead before two-wheel lift, warning", fmt_s(summary["lead_time_warning_s"]), "-"),
        ]
    return rows


def _value(v, digits=3) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def _closeness_rows(summary: dict) -> list[tuple]:
    """How close the run came: the peaks and least times with when they came and the side."""
    return [
        (
            "peak |LTR| (estimate)",
            _value(summary.get("peak_abs_ltr")),
            fmt_s(summary.get("peak_abs_ltr_at_s")),
            _side(summary.get("peak_ltr_side")),
        ),
        (
            "peak |roll| [deg] (estimate)",
            _value(summary.get("peak_abs_roll_deg")),
            fmt_s(summary.get("peak_roll_at_s")),
            _side(summary.get("peak_roll_side")),
        ),
        (
            "least time to rollover [s]",
            fmt_s(summary.get("least_time_to_rollover_s")),
            fmt_s(summary.get("least_time_to_rollover_at_s")),
            "-",
        ),
        (
            "least time to lift [s]",
            fmt_s(summary.get("least_time_to_lift_s")),
            fmt_s(summary.get("least_time_to_lift_at_s")),
            "-",
        ),
        (
            "peak probability of rollover",
            _value(summary.get("peak_probability"), 2),
            fmt_s(summary.get("peak_probability_at_s")),
            "-",
        ),
        (
            "peak probability of lift",
            _value(summary.get("peak_lift_probability"), 2),
            fmt_s(summary.get("peak_lift_probability_at_s")),
            "-",
        ),
    ]
