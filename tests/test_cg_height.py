"""The CG-height estimator against the simulated truth, and its guards."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover import simulate
from rollover.cli import main
from rollover.estimation.cg_height import ACCEL_FILTERED, CgHeightEstimator, RlsSettings, loaded_roll_inertia
from rollover.estimation.mass import effective_radii, estimate_mass, rotating_mass, wheel_force, wheel_slip
from rollover.estimation.roll_moment import suspension_roll_gains
from rollover.estimation.roll_regression import (
    cg_height_bounds,
    cg_height_summary,
    effective_roll_damping,
    estimate_cg_height,
    suspension_near_stops,
)
from rollover.estimation.roll_sources import suspension_roll
from rollover.evaluation.normal_driving import sine_steer
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import Maneuver, profile
from rollover.models.roll_plane import RollPlaneParams
from rollover.physics.mismatch import MismatchDraw
from rollover.physics.sensors import with_measurements
from rollover.units import DEG, KMH
from rollover.vehicle.record import load_vehicle

COLUMNS = [
    "t",
    "cg_height",
    "cg_height_sigma",
    "cg_height_above_roll_axis",
    "ssf",
    "excited",
    "valid",
    "mass",
    "mass_sigma",
    "cg_height_regression",
    "cg_height_regression_sigma",
]


@pytest.fixture(scope="module")
def thesis():
    return load_vehicle("thesis")


@pytest.fixture(scope="module")
def raised_turn(thesis):
    """A steady turn of the thesis car with its CG 10 cm above the file's."""
    truth = thesis.with_changes(body={"cg_height": thesis.body.cg_height + 0.1})
    r = simulate(truth, M.constant_steer(40 * DEG, duration=14), 60 * KMH)
    return truth, with_measurements(r.table, seed=3)


def _seconds_of(mask, t):
    return np.cumsum(np.diff(t, prepend=t[0]) * mask)


def test_steady_cornering_tracks_a_raised_cg_the_estimator_was_not_told_about(thesis, raised_turn):
    truth, log = raised_turn
    est = estimate_cg_height(log, thesis)
    assert list(est.columns[:3]) == ["t", "cg_height", "cg_height_sigma"]
    assert est.attrs["roll_axis_source"] == "geometry"
    h = truth.body.cg_height
    after = _seconds_of(np.abs(log["ay"].to_numpy()) > 2.0, log["t"].to_numpy()) >= 5.0
    err = np.abs(est["cg_height"].to_numpy()[after] - h) / h
    # measured: 10 % low 5 s into the turn (the gyro-bias loop settling), +0.5 % at the end
    # of 12 s; the nominal file is 12.5 % low
    assert err.max() < 0.13 and err[-1] < 0.03
    assert abs(est["cg_height"].iloc[-1] - h) < abs(thesis.body.cg_height - h)
    assert est["ssf"].iloc[-1] == pytest.approx(thesis.track / (2 * est["cg_height"].iloc[-1]))
    assert est["valid"].all() and est["excited"].sum() > 500


def test_truth_roll_gives_the_cg_above_ground_not_above_a_roll_axis(thesis):
    r = simulate(thesis, M.constant_steer(30 * DEG, duration=12), 60 * KMH)
    log = with_measurements(r.table, seed=1)
    est = estimate_cg_height(log, thesis, RlsSettings(prior=0.5, prior_covariance=0.1), roll_source="truth")
    assert est["cg_height"].iloc[-1] == pytest.approx(thesis.body.cg_height, rel=0.03)
    assert (est["cg_height"] == est["cg_height_above_roll_axis"] + est["roll_axis_height"]).all()


def test_straight_driving_is_not_informative_and_holds_the_prior(thesis):
    r = simulate(thesis, M.straight(3.0), 60 * KMH)
    log = with_measurements(r.table, seed=2)
    est = estimate_cg_height(log, thesis)
    assert not est["excited"].any()
    assert (est["cg_height"] == thesis.body.cg_height).all()
    s = cg_height_summary(est, thesis)
    assert s["informative_s"] == 0.0 and s["updates"] == 0 and not s["informative"]


