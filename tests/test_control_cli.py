"""The closed loop from the command line and the control battery's figures."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.evaluation import control_summary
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


def test_evaluate_with_rsc_reports_prevention_figures_on_a_small_battery(tmp_path, monkeypatch):
    """``rollover evaluate --controller rsc`` on two runs: a fishhook 20 % above the tall SUV's
    critical speed (it rolls over uncontrolled) and one normal-driving run (a gentle 0.3 g
    double lane change). The summary carries the issue's keys; the rollover is prevented and
    normal driving sees no intervention."""
    import rollover.evaluation.scenarios as SC
    from rollover.evaluation.normal_driving import scenarios

    gentle = [s for s in scenarios() if s.name.startswith("double lane change 0.3 g")]
    assert len(gentle) == 1
    # one normal-driving scenario instead of the eleven (the battery's plan and the control
    # runs look the scenarios up by name)
    monkeypatch.setattr(SC, "scenarios", lambda: gentle)
    battery = tmp_path / "b.toml"
    battery.write_text(
        'vehicles = ["tall_suv"]\nmaneuvers = ["fishhook"]\nbanks_deg = [0.0]\nspeed_factors = [1.2]\n'
        "seeds = [1]\nduration_s = 5.0\nmismatch = [false]\nnormal_driving = true\nnormal_seeds = [1]\n"
    )
    out = tmp_path / "ev"
    res = CliRunner().invoke(
        main,
        [
            *("evaluate", "--battery", str(battery), "--out", str(out)),
            *("--workers", "1", "--controller", "rsc", "--json"),
        ],
    )
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    keys = (
        "rollovers_prevented_rate",
        "tip_ups_prevented_rate",
        "normal_driving_interventions",
        "median_speed_loss_kmh",
    )
    for key in keys:
        assert key in s, key
    # the control figures keep the key rule (the speed loss in km/h: _kmh)
    assert key_problems({k: s[k] for k in keys}) == [] and key_problems(s["control"]) == []
    table = pd.read_csv(out / "control_runs.csv")
    thr = table[table["kind"] == "threshold"].iloc[0]
    normal = table[table["kind"] == "normal"].iloc[0]
    assert len(table) == 2 and (table["controller"] == "rsc").all()
    # the truth: uncontrolled, the fishhook rolls over; with rsc it does not lift two wheels
    assert not np.isnan(thr["uncontrolled_rollover"])
    assert np.isnan(thr["rollover"]) and np.isnan(thr["two_wheel_lift"])
    assert thr["intervention_start"] < thr["uncontrolled_two_wheel_lift"]
    assert s["rollovers_prevented_rate"] == 1.0
    assert s["tip_ups_prevented_rate"] is None  # no run tips up without rolling over
    # a 0.3 g lane change loads the outer wheels far from a lift: no intervention
    assert normal["uncontrolled_peak_abs_ltr"] < 0.6 and np.isnan(normal["intervention_start"])
    assert s["normal_driving_interventions"] == 0
    # the speed loss: the braked fishhook's shortfall against the uncontrolled run, positive
    # and less than the entry speed
    assert s["median_speed_loss_kmh"] == pytest.approx(thr["speed_loss_kmh"])
    assert 0.0 < s["median_speed_loss_kmh"] < thr["speed_kmh"]


def test_a_spin_out_is_a_side_slip_beyond_15_deg_above_20_kmh():
    from rollover.evaluation.control import peak_side_slip, spin_out

    v = 25.0
    slip = np.radians([0.0, 5.0, 14.0, 16.0, 30.0])
    fast = pd.DataFrame({"vx": v * np.cos(slip), "vy": v * np.sin(slip)})
    assert spin_out(fast) and peak_side_slip(fast) == pytest.approx(np.radians(30.0))
    calm = fast.iloc[:3]
    assert not spin_out(calm)
    # the same slip below 20 km/h is a tight turn's kinematics, not a spin
    slow = pd.DataFrame({"vx": [5.0, 5.0], "vy": [-5.0 * np.tan(np.radians(40.0)), 0.0]})
    assert not spin_out(slow) and peak_side_slip(slow) == 0.0
    # mirror: a slide to the other side is one too
    assert spin_out(fast.assign(vy=-fast["vy"]))


def test_control_summary_counts_spin_outs_and_reads_none_off_the_uncontrolled_runs():
    nan = np.nan
    rows = [
        # kind, unc. lift, unc. rollover, lift, rollover, intervention, loss, dev, spin, unc. spin
        ("threshold", 2.0, 3.0, nan, nan, 1.2, 10.0, 2.0, False, True),
        ("threshold", 2.0, nan, nan, nan, nan, 0.0, 0.0, True, False),
        ("normal", nan, nan, nan, nan, nan, 0.0, 0.0, False, False),
    ]
    columns = [
        "kind",
        "uncontrolled_two_wheel_lift",
        "uncontrolled_rollover",
        "two_wheel_lift",
        "rollover",
        "intervention_start",
        "speed_loss_kmh",
        "path_deviation_m",
        "spin_out",
        "uncontrolled_spin_out",
    ]
    table = pd.DataFrame(rows, columns=columns).assign(controller="esc")
    s = control_summary(table, "esc")
    assert s["spin_outs"] == 1 and s["uncontrolled_spin_outs"] == 1
    assert s["threshold_interventions"] == 1 and s["rollovers_prevented"] == 1
    none = control_summary(table, "none")
    assert none["controller"] == "none" and none["rollover_runs"] == 1 and none["rollovers_prevented"] == 0
    assert none["spin_outs"] == 1 and none["normal_driving_interventions"] == 0
    assert none["median_speed_loss_kmh"] is None
    assert key_problems(s) == [] and key_problems(none) == []
    # a table of before the spin-out columns: the counts are unknown, not zero
    old = control_summary(table.drop(columns=["spin_out", "uncontrolled_spin_out"]), "esc")
    assert old["spin_outs"] is None
