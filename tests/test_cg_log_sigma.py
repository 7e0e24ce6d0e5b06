"""estimate-cg on a production car (no suspension sensors), from MDF and CAN logs, with a sigma
that carries what the log does not observe (issue 26)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover import simulate
from rollover.cli import main
from rollover.estimation.roll_regression import estimate_cg_height
from rollover.estimation.roll_sources import observer_roll, quasi_steady, resolve_roll_source
from rollover.estimation.runner import EstimationError
from rollover.maneuvers import standard as M
from rollover.monitor.cg_height_posterior import combine
from rollover.monitor.log_cg_height import LOG_CG_PRIORS, LogCgPriors, MonitorError, estimate_log_cg
from rollover.physics.mismatch import MismatchDraw
from rollover.physics.sensors import with_measurements
from rollover.units import DEG, KMH
from rollover.vehicle.record import load_vehicle

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parents[1] / "tools" / "validation"))

from _log_writers import can_signal_map, dbc_text, mdf_signal_map, write_can, write_mdf  # noqa: E402

PRODUCTION_DROPS = ["meas_susp_fl", "meas_susp_fr", "meas_susp_rr", "meas_susp_rl", "meas_tilt"]


@pytest.fixture(scope="module")
def thesis():
    return load_vehicle("thesis")


def _turn(truth, seed: int = 3) -> pd.DataFrame:
    """A steady turn (40 deg of handwheel, 60 km/h, 14 s, about 4 m/s^2) at a held speed."""
    return with_measurements(
        simulate(truth, M.constant_steer(40 * DEG, duration=14), 60 * KMH).table, seed=seed
    )


@pytest.fixture(scope="module")
def roof_turn(thesis):
    """The sedan with 250 kg on the roof (0.6 m above the CG: 0.775 m, 14 % heavier) cornering at
    a held speed: no mass from the torques, no pitch."""
    truth = MismatchDraw(payload=250.0, payload_height=0.6).vehicle(thesis)
    return truth, _turn(truth)


@pytest.fixture(scope="module")
def raised_turn(thesis):
    """The sedan's CG 10 cm above the file's (0.80 m), its mass and stiffness the file's."""
    truth = MismatchDraw(cg_shift=0.1).vehicle(thesis)
    return truth, _turn(truth)


def _covered(est, h) -> float:
    """How many sigmas the final estimate is off the truth."""
    return abs(float(est["cg_height"].iloc[-1]) - h) / float(est["cg_height_sigma"].iloc[-1])


def test_a_roof_load_without_a_speed_change_is_within_three_sigma(thesis, roof_turn):
    truth, log = roof_turn
    h = truth.body.cg_height
    est = estimate_log_cg(log, thesis)
    assert est.attrs["roll_source"] == "suspension" and not est.attrs["mass_observed"]
    # the roll regression reads h m / m_file: +11 % high with a sigma of 2 cm, 4-5 sigma off (the
    # sigma estimate-cg printed before)
    reg = float(est["cg_height_regression"].iloc[-1])
    assert reg / h - 1 > 0.08
    assert abs(reg - h) > 3 * float(est["cg_height_regression_sigma"].iloc[-1])
    # combined with the mass prior (+-10 %) and the stiffness prior: covered, and not by a huge sigma
    # (measured: 0.755 +- 0.049 m against 0.775 m)
    assert _covered(est, h) < 3.0
    assert est["cg_height_sigma"].iloc[-1] / h < 0.10
    # the production car (no suspension sensors, no tilt channel) alike
    prod = estimate_log_cg(log.drop(columns=PRODUCTION_DROPS), thesis)
    assert prod.attrs["roll_source"] == "observer"
    assert _covered(prod, h) < 3.0 and prod["cg_height_sigma"].iloc[-1] / h < 0.10


def test_the_production_car_reads_a_raised_cg_from_the_imu_and_the_wheel_speed(thesis, raised_turn):
    truth, log = raised_turn
    h = truth.body.cg_height
    prod = log.drop(columns=PRODUCTION_DROPS)
    assert resolve_roll_source(prod.columns) == "observer"
    est = estimate_cg_height(prod, thesis, roll_source="auto")
    assert est.attrs["roll_source"] == "observer"
    assert "straight driving" in est.attrs["roll_source_detail"]
    # mass and stiffness are the file's, so the regression reads the CG height itself: within 3 %
    # (measured +-1.5 % on seeds 3-5; the file's 0.70 m is 12.5 % low; the monitor's EKF roll, told
    # the file, read 0.697 m: its roll is its model's)
    assert abs(est["cg_height"].iloc[-1] / h - 1) < 0.03
    assert abs(est["cg_height"].iloc[-1] - h) < 0.3 * abs(thesis.body.cg_height - h)
    combined = estimate_log_cg(prod, thesis)
    assert _covered(combined, h) < 3.0


