"""Model mismatch: reproducible draws, and each factor reaches the truth it is meant to change."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover import load_vehicle, simulate
from rollover.maneuvers import standard as M
from rollover.physics.mismatch import MismatchDraw, MismatchError, MismatchSpec, axle_roll_stiffness, draw
from rollover.physics.sensors import ImuMounting, SensorError, with_measurements
from rollover.physics.tire import cornering_stiffness
from rollover.units import DEG, GRAVITY


@pytest.fixture(scope="module")
def suv():
    return load_vehicle("tall_suv")


def test_draws_are_reproducible_from_the_seed_and_differ_between_seeds(suv):
    spec = MismatchSpec()
    assert draw(suv, spec, 3) == draw(suv, spec, 3)
    assert draw(suv, spec, 3) != draw(suv, spec, 4)


def test_draws_stay_in_their_ranges(suv):
    spec = MismatchSpec()
    for seed in range(200):
        d = draw(suv, spec, seed)
        assert abs(d.payload) <= 0.10 * suv.body.mass
        assert abs(d.cg_shift) <= 0.08
        assert 0.8 <= d.roll_inertia_factor <= 1.2 and 0.8 <= d.roll_stiffness_factor <= 1.2
        assert 0.8 <= d.roll_damping_factor <= 1.2 and 0.85 <= d.cornering_factor <= 1.15
        assert 0.8 <= d.friction <= 1.1 and 0.98 <= d.accel_scale <= 1.02
        assert abs(d.mount_roll) <= 1 * DEG and abs(d.mount_pitch) <= 1 * DEG


def test_switching_one_factor_off_leaves_the_others(suv):
    on = draw(suv, MismatchSpec(), 11)
    off = draw(suv, MismatchSpec.from_dict({"cg_height": False}), 11)
    assert off.cg_shift == 0.0
    assert off.payload == on.payload and off.roll_stiffness_factor == on.roll_stiffness_factor


def test_no_mismatch_is_the_nominal_vehicle(suv):
    d = draw(suv, MismatchSpec.off(), 5)
    assert d.is_nominal and d.vehicle(suv) is suv


def test_payload_placed_high_raises_the_cg_and_the_roll_inertia(suv):
    d = MismatchDraw(payload=200.0, payload_height=0.6)
    truth = d.vehicle(suv)
    assert truth.body.mass == pytest.approx(2200.0) and truth.body.sprung_mass == pytest.approx(1970.0)
    # CG: (2000 * 0.72 + 200 * 1.32) / 2200
    assert truth.body.cg_height == pytest.approx((2000 * 0.72 + 200 * 1.32) / 2200)
    dz = 200 * 0.6 / 2200
    assert truth.body.roll_inertia == pytest.approx(900 + 2000 * dz**2 + 200 * (0.6 - dz) ** 2)
    assert truth.static_stability_factor < suv.static_stability_factor
    # the static loads carry the payload's weight
    assert sum(truth.static_loads) == pytest.approx(2200 * GRAVITY)


def test_cg_shift_and_inertia_factor(suv):
    truth = MismatchDraw(cg_shift=-0.05, roll_inertia_factor=1.2).vehicle(suv)
    assert truth.body.cg_height == pytest.approx(0.67)
    assert truth.body.roll_inertia == pytest.approx(1.2 * 900)


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_roll_stiffness_factor_scales_the_total_roll_stiffness(suv, factor):
    truth = MismatchDraw(roll_stiffness_factor=factor).vehicle(suv)
    assert sum(axle_roll_stiffness(truth)) == pytest.approx(factor * sum(axle_roll_stiffness(suv)))
    assert truth.static_compressions == pytest.approx(suv.static_compressions)  # ride height kept


def test_stiffer_roll_means_less_steady_roll(suv):
    """Physics: in the same steady turn, roll falls with the roll stiffness."""
    man = M.constant_steer(40 * DEG, duration=4.0)
    roll = {}
    for f in (0.8, 1.2):
        res = simulate(MismatchDraw(roll_stiffness_factor=f).vehicle(suv), man, 15.0, duration=4.0, dt=2e-3)
        last = res.table[res.table["t"] > 3.0]
        roll[f] = abs(last["roll"].mean()) / abs(last["ay"].mean())
    # a roll gradient m_s h' / (K - m_s g h'): 1.5x the stiffness, well over 1.3x less roll
    assert roll[0.8] / roll[1.2] > 1.3


def test_damping_factor(suv):
    truth = MismatchDraw(roll_damping_factor=0.8).vehicle(suv)
    assert truth.suspension.damping_front == pytest.approx(0.8 * suv.suspension.damping_front)
    assert truth.suspension.damping_rear == pytest.approx(0.8 * suv.suspension.damping_rear)


def test_cornering_factor_scales_cornering_stiffness_not_the_peak(suv):
    truth = MismatchDraw(cornering_factor=1.15).vehicle(suv)
    fz = 5500.0
    assert cornering_stiffness(truth, fz) == pytest.approx(1.15 * cornering_stiffness(suv, fz))
    assert truth.tire.lateral_d == suv.tire.lateral_d


def _straight_log(vehicle, mounting):
    res = simulate(vehicle, M.straight(duration=2.0), 20.0, duration=2.0, dt=2e-3)
    return with_measurements(res.table, seed=1, mounting=mounting)


def test_accelerometer_scale_and_mount_roll_reach_the_measurement(suv):
    base = _straight_log(suv, None)
    tilted = _straight_log(suv, MismatchDraw(mount_roll=1 * DEG).mounting())
    # a 1 deg roll misalignment lets the vertical specific force into the lateral channel
    offset = float(np.mean(tilted["meas_ay"] - base["meas_ay"]))
    assert abs(offset) == pytest.approx(GRAVITY * math.sin(1 * DEG), rel=0.05)
    # the truth stays in the body frame
    np.testing.assert_allclose(tilted["ay_body"], base["ay_body"])


def test_mount_pitch_mixes_yaw_rate_into_the_roll_gyro(suv):
    res = simulate(suv, M.constant_steer(40 * DEG, duration=3.0), 15.0, duration=3.0, dt=2e-3)
    table = res.table
    m = ImuMounting(pitch=1 * DEG).apply(table)
    # sensor x turned by the pitch misalignment: it reads p cos(d) - r sin(d)
    expected = np.cos(DEG) * table["roll_rate_body"] - np.sin(DEG) * table["yaw_rate_body"]
    np.testing.assert_allclose(m["roll_rate_body"], expected, atol=1e-12)


def test_accel_scale_scales(suv):
    res = simulate(suv, M.constant_steer(40 * DEG, duration=2.0), 15.0, duration=2.0, dt=2e-3)
    m = ImuMounting(accel_scale=1.02).apply(res.table)
    np.testing.assert_allclose(m["ay_body"], 1.02 * res.table["ay_body"])


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"mass": 0.9}, r"^mismatch: mass must be a number in \[0, 0\.5\], got 0\.9$"),
        (
            {"friction": [1.1, 0.8]},
            r"^mismatch: friction must be a range within \[0\.2, 1\.5\], got \(1\.1, 0\.8\)$",
        ),
        ({"roll_inertia": "lots"}, r"^mismatch: roll_inertia must be a number or false, got 'lots'$"),
        ({"payload": 0.1}, r"^mismatch: unknown key\(s\) payload; known: accel_scale, cg_height, "),
        ({"cg_height": math.nan}, r"^mismatch: cg_height must be a number or false, got nan$"),
    ],
)
def test_bad_mismatch_tables_are_named(data, match):
    with pytest.raises(MismatchError, match=match):
        MismatchSpec.from_dict(data)


def test_degree_keys_are_degrees():
    spec = MismatchSpec.from_dict({"mount_roll_deg": 2.0, "mount_pitch_deg": 0.5})
    assert spec.mount_roll == pytest.approx(2 * DEG) and spec.mount_pitch == pytest.approx(0.5 * DEG)


@settings(max_examples=40, deadline=None)
@given(st.floats(-1.0, 1.0), st.floats(0.5, 1.5))
def test_mounting_validation(roll, scale):
    if abs(roll) > 0.35:
        with pytest.raises(SensorError):
            ImuMounting(roll=roll, accel_scale=scale)
    else:
        assert ImuMounting(roll=roll, accel_scale=scale).accel_scale == scale
