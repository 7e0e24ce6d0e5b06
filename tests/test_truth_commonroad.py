"""The CommonRoad truth (issue 25): CommonRoad's multibody model against first principles, its
lift detection, its sensor log, and its battery (grid, keys, errors, the by-family split)."""

from __future__ import annotations

import json
import sys

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

pytest.importorskip("vehiclemodels")

from rollover.cli import main  # noqa: E402
from rollover.errors import MissingExtraError  # noqa: E402
from rollover.evaluation import Battery, BatteryError, plan, steer_onset, summarise  # noqa: E402
from rollover.evaluation.scoring import judge_run  # noqa: E402
from rollover.maneuvers import standard as M  # noqa: E402
from rollover.maneuvers.record import Maneuver  # noqa: E402
from rollover.sim import commonroad as CR  # noqa: E402
from rollover.units import DEG, GRAVITY, MPH  # noqa: E402

HARD = 100 * DEG  # handwheel of a J-turn that lifts vehicle 1 at 50 mph (about 6.3 A)


@pytest.fixture(scope="module")
def j_turns():
    """Vehicle 1, J-turns left and right at 50 mph, 2 s: both lift."""
    return {
        side: CR.simulate_commonroad(1, M.j_turn(HARD, direction=side, duration=2.0), 50 * MPH)
        for side in ("left", "right")
    }


def test_straight_ahead_is_static_equilibrium():
    # straight at a steady speed the loads carry the car's weight and both sides are equal
    run = CR.simulate_commonroad(1, Maneuver.held(0.0, duration=1.5), 10.0)
    p = CR.parameters(1)
    loads = run.table[["fz_fl", "fz_fr", "fz_rr", "fz_rl"]]
    # the model's init puts each axle on its static load
    front = (p.m_s * 9.81 * p.b / (p.a + p.b) + p.m_uf * 9.81) / 2
    np.testing.assert_allclose(loads[["fz_fl", "fz_fr"]].iloc[0], front, rtol=1e-9)
    np.testing.assert_allclose(loads.sum(axis=1).iloc[-1], p.m * 9.81, rtol=0.01)
    # left and right alike, to the model's own small chatter: its tire shifts the lateral force
    # by sign(camber), which flips about zero camber (a few hundredths of LTR, 0.2 deg of roll)
    np.testing.assert_allclose(run.table["fz_fl"], run.table["fz_fr"], atol=0.05 * front)
    assert np.abs(run.table["ltr"]).max() < 0.05 and np.abs(run.table["roll"]).max() < 0.3 * DEG
    assert run.events["two_wheel_lift"] is None and run.lift_side == "none"


def test_gentle_constant_steer_steady_state_kinematics():
    # ISO axes: a left steer turns left (r > 0), the body rolls right side down (roll > 0) and
    # the right wheels take the load (LTR > 0); steady, the lateral acceleration is vx * r
    run = CR.simulate_commonroad(1, Maneuver.held(10 * DEG, duration=3.0, speed_hold=True), 20.0)
    end = run.table.iloc[-1]
    assert end["yaw_rate"] > 0 and end["roll"] > 0 and end["ltr"] > 0 and end["ay"] > 0
    np.testing.assert_allclose(end["ay"], end["vx"] * end["yaw_rate"], rtol=0.02)
    np.testing.assert_allclose(end["vx"], 20.0, rtol=0.01)  # the speed hold
    # the body-frame accelerometer reads the roll's share of gravity too
    np.testing.assert_allclose(
        end["ay_body"], end["ay"] * np.cos(end["roll"]) + GRAVITY * np.sin(end["roll"]), rtol=0.02
    )
    assert run.events["two_wheel_lift"] is None


def test_left_and_right_j_turns_mirror(j_turns):
    left, right = j_turns["left"].table, j_turns["right"].table
    assert len(left) == len(right)
    # to the model's own drift before the steer (the same in both runs, not mirrored: its tire
    # shifts the lateral force by sign(camber)), a few hundredths of LTR
    np.testing.assert_allclose(left["ltr"], -right["ltr"], atol=0.06)
    np.testing.assert_allclose(left["roll"], -right["roll"], atol=0.4 * DEG)
    np.testing.assert_allclose(left["yaw_rate"], -right["yaw_rate"], atol=0.02)
    steering = left["t"] > 1.1
    assert (np.sign(left.loc[steering, "ltr"]) == -np.sign(right.loc[steering, "ltr"])).all()
    assert j_turns["left"].lift_side == "left" and j_turns["right"].lift_side == "right"
    np.testing.assert_allclose(
        j_turns["left"].events["two_wheel_lift"], j_turns["right"].events["two_wheel_lift"], atol=0.01
    )


