"""The tire: plausibility of the default, behaviour of the printed tables, edge cases."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover import load_vehicle
from rollover.physics import params as P
from rollover.physics.tire import cornering_stiffness, lateral_curve, slip_angle, slip_ratio, tire_forces

ALPHAS = np.radians(np.linspace(0.0, 25.0, 501))


@pytest.fixture(scope="module")
def default_tire():
    return load_vehicle("thesis")


def peak_lateral(vehicle, fz):
    return lateral_curve(vehicle, fz, ALPHAS).max()


@pytest.mark.parametrize("fz", [2000.0, 3000.0, 4500.0, 6000.0, 9000.0])
def test_default_peak_friction_is_plausible(default_tire, fz):
    mu = peak_lateral(default_tire, fz) / fz
    assert 0.7 <= mu <= 1.3


@pytest.mark.parametrize("fz", [3000.0, 4500.0, 6000.0])
def test_default_cornering_stiffness_is_in_range_of_car_tires(default_tire, fz):
    # passenger-car tires: about 40-100 kN/rad near their rated load
    c = cornering_stiffness(default_tire, fz)
    assert 40e3 <= c <= 110e3
    # and the numerical slope of the curve agrees with B C D
    slope = lateral_curve(default_tire, fz, [1e-5])[0] / 1e-5
    assert slope == pytest.approx(c, rel=1e-4)


def test_default_lateral_force_rises_with_load_to_twice_nominal(default_tire):
    nominal = default_tire.static_loads[0]
    loads = np.linspace(0.5 * nominal, 2.0 * nominal, 16)
    peaks = [peak_lateral(default_tire, fz) for fz in loads]
    assert np.all(np.diff(peaks) > 0)
    # at every slip angle too, not only at the peak
    curves = np.array([lateral_curve(default_tire, fz, ALPHAS[1:]) for fz in loads])
    assert np.all(np.diff(curves, axis=0) > 0)


def test_as_printed_lateral_peak_turns_negative_above_6kN():
    """The documented defect of Table B.5 (docs/errata.md): no cornering force at 7 kN."""
    printed = load_vehicle("thesis_as_printed")
    d = printed.tire.lateral_d
    assert d[0] + d[1] * 3000 + d[2] * 3000**2 == pytest.approx(2706.07)
    assert peak_lateral(printed, 5000.0) < 0.6 * 5000.0
    assert peak_lateral(printed, 7000.0) == 0.0  # D clipped at zero: the tire cannot corner
    assert cornering_stiffness(printed, 4500.0) < 12e3


@settings(deadline=None)  # the first example compiles the tire (seconds on a loaded machine)
@given(
    fz=st.floats(0.0, 20000.0),
    lam=st.floats(-1.0, 1.0),
    alpha=st.floats(-1.5, 1.5),
)
def test_forces_are_finite_odd_and_bounded(fz, lam, alpha):
    p = P.pack(load_vehicle("thesis"))
    fa, fb = tire_forces(p, fz, lam, alpha, 0.0)
    assert math.isfinite(fa) and math.isfinite(fb)
    # lateral force is odd in slip angle
    _, fb_neg = tire_forces(p, fz, lam, -alpha, 0.0)
    assert fb_neg == pytest.approx(-fb, abs=1e-9)
    # combined force stays inside the friction ellipse of the peaks
    dx = max(P_poly(p, P.TIRE_TRACKING if lam >= 0 else P.TIRE_BRAKING, fz), 0.0)
    dy = max(P_poly(p, P.TIRE_LATERAL, fz), 0.0)
    if dx > 0 and dy > 0:
        assert (fa / dx) ** 2 + (fb / dy) ** 2 <= 1.0 + 1e-9


def P_poly(p, block, fz):
    s = block + P.COEF_D
    return p[s] + p[s + 1] * fz + p[s + 2] * fz * fz


def test_lifted_wheel_makes_no_force(default_tire):
    p = P.pack(default_tire)
    assert tire_forces(p, 0.0, 0.1, 0.1, 0.05) == (0.0, 0.0)
    assert tire_forces(p, -10.0, 0.1, 0.1, 0.05) == (0.0, 0.0)


def test_slips_defined_at_standstill():
    assert slip_ratio(0.0, 0.3, 0.0) == 0.0
    assert slip_angle(0.0, 0.0) == 0.0
    assert math.isfinite(slip_ratio(10.0, 0.3, 0.0))
    assert math.isfinite(slip_angle(0.0, 1.0))
    # a wheel sliding sideways at standstill makes a restoring (leftward) force
    assert slip_angle(0.0, -0.1) > 0


def test_camber_thrust_pushes_toward_the_lean(default_tire):
    p = P.pack(default_tire)
    _, fb_left = tire_forces(p, 4500.0, 0.0, 0.0, 0.05)  # wheel top leaning left
    assert fb_left == pytest.approx(
        default_tire.tire.camber_thrust * 0.05 * 4500.0 / default_tire.tire.nominal_load
    )
    assert fb_left > 0
