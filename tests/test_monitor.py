"""The streaming monitor: warnings against simulated truth, degraded sensors, replay, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover import simulate
from rollover.cli import main
from rollover.jobs.log_run import read_sample, sample_log_path
from rollover.maneuvers import standard as M
from rollover.monitor import MonitorError, MonitorSettings, RolloverMonitor, replay
from rollover.physics.indices import time_to_threshold
from rollover.physics.road import Road
from rollover.physics.sensors import with_measurements
from rollover.standards.procedures import build, reference_steer_angle

MPH = 0.44704
DEG = math.pi / 180


@pytest.fixture(scope="module")
def sample_log():
    return read_sample()


@pytest.fixture(scope="module")
def sample_replay(suv, sample_log):
    return replay(sample_log, suv)


def test_ttr_on_a_constructed_trajectory():
    """Roll rising linearly at 10 deg/s from 20 deg crosses 45 deg at exactly 2.5 s."""
    t = np.linspace(0.0, 4.0, 401)
    roll = (20 + 10 * t) * DEG
    assert time_to_threshold(t, roll, 45 * DEG) == pytest.approx(2.5, abs=1e-9)
    assert time_to_threshold(t, -roll, 45 * DEG) == pytest.approx(2.5, abs=1e-9)  # either side
    assert time_to_threshold(t, roll, 70 * DEG) == math.inf


def test_ltr_is_exactly_one_at_two_wheel_lift(suv):
    """In simulation |LTR| reaches 1 exactly when a side's tires lift, and not before."""
    speed = 50 * MPH
    res = simulate(suv, build("fishhook", suv, speed), speed, duration=4.0)
    df = res.table
    left = np.maximum(df["tire_defl_fl"], df["tire_defl_rl"]).to_numpy()
    right = np.maximum(df["tire_defl_fr"], df["tire_defl_rr"]).to_numpy()
    lifted = (left <= 0) | (right <= 0)
    ltr = df["ltr"].abs().to_numpy()
    assert lifted.any()
    np.testing.assert_allclose(ltr[lifted], 1.0, atol=1e-12)
    assert ltr[~lifted].max() < 1.0


def test_the_sample_fishhook_is_warned_before_the_wheels_lift(sample_replay, sample_log, suv):
    levels = sample_replay["level"]
    t = sample_replay["t"].to_numpy()
    first_warning = t[(levels == "warning").to_numpy()].min()
    lift = t[(sample_log["ltr"].abs() >= 1 - 1e-9).to_numpy()].min()
    rollover = t[(sample_log["roll"].abs() >= suv.critical_roll).to_numpy()].min()
    assert first_warning < lift < rollover
    # issue 11: the warning comes from the ensemble's probability, before the nominal (held)
    # prediction itself sees the rollover; once it does, its time to rollover is the actual
    # one within 0.5 s
    assert lift - first_warning > 0.3
    k = int(np.flatnonzero(np.isfinite(sample_replay["ttr"].to_numpy()))[0])
    assert sample_replay["ttr"].iloc[k] == pytest.approx(rollover - t[k], abs=0.5)
    # the estimate follows the truth
    err = sample_replay["roll"].to_numpy() - sample_log["roll"].to_numpy()
    assert np.sqrt(np.mean(err**2)) < 0.5 * DEG
    assert set(levels) <= {"none", "caution", "warning"}


def test_no_warning_without_rollover(suv):
    """A fishhook below the tip-up speed: no warning, no probability."""
    speed = 35 * MPH
    res = simulate(suv, build("fishhook", suv, speed), speed, duration=6.0, dt=1e-3, record_every=10)
    out = replay(with_measurements(res.table, seed=3), suv)
    assert res.events["two_wheel_lift"] is None
    assert (out["level"] != "warning").all()
    assert out["probability"].max() < 0.5


def test_replay_is_deterministic(sample_log, sample_replay, suv):
    again = replay(sample_log, suv)
    pd.testing.assert_frame_equal(again, sample_replay)


def test_left_and_right_fishhooks_warn_at_the_same_time(suv):
    """Mirror symmetry through the whole chain: sensors (same seed), EKF, predictor."""
    speed = 50 * MPH
    firsts = []
    for direction in ("left", "right"):
        man = build("fishhook", suv, speed, direction=direction)
        res = simulate(suv, man, speed, duration=3.0, dt=1e-3, record_every=10)
        out = replay(with_measurements(res.table, seed=0), suv)
        firsts.append(out["t"][out["level"] == "warning"].min())
    assert firsts[0] == pytest.approx(firsts[1], abs=0.05)


