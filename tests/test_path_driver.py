"""The path-following driver against closed forms: pure pursuit on a line and on a circle."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from rollover.control.path_following import (
    DriverSettings,
    Path,
    PathError,
    PathFollower,
    circle_path,
    straight_path,
)
from rollover.maneuvers.standard import constant_steer, straight
from rollover.sim.simulate import simulate
from rollover.standards.iso3888_2 import course_line, driver_settings
from rollover.units import DEG, KMH
from rollover.vehicle.record import load_vehicle


@pytest.fixture(scope="module")
def car():
    return load_vehicle("thesis")


def test_an_offset_on_a_straight_line_decays_as_linear_pure_pursuit(car):
    # e'' + (2/d) e' + (2/d^2) e = 0 in distance: e0 exp(-s/d) (cos(s/d) + sin(s/d))
    speed, e0 = 40 * KMH, 0.5
    settings = DriverSettings(reaction_delay=0.0, lead_time=0.0)
    driver = PathFollower(car, straight_path(200.0, lateral=e0), speed, settings)
    simulate(car, straight(8.0, speed_hold=False), speed, controller=driver)
    d = settings.preview_distance + settings.preview_time * speed
    s = np.array(driver.log["s"])
    error = np.array(driver.log["lateral_error"])
    closed_form = -e0 * np.exp(-s / d) * (np.cos(s / d) + np.sin(s / d))
    assert np.abs(error - closed_form).max() < 0.03 * e0  # the tire and yaw lags are small
    assert abs(error[-1]) < 1e-3


def test_on_a_circle_the_steady_error_follows_the_steering_gain(car):
    radius, speed = 40.0, 50 * KMH
    # a driver steering kinematically (K = 0) gets g = L / (L + K v^2) of the curvature it
    # asks and settles D outside: g (1/R + 2 D / d^2) = 1 / (R + D)
    settings = DriverSettings(understeer_gradient=0.0, lead_time=0.0)
    driver = PathFollower(car, circle_path(radius, turns=1.2), speed, settings)
    run = simulate(car, straight(10.0, speed_hold=False), speed, controller=driver).table
    v = math.hypot(run["vx_road"].iloc[-1], run["vy_road"].iloc[-1])
    d = settings.preview_distance + settings.preview_time * v
    # the vehicle's understeer gradient at this operating point, measured open loop with the
    # driver's steady handwheel (the vehicle's steady state, not the driver's geometry)
    steer = driver.log["handwheel"][-1]
    ss = simulate(car, constant_steer(steer, start=0.2, duration=8.0), v, record_every=10).table.iloc[-1]
    ay = ss["vx"] * ss["yaw_rate"]
    understeer = (steer / car.steering.ratio - car.wheelbase * ss["yaw_rate"] / ss["vx"]) / ay
    g = car.wheelbase / (car.wheelbase + understeer * v**2)
    # g (2/d^2) D^2 + g (1/R + 2R/d^2) D + g - 1 = 0
    qa, qb, qc = 2 * g / d**2, g * (1 / radius + 2 * radius / d**2), g - 1
    expected = (-qb + math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    error = np.array(driver.log["lateral_error"])
    assert -error[-1] == pytest.approx(expected, rel=0.1)  # outside the circle
    assert abs(error[-1] - error[-100]) < 1e-3  # converged
    assert v == pytest.approx(speed, abs=0.05)  # the speed loop holds it
    # with the vehicle's linear understeer gradient it stays within a centimetre
    driver = PathFollower(car, circle_path(radius, turns=1.2), speed)
    simulate(car, straight(10.0, speed_hold=False), speed, controller=driver)
    assert abs(driver.log["lateral_error"][-1]) < 0.01


def test_a_lane_change_is_followed_and_the_limits_hold(car):
    speed = 40 * KMH
    line = course_line(car, speed)
    path = Path.from_points(line.x - line.x[0], line.y)
    settings = replace(driver_settings(), max_handwheel=90 * DEG, max_handwheel_rate=400 * DEG)
    driver = PathFollower(car, path, speed, settings)
    run = simulate(car, straight(10.0, speed_hold=False), speed, controller=driver).table
    error = np.abs(driver.log["lateral_error"])
    assert error.max() < 0.15  # well within lane 3's 0.5 m spare width a side
    assert error[-1] < 0.01  # converged back onto the line
    hw = np.array(driver.log["handwheel"])
    assert np.abs(hw).max() <= 90 * DEG + 1e-12
    assert np.abs(np.diff(hw)).max() <= 400 * DEG * 0.01 + 1e-12
    assert np.abs(run["handwheel"]).max() > 20 * DEG  # it did steer


def test_the_reaction_delay_shifts_the_steering(car):
    speed = 40 * KMH
    path = straight_path(100.0, lateral=0.5)
    quick = PathFollower(car, path, speed, DriverSettings(reaction_delay=0.0))
    slow = PathFollower(car, path, speed, DriverSettings(reaction_delay=0.2))
    for driver in (quick, slow):
        simulate(car, straight(0.5, speed_hold=False), speed, controller=driver)
    first = [int(np.flatnonzero(np.array(d.log["handwheel"]) != 0.0)[0]) for d in (quick, slow)]
    assert first == [1, 20]  # the rate limit starts with the first interval; 0.2 s at 10 ms a step
    # what the slow driver does then is what the quick one did from the same (initial) view
    assert slow.log["handwheel"][first[1]] == pytest.approx(quick.log["handwheel"][first[0]], rel=1e-9)


def test_the_speed_loop_brakes_to_a_lower_target(car):
    driver = PathFollower(car, straight_path(300.0), lambda s: 50 * KMH)
    run = simulate(car, straight(8.0, speed_hold=False), 70 * KMH, controller=driver).table
    assert run["vx"].iloc[-1] == pytest.approx(50 * KMH, abs=0.3)
    assert run["brake_torque"].max() > 0


def test_bad_paths_and_settings_are_refused():
    with pytest.raises(PathError, match="differ"):
        Path.from_points([0.0, 0.0, 1.0], [0.0, 0.0, 1.0])
    with pytest.raises(PathError, match="2 points"):
        Path.from_points([0.0], [0.0])
    with pytest.raises(PathError, match="reaction_delay"):
        DriverSettings(reaction_delay=-0.1)
    with pytest.raises(PathError, match="max_handwheel_rate"):
        DriverSettings(max_handwheel_rate=0.0)