def test_the_observer_roll_follows_the_truth_and_says_how(raised_turn):
    _, log = raised_turn
    roll, offset, how = observer_roll(log.drop(columns=PRODUCTION_DROPS))
    cornering = np.abs(log["ay"].to_numpy()) > 2.0
    steady = quasi_steady(log) & cornering
    assert steady.sum() > 0.8 * cornering.sum()  # the steady turn, but its first second
    err = roll[steady] - log["roll"].to_numpy()[steady]
    # the accelerometer's and the yaw gyro's offsets taken out over the first second's straight
    # driving: 0.2 deg RMS on a 3.7 deg roll (without: 0.6 deg and 1.7 deg of bias bounds)
    assert np.sqrt(np.mean(err**2)) < 0.25 * DEG
    assert 0.0 < offset < 0.3 * DEG and "straight driving" in how
    # without the straight driving: the sensors' bias bounds, and the sigma says so
    no_straight = log[log["t"] > 2.0].drop(columns=PRODUCTION_DROPS)
    _, bound, how = observer_roll(no_straight)
    assert bound > 0.5 * DEG and "not calibrated" in how


def test_the_roll_source_is_checked_by_name(thesis, raised_turn):
    _, log = raised_turn
    with pytest.raises(EstimationError, match="one of auto, suspension, observer"):
        resolve_roll_source(log.columns, "ekf")
    prod = log.drop(columns=PRODUCTION_DROPS)
    with pytest.raises(EstimationError, match="needs the four meas_susp_\\* columns.*meas_susp_fl"):
        resolve_roll_source(prod.columns, "suspension")
    with pytest.raises(EstimationError, match="observer' needs the log's meas_roll_rate"):
        resolve_roll_source(prod.drop(columns=["meas_roll_rate"]).columns, "observer")
    with pytest.raises(EstimationError, match="meas_yaw_rate"):
        resolve_roll_source(prod.drop(columns=["meas_yaw_rate"]).columns, "observer")
    assert resolve_roll_source(log.columns) == "suspension"
    assert resolve_roll_source(log.columns, "observer") == "observer"
    with pytest.raises(MonitorError, match="mass_std"):
        LogCgPriors(mass_std=-0.1)
    with pytest.raises(MonitorError, match="mass_min_updates"):
        LogCgPriors(mass_min_updates=0)


