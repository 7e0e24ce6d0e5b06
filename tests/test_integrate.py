"""Butcher tableaux as data: their invariants, and the observed order of convergence."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from rollover import simulate
from rollover.integration.loop import events, run_config, run_fixed_step, slot_events
from rollover.integration.solvers import METHODS, forced_oscillator_rhs
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import N_SETTINGS, NEVER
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
        config = run_config(dt, n, n_aux=1)
        out = run_fixed_step(
            forced_oscillator_rhs,
            *slot_events(0, 1),
            np.array([1.0, 0.0]),
            0.0,
            config,
            tab.arrays,
            (w,),
            events(np.array([NEVER]), settings, 1e9),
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


# -- exponential RK4 (ETDRK4 on the stiff rows) ----------------------------------------------


@njit(cache=False)
def _stiff_relaxation_rhs(t, x, args, aux, dx):
    """x0' = lam (x0 - cos t) - sin t (exact: cos t + (x0(0) - 1) e^(lam t)) and the
    non-stiff oscillator x1'' = -x1 in slots 1, 2; aux[0] = x0."""
    lam = args[0]
    dx[0] = lam * (x[0] - math.cos(t)) - math.sin(t)
    dx[1] = x[2]
    dx[2] = -x[1]
    aux[0] = x[0]


def _run_exp(dt, rows, lam=-2000.0, t_end=2.0):
    from rollover.integration.loop import run_exponential

    n = int(round(t_end / dt))
    config = run_config(dt, n, n_aux=1)
    stiff_rows = np.asarray(rows, dtype=np.int64)
    t, x, _, k, status = run_exponential(
        _stiff_relaxation_rhs,
        *slot_events(1, 2),
        np.array([3.0, 1.0, 0.0]),
        0.0,
        config,
        stiff_rows,
        (lam,),
        events(np.array([NEVER]), np.zeros(N_SETTINGS), 1e9),
    )
    return t[k - 1], x[k - 1], status


def test_exponential_rk4_is_stable_and_accurate_past_the_explicit_limit():
    """lam h = -20: far past RK4's -2.79, the stiff row's decay is taken exactly and the
    slow forcing followed; the non-stiff rows are RK4's fourth order."""
    t, x, status = _run_exp(0.01, [0])
    assert status == 0 and t == pytest.approx(2.0)
    assert x[0] == pytest.approx(math.cos(2.0), abs=2e-6)  # the transient 2 e^(-4000) is gone
    assert x[1] == pytest.approx(math.cos(2.0), abs=1e-8)
    errs = [abs(_run_exp(dt, [0])[1][1] - math.cos(2.0)) for dt in (0.02, 0.01)]
    assert math.log2(errs[0] / errs[1]) == pytest.approx(4.0, abs=0.3)


def test_exponential_rk4_without_stiff_rows_is_classical_rk4():
    from rollover.integration.solvers import RK4

    dt = 0.01
    _, x_exp, status = _run_exp(dt, [], lam=-1.0)
    config = run_config(dt, 200, n_aux=1)
    t, x, _, k, _ = run_fixed_step(
        _stiff_relaxation_rhs,
        *slot_events(1, 2),
        np.array([3.0, 1.0, 0.0]),
        0.0,
        config,
        RK4.arrays,
        (-1.0,),
        events(np.array([NEVER]), np.zeros(N_SETTINGS), 1e9),
    )
    assert status == 0
    np.testing.assert_allclose(x_exp, x[k - 1], rtol=0, atol=1e-14)


def test_the_etd_weights_meet_their_series_at_the_switch():
    from rollover.integration.solvers import etd_coefficients

    for z in (-0.999999, -1.000001, 0.999999, 1.000001):
        near = etd_coefficients(z)
        far = etd_coefficients(z * (1 + 1e-12))
        np.testing.assert_allclose(near, far, rtol=1e-9)
    ez, ez2, phi, f1, f2, f3 = etd_coefficients(0.0)
    assert (ez, ez2, phi) == (1.0, 1.0, 1.0) and f1 == f2 == f3 == pytest.approx(1 / 6)


def test_the_default_full_car_run_meets_a_fine_rk4_run():
    """The default (exponential RK4, 5 ms) against RK4 at 0.25 ms on a fishhook: under
    0.01 deg RMS roll, and the countersteer located inside its step."""
    from rollover import load_vehicle, reference_steer_angle

    v = load_vehicle("tall_suv")
    man = M.fishhook(6.5 * reference_steer_angle(v), duration=5.0)
    fast = simulate(v, man, 60 * KMH)
    fine = simulate(v, man, 60 * KMH, dt=2.5e-4, method="rk4")
    assert float(fast.table["t"].iloc[1]) == pytest.approx(5e-3)
    t = fine.table["t"].to_numpy()
    err = np.interp(t, fast.table["t"], fast.table["roll"]) - fine.table["roll"].to_numpy()
    assert math.degrees(math.sqrt(np.mean(err**2))) < 0.01
    assert fast.events["countersteer"] == pytest.approx(fine.events["countersteer"], abs=2e-4)
