"""``rollover sweep``: a vehicle's rollover envelope over a grid or a Monte Carlo sample."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ._common import RunFolder, check_outputs, err_console, fail, user_errors

AXIS_HELP = "{what}: start:stop:step (stop included), a,b,c or one value [{unit}]."


@click.command("sweep")
@click.option(
    "--vehicle", "vehicle_name", default="tall_suv", show_default=True, help="Preset or vehicle TOML."
)
@click.option(
    "--maneuver", default="fishhook", show_default=True, help="Maneuver name (rollover simulate --help)."
)
@click.option("--speed", default=None, help=AXIS_HELP.format(what="Entry speeds", unit="km/h"))
@click.option(
    "--amplitude",
    default=None,
    help=AXIS_HELP.format(what="Handwheel amplitudes", unit="deg")
    + " Default the maneuver's standard multiple of the 0.3 g reference angle.",
)
@click.option(
    "--cg-height", default=None, help=AXIS_HELP.format(what="CG heights above the ground", unit="m")
)
@click.option("--friction", default=None, help=AXIS_HELP.format(what="Road friction factors", unit="-"))
@click.option("--bank", default=None, help=AXIS_HELP.format(what="Road banks", unit="deg"))
@click.option(
    "--samples",
    type=click.IntRange(1, 1_000_000),
    default=None,
    help="Monte Carlo: this many runs drawn from --distributions.",
)
@click.option(
    "--distributions",
    type=click.Path(exists=True, dir_okay=False),
    default=None,
    help="TOML of the Monte Carlo distributions, one table an axis (docs/scale.md).",
)
@click.option(
    "--duration",
    type=click.FloatRange(0.1, 600.0),
    default=None,
    help="Simulated time of a run [s]; default the maneuver's.",
)
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="out/sweep", show_default=True)
@click.option("--workers", type=click.IntRange(1, 256), default=None, help="Processes (default: every core).")
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS|local",
    help="A Dask scheduler, or 'local' for a LocalCluster.",
)
@click.option("--resume", is_flag=True, help="Keep the runs OUT/runs/ already holds.")
def sweep_cmd(
    vehicle_name,
    maneuver,
    speed,
    amplitude,
    cg_height,
    friction,
    bank,
    samples,
    distributions,
    duration,
    out_dir,
    workers,
    scheduler,
    resume,
) -> None:
    """Run a maneuver over a grid (or a Monte Carlo sample) of speed, amplitude, CG height,
    friction and bank; write OUT/sweep.csv (one row a run: inputs, two-wheel lift,
    rollover, peak roll, peak |LTR|) and OUT/envelope.png (peak |LTR| over speed x
    amplitude with the lift and rollover boundaries).

    \b
    Examples:
      rollover sweep --vehicle tall_suv --maneuver fishhook --speed 40:90:2 --amplitude 100:300:20
      rollover sweep --maneuver j-turn --samples 500 --distributions mc.toml
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from ..io.tables import atomic_write
    from ..jobs import sweep as SW

    check_outputs(out_dir=out_dir)
    try:
        if samples is not None or distributions is not None:
            if samples is None or distributions is None:
                raise click.UsageError("a Monte Carlo sweep needs both --samples and --distributions")
            if any(v is not None for v in (speed, amplitude, cg_height, friction, bank)):
                raise click.UsageError(
                    "a Monte Carlo sweep draws every axis from --distributions; drop the axis options"
                )
            runs = SW.monte_carlo(SW.read_distributions(distributions), samples)
        else:
            if speed is None:
                raise click.UsageError("a grid sweep needs --speed (or --samples with --distributions)")
            given = {
                "speed": speed,
                "amplitude": amplitude,
                "cg_height": cg_height,
                "friction": friction,
                "bank": bank,
            }
            try:
                axes = {k: SW.parse_axis(k, v) for k, v in given.items() if v is not None}
            except SW.SweepError as exc:
                # a bad range is a bad option value: exit 2, as the README's exit status says
                option, _, why = str(exc).partition(": ")
                raise click.BadParameter(why or str(exc), param_hint=f"'{option}'") from None
            runs = SW.grid(axes)
        out = Path(out_dir)
        columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
        bar = Progress(*columns, console=err_console, transient=True)
        with RunFolder(out, resume) as run_dir, bar:
            job = bar.add_task("sweep", total=len(runs))

            def report(done: int, total: int, eta: float) -> None:
                left = "" if not math.isfinite(eta) else f", {eta:.0f} s left"
                bar.update(job, description=f"{done} of {total} runs{left}", completed=done, total=total)

            table = SW.sweep_table(
                vehicle_name,
                maneuver,
                runs,
                duration=duration,
                workers=workers,
                scheduler=scheduler,
                resume_dir=run_dir,
                progress=report,
            )
        # after the run folder's block: the finished runs stay even if a write fails
        with atomic_write(out / "sweep.csv") as tmp:
            table.to_csv(tmp, index=False)
        from ..plotting.sweep import envelope_figure

        with atomic_write(out / "envelope.png") as tmp:
            envelope_figure(table, tmp, title=f"{vehicle_name}, {maneuver}")
    except user_errors() as exc:
        fail(exc)
    lifts, rolls = int(table["two_wheel_lift"].sum()), int(table["rollover"].sum())
    click.echo(f"{len(table)} runs: {lifts} with two-wheel lift, {rolls} with rollover")
    click.echo(f"wrote {out}/sweep.csv, envelope.png")