def test_cli_roll_source_option(tmp_path, raised_turn):
    truth, log = raised_turn
    prod = tmp_path / "prod.csv"
    log.drop(columns=PRODUCTION_DROPS).to_csv(prod, index=False)
    runner = CliRunner()
    out = str(tmp_path / "cg.csv")
    res = runner.invoke(
        main, ["estimate-cg", str(prod), "--vehicle", "thesis", "--out", out, "--roll-source", "x"]
    )
    assert res.exit_code == 2 and "'--roll-source'" in res.output
    res = runner.invoke(
        main, ["estimate-cg", str(prod), "--vehicle", "thesis", "--out", out, "--roll-source", "suspension"]
    )
    assert res.exit_code == 1 and "meas_susp_fl" in res.output and "Traceback" not in res.output
    res = runner.invoke(main, ["estimate-cg", str(prod), "--vehicle", "thesis", "--out", out, "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["roll_source"] == "observer" and "straight driving" in summary["roll_source_detail"]
    assert summary["mass_observed"] is False and summary["roll_stiffness_observed"] is False
    assert summary["pitch_cg_height_m"] is None
    h = truth.body.cg_height
    assert abs(summary["final_cg_height_m"] - h) < 3 * summary["final_cg_height_sigma_m"]
    assert abs(summary["regression_cg_height_m"] / h - 1) < 0.03
    res = runner.invoke(main, ["estimate-cg", str(prod), "--vehicle", "thesis", "--out", out])
    text = " ".join(res.output.split())
    assert res.exit_code == 0 and "roll from the observer" in text
    assert "no CG height from pitch" in text and "no mass from the log" in text
    cg = pd.read_csv(out)
    assert {"cg_height_regression", "cg_height_regression_sigma"} <= set(cg.columns)


@pytest.fixture(scope="module")
def short_drive(thesis):
    """8 s of a turn, the CG 10 cm up: small enough for the MDF and CAN writers."""
    truth = MismatchDraw(cg_shift=0.1).vehicle(thesis)
    log = with_measurements(simulate(truth, M.constant_steer(40 * DEG, duration=8), 60 * KMH).table, seed=5)
    return truth, log


def _json_cg(args) -> dict:
    res = CliRunner().invoke(main, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_estimate_cg_reads_mdf_and_can_through_a_signal_map(tmp_path, short_drive):
    pytest.importorskip("asammdf")
    pytest.importorskip("can")
    pytest.importorskip("cantools")
    truth, drive = short_drive
    csv = tmp_path / "drive.csv"
    drive.to_csv(csv, index=False)
    out = str(tmp_path / "cg.csv")
    ours = _json_cg(["estimate-cg", str(csv), "--vehicle", "thesis", "--out", out])
    mdf = write_mdf(drive, tmp_path / "drive.mf4")
    from_mdf = _json_cg(
        [
            "estimate-cg",
            str(mdf),
            "--signals",
            str(mdf_signal_map(tmp_path / "mdf.toml")),
            "--vehicle",
            "thesis",
        ]
        + ["--out", out]
    )
    dbc = tmp_path / "car.dbc"
    dbc.write_text(dbc_text())
    trace = write_can(drive, tmp_path / "drive.asc")
    from_can = _json_cg(
        [
            "estimate-cg",
            str(trace),
            "--signals",
            str(can_signal_map(tmp_path / "can.toml")),
            "--dbc",
            str(dbc),
        ]
        + ["--vehicle", "thesis", "--out", out]
    )
    for got in (from_mdf, from_can):
        assert got["roll_source"] == "suspension" and got["updates"] > 300
        # the same drive through another logger: the same estimate within its resampling
        assert got["final_cg_height_m"] == pytest.approx(ours["final_cg_height_m"], abs=0.01)
        assert got["regression_cg_height_m"] == pytest.approx(ours["regression_cg_height_m"], rel=0.02)
    res = CliRunner().invoke(
        main,
        [
            "estimate-cg",
            str(csv),
            "--vehicle",
            "thesis",
            "--out",
            out,
            "--map",
            "x=y",
            "--signals",
            str(mdf_signal_map(tmp_path / "m2.toml")),
        ],
    )
    assert res.exit_code == 1 and "--signals" in res.output
    est = _json_cg(
        [
            "estimate",
            str(mdf),
            "--signals",
            str(mdf_signal_map(tmp_path / "m3.toml")),
            "--observer",
            "dynamic",
            "--vehicle",
            "thesis",
            "--out",
            str(tmp_path / "e.csv"),
        ]
    )
    assert est["samples"] > 700


def test_the_fast_coverage_subset():
    """tools/validation/cg_coverage.py's battery on two seeds: every run within 3 sigma, the sigma
    under 10 %."""
    import cg_coverage

    rows = cg_coverage.battery([4, 7])
    m = cg_coverage.summarise(rows)
    assert m["coverage"] == 1.0, rows.to_string()
    assert m["median_sigma"] < 0.10 and m["rms_error"] < 0.10
    # the regression's own sigma did not carry the mass and the stiffness
    assert m["regression_coverage"] < 1.0


def test_the_monitors_combination_keeps_its_figures_and_covers_the_roof_load(thesis):
    """The monitor's combination (its own priors, monitor.settings) is not changed: its sigma already
    carries the mass and stiffness priors. On the 250 kg roof load's regression reading it covers."""
    from rollover.monitor import MonitorSettings

    s = MonitorSettings()
    c = s.cg_height_estimate
    post = combine(
        0.85, 0.018, 0.70, s.cg_height_std, s.mass_std, c.roll_stiffness_std, c.payload_height, c.model_std
    )
    assert abs(post.cg_height - 0.775) < 3 * post.sigma
    # the log priors' CG spread is the shift's and the payload's lift together
    assert LOG_CG_PRIORS.cg_height_std == pytest.approx(math.hypot(0.05, 0.6 * 0.10))


def test_the_monitor_learns_a_production_cars_cg_from_the_imu_not_from_its_model(thesis, raised_turn):
    """Without the suspension deflections the monitor's roll was its EKF's, its model's: fed to the
    regression it read 0.704 +- 0.015 m for this car at 0.800 m and narrowed the posterior on
    nothing. It now takes the kinematic roll of the IMU and the wheel speed in quasi-steady
    cornering (the same as estimate-cg's, sample by sample) and reads 0.792 m."""
    from rollover.monitor import MonitorSettings, RolloverMonitor, run_over

    truth, log = raised_turn
    h = truth.body.cg_height
    settings = MonitorSettings()
    prod = RolloverMonitor(thesis, settings)
    run_over(prod, log.drop(columns=PRODUCTION_DROPS))
    tracker = prod.cg_tracker
    assert not tracker.suspension_seen and tracker.estimator.updates > 500
    assert abs(tracker.estimate[0] / h - 1) < 0.03
    post = tracker.posterior
    assert abs(post.cg_height - h) < 3 * post.sigma
    with_suspension = RolloverMonitor(thesis, settings)
    run_over(with_suspension, log)
    assert with_suspension.cg_tracker.suspension_seen
    assert abs(with_suspension.cg_tracker.estimate[0] / h - 1) < 0.03
    # the streaming observer against the whole log's
    from rollover.estimation.roll_sources import ObserverRollTracker

    online = ObserverRollTracker()
    z = log.drop(columns=PRODUCTION_DROPS)
    rolls = np.array(
        [
            online.step(r.t, r.meas_ay, r.meas_vx, r.meas_yaw_rate, r.meas_roll_rate, r.meas_handwheel)
            for r in z.itertuples()
        ]
    )
    offline, _, _ = observer_roll(z)
    steady = quasi_steady(z) & (np.abs(log["ay"].to_numpy()) > 2.0)
    assert np.sqrt(np.mean((rolls[steady] - offline[steady]) ** 2)) < 0.1 * DEG
