"""Rollover indices (Rajamani (1)-(3)) and time to threshold."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rollover.physics import indices as I
from rollover.units import GRAVITY, KMH


def test_ltr_limits_and_symmetry():
    assert I.load_transfer_ratio(0.0, 5000.0) == 1.0
    assert I.load_transfer_ratio(5000.0, 0.0) == -1.0
    assert I.load_transfer_ratio(3000.0, 3000.0) == 0.0
    assert I.load_transfer_ratio(0.0, 0.0) == 0.0
    np.testing.assert_allclose(I.load_transfer_ratio([1.0, 2.0], [3.0, 2.0]), [0.5, 0.0])


def test_ltr_of_the_simulation_matches_its_tire_loads(sedan_fishhook):
    df = sedan_fishhook.table
    left = df["fz_fl"] + df["fz_rl"]
    right = df["fz_fr"] + df["fz_rr"]
    np.testing.assert_allclose(I.load_transfer_ratio(left, right), df["ltr"], atol=1e-12)


def test_rollover_index_reduces_to_rigid_vehicle_and_approximation():
    h, t = 0.7, 1.45
    ay = 0.5 * GRAVITY
    assert I.rollover_index(ay, 0.0, h, t) == pytest.approx(I.rollover_index_approx(ay, h, t))
    # tip-up of a rigid vehicle: a_y / g = SSF gives R = 1
    assert I.rollover_index_approx(I.static_stability_factor(t, h) * GRAVITY, h, t) == pytest.approx(1.0)
    # roll adds to R in the direction of the turn
    assert I.rollover_index(ay, 0.05, h, t) > I.rollover_index_approx(ay, h, t)
    assert I.critical_roll(t, h) == pytest.approx(math.atan(t / (2 * h)))
    with pytest.raises(ValueError):
        I.rollover_index(ay, 0.0, -1.0, t)


def test_rollover_index_against_the_full_car_in_a_steady_turn(sedan, sedan_reference):
    """With h_R the CG height, (2) tracks the full car's LTR in a steady turn (within the
    model's lateral CG shift, which (2) leaves out)."""
    from rollover import simulate
    from rollover.maneuvers import standard as M

    r = simulate(sedan, M.constant_steer(2 * sedan_reference, start=0.5), 80 * KMH, duration=6.0)
    last = r.table.iloc[-1]
    est = I.rollover_index(last["ay"], last["roll"], sedan.body.cg_height, sedan.track)
    assert est == pytest.approx(last["ltr"], rel=0.08)


def test_time_to_threshold_on_a_constructed_trajectory():
    t = np.linspace(0.0, 2.0, 201)
    roll = 0.5 * t  # reaches 0.8 rad at 1.6 s
    assert I.time_to_threshold(t, roll, 0.8) == pytest.approx(1.6)
    assert I.time_to_threshold(t, -roll, 0.8) == pytest.approx(1.6)  # either side
    assert I.time_to_threshold(t, roll, 5.0) == math.inf
    assert I.time_to_threshold(t, roll + 1.0, 0.8) == 0.0


@given(st.floats(0.01, 10.0), st.floats(0.05, 1.9))
def test_time_to_threshold_of_a_ramp_is_exact(rate, thr):
    t = np.linspace(0.0, 2.0, 401)
    expected = thr / rate
    got = I.time_to_threshold(t, rate * t, thr)
    if expected <= 2.0:
        assert got == pytest.approx(expected, rel=1e-9, abs=1e-12)
    else:
        assert got == math.inf