def test_lift_is_both_tires_of_one_side_unloaded(j_turns):
    run = j_turns["left"]
    lift = run.events["two_wheel_lift"]
    assert lift is not None and 1.0 < lift < 2.0
    tab = run.table
    at = tab.iloc[int(np.argmin(np.abs(tab["t"] - lift)))]
    p = CR.parameters(1)
    # the left (inner) side is off: its larger load is zero at the lift, the right carries it
    assert max(at["fz_fl"], at["fz_rl"]) == pytest.approx(0.0, abs=1e-3 * p.m * 9.81)
    assert at["ltr"] == pytest.approx(1.0, abs=1e-6)
    before = tab[tab["t"] < lift - 1e-6]
    assert (np.maximum(before["fz_fl"], before["fz_rl"]) > 0).all()
    assert (before["ltr"] < 1.0).all()
    # the model has no lift-off: the run ends AFTER_LIFT later
    assert tab["t"].iloc[-1] == pytest.approx(lift + CR.AFTER_LIFT, abs=1e-6) or not run.completed
    assert CR.lift_side_of_ltr(float(at["ltr"])) == "left"
    assert CR.lift_side_of_ltr(-1.0) == "right" and CR.lift_side_of_ltr(None) == "none"


def test_fishhook_countersteers_on_the_roll_rate():
    man = M.fishhook(60 * DEG, direction="left", duration=3.0)
    run = CR.simulate_commonroad(1, man, 40 * MPH, duration=3.0)
    t_switch = run.events["countersteer"]
    assert t_switch is not None and man.trigger_armed <= t_switch <= man.trigger_latest
    tab = run.table
    # the handwheel turns to the other side once the switch fired
    assert tab.loc[tab["t"] > t_switch + 0.2, "handwheel"].iloc[0] < 0
    assert steer_onset(tab["t"].to_numpy(), tab["handwheel"].to_numpy(), 2.5) == pytest.approx(
        t_switch, abs=0.011
    )


def test_sensor_log_columns_and_units(j_turns):
    run = j_turns["left"]
    log = CR.sensor_log(run, seed=3)
    for col in CR.log_columns():
        assert col in log
    assert not any(c in log for c in ("meas_tilt", "meas_susp_fl"))  # the production cluster
    dt = np.diff(log["t"].to_numpy())
    np.testing.assert_allclose(dt, 0.01, atol=1e-9)  # 100 Hz
    # SI: m/s, m/s^2, rad/s, rad, within the sensor model's noise and bias (a wheel off the
    # road is held at its speed: the model's would spin up on its negative load)
    assert np.abs(log["meas_vx"] - log["vx"]).max() < 0.5
    assert np.abs(log["meas_ay"] - log["ay_body"]).max() < 0.5
    assert np.abs(log["meas_yaw_rate"] - log["yaw_rate_body"]).max() < 3 * DEG
    assert np.abs(log["meas_roll_rate"] - log["roll_rate_body"]).max() < 3 * DEG
    assert np.abs(log["meas_handwheel"] - log["handwheel"]).max() < 0.5 * DEG
    assert log["meas_handwheel"].max() == pytest.approx(HARD, abs=0.5 * DEG)  # radians, not degrees
    pd.testing.assert_frame_equal(log, CR.sensor_log(run, seed=3))  # seeded
    assert not log["meas_ay"].equals(CR.sensor_log(run, seed=4)["meas_ay"])


def test_written_log_reads_as_a_log(j_turns, tmp_path):
    from rollover.io.logs import read_log

    path = CR.write_sensor_log(j_turns["right"], tmp_path / "cr.csv", seed=1)
    log = read_log(path, required=tuple(f"meas_{c}" for c in CR.LOG_CHANNELS))
    assert list(log.columns[: len(CR.log_columns())]) == CR.log_columns()
    assert log["ltr"].min() == pytest.approx(-1.0, abs=1e-6)  # the right wheels lift