def test_excitation_gates():
    rls = CgHeightEstimator(RollPlaneParams.table_i(), RlsSettings())
    assert rls.is_excited(2 * DEG, 0.0, 3.0)
    assert not rls.is_excited(2 * DEG, 0.0, 1.0)  # too little a_y
    assert not rls.is_excited(0.2 * DEG, 0.0, 3.0)  # too little roll
    assert not rls.is_excited(5 * DEG, 0.0, 8.0)  # beyond the lift-off ceiling
    assert not rls.is_excited(2 * DEG, 1.0, 3.0)  # fast roll transient
    assert not rls.is_excited(math.nan, 0.0, 3.0)


def test_an_impossible_update_is_rejected_and_the_estimate_holds():
    params = RollPlaneParams(2000.0, 800.0, 0.8, 150000.0, 10000.0, 1.5, 1.5)
    rls = CgHeightEstimator(
        params, RlsSettings(prior=0.7, prior_covariance=1.0, forgetting=0.9, min_height=0.3, max_height=2.0)
    )
    # data that drive the regression far below ground: the roll has the wrong sign
    for k in range(300):
        rls.step(0.01 * k, -2 * DEG, 0.0, 3.0)
        assert 0.3 <= rls.cg_height <= 2.0
    assert rls.rejected > 0


def test_bounds_are_the_wheel_centre_and_the_roof(thesis):
    low, high = cg_height_bounds(thesis)
    assert low == thesis.tire.radius
    assert high == pytest.approx(min(2.5 * thesis.track, thesis.body.cg_height + 1.0))


def test_settings_are_checked():
    with pytest.raises(ValueError):
        RlsSettings(min_height=1.0, max_height=0.5)
    with pytest.raises(ValueError):
        RlsSettings(max_roll_rate=0.0)


def test_cli_writes_the_columns_and_warns_when_never_informative(tmp_path, thesis, raised_turn):
    runner = CliRunner()
    _, log = raised_turn
    path = tmp_path / "turn.csv"
    log.to_csv(path, index=False)
    res = runner.invoke(
        main, ["estimate-cg", str(path), "--vehicle", "thesis", "--out", str(tmp_path / "cg.csv")]
    )
    assert res.exit_code == 0, res.output
    assert "informative" in res.output and "above the ground" in res.output
    cg = pd.read_csv(tmp_path / "cg.csv")
    assert list(cg.columns) == COLUMNS and cg["cg_height"].notna().all()
    straight = with_measurements(simulate(thesis, M.straight(2.0), 60 * KMH).table, seed=1)
    path = tmp_path / "straight.csv"
    straight.to_csv(path, index=False)
    res = runner.invoke(
        main, ["estimate-cg", str(path), "--vehicle", "thesis", "--out", str(tmp_path / "s.csv"), "--json"]
    )
    assert res.exit_code == 0, res.output
    assert "never informative" in res.stderr
    assert json.loads(res.stdout)["pitch_cg_height_m"] is None  # no speed change: no pitch estimate


# -- the payload the estimator was not told about: mass first, then the CG height ------------


@pytest.fixture(scope="module")
def loaded(thesis):
    """The thesis car with 260 kg on the roof (0.6 m above the CG) and its CG 5 cm lower
    otherwise: the file says 1740 kg and 0.70 m (a draw not used to tune the estimators)."""
    draw = MismatchDraw(payload=260.0, payload_height=0.6, cg_shift=-0.05)
    truth = draw.vehicle(thesis)
    drive = with_measurements(simulate(truth, M.accelerate_brake(), 60 * KMH).table, seed=11)
    return truth, drive


