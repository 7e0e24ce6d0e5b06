"""The mass from the drive and brake torques in the monitor (``cg_height_estimate.mass``): the
streaming estimator against the log estimator and the simulated truth, its place in the CG
combination, and the inputs it reads."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import load_vehicle, simulate
from rollover.estimation.mass import MassTracker, estimate_mass, wheel_slip
from rollover.evaluation.normal_driving import LEAD_IN_SPEED, stop_and_go
from rollover.monitor import CgHeightSettings, MonitorError, MonitorSettings, RolloverMonitor, run_over
from rollover.monitor.cg_height_posterior import CgHeightPrior, combine
from rollover.monitor.inputs import log_inputs, torques
from rollover.physics.mismatch import MismatchDraw
from rollover.physics.sensors import with_measurements

PAYLOAD = 180.0  # kg on the roof, 0.6 m above the CG: a truth the monitor is not told about


@pytest.fixture(scope="module")
def sedan():
    return load_vehicle("thesis")


@pytest.fixture(scope="module")
def stop_and_go_log(sedan):
    """The loaded sedan slowing down and speeding up straight, as its sensors read it."""
    truth = MismatchDraw(payload=PAYLOAD, payload_height=0.6).vehicle(sedan)
    man = stop_and_go(sedan)
    res = simulate(truth, man, LEAD_IN_SPEED, duration=man.duration, record_interval=0.01)
    return truth, with_measurements(res.table, seed=5)


def test_the_streaming_mass_is_the_log_estimators_to_the_last_bit(sedan, stop_and_go_log):
    """MassTracker sample by sample gives what estimate_mass gives over the whole log."""
    _, log = stop_and_go_log
    whole = estimate_mass(log, sedan)
    tracker = MassTracker(sedan)
    got = []
    for row in log.itertuples():
        tracker.step(
            row.t, row.meas_vx, row.drive_torque, row.brake_torque, row.meas_handwheel, row.meas_ay,
            row.meas_yaw_rate,
        )  # fmt: skip
        got.append(tracker.mass)
    np.testing.assert_allclose(got, whole["mass"].to_numpy(), rtol=1e-9)
    assert tracker.updates == int(whole["mass_excited"].sum()) > 100


def test_missing_speed_readings_do_not_bias_the_mass(sedan, stop_and_go_log):
    """A NaN wheel speed is skipped and the next step runs from the last sample used: with every
    tenth reading missing the mass stays within 1 % of the clean log's (before, two samples'
    change of speed in one step read it 10 % low). A 1 s hole in the braking restarts the
    filters, which settle before they update again (restarted at rest under the full brake
    force they read 7 % high): within 3 % of the truth, though the hole takes most of the
    braking, which reads the mass lower than the driving does."""
    truth, log = stop_and_go_log
    clean = float(estimate_mass(log, sedan)["mass"].iloc[-1])
    holes = log.copy()
    holes.loc[holes.index % 10 == 5, "meas_vx"] = np.nan
    assert abs(float(estimate_mass(holes, sedan)["mass"].iloc[-1]) - clean) < 0.01 * clean
    run = log.copy()
    t = run["t"].to_numpy()
    braking = run.index[(run["brake_torque"] > 0).to_numpy()]
    start = t[braking[len(braking) // 3]]
    run.loc[(t >= start) & (t < start + 1.0), "meas_vx"] = np.nan  # longer than max_gap: a restart
    m = truth.body.mass
    assert abs(float(estimate_mass(run, sedan)["mass"].iloc[-1]) - m) < 0.03 * m


def test_wheel_slip_is_the_tabulated_one_for_scalars_and_arrays(sedan):
    """The slip a torque asks for: the same for a float as for an array, and of the right sign
    and size (a 2000 N m drive, 7 kN on the driven wheels: 1-2 %; a 3000 N m brake on all four:
    2-3 %), and more than linear in the torque: the load transfer unloads the wheels that
    slip most (the rear under braking), by 10-20 % at these torques."""
    drive = np.array([0.0, 2000.0, 0.0])
    brake = np.array([0.0, 0.0, 3000.0])
    slip = wheel_slip(sedan, drive, brake)
    assert slip[0] == 0.0 and 0.01 < slip[1] < 0.02 and -0.03 < slip[2] < -0.02
    half = wheel_slip(sedan, drive / 2, brake / 2)
    ratio = slip[1:] / (2 * half[1:])
    assert np.all((1.05 < ratio) & (ratio < 1.3))
    tracker = MassTracker(sedan)
    assert float(tracker.slip(2000.0, 0.0)) == pytest.approx(slip[1], rel=1e-12)


def test_the_monitor_learns_the_payload_from_the_torques(sedan, stop_and_go_log):
    """A monitor on the nominal file, handed the torques of one stop-and-go (about 6 s of
    braking and accelerating), has the loaded mass within 2 % (the estimator's own model-error
    floor is 2.5 %, so its sigma covers it) and hands it on; without the torques it has none."""
    truth, log = stop_and_go_log
    settings = MonitorSettings(cg_height_online=True)
    mon = RolloverMonitor(sedan, settings)
    for row, inputs in zip(log.itertuples(), log_inputs(log), strict=True):
        mon.observe(row.t, {"vx": row.meas_vx, "ay": row.meas_ay, "yaw_rate": row.meas_yaw_rate}, inputs)
    prior = mon.cg_height_prior
    m = truth.body.mass
    assert prior.mass is not None and abs(prior.mass - m) / m < 0.02
    assert abs(prior.mass - m) < 3 * prior.mass_sigma
    assert abs(prior.mass - sedan.body.mass) > 0.05 * sedan.body.mass  # it learned: not the file's
    bare = RolloverMonitor(sedan, settings)
    for row in log.itertuples():
        bare.observe(row.t, {"vx": row.meas_vx, "ay": row.meas_ay, "yaw_rate": row.meas_yaw_rate})
    assert bare.cg_height_prior.mass is None
    # the next monitor combines the handed-on mass: its posterior mass is the loaded car's
    nxt = RolloverMonitor(sedan, settings, cg_height_prior=prior)
    assert nxt.cg_tracker.mass_estimate[0] == pytest.approx(prior.mass / sedan.body.mass)
    off = MonitorSettings(cg_height_online=True, cg_height_estimate=CgHeightSettings(mass=False))
    assert math.isnan(RolloverMonitor(sedan, off, cg_height_prior=prior).cg_tracker.mass_estimate[0])


def test_run_over_hands_a_logs_torques_to_the_monitor(sedan, stop_and_go_log):
    """run_over passes a log's drive_torque and brake_torque columns as the inputs."""
    truth, log = stop_and_go_log
    mon = RolloverMonitor(sedan, MonitorSettings(cg_height_online=True, record=0))
    run_over(mon, log)
    assert mon.cg_tracker.mass_rls.updates > 100
    assert abs(mon.cg_tracker.mass_rls.mass - truth.body.mass) / truth.body.mass < 0.02


