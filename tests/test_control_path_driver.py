"""The closed loop with a path-following driver: the path deviation from the intended path."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.control import run_closed_loop
from rollover.control.path_following import Path, PathFollower
from rollover.maneuvers.standard import iso_lane_change_path, straight
from rollover.units import KMH
from rollover.vehicle.record import load_vehicle
from test_cli_conventions import key_problems

SPEED = 50 * KMH
RUN_UP = 30.0


@pytest.fixture(scope="module")
def lane_change():
    """The thesis car through an ISO 3888-2 centreline at 50 km/h, uncontrolled, steered by
    the path-following driver in the closed loop (no stability controller)."""
    car = load_vehicle("thesis")
    s, y = iso_lane_change_path(car.body.track_front + 0.2)
    x = np.concatenate([[0.0], RUN_UP + s, [RUN_UP + 61.0 + 40.0]])
    y = np.concatenate([[0.0], y, [0.0]])
    path = Path.from_points(x, y)
    driver = PathFollower(car, path, SPEED)
    duration = 5.0  # about 70 m
    run = run_closed_loop(car, straight(duration, speed_hold=False), SPEED, duration=duration, driver=driver)
    return run, driver, path


def test_the_driver_steers_the_truth_through_the_lane_change(lane_change):
    run, driver, path = lane_change
    tab = run.result.table
    offset = path.y.max()
    # in the offset lane (course x 25.5-36.5 m: simulation x 55.5-66.5) the car is across
    lane = tab[(tab["x"] > RUN_UP + 28.0) & (tab["x"] < RUN_UP + 36.0)]
    assert len(lane) > 0
    assert np.all(np.abs(lane["y"] - offset) < 0.5)
    # the speed loop through the powertrain (throttle, engine lag) holds 50 km/h within 2 km/h
    assert np.all(np.abs(tab["vx"] - SPEED) < 2 * KMH)


def test_path_deviation_is_measured_from_the_intended_path(lane_change):
    run, driver, path = lane_change
    assert run.path_reference == "intended" and run.path is path
    dev = run.path_deviation()
    # the same as the driver's own largest lateral error (its projection on the path, every
    # 10 ms; the deviation samples the truth every 10 ms too): a centimetre apart at most
    err = np.abs(np.array(driver.log["lateral_error"]))
    assert dev == pytest.approx(err.max(), abs=0.01)
    # it is not the distance from an uncontrolled run's path: against itself that is zero,
    # and the driver does not follow a lane change exactly
    assert dev > 0.05
    s = run.summary(run.result)
    assert s["path_reference"] == "intended" and s["path_deviation_m"] == pytest.approx(dev)


def test_without_a_driver_the_reference_is_the_uncontrolled_path():
    car = load_vehicle("thesis")
    run = run_closed_loop(car, straight(1.0), SPEED, duration=1.0)
    assert run.path is None and run.path_reference == "uncontrolled"
    with pytest.raises(ValueError, match="needs the uncontrolled run"):
        run.path_deviation()
    assert run.path_deviation(run.result) == 0.0  # no intervention


def test_simulate_path_driver_with_rsc_reports_the_deviation_from_the_course():
    args = (
        "simulate --vehicle thesis --maneuver double-lane-change --speed 60 --path-driver "
        "--controller rsc --json"
    )
    res = CliRunner().invoke(main, args.split())
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    assert s["path_reference"] == "intended"
    # the procedure's driver keeps within a lane's half-width of the course line at 60 km/h
    assert 0.0 < s["path_deviation_m"] < 1.0
    assert s["rollover_s"] is None
    assert key_problems(s) == []


def test_path_driver_needs_the_double_lane_change():
    res = CliRunner().invoke(main, "simulate --maneuver fishhook --path-driver --duration 1".split())
    assert res.exit_code != 0 and "--maneuver double-lane-change" in res.output
    assert "Traceback" not in res.output
