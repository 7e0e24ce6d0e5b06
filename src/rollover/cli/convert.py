"""``rollover convert``: any supported log into our canonical CSV/Parquet log."""

from __future__ import annotations

import click

from ._common import echo_json, err_console, fail, user_errors
from ._inputs import ACCEPT_IMPLAUSIBLE_OPTION, DBC_OPTION, MAP_OPTION, SIGNALS_OPTION, UNIT_OPTION, open_any


@click.command("convert")
@click.argument("log", type=click.Path(exists=True))
@click.option(
    "--out",
    required=True,
    type=click.Path(dir_okay=False),
    help="The canonical log to write (.parquet or .csv); written complete or not at all.",
)
@SIGNALS_OPTION
@DBC_OPTION
@MAP_OPTION
@UNIT_OPTION
@ACCEPT_IMPLAUSIBLE_OPTION
@click.option("--json", "as_json", is_flag=True, help="Print what was read (rows, channels, gaps) as JSON.")
def convert_cmd(log, out, signals, dbc, mapping, units, accept_implausible, as_json) -> None:
    """Convert LOG (MDF4/MDF3, a CAN trace with --dbc, a ROS 2 bag, CSV/Parquet) to OUT.

    The channels are renamed, converted to SI and ISO 8855 and aligned on one clock by the
    signal map (docs/logs.md); a tick inside a gap is left empty (NaN). Read and written a
    chunk at a time. A log failing the plausibility checks (a clock or unit slip) is refused
    unless --accept-implausible; an absolute clock is written relative to its first sample
    (--json: clock_start_s, clock_start_utc).
    """
    from pathlib import Path

    from ..io.logs import PLAUSIBILITY_KEYS
    from ..io.tables import TableFormatError, TableWriter, _check_suffix

    try:
        _check_suffix(Path(out))  # before reading anything
        chunks = open_any(log, signals, dbc, mapping, units, accept_implausible=accept_implausible)
        rows = 0
        with err_console.status("converting"), TableWriter(out) as writer:
            for chunk in chunks:
                writer.write(chunk)
                rows += len(chunk)
        if rows == 0:
            raise TableFormatError(f"{log}: no samples to write")
    except user_errors() as exc:
        fail(exc)
    report = getattr(chunks, "report", {})
    summary = {"log": str(log), "out": str(out), "rows": rows, "clock_rate_per_s": report.get("rate_hz")}
    for key in PLAUSIBILITY_KEYS:
        if key in report:
            summary[key] = report[key]
    for message in report.get("plausibility_warnings", []):
        click.echo(f"warning: {message}", err=True)
    channels = report.get("channels", {})
    for column, r in channels.items():
        if r["dropped_samples"]:
            click.echo(
                f"warning: {column}: dropped {r['dropped_samples']} samples (repeated or backward times)",
                err=True,
            )
        if r["gap_ticks"]:
            click.echo(f"warning: {column}: {r['gap_ticks']} clock ticks in gaps, left empty", err=True)
        if r["samples"] == 0:
            click.echo(f"warning: {column}: no samples at all", err=True)
    if report.get("skipped_frames"):
        click.echo(
            f"warning: skipped {report['skipped_frames']} CAN frames (wrong length or undecodable)", err=True
        )
    if as_json:
        summary["channels"] = channels
        echo_json(summary)
        return
    click.echo(f"wrote {out}: {rows} rows")