def test_combine_takes_the_mass_as_an_observation():
    """An exact mass puts the posterior's mass there; an unknown one (inf) changes nothing;
    a known lighter car with the same pitch reading reads a higher CG (m h is what pitch sees)."""
    common = dict(
        nominal=0.7, cg_height_std=0.05, mass_std=0.06, roll_stiffness_std=0.115, payload_height=0.6
    )
    pitch = dict(pitch=0.68, pitch_sigma=0.005, pitch_exponent=0.5, pitch_model_std=0.01)
    base = combine(0.7, math.inf, **common, **pitch)
    same = combine(0.7, math.inf, **common, **pitch, mass_factor=0.9, mass_factor_std=math.inf)
    assert same == base
    exact = combine(0.7, math.inf, **common, **pitch, mass_factor=0.9, mass_factor_std=1e-6)
    assert exact.mass_factor == pytest.approx(0.9, rel=1e-4)
    heavy = combine(0.7, math.inf, **common, **pitch, mass_factor=1.1, mass_factor_std=1e-6)
    assert exact.cg_height > heavy.cg_height
    # h mu^(1 - beta) = 0.68 with mu = 0.9 exactly: h = 0.68 / 0.9^0.5 = 0.717, up to the priors' pull
    assert 0.70 < exact.cg_height < 0.72


@pytest.mark.parametrize(
    "inputs, message",
    [
        ({"throttle": 1.0}, "unknown input"),
        ({"drive_torque": "lots", "brake_torque": 0.0}, "drive_torque"),
        ({"drive_torque": 10.0, "brake_torque": [1, 2]}, "brake_torque"),
        ({"drive_torque": True, "brake_torque": 0.0}, "drive_torque"),
    ],
)
@pytest.mark.parametrize("online", [True, False])
def test_bad_torque_inputs_are_refused_by_name(sedan, inputs, message, online):
    """Refused before any estimator moves (the same sample can be given again, corrected),
    with or without online CG."""
    mon = RolloverMonitor(sedan, MonitorSettings(cg_height_online=online))
    with pytest.raises(MonitorError, match=message):
        mon.observe(0.0, {"vx": 20.0}, inputs)
    mon.observe(0.0, {"vx": 20.0}, {"drive_torque": 10.0, "brake_torque": 0.0})


def test_a_mass_prior_the_clamp_moves_is_no_better_known_than_the_clamp(sedan):
    m0 = sedan.body.mass
    prior = CgHeightPrior(0.7, 0.02, mass=10 * m0, mass_sigma=5.0)
    mon = RolloverMonitor(sedan, MonitorSettings(cg_height_online=True), cg_height_prior=prior)
    rls = mon.cg_tracker.mass_rls
    assert rls.mass == pytest.approx(2.0 * m0) and rls.sigma >= 8 * m0


def test_missing_or_nan_torques_are_not_known_this_sample():
    assert torques(None) is None
    assert torques({"drive_torque": 10.0}) is None
    assert torques({"drive_torque": math.nan, "brake_torque": 0.0}) is None
    assert torques({"drive_torque": 10, "brake_torque": None}) is None
    assert torques({"drive_torque": 10, "brake_torque": 2}) == (10.0, 2.0)


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"mass": 1800.0}, "go together"),
        ({"mass_sigma": 40.0}, "go together"),
        ({"mass": -1.0, "mass_sigma": 40.0}, "mass must be"),
        ({"mass": 1800.0, "mass_sigma": math.nan}, "mass_sigma must be"),
        ({"mass": True, "mass_sigma": 40.0}, "mass must be"),
    ],
)
def test_a_bad_mass_prior_is_refused_by_name(fields, message):
    with pytest.raises(MonitorError, match=message):
        CgHeightPrior(0.7, 0.02, **fields)


def test_mass_settings_are_checked():
    with pytest.raises(
        MonitorError, match=r"^\[monitor\.cg_height_estimate\] mass must be true or false, got 1$"
    ):
        CgHeightSettings(mass=1)
    with pytest.raises(MonitorError, match="mass_min_updates"):
        CgHeightSettings(mass_min_updates=0)
    with pytest.raises(ValueError, match="mass prior"):
        MassTracker(load_vehicle("thesis"), prior=(10.0, 40.0))