def test_mass_from_accelerating_and_braking(thesis, loaded):
    truth, drive = loaded
    est = estimate_mass(drive, thesis)
    t = est["t"].to_numpy()
    after = t >= t[est["mass_excited"].to_numpy()][0] + 10.0
    err = np.abs(est["mass"].to_numpy()[after] - truth.body.mass) / truth.body.mass
    # measured: -0.5 to +0.0 % on seeds 1-4 of the report, 0.5 % at most on this draw (before the
    # derivative's discrete gain was exact: 1-2.5 % high)
    assert after.any() and err.max() < 0.02
    # the file's mass is 13 % off: the estimate must have moved most of the way
    assert abs(est["mass"].iloc[-1] - truth.body.mass) < 0.3 * (truth.body.mass - thesis.body.mass)
    excited = est["mass_excited"].to_numpy()
    inside = np.abs(est["mass"].to_numpy() - truth.body.mass) <= 3 * est["mass_sigma"].to_numpy()
    assert inside[excited].mean() >= 0.95


def test_mass_of_an_exact_constant_acceleration_is_exact(thesis):
    """A constant drive torque and the speed it gives by Newton (m + 4 I / r_e^2) a = F, the slip
    it asks put on the wheel speed: the RLS's filtered derivative must return the mass itself (its
    discrete gain was 0.975 at 100 Hz, which read the mass 2.5 % high)."""
    t = np.arange(0.0, 12.0, 0.01)
    torque = np.where(t >= 1.0, 1500.0, 0.0)
    brake = np.zeros_like(t)
    force = wheel_force(thesis, torque, brake)
    accel = force / (thesis.body.mass + rotating_mass(thesis))
    speed = 20.0 + np.cumsum(accel) * 0.01
    log = pd.DataFrame(
        {
            "t": t,
            "meas_vx": speed * (1.0 + wheel_slip(thesis, torque, brake)),
            "drive_torque": torque,
            "brake_torque": brake,
        }
    )
    est = estimate_mass(log, thesis)
    assert est["mass_excited"].sum() > 500
    assert est["mass"].iloc[-1] == pytest.approx(thesis.body.mass, rel=2e-3)


def test_a_payload_shortens_the_rolling_radius(thesis):
    front, rear = effective_radii(thesis)
    front_loaded, rear_loaded = effective_radii(thesis, thesis.body.mass + 300.0)
    # 300 kg of weight on the four tires' 150 kN/m: 4.9 mm on average, shared as the CG's position
    kt = thesis.tire.vertical_stiffness
    assert (front - front_loaded) + (rear - rear_loaded) == pytest.approx(
        300.0 * 9.81 / 2 / kt, rel=1e-6
    )  # the package g
    assert front - front_loaded > rear - rear_loaded  # the CG is nearer the front axle
    f = wheel_force(thesis, np.array([1000.0]), np.array([0.0]), mass=thesis.body.mass + 300.0)
    assert f[0] == pytest.approx(1000.0 / front_loaded)


def test_mass_without_torques_is_the_file_and_straight_driving_holds_it(thesis):
    log = with_measurements(simulate(thesis, M.straight(2.0), 60 * KMH).table, seed=2)
    est = estimate_mass(log.drop(columns=["drive_torque", "brake_torque"]), thesis)
    assert (est["mass"] == thesis.body.mass).all() and not est["mass_excited"].any()
    held = estimate_mass(log, thesis)  # speed hold: no acceleration, no update
    assert (held["mass"] == thesis.body.mass).all()


def test_wheel_force_uses_the_loaded_rolling_radius(thesis):
    f = wheel_force(thesis, np.array([1000.0]), np.array([0.0]))
    loads = thesis.static_loads
    assert f[0] == pytest.approx(1000.0 / (thesis.tire.radius - loads[0] / thesis.tire.vertical_stiffness))


def _repeated(one, n, gap, name):
    t, v = one.steer
    period = t[-1] + gap
    times = np.concatenate([t + period * i for i in range(n)])
    times, idx = np.unique(times, return_index=True)
    return Maneuver(
        name, steer=profile(times, np.tile(v, n)[idx]), duration=n * period + 2.0, speed_hold=True
    )


# the handwheel amplitude amplitude_for_peak_ay finds for a peak of 4.5 m/s^2 on the file's car in
# normal_driving's double lane change at 80 km/h (tools/docs/estimation_report.py sizes it so; the test
# checks the peak on the truth below instead of spending 25 s on the bisection)
LANE_CHANGE_AMPLITUDE = 29.3 * DEG


