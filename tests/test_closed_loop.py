"""The closed loop: commands written between control intervals reach the full-car model."""

from __future__ import annotations

import numpy as np
import pytest

from rollover.maneuvers.record import Maneuver, profile
from rollover.maneuvers.standard import constant_steer, straight
from rollover.physics import command as C
from rollover.physics.params import STATIC_LOAD, WHEEL_INERTIA, pack
from rollover.sim.simulate import SimulationError, simulate
from rollover.units import DEG, KMH
from rollover.vehicle.record import load_vehicle

SPEED = 60 * KMH


@pytest.fixture(scope="module")
def car():
    return load_vehicle("thesis")


def test_a_silent_controller_reproduces_the_open_loop_run(car):
    man = constant_steer(40 * DEG, duration=3.0)
    open_loop = simulate(car, man, SPEED).table
    calls = []
    closed = simulate(car, man, SPEED, controller=lambda t, x, out, cmd: calls.append(t)).table
    assert len(calls) == 300 and calls[1] == pytest.approx(0.01)
    assert len(closed) == len(open_loop)
    for col in ("t", "roll", "yaw_rate", "vx", "ltr"):
        np.testing.assert_allclose(closed[col], open_loop[col], rtol=0, atol=1e-9)


def test_a_steering_command_replaces_the_maneuver(car):
    # a driver holding 40 deg from the start gives the run of a maneuver that does the same
    held = constant_steer(40 * DEG, start=0.0, duration=3.0)  # ramps over 1 s from t = 0
    reference = simulate(car, held, SPEED, dt=1e-3).table

    def driver(t, x, out, cmd):
        cmd[C.STEER_ACTIVE] = 1.0
        cmd[C.HANDWHEEL] = 40 * DEG * min(t / 1.0, 1.0)

    # the command is held over each 1 ms interval: a staircase of the ramp
    closed = simulate(car, straight(3.0), SPEED, controller=driver, control_dt=0.001, dt=1e-3).table
    assert closed["roll"].iloc[-1] == pytest.approx(reference["roll"].iloc[-1], rel=2e-3)
    assert closed["yaw_rate"].iloc[-1] == pytest.approx(reference["yaw_rate"].iloc[-1], rel=2e-3)


def test_brake_commands_decelerate_by_the_hand_calculation(car):
    torque = 400.0  # N m at each wheel

    def brake_all(t, x, out, cmd):
        if t >= 0.5:
            cmd[C.BRAKE : C.BRAKE + 4] = torque

    run = simulate(car, straight(3.0, speed_hold=False), SPEED, controller=brake_all).table
    after = run[run["t"] > 1.5]
    decel = -np.polyfit(after["t"], after["vx"], 1)[0]
    # sum of torques = r_e (m a) + 4 I_w a / r_e: the wheels spin down with the car
    p = pack(car)
    r_e = car.tire.radius - np.mean(p[STATIC_LOAD : STATIC_LOAD + 4]) / car.tire.vertical_stiffness
    expected = 4 * torque / (r_e * car.body.mass + 4 * p[WHEEL_INERTIA] / r_e)
    assert decel == pytest.approx(expected, rel=0.02)
    assert after["brake_torque"].iloc[-1] == pytest.approx(4 * torque)
    assert after["yaw_rate"].abs().max() < 1e-9  # symmetric: straight on


def test_one_sided_braking_yaws_toward_the_braked_side_mirror_symmetrically(car):
    def brake_side(wheels):
        def controller(t, x, out, cmd):
            if t >= 0.5:
                for w in wheels:
                    cmd[C.BRAKE + w] = 800.0

        return controller

    man = straight(3.0, speed_hold=False)
    left = simulate(car, man, SPEED, controller=brake_side((0, 3))).table  # FL, RL
    right = simulate(car, man, SPEED, controller=brake_side((1, 2))).table  # FR, RR
    assert (left.loc[left["t"] > 1.0, "yaw_rate"] > 0).all()  # the braked side drags
    np.testing.assert_allclose(right["yaw_rate"], -left["yaw_rate"], atol=1e-9)
    np.testing.assert_allclose(right["vx"], left["vx"], atol=1e-9)


def test_a_drive_limit_caps_the_drivers_torque(car):
    accelerate = Maneuver("accelerate", drive=profile([0.0], [1200.0]), duration=3.0)

    def cut(t, x, out, cmd):
        cmd[C.DRIVE_LIMIT] = 300.0 if t >= 1.0 else C.NO_LIMIT

    run = simulate(car, accelerate, SPEED, controller=cut).table
    before, after = run[(run["t"] > 0.3) & (run["t"] < 0.95)], run[run["t"] > 1.5]
    assert before["drive_torque"].iloc[-1] == pytest.approx(1200.0)
    assert (after["drive_torque"] == 300.0).all()
    a_before = np.polyfit(before["t"], before["vx"], 1)[0]
    a_after = np.polyfit(after["t"], after["vx"], 1)[0]
    assert a_after / a_before == pytest.approx(300.0 / 1200.0, rel=0.03)  # no drag in the model


def test_a_speed_controller_replaces_the_speed_hold(car):
    def coast(t, x, out, cmd):
        cmd[C.DRIVE_ACTIVE] = 1.0
        cmd[C.DRIVE] = 0.0

    held = simulate(car, Maneuver("hold", drive=profile([0.0], [500.0]), duration=2.0), SPEED).table
    coasting = simulate(
        car, Maneuver("hold", drive=profile([0.0], [500.0]), duration=2.0), SPEED, controller=coast
    ).table
    assert held["vx"].iloc[-1] > SPEED + 0.3
    assert coasting["vx"].iloc[-1] == pytest.approx(SPEED, abs=1e-3)


def test_the_closed_loop_refuses_what_it_cannot_run(car):
    quiet = lambda t, x, out, cmd: None  # noqa: E731
    with pytest.raises(SimulationError, match="control_dt"):
        simulate(car, straight(1.0), SPEED, controller=quiet, control_dt=0.0105)
    with pytest.raises(SimulationError, match="fixed-step monolithic"):
        simulate(car, straight(1.0), SPEED, controller=quiet, model="separated")
    with pytest.raises(SimulationError, match="record_every"):
        simulate(car, straight(1.0), SPEED, controller=quiet, record_every=3)
