"""The full car's quasi-static roll moment (the CG-height regression's restoring side) against
steady turns of the full car, and the estimator that uses it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import simulate
from rollover.estimation.cg_height import loaded_roll_inertia
from rollover.estimation.roll_moment import roll_moment_curve
from rollover.estimation.roll_regression import estimate_cg_height, loaded_vehicle
from rollover.maneuvers import standard as M
from rollover.models.roll_plane import RollPlaneParams
from rollover.physics.mismatch import MismatchDraw
from rollover.physics.sensors import with_measurements
from rollover.units import DEG, GRAVITY, KMH
from rollover.vehicle.record import load_vehicle

CORNERS = ("fl", "fr", "rr", "rl")


def _steady(vehicle, steer_deg, speed_kmh=60.0):
    """The last 0.5 s of a constant-steer turn: roll, a_y, yaw rate, heave and the full car's
    restoring moment -sum y_i F_z,i (patches at cos(phi) y_i0 + sin(phi) h_m about the CG)."""
    table = simulate(vehicle, M.constant_steer(steer_deg * DEG, duration=10), speed_kmh * KMH).table
    last = table.iloc[-50:].mean()
    b = vehicle.body
    y0 = {"fl": b.track_front / 2, "fr": -b.track_front / 2, "rr": -b.track_rear / 2, "rl": b.track_rear / 2}
    phi = last["roll"]
    moment = -sum(
        (math.cos(phi) * y0[c] + math.sin(phi) * b.mount_below_cg) * last[f"fz_{c}"] for c in CORNERS
    )
    return phi, last["ay"], last["yaw_rate"], last["z"], moment


@pytest.fixture(scope="module")
def thesis():
    return load_vehicle("thesis")


@pytest.mark.parametrize("name", ["thesis", "tall_suv"])
def test_the_curve_is_the_full_cars_steady_roll_moment(name):
    vehicle = load_vehicle(name)
    curve = roll_moment_curve(vehicle)
    k = RollPlaneParams.from_vehicle(vehicle).roll_stiffness
    w_hm = vehicle.body.mass * GRAVITY * vehicle.body.mount_below_cg
    for steer in (30, 60):
        phi, a_y, r, z, moment = _steady(vehicle, steer)
        assert math.degrees(phi) > 2.0
        # the solved equilibrium is the simulated one: within 0.1 % (the linear equivalent
        # (k - m g h_m) sin(phi) is 0.5-2 % off here)
        assert float(curve.moment_at(phi)) == pytest.approx(moment, rel=1e-3)
        linear = (k - w_hm) * math.sin(phi)
        assert abs(linear / moment - 1) > 0.003
        assert float(curve.heave_at(phi)) == pytest.approx(z, rel=0.05)
        # the secant stiffness makes the roll-plane regression read the full car's static height
        h = vehicle.body.cg_height
        ke = float(curve.secant_stiffness(phi, a_y, r, GRAVITY))
        m = vehicle.body.mass
        h_read = (ke - w_hm) * math.sin(phi) / (m * a_y * math.cos(phi))
        assert h_read == pytest.approx(h, rel=1e-3)
        h_linear = (k - w_hm) * math.sin(phi) / (m * a_y * math.cos(phi))
        assert h_linear / h - 1 > 0.002  # the softening the curve removes


def test_the_curve_is_odd_ends_before_a_wheel_lifts_and_maps_the_reading(thesis):
    curve = roll_moment_curve(thesis)
    assert np.allclose(curve.moment, -curve.moment[::-1], rtol=1e-6, atol=1e-3)
    assert np.allclose(curve.heave, curve.heave[::-1], atol=1e-9)
    # the body rises in a turn (progressive springs), by millimetres at 5 deg
    assert 1e-3 < float(curve.heave_at(5 * DEG)) < 1e-2
    # beyond the last point a wheel carries no load: within the tip-up roll, not at the grid's end
    assert 3 * DEG < curve.roll[-1] < 12 * DEG
    # the suspension reading is the roll to within a few per cent, and maps back exactly
    assert np.allclose(curve.true_roll(curve.suspension_roll), curve.roll, atol=1e-9)
    assert np.allclose(curve.suspension_roll, curve.roll, rtol=0.05)
    # at small roll the secant stiffness is the roll-plane equivalent's linear one
    k = RollPlaneParams.from_vehicle(thesis).roll_stiffness
    assert float(curve.secant_stiffness(0.2 * DEG, 0.0)) == pytest.approx(k, rel=2e-3)


def test_steady_cornering_of_a_variant_within_3_percent_after_5_s(thesis):
    """A variant the estimator is not told about (250 kg on the roof, the CG 6 cm further up);
    the mass given, the nominal file's curve at it. The linear equivalent reads it high."""
    truth = MismatchDraw(payload=250.0, payload_height=0.6, cg_shift=0.06).vehicle(thesis)
    log = with_measurements(simulate(truth, M.constant_steer(50 * DEG, duration=14), 60 * KMH).table, seed=5)
    t = log["t"].to_numpy()
    seconds = np.cumsum(np.diff(t, prepend=t[0]) * (np.abs(log["ay"].to_numpy()) > 2.0))
    h = truth.body.cg_height
    errors = {}
    for moment in ("full-car", "linear"):
        est = estimate_cg_height(log, thesis, mass=truth.body.mass, roll_moment=moment)
        e = (est["cg_height"].to_numpy() - h) / h
        errors[moment] = e[seconds >= 5.0]
    assert np.abs(errors["full-car"]).max() < 0.03
    # the correction is the softening: the linear equivalent reads it 1.5-3 % higher at 4.5-5 deg
    assert 0.01 < np.mean(errors["linear"] - errors["full-car"]) < 0.04


