"""``rollover evaluate``: the scenario battery."""

from __future__ import annotations

from pathlib import Path

import click

from .. import names as builtin
from ._common import (
    RegistryChoice,
    RunFolder,
    echo_json,
    err_console,
    fail,
    fmt_value,
    print_table,
    unit_of,
    user_errors,
)

BATTERY_HELP = """Battery TOML (docs/battery-format.md), every key optional: vehicles (list of presets
or files), maneuvers (list of names), banks_deg (road banks [deg]), speed_factors (entry speeds as
factors of each combination's critical speed), seeds (sensor-noise and mismatch seeds), duration_s
(a run [s]), min_speed_kmh and max_speed_kmh (search range of the critical speed [km/h]), mismatch
(list of true/false: runs with the truth drawn away from the monitor's vehicle, without, or both),
a [mismatch_factors] table (mass, cg_height, roll_inertia, ... ranges, false to switch one off),
normal_driving (true/false) and normal_seeds, and a [monitor] table of monitor settings. truth =
"commonroad" makes CommonRoad's multibody model the truth (needs rollover[commonroad]), over
commonroad_vehicles (1-3), maneuvers (fishhook, j-turn), amplitudes_a (multiples of the 0.3 g
angle), speeds_mph and directions (left, right)."""


@click.command("evaluate")
@click.option("--battery", "battery_file", type=click.Path(exists=True, dir_okay=False), help=BATTERY_HELP)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="out/evaluate", show_default=True)
@click.option(
    "--workers",
    type=click.IntRange(1, 256),
    default=None,
    help="Processes running the battery (default: every core). Results do not depend on it.",
)
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS|local",
    help="Run on a Dask cluster: a scheduler's address (tcp://host:8786) or 'local' for a "
    "LocalCluster of --workers processes (needs dask[distributed]).",
)
@click.option(
    "--resume",
    is_flag=True,
    help="Keep the runs OUT/runs/ already holds (each run is written there as it finishes).",
)
@click.option(
    "--controller",
    type=RegistryChoice("rollover.control.controllers:CONTROLLERS", builtin.CONTROLLERS),
    default="none",
    show_default=True,
    help="Also drive every run uncontrolled and, where it lifts two wheels and in normal driving, "
    "with this stability controller in closed loop (docs/control.md); adds rollovers_prevented_rate, "
    "tip_ups_prevented_rate, normal_driving_interventions, spin_outs, median_speed_loss_kmh; "
    "writes OUT/control_runs.csv.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def evaluate_cmd(battery_file, out_dir, workers, scheduler, resume, controller, as_json) -> None:
    """Run a scenario battery and report detection, false alarms, lead time, prediction error.

    Writes OUT/runs.csv (one row a run), OUT/calibration.csv (the probability samples),
    OUT/evaluation.json (the --json summary), OUT/evaluation.png and OUT/calibration.png;
    OUT/runs/ holds each run as it finishes (--resume reuses them).
    Without --battery the default battery runs (over 600 runs: ten minutes or more).

    \b
    Example battery (docs/battery-format.md):
      vehicles = ["tall_suv"]
      maneuvers = ["fishhook"]
      banks_deg = [0.0]
      speed_factors = [0.9, 1.1]
      seeds = [1]
      duration_s = 5.0
      min_speed_kmh = 36
      max_speed_kmh = 144
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from ..evaluation import Battery, plan_battery, run_battery, run_control_battery
    from ..io.tables import OutputDir, json_text
    from ..plotting.battery import battery_figure, calibration_figure

    try:
        battery = Battery.from_toml(battery_file) if battery_file else Battery()
        out = Path(out_dir)
        # OUT/runs/: kept on Ctrl-C when it holds finished runs (--resume), removed on a failure
        with RunFolder(out, resume) as run_dir:
            columns = (
                TextColumn("{task.description}"),
                BarColumn(),
                MofNCompleteColumn(),
                TimeRemainingColumn(),
            )
            with Progress(*columns, console=err_console, transient=True) as progress:
                task = progress.add_task("finding critical speeds", total=battery.size)

                def report(message, done, total):
                    progress.update(task, description=message, completed=done, total=total)

                # one plan for both batteries: the critical speeds are searched once
                planned = plan_battery(battery, report, workers=workers, scheduler=scheduler)
                result = run_battery(
                    battery, report, workers=workers, scheduler=scheduler, resume_dir=run_dir, planned=planned
                )
                summary = result.summary
                if controller != "none":
                    control = run_control_battery(
                        battery,
                        (controller,),
                        workers=workers,
                        progress=report,
                        scheduler=scheduler,
                        resume_dir=run_dir,
                        planned=planned,
                    )
                    control.to_csv(out / "control_runs.csv", index=False)
                    _add_control(summary, control, controller)
        with OutputDir(out) as outputs:  # all five files, complete, or none
            result.runs.to_csv(outputs.stage("runs.csv"), index=False)
            result.samples.to_csv(outputs.stage("calibration.csv"), index=False)
            outputs.stage("evaluation.json").write_text(json_text(summary, indent=2) + "\n")
            battery_figure(result.runs, outputs.stage("evaluation.png"))
            calibration_figure(summary, result.runs, outputs.stage("calibration.png"))
    except user_errors() as exc:
        fail(exc)
    if as_json:
        echo_json(summary)
        return
    print_evaluation(summary)
    click.echo(f"wrote {out}/runs.csv, calibration.csv, evaluation.json, evaluation.png, calibration.png")


def _add_control(summary: dict, control, controller: str) -> None:
    """The control battery's figures into the summary: ``control`` (and ``control_by_mismatch``
    when the battery has both truths) and five of its keys at the top level."""
    from ..evaluation import control_summary

    figures = control_summary(control, controller)
    summary["control"] = figures
    if control["mismatched"].nunique() > 1:
        summary["control_by_mismatch"] = {
            label: control_summary(control[control["mismatched"] == flag], controller)
            for label, flag in (("nominal", False), ("mismatched", True))
        }
    for key in (
        "rollovers_prevented_rate",
        "tip_ups_prevented_rate",
        "normal_driving_interventions",
        "spin_outs",
        "median_speed_loss_kmh",
    ):
        summary[key] = figures[key]


# what lead_time_* is in the table (the design notes' lead time of one tier, docs/glossary.md)
LEAD_TIME_NOTE = (
    "lead_time_*: two-wheel lift minus the first alert of the caution tier (a caution or a warning, "
    "whichever came first); the warning tier's lead is warning_lead_time in runs.csv"
)


def print_evaluation(summary: dict) -> None:
    """Print a battery summary: one row a figure, over all runs and (when the battery has both)
    with the nominal and the mismatched truth side by side (else, with both, the truth
    families), and its unit.

    Parameters
    ----------
    summary : dict
        From :func:`rollover.evaluation.run_battery` (its ``summary``).
    """
    groups = summary.get("by_mismatch", {})
    if not groups and len(summary.get("by_truth_family", {})) > 1:
        groups = summary["by_truth_family"]  # a table of both truth families: side by side
    headers = ["figure", "all runs", *(f"{g} truth" for g in groups), "unit"]
    rows = []
    for key, value in summary.items():
        if isinstance(value, (dict, list)) and not (isinstance(value, list) and key.endswith("_ltr")):
            continue  # tables (trade-off, reliability) are in the JSON and the figures
        rows.append((key, fmt_value(value), *(fmt_value(g.get(key)) for g in groups.values()), unit_of(key)))
    print_table(
        headers,
        rows,
        title=f"battery: {summary['runs']} runs ({summary['rollover_runs']} with rollover)",
        right=(False, *([True] * (len(headers) - 2)), False),
    )
    click.echo(LEAD_TIME_NOTE)