@pytest.mark.parametrize("maneuver", ["steady", "sine-with-dwell", "lane-change"])
def test_cg_height_of_a_loaded_car_with_the_estimated_mass(thesis, loaded, maneuver):
    truth, drive = loaded
    mass = float(estimate_mass(drive, thesis)["mass"].iloc[-1])
    if maneuver == "steady":
        man, speed = M.constant_steer(40 * DEG, duration=14), 60 * KMH
    elif maneuver == "sine-with-dwell":  # four sine-with-dwells at 40 deg, 70 km/h (below lift-off)
        man, speed = _repeated(M.sine_with_dwell(40 * DEG, duration=4), 4, 0.5, "swd-x4"), 70 * KMH
    else:  # a double lane change of ordinary driving (out, 1 s straight, back), three times
        man = _repeated(sine_steer(LANE_CHANGE_AMPLITUDE, 2.0, pause=1.0), 3, 1.0, "lane-change-x3")
        speed = 80 * KMH
    log = with_measurements(simulate(truth, man, speed).table, seed=12)
    ay = np.abs(log["ay"].to_numpy())
    if maneuver == "lane-change":  # a lane change inside the linear regime, no wheel near lifting
        assert 4.0 < ay.max() < 5.0 and np.abs(log["ltr"]).max() < 0.8
    est = estimate_cg_height(log, thesis, mass=mass)
    h = truth.body.cg_height
    seconds = _seconds_of(ay > 2.0, log["t"].to_numpy())
    err = np.abs(est["cg_height"].to_numpy() - h) / h
    # the goal: within 3 % after 5 s of |a_y| > 2 m/s^2 and never outside 10 % after that
    # (measured on this draw: 1.9 % steady, 2.4 % sine with dwell, 1.7 % lane change; the file's
    # 0.70 m is 4 % off this truth; told the file's mass the payload read 12-13 % high, with the
    # tilt roll the sine with dwell read 13-24 % low)
    after = seconds >= 5.0
    assert after.any() and err[after].max() < 0.03
    assert err[seconds >= 1.0].max() < 0.10
    excited = est["excited"].to_numpy()
    inside = np.abs(est["cg_height"].to_numpy() - h) <= 3 * est["cg_height_sigma"].to_numpy()
    assert inside[excited].mean() >= 0.95
    nominal = estimate_cg_height(log, thesis)  # told the file's mass: the payload reads as height
    assert abs(nominal["cg_height"].iloc[-1] - h) > abs(est["cg_height"].iloc[-1] - h)


def test_residual_weighting_converges_faster_than_the_papers_unit_noise(thesis):
    """The data weighed against the prior by the residuals' own variance: with the paper's unit
    noise the prior of +-10 cm is worth some 1000 samples and is only forgotten by the factor.
    The truth: the CG 10 cm above the file's (14 %), the mass known."""
    import dataclasses

    truth = MismatchDraw(cg_shift=0.1).vehicle(thesis)
    mass = truth.body.mass
    man = _repeated(M.sine_with_dwell(40 * DEG, duration=4), 4, 0.5, "swd-x4")
    log = with_measurements(simulate(truth, man, 70 * KMH).table, seed=12)
    h = truth.body.cg_height
    seconds = _seconds_of(np.abs(log["ay"].to_numpy()) > 2.0, log["t"].to_numpy())
    base = RlsSettings(prior=thesis.body.cg_height, prior_covariance=0.1**2)
    errors = {}
    for weighting in (True, False):
        est = estimate_cg_height(
            log, thesis, dataclasses.replace(base, residual_weighting=weighting), mass=mass
        )
        errors[weighting] = abs(est["cg_height"].to_numpy()[np.searchsorted(seconds, 3.0)] - h)
    # after 3 s of excitation the weighted estimate has left most of the prior's error behind
    # (measured: 0.5 cm against the paper weighting's 3.5 cm)
    assert errors[True] < 0.5 * errors[False]


