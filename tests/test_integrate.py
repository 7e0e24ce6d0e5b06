"""Butcher tableaux as data: their invariants, and the observed order of convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import maneuvers as M
from rollover import simulate
from rollover.driver import N_SETTINGS, NEVER
from rollover.integrate import METHODS, forced_oscillator_rhs, run_fixed_step
from rollover.models import full_car as FC
from rollover.units import KMH


@pytest.mark.parametrize("tab", list(METHODS.values()), ids=list(METHODS))
def test_tableau_invariants(tab):
    a, b, c = tab.a, tab.b, tab.c
    assert b.sum() == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(a.sum(axis=1), c, atol=1e-15)  # row-sum condition
    assert np.all(np.triu(a) == 0.0)  # explicit
    # order conditions up to the method's order
    if tab.order >= 2:
        assert b @ c == pytest.approx(1 / 2)
    if tab.order >= 3:
        assert b @ c**2 == pytest.approx(1 / 3)
        assert b @ a @ c == pytest.approx(1 / 6)
    if tab.order >= 4:
        assert b @ c**3 == pytest.approx(1 / 4)
        assert (b * c) @ a @ c == pytest.approx(1 / 8)
        assert b @ a @ c**2 == pytest.approx(1 / 12)
        assert b @ a @ a @ c == pytest.approx(1 / 24)


@pytest.mark.parametrize("name", list(METHODS))
def test_observed_order_on_forced_oscillator(name):
    tab = METHODS[name]
    w = 3.0

    def final(dt):
        n = int(round(2.0 / dt))
        settings = np.zeros(N_SETTINGS)
        out = run_fixed_step(
            forced_oscillator_rhs,
            np.array([1.0, 0.0]),
            0.0,
            dt,
            n,
            tab.a,
            tab.b,
            tab.c,
            (w,),
            np.array([NEVER]),
            settings,
            1,
            0,
            1,
            1e9,
            1,
        )
        return out[1][out[3] - 1]

    # exact solution of x'' + w^2 x = cos t, x(0) = 1, x'(0) = 0
    t = 2.0
    xp = math.cos(t) / (w * w - 1)
    exact = (1 - 1 / (w * w - 1)) * math.cos(w * t) + xp
    errs = [abs(final(dt)[0] - exact) for dt in (0.02, 0.01, 0.005)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert orders == pytest.approx([tab.order, tab.order], abs=0.25)


def test_rk4_fourth_order_on_the_full_car_model(sedan, sedan_reference):
    """Smooth maneuver (steer ramp with breakpoints on every step grid), smooth tire
    (braking set = tracking set so the slip-ratio sign switch has no kink)."""
    t = sedan.tire
    smooth = sedan.with_changes(
        tire={
            "braking_b": t.tracking_b,
            "braking_c": t.tracking_c,
            "braking_d": t.tracking_d,
            "braking_e": t.tracking_e,
        }
    )
    man = M.step_steer(sedan_reference, start=0.5, rate=sedan_reference / 0.5)
    slots = [FC.Y, FC.VY_ROAD, FC.YAW_RATE, FC.ROLL, FC.ROLL_RATE, FC.PITCH, FC.Z]

    def final(dt):
        r = simulate(smooth, man, speed=25.0, duration=2.0, dt=dt)
        return r.table[[FC.STATE_NAMES[s] for s in slots]].iloc[-1].to_numpy()

    ref = final(1 / 16000)
    errs = [np.max(np.abs(final(dt) - ref) / (np.abs(ref) + 1e-3)) for dt in (1 / 500, 1 / 1000, 1 / 2000)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > 3.5) & (orders < 4.6)), (errs, orders)


def test_adaptive_reference_agrees_with_rk4(sedan, sedan_reference):
    man = M.sine_with_dwell(2.0 * sedan_reference)
    fixed = simulate(sedan, man, speed=80 * KMH, duration=4.0, dt=1e-3)
    ref = simulate(sedan, man, speed=80 * KMH, duration=4.0, dt=1e-3, adaptive=True, rtol=1e-9, atol=1e-11)
    n = min(len(fixed.table), len(ref.table))
    diff = np.abs(fixed.table["roll"].to_numpy()[:n] - ref.table["roll"].to_numpy()[:n])
    assert diff.max() < math.radians(0.01)
