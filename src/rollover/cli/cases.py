"""``rollover cases``: thesis chapter 5, Cases I-V, the thesis's system against ours."""

from __future__ import annotations

import math
from pathlib import Path

import click

from ._common import check_outputs, echo_json, err_console, fail, fmt_value, print_table, user_errors
from ._inputs import vehicle_option

# rollover.analysis.cases.run_cases's columns -> the JSON keys (times in s carry _s)
CASE_KEYS = {
    "case": "case",
    "description": "description",
    "system": "system",
    "thesis_outcome": "thesis_outcome",
    "rolled_over": "rolled_over",
    "predicted_rollover": "predicted",
    "verdict": "verdict",
    "rollover_time": "rollover_s",
    "predicted_rollover_time": "predicted_rollover_s",
    "estimation_rms_deg": "estimation_rms_deg",
    "prediction_rms_5_8s_deg": "prediction_rms_5_8s_deg",
    "bank_used_deg": "bank_used_deg",
}


def case_records(table) -> list[dict]:
    """The cases table as JSON records under :data:`CASE_KEYS`.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`rollover.analysis.cases.run_cases`.

    Returns
    -------
    list of dict
    """
    out = []
    for row in table.to_dict(orient="records"):
        out.append({CASE_KEYS.get(k, k): v for k, v in row.items()})
    return out


@click.command("cases")
@vehicle_option(help="Preset name or vehicle TOML file (the thesis's cases use the repaired sedan).")
@click.option(
    "--case",
    "names",
    multiple=True,
    type=click.Choice(["I", "II", "III", "IV", "V"]),
    help="Run only this case (repeatable); all five by default.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the sensor noise.")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Write DIR/cases.csv and one figure a case, DIR/case_I.png ...",
)
@click.option(
    "--json",
    "as_json",
    is_flag=True,
    help="Print a list, one object a case and system: case, system (thesis/ours), rolled_over, "
    "predicted, verdict, rollover_s, predicted_rollover_s, estimation_rms_deg, "
    "prediction_rms_5_8s_deg, bank_used_deg ...",
)
def cases_cmd(vehicle_name, names, seed, out_dir, as_json) -> None:
    """Thesis chapter 5, Cases I-V: the thesis's system and ours against the simulated truth.

    90 km/h, the turn at 4 s, sensors on 0-5 s, then the predictor alone with the handwheel
    held; the driver changes the steer at 8 s (docs/evaluation.md). The verdict is correct
    when the system's rollover call matches the truth's.
    """
    from ..analysis.cases import CASES, run_cases
    from ..plotting.cases import case_figure
    from ..vehicle.record import load_vehicle

    check_outputs(out_dir=out_dir)
    try:
        vehicle = load_vehicle(vehicle_name)
        with err_console.status("running the thesis cases (the first run compiles the models)"):
            table, raw = run_cases(vehicle, seed=seed, names=set(names) if names else None)
        if out_dir:
            from ..io.tables import OutputDir

            with OutputDir(out_dir) as outputs:  # the table and the figures, complete, or none
                table.to_csv(outputs.stage("cases.csv"), index=False)
                for case in CASES:
                    if (case.name, "thesis") in raw:
                        case_figure(
                            raw[(case.name, "thesis")],
                            raw[(case.name, "ours")],
                            case,
                            outputs.stage(f"case_{case.name}.png"),
                        )
    except user_errors() as exc:
        fail(exc)
    records = case_records(table)
    if as_json:
        echo_json(records)
        return
    headers = (
        "case",
        "system",
        "rolled over",
        "predicted",
        "verdict",
        "rollover [s]",
        "predicted rollover [s]",
        "estimation RMS [deg]",
        "prediction RMS 5-8 s [deg]",
    )
    keys = (
        "case",
        "system",
        "rolled_over",
        "predicted",
        "verdict",
        "rollover_s",
        "predicted_rollover_s",
        "estimation_rms_deg",
        "prediction_rms_5_8s_deg",
    )
    rows = [[_cell(r[k]) for k in keys] for r in records]
    print_table(
        headers,
        rows,
        title=f"thesis Cases I-V on {vehicle.name}: the thesis's system and ours",
        right=[False, False, False, False, False, True, True, True, True],
    )
    if out_dir:
        click.echo(f"wrote {Path(out_dir) / 'cases.csv'} and the case figures")


def _cell(value) -> str:
    if isinstance(value, float) and math.isfinite(value):
        return f"{value:.3f}"
    return fmt_value(value if not (isinstance(value, float) and math.isnan(value)) else None)