def test_monitor_vehicle_is_the_importers_and_keeps_its_steering_ratio():
    from rollover.vehicle.importer import from_commonroad

    vehicle = CR.monitor_vehicle(2)
    imported = from_commonroad(CR.parameter_file(2)).vehicle
    assert vehicle.steering.ratio == imported.steering.ratio
    assert vehicle.body == imported.body


def test_unknown_vehicle_number_and_speed():
    with pytest.raises(CR.CommonRoadTruthError, match="one of 1, 2, 3, got 4"):
        CR.check_vehicle_number(4)
    with pytest.raises(CR.CommonRoadTruthError, match="at least"):
        CR.simulate_commonroad(1, Maneuver.held(0.0, duration=1.0), 0.0)


def test_missing_package_is_one_clear_line(monkeypatch, tmp_path):
    for name in [m for m in sys.modules if m == "vehiclemodels" or m.startswith("vehiclemodels.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "vehiclemodels", None)  # import vehiclemodels -> ImportError
    with pytest.raises(MissingExtraError) as err:
        CR.vehiclemodels()
    assert 'pip install "rollover[commonroad]"' in str(err.value) and "\n" not in str(err.value)
    battery = tmp_path / "b.toml"
    battery.write_text(
        'truth = "commonroad"\ncommonroad_vehicles = [1]\namplitudes_a = [5.0]\nspeeds_mph = [50]\n'
    )
    result = CliRunner().invoke(main, ["evaluate", "--battery", str(battery), "--out", str(tmp_path / "o")])
    assert result.exit_code != 0
    assert 'pip install "rollover[commonroad]"' in result.output


def _write(tmp_path, text: str):
    path = tmp_path / "battery.toml"
    path.write_text(text)
    return path


def test_battery_keys_of_the_commonroad_truth(tmp_path):
    b = Battery.from_toml(
        _write(
            tmp_path,
            'truth = "commonroad"\ncommonroad_vehicles = [2, 3]\nmaneuvers = ["fishhook", "j-turn"]\n'
            'amplitudes_a = [3.0, 6.5]\nspeeds_mph = [30, 60]\ndirections = ["left", "right"]\nseeds = [1]\n',
        )
    )
    assert b.truth == "commonroad" and b.mismatch == (False,) and not b.normal_driving
    assert b.sensor_set == "production" and b.size == 2 * 2 * 2 * 2 * 2
    runs, skipped = plan(b)
    assert len(runs) == b.size and not skipped
    assert {r.commonroad_vehicle for r in runs} == {2, 3} and {r.truth for r in runs} == {"commonroad"}
    assert {round(r.speed / MPH, 9) for r in runs} == {30.0, 60.0}


def test_a_commonroad_battery_without_runs_is_refused_by_name(tmp_path):
    # no maneuver and no normal driving: one line naming the file, not an empty evaluation
    path = _write(tmp_path, 'truth = "commonroad"\ncommonroad_vehicles = [2]\nmaneuvers = []\n')
    with pytest.raises(BatteryError, match=r"battery\.toml: the battery has no runs$"):
        Battery.from_toml(path)


def test_normal_driving_on_the_commonroad_truth(tmp_path):
    """The multibody model drives our lane changes and slaloms (flat road, no brakes): planned
    per vehicle and seed, and a 0.6 g lane change stays well inside the lift without an alert."""
    from rollover.evaluation import commonroad_scenarios, run_one
    from rollover.evaluation.normal_driving import scenarios

    b = Battery.from_toml(
        _write(
            tmp_path,
            'truth = "commonroad"\ncommonroad_vehicles = [2, 3]\nmaneuvers = []\n'
            "normal_driving = true\nnormal_seeds = [1, 2]\n",
        )
    )
    kinds = {sc.kind for sc in commonroad_scenarios()}
    assert kinds == {"double lane change", "slalom"}
    assert len(commonroad_scenarios()) == sum(sc.kind in kinds for sc in scenarios())
    runs, _ = plan(b)
    assert len(runs) == b.size == 2 * len(commonroad_scenarios()) * 2
    assert {r.kind for r in runs} == {"normal"} and {r.commonroad_vehicle for r in runs} == {2, 3}
    spec = next(
        r for r in runs if r.maneuver == "double lane change 0.6 g 80 km/h" and r.commonroad_vehicle == 2
    )
    row, _ = run_one(spec, b)
    assert row["truth_completed"] and row["two_wheel_lift"] is None
    # steered for 0.6 g on the vehicle file, the truth's load transfer is far from the lift
    assert 0.4 < row["peak_abs_ltr"] < 0.7
    assert row["first_caution"] is None and row["first_warning"] is None
    assert abs(row["monitor_peak_ltr"] - row["peak_abs_ltr"]) < 0.05


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ('truth = "carsim"\n', r"battery.toml: truth must be one of 'ours', 'commonroad', got 'carsim'"),
        (
            'truth = "commonroad"\ncommonroad_vehicles = [4]\n',
            r"battery.toml: commonroad_vehicles must be among 1, 2, 3, got 4",
        ),
        (
            'truth = "commonroad"\nvehicles = ["tall_suv"]\n',
            r"battery.toml: vehicles is a key of the ours truth",
        ),
        (
            "commonroad_vehicles = [1]\n",
            r"battery.toml: commonroad_vehicles is a key of the commonroad truth",
        ),
        ('truth = "commonroad"\nmaneuvers = ["step"]\n', r"battery.toml: maneuvers of the commonroad truth"),
        ('truth = "commonroad"\nmismatch = [true]\n', r"battery.toml: mismatch must be \[false\]"),
        ('truth = "commonroad"\namplitudes_a = [-1.0]\n', r"battery.toml: amplitudes_a must be"),
        ('truth = "commonroad"\ndirections = ["up"]\n', r"battery.toml: directions must be among"),
    ],
)
def test_bad_commonroad_battery_is_refused_naming_the_field(tmp_path, text, match):
    with pytest.raises(BatteryError, match=match):
        Battery.from_toml(_write(tmp_path, text))