def test_a_light_payload_never_sits_above_the_roof(thesis):
    b = thesis.body
    # 40 kg more and the CG 10 cm up: the payload alone would sit 4.5 m above the CG
    m, h = b.mass + 40.0, b.cg_height + 0.1
    bounded = loaded_roll_inertia(b.mass, b.cg_height, b.roll_inertia, m, h, (-0.4, 1.0))
    dz = 40.0 * 1.0 / m  # the rise the payload explains at the roof bound
    assert bounded == pytest.approx(b.roll_inertia + b.mass * dz**2 + 40.0 * (1.0 - dz) ** 2)
    # within the bounds it is the payload that moves the CG there (mismatch's truth)
    truth = MismatchDraw(payload=300.0, payload_height=0.6).vehicle(thesis)
    got = loaded_roll_inertia(
        b.mass, b.cg_height, b.roll_inertia, truth.body.mass, truth.body.cg_height, (-0.4, 1.0)
    )
    assert got == pytest.approx(truth.body.roll_inertia, rel=1e-9)


def test_the_loaded_curve_follows_the_payload(thesis):
    """300 kg at the CG compress the progressive springs: the curve of the loaded file is stiffer
    in roll per unit of weight, and its heave at a roll smaller."""
    light, heavy = (
        roll_moment_curve(thesis),
        roll_moment_curve(loaded_vehicle(thesis, thesis.body.mass + 300)),
    )
    assert float(heavy.moment_at(4 * DEG)) > float(light.moment_at(4 * DEG))
    assert float(heavy.heave_at(4 * DEG)) < float(light.heave_at(4 * DEG))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"max_roll": 0.0}, "max_roll"),
        ({"max_roll": math.nan}, "max_roll"),
        ({"max_roll": math.radians(60.0)}, "max_roll"),
        ({"step": -0.01}, "step"),
        ({"step": 1.0, "max_roll": 0.1}, "step"),
    ],
)
def test_absurd_curve_arguments_are_refused_by_name(thesis, kwargs, match):
    with pytest.raises(ValueError, match=match):
        roll_moment_curve(thesis, **kwargs)


def test_an_unknown_roll_moment_form_is_refused_by_name(thesis):
    log = with_measurements(simulate(thesis, M.constant_steer(20 * DEG, duration=2), 60 * KMH).table, seed=1)
    with pytest.raises(ValueError, match="roll_moment must be 'full-car' or 'linear'"):
        estimate_cg_height(log, thesis, roll_moment="quadratic")
