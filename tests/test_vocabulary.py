"""One word, one meaning: a name the outputs share means the same in each of them."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.physics.sensors import DEFAULT_SENSORS

MONITOR_CHANNELS = (
    "vx",
    "ay",
    "yaw_rate",
    "roll_rate",
    "susp_fl",
    "susp_fr",
    "susp_rr",
    "susp_rl",
    "handwheel",
)


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


def test_a_simulated_table_read_as_a_log_does_not_alert_on_a_straight_road(runner, tmp_path):
    """The table's columns named as the monitor's channels mean what the monitor reads.

    Each channel is read from the table's column of the same name where there is one,
    otherwise from the column its sensor model measures (rollover.physics.sensors). A table whose
    ``susp_fl`` was the spring's compression from free length (0.1-0.16 m at rest) read as
    the deflection from static warned within half a second of driving straight.
    """
    table = tmp_path / "straight.csv"
    res = runner.invoke(
        main,
        ["simulate", "--vehicle", "thesis", "--maneuver", "straight", "--speed", "80", "--duration", "3"]
        + ["--record-every", "2", "--out", str(table)],
    )
    assert res.exit_code == 0, res.output
    columns = set(pd.read_csv(table, nrows=1).columns)
    maps = []
    for channel in MONITOR_CHANNELS:
        source = channel if channel in columns else DEFAULT_SENSORS[channel].truth
        assert source in columns, channel
        maps += ["--map", f"meas_{channel}={source}"]
    res = runner.invoke(
        main,
        ["run", str(table), "--vehicle", "thesis", "--out", str(tmp_path / "run"), "--no-plot", "--json"]
        + ["--allow-degraded", *maps],
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["first_alert_s"] is None, summary
    # the suspension channels at rest read zero, as a deflection from static does
    assert (
        pd.read_csv(table)[[DEFAULT_SENSORS[f"susp_{w}"].truth for w in ("fl", "fr", "rr", "rl")]]
        .abs()
        .max()
        .max()
        < 1e-3
    )


@pytest.mark.parametrize("direction", ["left", "right"])
def test_peak_roll_deg_is_the_peak_absolute_roll_everywhere(runner, tmp_path, direction):
    """simulate's peak_roll_deg is |roll| as in sweep, evaluate and the standard tests; the sign is a side."""
    import numpy as np

    table = tmp_path / "t.csv"
    res = runner.invoke(
        main,
        ["simulate", "--maneuver", "j-turn", "--direction", direction, "--speed", "60", "--duration", "2"]
        + ["--out", str(table), "--json"],
    )
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    roll = pd.read_csv(table)["roll"].to_numpy()
    assert s["peak_roll_deg"] == pytest.approx(np.degrees(np.abs(roll).max()))
    # a left turn rolls the body right side down (positive roll), lifting the left wheels
    assert s["peak_roll_side"] == ("left" if direction == "left" else "right")


def test_the_evaluate_table_names_the_tier_of_its_lead_time(capsys):
    import rollover.evaluation as E
    from rollover.cli.evaluate import print_evaluation
    from test_cli_conventions import _fake_battery_runs

    print_evaluation(E.summarise(_fake_battery_runs()))
    out = capsys.readouterr().out
    assert "lead_time_median_s" in out and "first alert of the caution tier" in out


def test_the_ncap_tip_up_is_named_apart_from_a_two_wheel_lift():
    """two_wheel_lift is |LTR| = 1 (a time or a bool); the NCAP's 2-inch criterion is a tip-up."""
    import math

    from rollover.standards.ncap_fishhook import NcapFishhookResult, fishhook_run
    from rollover.vehicle.record import load_vehicle

    run = fishhook_run(load_vehicle("tall_suv"), math.radians(200), "left", 50.0, dt=2e-3)
    assert "two_wheel_lift" not in run["_table"] and "two_wheel_lift_height" in run["_table"]
    assert "tip_up_s" in run and "two_wheel_lift_s" not in run
    result = NcapFishhookResult(
        vehicle="tall_suv", ssf=1.0, reference_runs=[], reference_angle=0.1, runs=[{**run, "tip_up": False}]
    )
    assert "two-wheel lift" not in result.verdict()


def test_every_lead_time_key_of_the_run_summary_names_its_tier(runner, tmp_path):
    """Lead time is lift minus the first alert of a tier; a key without its tier is ambiguous."""
    res = runner.invoke(main, ["run", "--out", str(tmp_path / "run"), "--no-plot", "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    leads = sorted(k for k in summary if "lead_time" in k)
    assert leads == ["lead_time_caution_s", "lead_time_warning_s"]
    lift = summary["two_wheel_lift_s"]
    assert summary["lead_time_caution_s"] == pytest.approx(lift - summary["first_alert_s"])
    assert summary["lead_time_warning_s"] == pytest.approx(lift - summary["first_warning_s"])
    assert summary["first_alert_s"] == summary["first_caution_s"]
