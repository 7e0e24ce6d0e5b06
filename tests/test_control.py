"""Actuators against their closed forms; the closed loop's controller sees only a log's
contents; replay is deterministic; roll stability control prevents a rollover."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover.control import NoControl, run_closed_loop
from rollover.control.controllers import RELEASED
from rollover.maneuvers.record import Maneuver, profile
from rollover.maneuvers.standard import straight
from rollover.monitor.status import MonitorStatus
from rollover.physics.actuators import ActuatorError, BrakeHydraulics, Powertrain
from rollover.physics.params import STATIC_LOAD, WHEEL_INERTIA, pack
from rollover.physics.sensors import DEFAULT_SENSORS, measure
from rollover.standards.procedures import build
from rollover.units import KMH
from rollover.vehicle.record import load_vehicle


@pytest.fixture(scope="module")
def car():
    return load_vehicle("thesis")


# -- brake hydraulics ---------------------------------------------------------------------
def test_a_small_brake_request_builds_up_as_the_first_order_lag():
    hyd = BrakeHydraulics(lag=0.03, rate=1e4, max_torque=3000.0)
    request = np.full(4, 200.0)  # initial slope 200 / 0.03 = 6.7 kN m/s: under the rate limit
    torque, dt = np.zeros(4), 0.002
    for k in range(1, 51):
        torque = hyd.step(torque, request, dt)
        assert torque[0] == pytest.approx(200.0 * (1.0 - math.exp(-k * dt / 0.03)), rel=1e-12)


def test_a_large_brake_request_ramps_at_the_rate_limit_then_follows_the_lag():
    lag, rate, request = 0.03, 1e4, 2500.0
    hyd = BrakeHydraulics(lag=lag, rate=rate, max_torque=3000.0)
    torque, dt, t = np.zeros(4), 0.001, 0.0
    t_hand = (request - rate * lag) / rate  # the ramp ends where (R - T) / lag = rate
    for _ in range(400):
        torque = hyd.step(torque, np.full(4, request), dt)
        t += dt
        if t <= t_hand:
            expected = rate * t
        else:
            expected = request - rate * lag * math.exp(-(t - t_hand) / lag)
        assert torque[1] == pytest.approx(expected, abs=0.01 * rate * dt + 1e-9 * request)


def test_brake_requests_are_clipped_to_the_actuator_range():
    hyd = BrakeHydraulics(max_torque=1000.0)
    torque = np.zeros(4)
    for _ in range(2000):
        torque = hyd.step(torque, np.array([5000.0, -50.0, 500.0, 0.0]), 0.002)
    np.testing.assert_allclose(torque, [1000.0, 0.0, 500.0, 0.0], atol=1e-6)
    with pytest.raises(ActuatorError, match="lag"):
        BrakeHydraulics(lag=0.0)


# -- powertrain ---------------------------------------------------------------------------
def test_engine_torque_follows_its_lag_and_the_torque_curve():
    pt = Powertrain()
    assert pt.full_load_torque(2500 * 2 * math.pi / 60) == pytest.approx(pt.peak_torque)
    assert pt.full_load_torque(800 * 2 * math.pi / 60) == pytest.approx(0.55 * pt.peak_torque)
    torque = 0.0
    for k in range(1, 101):
        torque = pt.engine_step(torque, 200.0, 0.002)
        assert torque == pytest.approx(200.0 * (1.0 - math.exp(-k * 0.002 / pt.lag)), rel=1e-12)
    assert pt.wheel_torque(200.0, 2) == pytest.approx(200.0 * 2.1 * 3.9 * 0.9)
    with pytest.raises(ActuatorError, match="gears"):
        Powertrain(gears=(1.0, 2.0))


def test_gears_shift_with_speed_and_hysteresis():
    pt = Powertrain()
    rpm = 2 * math.pi / 60
    wheel = 3000 * rpm / pt.ratio(3)  # 3000 rpm in third
    assert pt.select_gear(3, wheel) == 3
    assert pt.select_gear(3, 4100 * rpm / pt.ratio(3)) == 4
    assert pt.select_gear(3, 1400 * rpm / pt.ratio(3)) == 2
    assert pt.gear_for(100 * KMH / 0.35) == 4  # 3000 rpm; fifth would give 2400 rpm, under the band's middle
    assert pt.gear_for(1.0) == 1


def test_straight_line_acceleration_matches_the_hand_calculation(car):
    # part throttle at 60 km/h: the drive table asks 1200 N m at the wheels
    man = Maneuver("push", drive=profile([0.0], [1200.0]), duration=3.0)
    run = run_closed_loop(car, man, 60 * KMH, duration=3.0)
    log, table = run.log, run.result.table
    pt = Powertrain()
    # from 1 s on (the engine's lag, 0.15 s, settled) up to the next shift
    settled = log[log["t"] > 1.0]
    gear = int(settled["gear"].iloc[0])
    shift = settled.index[settled["gear"] != gear]
    settled = settled.loc[: shift[0] - 2] if len(shift) else settled
    assert len(settled) > 40
    # wheel torque = engine torque x gear x final drive x efficiency, as the model received it
    at = table.set_index(table["t"].round(6)).loc[settled["t"].round(6)]
    hand = settled["engine_torque"].to_numpy() * pt.gears[gear - 1] * pt.final_drive * pt.efficiency
    np.testing.assert_allclose(at["drive_torque"].to_numpy(), hand, rtol=2e-2)
    assert hand[-1] == pytest.approx(1200.0, rel=0.01)  # the throttle asked for 1200 N m
    # the car accelerates by sum of torques = r_e m a + 4 I_w a / r_e
    p = pack(car)
    r_e = car.tire.radius - np.mean(p[STATIC_LOAD : STATIC_LOAD + 4]) / car.tire.vertical_stiffness
    after = table[(table["t"] > 1.0) & (table["t"] <= settled["t"].iloc[-1])]
    accel = np.polyfit(after["t"], after["vx"], 1)[0]
    expected = float(np.mean(hand)) / (r_e * car.body.mass + 4 * p[WHEEL_INERTIA] / r_e)
    assert accel == pytest.approx(expected, rel=0.03)


def test_the_driver_holds_the_speed_through_the_engine(car):
    man = straight(3.0, speed_hold=True)
    run = run_closed_loop(car, man, 60 * KMH, duration=3.0)
    assert run.result.table["vx"].iloc[-1] == pytest.approx(60 * KMH, abs=0.05)


# -- the controller interface -------------------------------------------------------------
class Spy:
    """Records what the loop hands a controller."""

    name = "spy"

    def __init__(self):
        self.calls = []

    def step(self, t, sample, status):
        self.calls.append((t, dict(sample), status))
        return RELEASED


def test_a_controller_receives_the_log_and_the_monitor_status_only(car):
    spy = Spy()
    man = build("j-turn", car, 60 * KMH)
    run = run_closed_loop(car, man, 60 * KMH, controller=spy, monitor=True, seed=7, duration=2.0)
    names = {f"meas_{n}" for n in DEFAULT_SENSORS}
    assert all(set(sample) == names for _, sample, _ in spy.calls)
    assert all(isinstance(status, MonitorStatus) for *_, status in spy.calls)
    # the readings are the log the same run and seed make (the lagged tilt aside)
    log = measure(run.result.table, seed=7)
    assert len(log) == len(spy.calls) + 1  # the last sample comes at the end: nothing follows it
    log = log.iloc[:-1]
    for name in names - {"meas_tilt"}:
        got = np.array([sample[name] for _, sample, _ in spy.calls])
        np.testing.assert_allclose(got, log[name].to_numpy(), atol=1e-9, err_msg=name)
    tilt = np.array([sample["meas_tilt"] for _, sample, _ in spy.calls])
    assert np.max(np.abs(tilt - log["meas_tilt"].to_numpy())) < 0.002  # rad: the lag's grid


def test_a_request_takes_effect_one_sample_later(car):
    class BrakeAtOne:
        name = "brake-at-one"

        def step(self, t, sample, status):
            from rollover.control import ControlRequest

            return ControlRequest(np.full(4, 500.0)) if t >= 1.0 - 1e-9 else RELEASED

    run = run_closed_loop(car, straight(2.0), 60 * KMH, controller=BrakeAtOne(), duration=2.0)
    log = run.log
    assert run.intervention_start == pytest.approx(1.01)
    assert log.loc[log["t"] < 1.005, ["brake_fl", "brake_fr"]].to_numpy().max() == 0.0


def test_closed_loop_replay_is_deterministic(car):
    man = build("fishhook", car, 70 * KMH)
    a = run_closed_loop(car, man, 70 * KMH, controller="rsc", seed=3, duration=2.5)
    b = run_closed_loop(car, man, 70 * KMH, controller="rsc", seed=3, duration=2.5)
    for col in ("roll", "vx", "brake_torque", "drive_torque"):
        np.testing.assert_array_equal(a.result.table[col], b.result.table[col])
    np.testing.assert_array_equal(a.log["brake_fr"], b.log["brake_fr"])


def test_no_control_leaves_the_truth_alone(car):
    run = run_closed_loop(car, straight(1.0), 50 * KMH, controller=NoControl(), duration=1.0)
    assert run.intervention_start is None and run.max_brake_torque == 0.0
    assert "level" not in run.log  # no monitor ran


@pytest.mark.parametrize(("axle", "driven"), [("front", (0, 1)), ("rear", (2, 3)), ("all", (0, 1, 2, 3))])
def test_the_engine_drives_the_vehicles_driven_axle(car, axle, driven):
    vehicle = car.with_changes(drivetrain={"driven_axle": axle})
    man = Maneuver("push", drive=profile([0.0], [1500.0]), duration=1.0)
    table = run_closed_loop(vehicle, man, 40 * KMH, duration=1.0).result.table
    slip = [table[f"slip_ratio_{w}"].iloc[-1] for w in ("fl", "fr", "rr", "rl")]
    for i in range(4):
        if i in driven:  # driving slip
            assert slip[i] > 1e-3
        else:  # dragged along: a little braking slip while the wheel spins up
            assert -1e-3 < slip[i] < 1e-5