def test_shipped_commonroad_batteries_parse():
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "docs" / "batteries"
    check = Battery.from_toml(root / "commonroad_check.toml")
    assert set(check.commonroad_vehicles) == {2, 3} and 60 <= check.size <= 70
    assert Battery.from_toml(root / "commonroad_tune.toml").commonroad_vehicles == (1,)
    assert Battery.from_toml(root / "commonroad_small.toml").size <= 4
    normal = Battery.from_toml(root / "commonroad_normal.toml")
    assert normal.normal_driving and normal.commonroad_vehicles == (1, 2, 3) and normal.size == 42


def _row(index, lift, caution, peak, family="ours", warning=None, side=None, truth_side=None) -> dict:
    judged = judge_run(lift, None, caution, warning).as_dict()
    return {
        "index": index,
        "kind": "threshold",
        "speed_factor": 0.9,
        "near_threshold": False,
        "mismatched": False,
        "truth_family": family,
        "two_wheel_lift": lift,
        "rollover": None,
        "first_caution": caution,
        "first_warning": warning,
        "peak_abs_ltr": peak,
        "caution_score": 0.0,
        "warning_score": 0.0,
        **judged,
        "truth_lift_side": truth_side or ("none" if lift is None else "left"),
        "first_alert_side": side,
        "lead_share": None if judged["lead_time"] is None else judged["lead_time"] / 0.5,
        "time_available": None if lift is None else 0.5,
        "roll_estimate_rms_before_lift_deg": 0.1,
    }


def test_nuisance_and_near_miss_by_margin_at_the_edges():
    rows = [
        _row(0, None, 1.0, 0.5),  # alert, far from the lift: nuisance
        _row(1, None, 1.0, 0.8999),  # just below the margin: nuisance
        _row(2, None, 1.0, 0.9),  # exactly at the margin: near miss
        _row(3, None, None, 0.95),  # near miss, no alert
        _row(4, None, 1.0, 1.0),  # |LTR| 1 without a lift event: near miss (the lift is the event)
        _row(5, None, None, 0.3),  # below the margin, no alert
        _row(6, 2.0, 1.5, 1.0),  # lifts: neither
    ]
    s = summarise(pd.DataFrame(rows))
    assert s["below_margin_runs"] == 3 and s["nuisance_runs"] == 2
    assert s["nuisance_rate"] == pytest.approx(2 / 3)
    assert s["nuisance_peak_abs_ltr"] == [0.5, 0.9]  # rounded to 3 places
    assert s["near_miss_runs"] == 3 and s["near_miss_alert_runs"] == 2
    assert s["near_miss_alert_rate"] == pytest.approx(2 / 3)
    assert s["near_miss_peak_abs_ltr"] == [0.9, 1.0]
    assert s["no_lift_alert_rate"] == pytest.approx(4 / 6)