def test_degraded_log_runs_with_flags_and_no_nan(sample_log, suv):
    """NaN bursts, a stuck sensor and a dropout: flagged unhealthy, no NaN anywhere, and the
    rollover still warned before the lift."""
    log = sample_log.copy()
    log.loc[50:60, "meas_ay"] = np.nan  # NaN burst
    log.loc[80:160, "meas_roll_rate"] = log.loc[80, "meas_roll_rate"]  # stuck gyro
    log.loc[100:103, "meas_susp_fl"] = 5.0  # out of range
    log = log.drop(index=range(30, 40)).reset_index(drop=True)  # 0.1 s dropout
    out = replay(log, suv)
    numeric = out.select_dtypes("number")
    assert not numeric.isna().any().any()
    assert not out["ok_ay"].iloc[40:51].any()
    stuck = out["ok_roll_rate"].to_numpy()
    assert not stuck[130:150].any() and stuck[:70].all()
    assert not out["ok_susp_fl"].iloc[90:94].any()
    lift = log["t"][log["ltr"].abs() >= 1 - 1e-9].min()
    assert out["t"][out["level"] == "warning"].min() < lift


def test_long_gap_restarts_the_observer_and_flags_it(suv):
    mon = RolloverMonitor(suv)
    z = {"vx": 20.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0, "handwheel": 0.0}
    mon.update(0.0, z)
    mon.update(0.01, z)
    status = mon.update(2.0, z)
    assert status.dropout
    assert not mon.update(2.01, z).dropout


def test_monitor_rejects_bad_input(suv):
    mon = RolloverMonitor(suv)
    mon.update(0.0, {"vx": 20.0})
    with pytest.raises(MonitorError, match="time must increase"):
        mon.update(0.0, {"vx": 20.0})
    with pytest.raises(MonitorError, match="unknown measurement"):
        mon.update(0.1, {"speed": 20.0})
    with pytest.raises(MonitorError, match="entries"):
        mon.update(0.2, [1.0, 2.0])
    with pytest.raises(MonitorError, match="finite"):
        mon.update(math.nan, {"vx": 20.0})
    with pytest.raises(MonitorError, match="caution_probability"):
        MonitorSettings(caution_probability=1.5)
    with pytest.raises(MonitorError, match=r"^\[monitor\]: unknown key\(s\) horizn; known: alert_hold, "):
        MonitorSettings.from_dict({"horizn": 2.0})
    with pytest.raises(MonitorError, match="bank"):
        MonitorSettings(bank="guess")
    with pytest.raises(MonitorError, match="horizon"):
        MonitorSettings(horizon=-2.0)
    with pytest.raises(MonitorError, match="dt"):
        MonitorSettings(dt=0.0)
    with pytest.raises(MonitorError, match="observer"):
        MonitorSettings(observer="crystal-ball")


@settings(max_examples=40, deadline=None)
@given(
    st.fixed_dictionaries(
        {
            "vx": st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True)),
            "ay": st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True)),
            "roll_rate": st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True)),
            "susp_fl": st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True)),
        }
    )
)
def test_any_reading_gives_a_finite_status(suv, reading):
    mon = RolloverMonitor(suv)
    good = {"vx": 20.0, "ay": 0.1, "yaw_rate": 0.0, "roll_rate": 0.0, "handwheel": 0.0}
    mon.update(0.0, good)
    s = mon.update(0.01, reading)
    s = mon.update(0.02, good)
    for value in (s.roll, s.roll_rate, s.ltr, s.probability, s.bank):
        assert math.isfinite(value)
    assert s.level in ("none", "caution", "warning")


def test_bank_estimate_on_a_banked_road(sedan):
    """Straight on a 10 deg bank: the monitor finds the bank from tilt minus suspension roll,
    within the bound the yaw gyro's bias sets: v * bias / g = 2.5 deg at 25 m/s and the
    sensor model's largest bias, 1 deg/s (docs/evaluation.md)."""
    bound = 25.0 * 1.0 * DEG / 9.81
    res = simulate(sedan, M.straight(6.0), 25.0, Road.constant(bank=10 * DEG), dt=1e-3, record_every=10)
    out = replay(with_measurements(res.table, seed=2), sedan)
    assert out["bank"].iloc[-1] == pytest.approx(10 * DEG, abs=bound)
    flat = replay(
        with_measurements(simulate(sedan, M.straight(3.0), 25.0, record_every=10).table, seed=2), sedan
    )
    assert abs(flat["bank"].iloc[-1]) < bound


