"""The closed loop from the command line and the control battery's figures."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.prevention import control_summary
from test_cli_conventions import key_problems


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


def test_simulate_with_rsc_prevents_the_rollover_and_reports_the_intervention(runner):
    args = "simulate --vehicle tall_suv --maneuver fishhook --speed 85 --duration 4 --controller rsc --json"
    res = runner.invoke(main, args.split())
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    assert s["controller"] == "rsc"
    assert s["uncontrolled_rollover_s"] is not None  # 85 km/h rolls the tall SUV over
    assert s["rollover_s"] is None and s["two_wheel_lift_s"] is None
    assert 0.5 < s["intervention_start_s"] < s["uncontrolled_two_wheel_lift_s"]
    assert 0 < s["max_brake_torque_nm"] <= 3000.0
    assert s["speed_loss_kmh"] > 0 and s["path_deviation_m"] > 0
    assert key_problems(s) == []


def test_monitor_vehicle_needs_a_controller(runner):
    res = runner.invoke(main, "simulate --vehicle tall_suv --monitor-vehicle thesis --duration 1".split())
    assert res.exit_code != 0
    assert "--monitor-vehicle needs a --controller" in res.output
    assert "Traceback" not in res.output


def test_control_summary_counts_prevented_rollovers_and_interventions():
    nan = np.nan
    rows = [
        # kind, uncontrolled lift, uncontrolled rollover, lift, rollover, intervention, loss, deviation
        ("threshold", 2.0, 3.0, nan, nan, 1.2, 10.0, 2.0),
        ("threshold", 2.0, 3.0, 2.5, 3.5, 1.9, 12.0, 3.0),
        ("threshold", 2.0, nan, nan, nan, 1.5, 4.0, 1.0),
        ("normal", nan, nan, nan, nan, nan, 0.0, 0.0),
        ("normal", nan, nan, nan, nan, 4.0, 1.0, 0.5),
    ]
    table = pd.DataFrame(
        rows,
        columns=[
            "kind",
            "uncontrolled_two_wheel_lift",
            "uncontrolled_rollover",
            "two_wheel_lift",
            "rollover",
            "intervention_start",
            "speed_loss_kmh",
            "path_deviation_m",
        ],
    ).assign(controller="rsc")
    s = control_summary(table, "rsc")
    assert s["rollover_runs"] == 2 and s["rollovers_prevented_rate"] == pytest.approx(0.5)
    assert s["tip_up_runs"] == 1 and s["tip_ups_prevented_rate"] == pytest.approx(1.0)
    assert s["normal_driving_runs"] == 2 and s["normal_driving_interventions"] == 1
    assert s["median_speed_loss_kmh"] == pytest.approx(10.0) and s["worst_speed_loss_kmh"] == 12.0
    assert s["worst_path_deviation_m"] == 3.0
    assert s["median_intervention_lead_s"] == pytest.approx(0.5)
    assert key_problems(s) == []