def test_a_violent_double_lane_change_holds_the_estimate_and_says_so(thesis, loaded):
    """The ISO DLC lifts wheels and hits the bump stops: little of it is informative."""
    truth, drive = loaded
    mass = float(estimate_mass(drive, thesis)["mass"].iloc[-1])
    one = M.double_lane_change(truth, 50 * KMH)
    t, v = one.steer
    times = np.concatenate([t + (t[-1] + 1.0) * i for i in range(3)])
    times, idx = np.unique(times, return_index=True)
    man = Maneuver("dlc-x3", steer=profile(times, np.tile(v, 3)[idx]), duration=22, speed_hold=True)
    log = with_measurements(simulate(truth, man, 50 * KMH).table, seed=13)
    est = estimate_cg_height(log, thesis, mass=mass)
    h = truth.body.cg_height
    prior_error = abs(thesis.body.cg_height - h)
    # measured: 188 informative samples of 2200 since the steering robot's rate limit (1200 deg/s,
    # issue 26) smoothed the DLC's steps (59 before), the estimate within 2.1 cm of the prior's error
    assert est["excited"].sum() < 200
    assert (np.abs(est["cg_height"] - h) <= prior_error + 0.025).all()
    assert est["cg_height_sigma"].iloc[-1] > 0.05  # it says how little it knows
    excited = est["excited"].to_numpy()
    inside = np.abs(est["cg_height"].to_numpy() - h) <= 3 * est["cg_height_sigma"].to_numpy()
    assert inside[excited].mean() >= 0.95


def test_gates_near_the_stops_and_in_a_violent_reversal(thesis):
    log = pd.DataFrame(
        {
            "meas_susp_fl": [0.0, 0.7 * thesis.suspension.bump_travel + 1e-3, 0.0],
            "meas_susp_fr": [0.0, 0.0, -0.7 * thesis.suspension.rebound_travel - 1e-3],
            "meas_susp_rr": [0.0, 0.0, 0.0],
            "meas_susp_rl": [0.0, 0.0, 0.0],
        }
    )
    assert suspension_near_stops(log, thesis, 0.7).tolist() == [False, True, True]
    rls = CgHeightEstimator(RollPlaneParams.table_i(), RlsSettings())
    rls.state[ACCEL_FILTERED] = 3.0  # rad/s^2: the roll rate reversing
    assert not rls.is_excited(2 * DEG, 0.0, 3.0)


def test_suspension_roll_and_the_effective_damping_are_the_series_tires(thesis):
    log = simulate(thesis, M.constant_steer(40 * DEG, duration=6), 60 * KMH).table
    log = log.assign(**{f"meas_susp_{c}": log[f"susp_defl_{c}"] for c in ("fl", "fr", "rr", "rl")})
    roll = suspension_roll(log, thesis)
    # the body's roll relative to the road, tires included: within 1 % at the held steer
    assert roll[-1] == pytest.approx(log["roll"].iloc[-1], rel=0.01)
    gains = suspension_roll_gains(thesis)
    b, s = thesis.body, thesis.suspension
    c = s.damping_front * b.track_front**2 / 2 / gains[0] ** 2
    c += s.damping_rear * b.track_rear**2 / 2 / gains[1] ** 2
    assert effective_roll_damping(thesis) == pytest.approx(c)
    assert 0.4 < c / (0.5 * (s.damping_front + s.damping_rear) * thesis.track**2) < 0.6


def test_loaded_roll_inertia_is_the_mismatch_payloads(thesis):
    draw = MismatchDraw(payload=300.0, payload_height=0.6)
    truth = draw.vehicle(thesis)
    b = thesis.body
    got = loaded_roll_inertia(b.mass, b.cg_height, b.roll_inertia, truth.body.mass, truth.body.cg_height)
    assert got == pytest.approx(truth.body.roll_inertia, rel=1e-9)
    assert loaded_roll_inertia(b.mass, b.cg_height, b.roll_inertia, b.mass - 50, 0.6) == b.roll_inertia