def test_run_command_on_the_sample(tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(main, ["run", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    for key in (
        "first_caution_s",
        "first_warning_s",
        "predicted_two_wheel_lift_s",
        "two_wheel_lift_s",
        "rollover_s",
        "lead_time_caution_s",
        "lead_time_warning_s",
        "first_alert_s",
    ):
        assert key in summary
    assert summary["lead_time_warning_s"] > 0
    assert summary["first_alert_s"] == min(summary["first_caution_s"], summary["first_warning_s"])
    table = pd.read_csv(out / "monitor.csv")
    for col in ("t", "roll", "roll_rate", "ltr", "ttr", "probability", "probability_lift", "level"):
        assert col in table.columns
    assert set(table["level"]) <= {"none", "caution", "warning"}
    assert json.loads((out / "summary.json").read_text()) == summary
    assert (out / "monitor.png").stat().st_size > 10_000


def test_run_command_reports_a_bad_log(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,meas_ay\n0,1\n0,2\n")
    result = CliRunner().invoke(main, ["run", str(bad), "--out", str(tmp_path / "o")])
    assert result.exit_code != 0
    assert "Error" in result.output and "Traceback" not in result.output


def test_sample_log_is_bundled():
    assert sample_log_path().exists()


def test_online_cg_height_follows_a_higher_cg(sedan):
    """With the online estimate on, a steady turn of a truth whose CG is 10 cm higher than the
    file's brings the predictor's CG height within 4 % of the truth (the log estimator's RLS on
    the suspension roll, docs/estimation.md; ``combine = false``: read as the CG height at the
    file's mass and stiffness, which this truth has), and the ensemble's CG members spread over
    the estimate's sigma, narrower than the fixed prior's 5 cm, where ``member_std_floor`` lets
    them (by default they keep the file's tolerance as a floor). Combined with the mass and
    stiffness priors (the default) the CG moves part of the way: the rest of what the roll
    showed may be a softer or heavier car."""
    from rollover.monitor import CgHeightSettings, run_over

    man = M.constant_steer(40 * DEG, duration=10.0)
    truth_vehicle = sedan.with_changes(body={"cg_height": sedan.body.cg_height + 0.10})
    res = simulate(truth_vehicle, man, 60 / 3.6, dt=1e-3, record_every=10)
    log = with_measurements(res.table, seed=4)
    # the predictors at the estimate itself (no alerts' margin: its own test is below)
    combined = RolloverMonitor(
        sedan, MonitorSettings(cg_height_online=True, cg_height_estimate=CgHeightSettings(margin_sigmas=0.0))
    )
    run_over(combined, log)
    raw = CgHeightSettings(combine=False, member_std_floor=0.0, margin_sigmas=0.0)
    mon = RolloverMonitor(sedan, MonitorSettings(cg_height_online=True, cg_height_estimate=raw))
    run_over(mon, log)
    assert sedan.body.cg_height + 0.01 < combined.cg_height < mon.cg_height
    assert mon.status.cg_height == mon.cg_height
    h = truth_vehicle.body.cg_height
    assert abs(mon.cg_height - h) / h < 0.04
    sigma = mon.cg_tracker.sigma
    assert sigma < MonitorSettings().cg_height_std
    spread = mon.ensemble.spread * sigma
    assert mon.ensemble.high.vehicle.body.cg_height == pytest.approx(mon.cg_height + spread)
    # by default the members keep the file's tolerance as their least spread
    floor = combined.ensemble.spread * MonitorSettings().cg_height_std
    assert combined.ensemble.high.vehicle.body.cg_height == pytest.approx(combined.cg_height + floor)


def test_online_cg_height_holds_the_file_through_a_violent_maneuver(sedan):
    """A sine with dwell that lifts wheels carries few informative samples: the online CG
    stays near the file's (within 5 cm of it) instead of running off."""
    from rollover.monitor import run_over

    a = reference_steer_angle(sedan)
    res = simulate(sedan, M.sine_with_dwell(3 * a, duration=8.0), 80 / 3.6, dt=1e-3, record_every=10)
    mon = RolloverMonitor(sedan, MonitorSettings(cg_height_online=True))
    run_over(mon, with_measurements(res.table, seed=4))
    assert abs(mon.cg_tracker.posterior.cg_height - sedan.body.cg_height) < 0.05
    # and the alerts' margin on top of it stays a few centimetres
    assert 0.0 <= mon.cg_height - mon.cg_tracker.posterior.cg_height < 0.1


def test_the_cg_margin_decides_conservatively_and_reports_calibrated(sample_log, suv):
    """``margin_sigmas = k``: the levels are decided by predictors at the posterior CG plus k
    posterior sigmas (the CG members spread about it), the reported probabilities by an
    ensemble at the posterior mean; the estimate handed on stays the posterior's. On the
    sample fishhook the margin warns earlier, a warning is on exactly when the deciding
    probability reaches the threshold, and the reported probabilities are the mean's (those of
    a monitor without the margin, within what the wider-open gate moves), well below the
    deciding ones. k = 0 is the posterior mean itself, with one ensemble."""
    from rollover.estimation import signals as S
    from rollover.monitor import CgHeightSettings

    prior = (suv.body.cg_height - 0.03, 0.02)  # a drive so far that read the CG 3 cm low

    def monitor(k):
        estimate = CgHeightSettings(margin_sigmas=k)
        settings = MonitorSettings(cg_height_online=True, cg_height_estimate=estimate)
        return RolloverMonitor(suv, settings, cg_height_prior=prior)

    mean, margin = monitor(0.0), monitor(2.0)
    post = mean.cg_tracker.posterior
    assert mean.cg_height == pytest.approx(post.cg_height) and mean.calibration is None
    assert margin.cg_height == pytest.approx(post.cg_height + 2.0 * post.sigma)
    assert margin.cg_height > mean.cg_height + 0.01  # a margin that matters: more than a centimetre
    assert margin.calibration.cg_height == pytest.approx(post.cg_height)
    spread = margin.ensemble.spread * max(post.sigma, CgHeightSettings().member_std_floor)
    assert margin.ensemble.high.vehicle.body.cg_height == pytest.approx(margin.cg_height + spread)
    levels = {"mean": [], "margin": []}
    reported = {"mean": [], "margin": []}
    deciding = []
    threshold = MonitorSettings().warning_probability
    for t, z in zip(sample_log["t"].to_numpy(), S.measurement_matrix(sample_log), strict=True):
        for name, mon in (("mean", mean), ("margin", margin)):
            status = mon.update(float(t), z)
            levels[name].append(status.raw_level)  # the raw decision (the latch holds past it)
            reported[name].append(status.probability)
        deciding.append(margin.decision_probability)
        assert (levels["margin"][-1] == "warning") == (deciding[-1] >= threshold)
    assert margin.cg_height_prior == mean.cg_height_prior  # the estimate does not see the margin
    first = {k: v.index("warning") for k, v in levels.items()}
    assert first["margin"] < first["mean"]
    a, b, d = (np.array(v) for v in (reported["mean"], reported["margin"], deciding))
    assert np.mean(np.abs(b - a)) < 0.03
    assert d.sum() > 1.15 * b.sum()
    with pytest.raises(MonitorError, match="margin_sigmas"):
        CgHeightSettings(margin_sigmas=-1.0)
    with pytest.raises(MonitorError, match="margin_sigmas"):
        CgHeightSettings(margin_sigmas=math.nan)


def test_the_nominal_prediction_survives_the_ensemble(sample_log, suv):
    """After a sample whose ensemble ran, the predictor still holds the nominal trajectory:
    re-running the nominal prediction from the same estimate gives the same roll."""
    from rollover.estimation import signals as S

    mon = RolloverMonitor(suv)
    z_all = S.measurement_matrix(sample_log)
    checked = 0
    for t, z in zip(sample_log["t"].to_numpy(), z_all, strict=True):
        status = mon.update(float(t), z)
        if status.probability > 0 and checked < 5:
            kept = mon.predictor.roll[: mon.predictor.rows].copy()
            x = mon.observer.full_state(z)
            ttr, _, _ = mon.predictor.predict(x, *mon._inputs(status.bank))
            np.testing.assert_array_equal(mon.predictor.roll[: mon.predictor.rows], kept)
            assert ttr == status.ttr or (math.isinf(ttr) and math.isinf(status.ttr))
            checked += 1
    assert checked == 5
