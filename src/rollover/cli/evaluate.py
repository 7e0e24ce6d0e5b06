"""``rollover evaluate``: the scenario battery."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ._common import echo_json, err_console, fail, fmt_value, plain, print_table, unit_of, user_errors

BATTERY_HELP = """Battery TOML (docs/battery-format.md), every key optional: vehicles (list of presets
or files), maneuvers (list of names), banks_deg (road banks [deg]), speed_factors (entry speeds as
factors of each combination's critical speed), seeds (sensor-noise seeds), duration_s (a run [s]),
min_speed_kmh and max_speed_kmh (search range of the critical speed [km/h]), and a [monitor] table
of monitor settings."""


@click.command("evaluate")
@click.option("--battery", "battery_file", type=click.Path(exists=True, dir_okay=False), help=BATTERY_HELP)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="out/evaluate", show_default=True)
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
def evaluate_cmd(battery_file, out_dir, as_json) -> None:
    """Run a scenario battery and report detection, false alarms, lead time, prediction error.

    Writes OUT/runs.csv (one row a run), OUT/evaluation.json (the --json summary) and
    OUT/evaluation.png. Without --battery the default battery runs (over 200 runs: long).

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

    from ..evaluate import Battery, battery_figure, run_battery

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
        (out / "evaluation.json").write_text(json.dumps(plain(summary), indent=2) + "\n")
        battery_figure(table, out / "evaluation.png")
    except user_errors() as exc:
        fail(exc)
    if as_json:
        echo_json(summary)
        return
    print_evaluation(summary)
    click.echo(f"wrote {out}/runs.csv, evaluation.json, evaluation.png")


def print_evaluation(summary: dict) -> None:
    """Print a battery summary: one row a figure, its value and its unit.

    Parameters
    ----------
    summary : dict
        From :func:`rollover.evaluate.run_battery`.
    """
    rows = [
        (key, fmt_value(value), unit_of(key)) for key, value in summary.items() if key != "threshold_sweep"
    ]
    print_table(
        ("figure", "value", "unit"),
        rows,
        title=f"battery: {summary['runs']} runs ({summary['rollover_runs']} with rollover)",
        right=(False, True, False),
    )
