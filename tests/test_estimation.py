"""Sensors, logs, filters and observers, judged against the simulated truth."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

import _test_models as TM
from rollover import Road, simulate
from rollover.cli import main
from rollover.estimation import filters as F
from rollover.estimation import signals as S
from rollover.estimation.cg_height import CgHeightEstimator, RlsSettings
from rollover.estimation.complementary import DynamicObserver
from rollover.estimation.runner import estimate
from rollover.io.logs import LogError, normalise, read_log
from rollover.maneuvers import standard as M
from rollover.models.roll_plane import RollPlaneParams
from rollover.physics.sensors import DEFAULT_SENSORS, SensorSpec, measure, with_measurements
from rollover.units import DEG, GRAVITY, KMH


@pytest.fixture(scope="module")
def sine_log(sedan, sedan_reference):
    r = simulate(sedan, M.sine_with_dwell(3 * sedan_reference), 80 * KMH)
    return with_measurements(r.table, seed=11)


# -- filters against filterpy -----------------------------------------------------------------


def _pendulum_data(n=120, dt=0.02, seed=1):
    args = TM.filter_args(np.array([GRAVITY, 0.3, 1.0]))
    rng = np.random.default_rng(seed)
    x = np.array([1.0, 0.0])
    zs = []
    for _ in range(n):
        x = TM.pendulum_fx(x, dt, args)
        zs.append(TM.pendulum_hx(x, args) + rng.normal(0, 0.05, 2))
    return args, dt, zs


def test_ekf_matches_filterpy():
    from filterpy.kalman import ExtendedKalmanFilter

    args, dt, zs = _pendulum_data()
    q, r = np.diag([1e-5, 1e-4]), np.eye(2) * 0.05**2
    x, p = np.array([0.4, 0.0]), np.eye(2) * 0.5
    ref = ExtendedKalmanFilter(2, 2)
    ref.x, ref.P, ref.Q, ref.R = x.copy(), p.copy(), q, r
    for z in zs:
        jac = F.numerical_jacobian_f(TM.pendulum_fx, ref.x.copy(), dt, args)
        ref.x = TM.pendulum_fx(ref.x.copy(), dt, args)
        ref.P = jac @ ref.P @ jac.T + q
        ref.update(
            z,
            lambda s: F.numerical_jacobian_h(TM.pendulum_hx, s.copy(), args),
            lambda s: TM.pendulum_hx(s.copy(), args),
        )
        F.ekf_predict(TM.pendulum_fx, x, p, q, dt, args)
        F.ekf_update(TM.pendulum_hx, x, p, z, r, args, 1)
        np.testing.assert_allclose(x, ref.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(p, ref.P, rtol=0, atol=1e-9)


def test_ukf_matches_filterpy():
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    args, dt, zs = _pendulum_data()
    q, r = np.diag([1e-5, 1e-4]), np.eye(2) * 0.05**2
    pts = MerweScaledSigmaPoints(2, alpha=0.5, beta=2.0, kappa=0.0)
    ref = UnscentedKalmanFilter(
        2,
        2,
        dt,
        hx=lambda s: TM.pendulum_hx(s.copy(), args),
        fx=lambda s, d: TM.pendulum_fx(s.copy(), d, args),
        points=pts,
    )
    x, p = np.array([0.4, 0.0]), np.eye(2) * 0.5
    ref.x, ref.P, ref.Q, ref.R = x.copy(), p.copy(), q, r
    sig = np.zeros((5, 2))
    for z in zs:
        ref.predict()
        ref.update(z)
        F.ukf_predict(TM.pendulum_fx, x, p, q, dt, args, 0.5, 2.0, 0.0, sig)
        F.ukf_update(TM.pendulum_hx, x, p, z, r, args, 0.5, 2.0, 0.0, sig)
        np.testing.assert_allclose(x, ref.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(p, ref.P, rtol=0, atol=1e-9)


def test_iterated_ekf_equals_ekf_on_a_linear_measurement_and_lowers_the_map_cost_otherwise():
    # linear measurement: relinearising changes nothing
    a = np.array([[1.0, 0.01], [-0.02, 0.99]])
    args = TM.filter_args(np.array([1.0, 0.5]), a)
    x1, p1 = np.array([1.0, -1.0]), np.eye(2)
    x4, p4 = x1.copy(), p1.copy()
    F.ekf_update(TM.linear_hx, x1, p1, np.array([0.3]), np.array([[0.01]]), args, 1)
    F.ekf_update(TM.linear_hx, x4, p4, np.array([0.3]), np.array([[0.01]]), args, 4)
    np.testing.assert_allclose(x4, x1, atol=1e-12)
    np.testing.assert_allclose(p4, p1, atol=1e-12)
    # nonlinear measurement with a poor prior: the iterated update is a Gauss-Newton step on
    # the MAP cost, so it ends with a lower cost than the single EKF step
    args, _, _ = _pendulum_data(n=1)
    prior, cov = np.array([0.2, 0.0]), np.diag([0.5, 0.5])
    r = np.eye(2) * 0.01**2
    z = TM.pendulum_hx(np.array([1.2, 0.0]), args)

    def cost(x):
        dz = z - TM.pendulum_hx(x, args)
        dx = x - prior
        return dz @ np.linalg.solve(r, dz) + dx @ np.linalg.solve(cov, dx)

    x_ekf, x_iekf = prior.copy(), prior.copy()
    F.ekf_update(TM.pendulum_hx, x_ekf, cov.copy(), z, r, args, 1)
    F.ekf_update(TM.pendulum_hx, x_iekf, cov.copy(), z, r, args, 6)
    assert cost(x_iekf) < 0.5 * cost(x_ekf)
    assert abs(x_iekf[0] - 1.2) < abs(x_ekf[0] - 1.2)


def test_ekf_on_a_linear_system_is_the_kalman_filter():
    a = np.array([[1.0, 0.01], [-0.02, 0.99]])
    h = np.array([1.0, 0.5])
    args = TM.filter_args(h, a)
    q, r = np.diag([1e-4, 4e-4]), np.array([[0.01]])
    rng = np.random.default_rng(4)
    x, p = np.array([1.0, -1.0]), np.eye(2)
    xk, pk = x.copy(), p.copy()
    truth = np.array([0.3, 0.2])
    for _ in range(200):
        truth = a @ truth + rng.normal(0, [0.01, 0.02])
        z = np.array([h @ truth + rng.normal(0, 0.1)])
        F.ekf_predict(TM.linear_fx, x, p, q, 0.01, args)
        F.ekf_update(TM.linear_hx, x, p, z, r, args, 1)
        # the textbook Kalman filter
        xk = a @ xk
        pk = a @ pk @ a.T + q
        s = h @ pk @ h + r[0, 0]
        gain = pk @ h / s
        xk = xk + gain * (z[0] - h @ xk)
        i_kh = np.eye(2) - np.outer(gain, h)
        pk = i_kh @ pk @ i_kh.T + np.outer(gain, gain) * r[0, 0]
        np.testing.assert_allclose(x, xk, atol=1e-8)
        np.testing.assert_allclose(p, pk, atol=1e-8)


def test_missing_measurements_are_skipped():
    args, dt, zs = _pendulum_data(n=3)
    x, p = np.array([0.4, 0.0]), np.eye(2) * 0.5
    before = (x.copy(), p.copy())
    used = F.ekf_update(TM.pendulum_hx, x, p, np.array([np.nan, np.nan]), np.eye(2), args, 1)
    assert used == 0 and np.array_equal(x, before[0]) and np.array_equal(p, before[1])
    used = F.ekf_update(TM.pendulum_hx, x, p, np.array([zs[0][0], np.nan]), np.eye(2) * 0.01, args, 1)
    assert used == 1 and np.all(np.isfinite(x))


def test_covariance_guard_repairs_indefinite_matrix():
    p = np.array([[1.0, 2.0], [2.0, 1.0]])  # eigenvalues 3 and -1
    assert F.guard_covariance(p, 1e-9)
    assert np.all(np.linalg.eigvalsh(p) >= 1e-9 - 1e-15)
    good = np.eye(2)
    assert not F.guard_covariance(good, 1e-9)


# -- observers against the truth ---------------------------------------------------------------


@pytest.mark.parametrize(
    "observer,limit_deg", [("dynamic", 0.5), ("ekf", 0.1), ("thesis", 0.15), ("ukf", 0.1), ("ekf-full", 0.05)]
)
def test_observer_tracks_roll_of_the_full_car(sedan, sine_log, observer, limit_deg):
    est = estimate(sine_log.drop(columns=["roll"]), observer, sedan)
    err = est["roll"].to_numpy() - sine_log["roll"].to_numpy()
    assert math.degrees(np.sqrt(np.mean(err**2))) < limit_deg
    assert np.all(np.isfinite(est[["roll", "roll_rate", "ay", "yaw_rate", "vx"]].to_numpy()))


def test_observers_converge_from_a_wrong_initial_state(sedan, sine_log):
    z = S.measurement_matrix(sine_log)
    t = sine_log["t"].to_numpy()
    obs = DynamicObserver(RollPlaneParams.from_vehicle(sedan))
    obs.state[0] = 5 * DEG  # start 5 deg off
    errs = []
    for k in range(len(t)):
        obs.step(t[k], z[k])
        errs.append(abs(obs.roll - sine_log["roll"].iloc[k]))
    assert errs[0] > 4 * DEG and max(errs[-100:]) < 1.0 * DEG
    from rollover.estimation.model_observers import SeparatedKalmanObserver

    ekf = SeparatedKalmanObserver(sedan)
    errs = []
    for k in range(len(t)):
        ekf.step(t[k], z[k])
        if k == 0:
            ekf.x[11] = 5 * DEG  # wrong roll after the first sample
        errs.append(abs(ekf.roll - sine_log["roll"].iloc[k]))
    assert max(errs[-300:]) < 0.3 * DEG


def test_gyro_bias_makes_integration_drift_but_not_the_dynamic_observer(sedan, sedan_reference):
    r = simulate(sedan, M.constant_steer(sedan_reference, duration=30.0), 80 * KMH)
    sensors = dict(DEFAULT_SENSORS)
    sensors["roll_rate"] = SensorSpec("roll_rate_body", noise=0.2 * DEG, bias=0.0)
    log = with_measurements(r.table, sensors, seed=2)
    log["meas_roll_rate"] += 1.0 * DEG  # a 1 deg/s bias
    truth = log["roll"].to_numpy()
    drift = estimate(log, "integrator", sedan)["roll"].to_numpy() - truth
    dyn = estimate(log, "dynamic", sedan)
    assert abs(drift[-1]) > 25 * DEG  # 1 deg/s for 30 s
    err = dyn["roll"].to_numpy() - truth
    assert np.abs(err[-500:]).max() < 0.5 * DEG
    assert dyn["gyro_bias"].iloc[-1] == pytest.approx(1.0 * DEG, abs=0.2 * DEG)
    # the paper's form (no bias estimate) settles at b / k
    paper = estimate(log, "dynamic", sedan, estimate_bias=False, gain=1.0)
    assert np.abs(paper["roll"].to_numpy() - truth)[-200:].mean() == pytest.approx(1.0 * DEG / 1.0, rel=0.3)


def test_rls_recovers_a_known_height():
    params = RollPlaneParams(2000.0, 800.0, 0.8, 150000.0, 10000.0, 1.5, 1.5)
    rng = np.random.default_rng(0)
    rls = CgHeightEstimator(
        params, RlsSettings(formulation=1, forgetting=0.995, prior=0.5, prior_covariance=1.0)
    )
    h_true = 0.8
    for k in range(3000):
        a_y = 4.0 + 2.0 * math.sin(0.01 * k)
        # the steady-state roll of (26) for that a_y, and exact data
        roll = RollPlaneParams(2000.0, 800.0, h_true, 150000.0, 10000.0, 1.5, 1.5).steady_state_roll(
            a_y, exact=True
        )
        rls.step(0.01 * k, roll + rng.normal(0, 1e-5), 0.0, a_y)
    assert rls.cg_height == pytest.approx(h_true, rel=1e-3)


def test_rls_holds_the_prior_while_driving_straight():
    params = RollPlaneParams.table_i()
    rls = CgHeightEstimator(params, RlsSettings(prior=0.6))
    for k in range(100):
        assert rls.step(0.01 * k, 0.0, 0.0, 0.1) == 0.6
    assert rls.updates == 0


# -- sensors and logs ------------------------------------------------------------------------------


def test_sensor_log_is_seeded_and_sane(sedan_fishhook):
    a = measure(sedan_fishhook.table, seed=5)
    b = measure(sedan_fishhook.table, seed=5)
    c = measure(sedan_fishhook.table, seed=6)
    pd.testing.assert_frame_equal(a, b)
    assert not a.equals(c)
    assert np.allclose(np.diff(a["t"]), 0.01)
    truth = np.interp(a["t"], sedan_fishhook.table["t"], sedan_fishhook.table["susp_defl_fl"])
    assert np.std(a["meas_susp_fl"] - truth) == pytest.approx(0.5e-3, rel=0.2)


def test_accelerometer_and_tilt_read_the_bank_at_rest(sedan):
    r = simulate(sedan, M.Maneuver("parked"), 0.0, Road.constant(bank=10 * DEG), duration=3.0)
    quiet = {k: SensorSpec(v.truth) for k, v in DEFAULT_SENSORS.items()}  # noiseless
    log = with_measurements(r.table, quiet, seed=0)
    last = log.iloc[-1]
    assert last["meas_tilt"] == pytest.approx(10 * DEG + last["roll"], abs=0.05 * DEG)
    assert last["meas_ay"] == pytest.approx(GRAVITY * math.sin(10 * DEG + last["roll"]), rel=1e-3)


def test_dropouts_blank_the_signal(sedan_fishhook):
    sensors = {"ay": SensorSpec("ay_body", noise=0.05, dropout_rate=1.0, dropout_length=0.2)}
    log = measure(sedan_fishhook.table, sensors, seed=1)
    assert log["meas_ay"].isna().mean() > 0.05


def test_log_mapping_units_and_errors(tmp_path):
    df = pd.DataFrame({"Time": [0.0, 0.01, 0.02], "RollRate": [0.0, 10.0, 20.0], "LatAcc": [0.0, 0.1, 0.2]})
    out = normalise(
        df,
        {"t": "Time", "meas_roll_rate": "RollRate", "meas_ay": "LatAcc"},
        {"meas_roll_rate": "deg/s", "meas_ay": "g"},
    )
    assert out["meas_roll_rate"].iloc[2] == pytest.approx(20 * DEG)
    assert out["meas_ay"].iloc[2] == pytest.approx(0.2 * GRAVITY)
    with pytest.raises(LogError, match="not strictly increasing at line 4"):
        normalise(pd.DataFrame({"t": [0.0, 0.1, 0.1], "meas_ay": [0, 0, 0]}))
    with pytest.raises(LogError, match="no time column"):
        normalise(pd.DataFrame({"x": [0.0, 0.1]}))
    with pytest.raises(LogError, match="declare its unit"):
        normalise(pd.DataFrame({"t": [0.0, 0.1], "meas_roll_rate": [0.0, 45.0]}))
    with pytest.raises(LogError, match="unknown unit"):
        normalise(df, {"t": "Time"}, {"Time": "furlongs"})
    with pytest.raises(LogError, match="non-numeric value"):
        normalise(pd.DataFrame({"t": [0.0, 0.1], "meas_ay": ["0", "abc"]}))
    with pytest.raises(LogError, match="missing column"):
        normalise(pd.DataFrame({"t": [0.0, 0.1]}), required=("meas_ay",))
    with pytest.raises(LogError, match="no such file"):
        read_log(tmp_path / "nope.csv")


@settings(max_examples=80, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=3)),
            st.floats(allow_nan=True, allow_infinity=True),
        ),
        max_size=6,
    )
)
def test_any_log_normalises_or_raises_log_error(rows):
    df = pd.DataFrame(rows, columns=["t", "meas_ay"]) if rows else pd.DataFrame({"t": [], "meas_ay": []})
    try:
        out = normalise(df)
    except LogError:
        return
    assert np.all(np.diff(out["t"]) > 0) and np.all(np.isfinite(out["t"]))


def test_cli_estimate_and_estimate_cg(tmp_path, sine_log):
    log = tmp_path / "log.csv"
    sine_log.to_csv(log, index=False)
    runner = CliRunner()
    out = tmp_path / "est.csv"
    res = runner.invoke(
        main,
        ["estimate", str(log), "--vehicle", "thesis", "--observer", "dynamic", "--out", str(out), "--json"],
    )
    assert res.exit_code == 0, res.output
    cols = pd.read_csv(out).columns
    assert {"t", "roll", "roll_rate", "ay", "yaw_rate", "vx"} <= set(cols)
    res = runner.invoke(
        main, ["estimate-cg", str(log), "--vehicle", "thesis", "--out", str(tmp_path / "cg.csv"), "--json"]
    )
    assert res.exit_code == 0, res.output
    cg = pd.read_csv(tmp_path / "cg.csv")
    assert list(cg.columns)[:3] == ["t", "cg_height", "cg_height_sigma"] and cg["cg_height"].notna().all()
    # the README's example: a sine with dwell barely informs it, but the value stays plausible
    assert 0.3 <= cg["cg_height"].min() and cg["cg_height"].max() <= 1.7 and cg["valid"].all()
    bad = tmp_path / "bad.csv"
    bad.write_text("t,meas_roll_rate\n0,0\n0,1\n")
    res = runner.invoke(main, ["estimate", str(bad), "--observer", "integrator", "--out", str(out)])
    assert res.exit_code != 0 and "not strictly increasing" in res.output
    res = runner.invoke(
        main,
        [
            "estimate",
            str(log),
            "--vehicle",
            "thesis",
            "--observer",
            "kinematic",
            "--out",
            str(out),
            "--map",
            "meas_tilt=nope",
        ],
    )
    assert res.exit_code != 0 and "not found" in res.output


def test_thesis_observer_takes_bank_and_grade_as_known_inputs(sedan, sedan_reference):
    road = Road.constant(bank=5 * DEG, grade=4 * DEG)
    r = simulate(sedan, M.constant_steer(sedan_reference, start=1.0, duration=6.0), 70 * KMH, road)
    log = with_measurements(r.table, seed=9)
    truth = log["roll"].to_numpy()
    known = log.drop(columns=["roll"]).assign(road_bank=5 * DEG, road_grade=4 * DEG)
    est = estimate(known, "thesis", sedan)
    err = est["roll"].to_numpy() - truth
    assert math.degrees(np.sqrt(np.mean(err[200:] ** 2))) < 0.2


def test_chunked_estimation_equals_the_whole_log(tmp_path, sedan, sine_log):
    from rollover.estimation.runner import estimate_stream
    from rollover.io.logs import iter_log

    path = tmp_path / "log.csv"
    sine_log.to_csv(path, index=False)
    whole = estimate(read_log(path), "dynamic", sedan)
    parts = pd.concat(
        list(estimate_stream(iter_log(path, chunk_rows=97), "dynamic", sedan)), ignore_index=True
    )
    pd.testing.assert_frame_equal(parts, whole)
