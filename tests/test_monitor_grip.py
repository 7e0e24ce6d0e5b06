"""The grip estimate (rollover.monitor.grip) from first principles, and its wiring."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import load_vehicle, simulate
from rollover.maneuvers import standard as M
from rollover.monitor import MonitorSettings, RolloverMonitor
from rollover.monitor.grip import GripEstimate, GripReference, GripSettings
from rollover.physics.road import Road

DEG = math.pi / 180


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("thesis")


@pytest.fixture(scope="module")
def reference(vehicle):
    return GripReference.of(vehicle)


def _ramp(vehicle, friction):
    man = M.ramp_steer(40 * DEG, start=1.0, maximum=200 * DEG, duration=6.0)
    run = simulate(vehicle, man, 22.0, Road.constant(friction=friction), duration=6.0, record_interval=0.01)
    return run.table


def _read(reference, table):
    grip = GripEstimate(reference)
    factors = [
        grip.step(r.t, r.vx, r.ay, r.yaw_rate, r.handwheel, r.ltr) for r in table.itertuples(index=False)
    ]
    return np.array(factors)


def test_reference_is_physical(vehicle, reference):
    # the capacity at rest is the tires' peak over the load: 0.7 to 1.3 g for a road tire
    assert 0.7 * 9.81 < reference.capacity[0] < 1.3 * 9.81
    # the load transfer costs capacity (load-sensitive tires), up to the inner wheels' lift
    below_lift = reference.ay_grid <= 6.0
    assert np.all(np.diff(reference.capacity[below_lift]) <= 1e-9)
    # the linear yaw rate at a small angle is the kinematic one, v delta / L, to the understeer
    r = reference.linear_yaw_rate(10.0, 16.0 * 0.01)
    assert r == pytest.approx(10.0 * 0.01 / vehicle.wheelbase, rel=0.05)


def test_a_road_of_0_7_reads_0_7(reference):
    # the truth's road is 0.7 of the file's tires: the car slides (no lift) and the estimate
    # reads the plateau it holds; tolerance 0.05 (the slack, 0.03, plus the quasi-static loads)
    table = _ramp(load_vehicle("thesis"), 0.7)
    assert float(np.max(np.abs(table["ltr"]))) < 0.9
    factors = _read(reference, table)
    assert factors[-1] == pytest.approx(0.7, abs=0.05)
    assert np.all(factors <= 1.0)


def test_a_nominal_run_reads_1(reference):
    # on the file's road the car lifts before it slides: the estimate stays at 1
    table = _ramp(load_vehicle("thesis"), 1.0)
    factors = _read(reference, table)
    assert np.all(factors == 1.0)


def test_bad_samples_are_skipped(reference):
    grip = GripEstimate(reference, GripSettings(hold_time=0.0))
    for t, ay in ((0.0, math.nan), (0.01, math.inf)):
        assert grip.step(t, 20.0, ay, 0.1, 1.0, 0.2) == 1.0
    # a sliding sample lowers it; a NaN after it leaves it where it is
    low = grip.step(0.02, 20.0, 4.0, 0.2, 3.0, 0.3)
    assert low < 0.6
    assert grip.step(0.03, math.nan, 4.0, 0.2, 3.0, 0.3) == low


def test_never_above_the_file_and_raised_by_evidence(reference):
    grip = GripEstimate(reference, GripSettings(hold_time=0.0))
    low = grip.step(0.0, 20.0, 4.0, 0.2, 3.0, 0.3)
    # the car then holds more than the factor allows: believe it at once
    higher = grip.step(0.01, 20.0, 7.0, 0.35, 0.5, 0.5)
    assert higher > low
    assert grip.step(0.02, 20.0, 30.0, 1.0, 0.5, 0.5) == 1.0


def test_a_lifting_car_is_not_read_as_sliding(reference):
    # the same saturated sample with the load transfer near the lift says nothing about grip
    grip = GripEstimate(reference, GripSettings(hold_time=0.0))
    assert grip.step(0.0, 20.0, 4.0, 0.2, 3.0, 0.95) == 1.0


def _lane_change_friction(vehicle, speed: float) -> float:
    """The lowest friction factor the grip estimate reads over the ISO lane change at ``speed``."""
    tb = simulate(
        vehicle, M.double_lane_change(vehicle, speed), speed, duration=5.0, record_interval=0.01
    ).table
    mon = RolloverMonitor(vehicle, MonitorSettings(grip_estimate=True, record=0))
    low = 1.0
    for r in tb.iloc[::2].itertuples(index=False):
        mon.update(
            r.t,
            {c: getattr(r, c) for c in ("vx", "ay", "yaw_rate", "roll_rate")},
            {"handwheel": r.handwheel},
        )
        low = min(low, mon.ensemble.friction)
    return low


@pytest.mark.xfail(strict=True, reason="known defect, why grip_estimate is off by default")
def test_a_lane_change_at_the_tires_own_limit_is_not_read_as_lost_friction(vehicle):
    # at 20 m/s the ISO lane change holds the car at its tires' own limit (peak a_y 0.80 g at
    # 15, 17 and 20 m/s alike, |LTR| 0.91) on the file's road: the estimate reads 0.83 of the
    # file's friction, taking the tires' saturation against its linear single-track demand for a
    # slide (measured after the steering robot's rate limit smoothed the lane change's steps)
    assert _lane_change_friction(vehicle, 20.0) == 1.0


def test_monitor_keeps_the_predictors_on_a_nominal_drive(vehicle):
    # a lane change inside the grip (12 m/s: peak a_y 0.75 g, |LTR| 0.83; at 20 m/s the car is at
    # its limit, the test above): the monitor with the estimate on never moves the predictors'
    # friction and gives the same statuses as without it
    man = M.double_lane_change(vehicle, 12.0)
    run = simulate(vehicle, man, 12.0, duration=5.0, record_interval=0.01)
    tb = run.table
    on = RolloverMonitor(vehicle, MonitorSettings(grip_estimate=True, record=0))
    off = RolloverMonitor(vehicle, MonitorSettings(record=0))
    cols = ("vx", "ay", "yaw_rate", "roll_rate")
    for r in tb.iloc[::2].itertuples(index=False):
        z = {c: getattr(r, c) for c in cols}
        a = on.update(r.t, z, {"handwheel": r.handwheel})
        b = off.update(r.t, z, {"handwheel": r.handwheel})
        assert on.ensemble.friction == 1.0
        assert a.level == b.level and a.peak_ltr == b.peak_ltr


def test_monitor_takes_the_grip(vehicle):
    # on the 0.7 road the monitor's predictors end on the grip the car showed
    table = _ramp(vehicle, 0.7)
    mon = RolloverMonitor(vehicle, MonitorSettings(grip_estimate=True, record=0))
    for r in table.iloc[::2].itertuples(index=False):
        mon.update(
            r.t,
            {"vx": r.vx, "ay": r.ay, "yaw_rate": r.yaw_rate, "roll_rate": r.roll_rate},
            {"handwheel": r.handwheel},
        )
    assert mon.ensemble.friction == pytest.approx(0.7, abs=0.08)
    assert mon.predictor.road[4, 0] == pytest.approx(mon.ensemble.friction)