def test_readme_example_is_plausible(tmp_path):
    """The README's sine with dwell (88 deg, lift-off): little informative, never a wild value."""
    runner = CliRunner()
    log = tmp_path / "log.csv"
    res = runner.invoke(main, ["simulate", "--maneuver", "sine-with-dwell", "--sensors", "--out", str(log)])
    assert res.exit_code == 0, res.output
    res = runner.invoke(
        main, ["estimate-cg", str(log), "--vehicle", "thesis", "--out", str(tmp_path / "cg.csv"), "--json"]
    )
    assert res.exit_code == 0, res.output
    cg = pd.read_csv(tmp_path / "cg.csv")
    low, high = cg_height_bounds(load_vehicle("thesis"))
    assert cg["cg_height"].between(low, high).all()
    assert abs(cg["cg_height"].iloc[-1] - 0.7) < 0.1  # was -0.115 m before the gates and bounds
    assert "informative" in res.stderr  # it says how little of the log carried information


def test_cli_reports_the_mass_and_how_long_it_was_informative(tmp_path, loaded):
    truth, drive = loaded
    path = tmp_path / "drive.csv"
    drive.to_csv(path, index=False)
    res = CliRunner().invoke(
        main, ["estimate-cg", str(path), "--vehicle", "thesis", "--out", str(tmp_path / "cg.csv"), "--json"]
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["final_mass_kg"] == pytest.approx(truth.body.mass, rel=0.05)
    assert summary["mass_informative_s"] > 5.0 and summary["final_mass_sigma_kg"] > 0
    cg = pd.read_csv(tmp_path / "cg.csv")
    assert cg["mass"].between(0.5 * 1740, 2 * 1740).all()
    # the same braking and accelerating gives the CG height from pitch, at the estimated mass
    # (the roll stiffness plays no part): within 3 % of the truth, inside its 3 sigma
    h, sigma = summary["pitch_cg_height_m"], summary["pitch_cg_height_sigma_m"]
    assert h == pytest.approx(truth.body.cg_height, rel=0.03)
    assert abs(h - truth.body.cg_height) <= 3 * sigma and summary["pitch_informative_s"] > 2.0


def test_an_impossible_mass_is_never_the_estimate(thesis):
    """Braking torque logged while the car speeds up (a wrong sign): the regression would
    run far off; the estimate stays within half and twice the file's mass."""
    log = with_measurements(simulate(thesis, M.accelerate_brake(), 60 * KMH).table, seed=5)
    swapped = log.assign(drive_torque=log["brake_torque"], brake_torque=log["drive_torque"])
    est = estimate_mass(swapped, thesis)
    assert est["mass"].between(0.5 * thesis.body.mass, 2.0 * thesis.body.mass).all()


def test_the_rls_step_reads_its_records_the_gravity_arm_only_when_known():
    """One compiled step on a steady sample: the record's unknown gravity arm is not read
    (any value gives the same update), a known arm of h_R is the unknown-arm regression
    moved to the other side (the same psi * theta balance once theta = h_R), and a sample
    below the a_y threshold only runs the derivative filter."""
    from rollover.estimation.cg_height import N_RLS, THETA, UPDATES, RlsModel, rls_step, rls_tuning

    tuning = rls_tuning(RlsSettings(formulation=1, forgetting=0.99))
    roll, a_y = 3.0 * DEG, 5.0

    def step(arm: float, known: bool, a: float = a_y) -> np.ndarray:
        state = np.zeros(N_RLS)
        state[THETA], state[1] = 0.6, 1.0
        rls_step(state, 0.01, roll, 0.0, a, RlsModel(1500.0, 8.0e4, 4.0e3, 600.0, arm, known), tuning, 1.0)
        return state

    assert np.array_equal(step(0.0, False), step(42.0, False))
    assert not np.array_equal(step(0.3, True), step(0.0, False))
    assert step(0.0, False)[UPDATES] == 1.0
    quiet = step(0.0, False, a=0.01)
    assert quiet[UPDATES] == 0.0 and quiet[THETA] == 0.6