def test_figures_by_truth_family():
    rows = [
        _row(0, None, 1.0, 0.5, family="ours"),
        _row(1, 2.0, 1.8, 1.0, family="ours", warning=1.9, side="left", truth_side="left"),
        _row(2, 2.0, None, 1.0, family="commonroad", truth_side="right"),
        _row(3, 2.0, 1.9, 1.0, family="commonroad", side="left", truth_side="right"),
        _row(4, None, None, 0.95, family="commonroad"),
        _row(5, None, 3.0, 0.92, family="commonroad"),
    ]
    s = summarise(pd.DataFrame(rows))
    ours, cr = s["by_truth_family"]["ours"], s["by_truth_family"]["commonroad"]
    assert ours["runs"] == 2 and cr["runs"] == 4
    assert ours["nuisance_rate"] == 1.0 and ours["near_miss_alert_rate"] is None
    assert cr["nuisance_rate"] is None and cr["near_miss_alert_rate"] == 0.5
    assert ours["tip_up_detection_rate"] == 1.0 and cr["tip_up_detection_rate"] == 0.5
    assert ours["tip_up_warned_before_lift_rate"] == 1.0 and cr["tip_up_warned_before_lift_rate"] == 0.0
    assert ours["lift_side_named_rate"] == 1.0 and cr["lift_side_named_rate"] == 0.0
    assert cr["lift_side_runs"] == {"left": 0, "right": 2}
    assert s["lift_side_named_rate"] == pytest.approx(1 / 3)
    assert cr["lead_share_median"] == pytest.approx(0.2)
    # no monitor that names a side: no figure rather than zero
    plain = summarise(pd.DataFrame([{**r, "first_alert_side": None} for r in rows]))
    assert plain["lift_side_named_rate"] is None


def test_steer_onset_is_the_start_of_the_last_steering_before_the_lift():
    t = np.arange(0.0, 4.0, 0.01)
    hw = np.interp(t, [0.0, 1.0, 1.2, 2.0, 2.4, 4.0], [0.0, 0.0, 2.0, 2.0, -2.0, -2.0])
    assert steer_onset(t, hw, 1.5) == pytest.approx(1.0, abs=0.011)  # lift in the first hold
    assert steer_onset(t, hw, 2.8) == pytest.approx(2.0, abs=0.011)  # lift after the countersteer
    assert steer_onset(t, hw, 2.2) == pytest.approx(2.0, abs=0.011)  # lift during it
    assert steer_onset(t, hw, None) is None and steer_onset(t, hw, 0.5) is None


def test_small_commonroad_battery_end_to_end(tmp_path):
    battery = _write(
        tmp_path,
        'truth = "commonroad"\ncommonroad_vehicles = [1]\nmaneuvers = ["j-turn"]\namplitudes_a = [6.5]\n'
        "speeds_mph = [50]\nseeds = [1]\nduration_s = 2.0\n",
    )
    out = tmp_path / "ev"
    result = CliRunner().invoke(
        main, ["evaluate", "--battery", str(battery), "--out", str(out), "--workers", "1", "--json"]
    )
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    runs = pd.read_csv(out / "runs.csv")
    assert list(summary["by_truth_family"]) == ["commonroad"]
    assert summary["lift_runs"] == 1 and runs["truth_family"].tolist() == ["commonroad"]
    assert runs["truth_lift_side"].tolist() == ["left"] and runs["vehicle"].tolist() == ["commonroad1"]
    for key in (
        "nuisance_rate",
        "near_miss_alert_rate",
        "tip_up_warned_before_lift_rate",
        "lead_share_median",
    ):
        assert key in summary
    assert 0.0 < runs["time_available"].iloc[0] < 1.0
