"""The predictor: consistent with the simulation it predicts, and its time to rollover."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import simulate
from rollover.maneuvers import standard as M
from rollover.models import full_car as FC
from rollover.sim.prediction import predict
from rollover.standards.procedures import reference_steer_angle


def test_prediction_with_the_same_model_reproduces_the_simulation(sedan):
    """From a state of a J-turn (steer held afterwards), the full-car predictor continues the
    very trajectory and predicts the rollover at the simulated time."""
    a = reference_steer_angle(sedan)
    man = M.j_turn(8 * a, start=0.5)
    truth = simulate(sedan, man, 90 / 3.6, duration=5.0, dt=1e-3)  # the predictor steps 1 ms RK4 too
    assert truth.events["rollover"] is not None
    t_now = 0.8  # after the ramp: the handwheel is held from here on
    k = int(round(t_now / 1e-3))
    state = truth.table[list(FC.STATE_NAMES)].iloc[k].to_numpy()
    pred = predict(sedan, state, float(truth.table["handwheel"].iloc[k]), horizon=3.0, model="full", dt=1e-3)
    n = min(len(pred.t), len(truth.table) - k)
    np.testing.assert_allclose(pred.roll[:n], truth.table["roll"].to_numpy()[k : k + n], atol=1e-6)
    assert pred.time_to_rollover == pytest.approx(truth.events["rollover"] - t_now, abs=2e-3)
    assert pred.time_to_two_wheel_lift <= pred.time_to_rollover


def test_no_rollover_within_the_horizon_is_infinite(sedan):
    x0 = FC.initial_state(sedan, 20.0)
    pred = predict(sedan, x0, 0.1, horizon=1.0, model="full")
    assert pred.time_to_rollover == math.inf and pred.time_to_two_wheel_lift == math.inf
    assert pred.t[-1] == pytest.approx(1.0)


def test_bad_prediction_arguments(sedan):
    x0 = FC.initial_state(sedan, 20.0)
    with pytest.raises(ValueError, match="horizon"):
        predict(sedan, x0, 0.1, horizon=-1.0, model="full")
    with pytest.raises(ValueError, match="handwheel"):
        predict(sedan, x0, math.nan, model="full")


@pytest.mark.parametrize(
    ("method", "dt", "free_rolling", "tol"),
    [("rk4", 1e-3, False, 3e-3), ("heun", 1e-2, True, 0.02), ("rk4", 2e-2, True, 0.02)],
)
def test_fast_predictor_agrees_with_the_full_car_simulation(sedan, method, dt, free_rolling, tol):
    """The monitor's predictor continues a J-turn with the handwheel held: with the wheel
    spin integrated at 1 ms RK4 it reproduces the simulated rollover time; with the wheels
    held at free rolling (coasting) it stays within 20 ms at 10-20 ms steps."""
    from rollover.sim.fast_predictor import FastPredictor

    a = reference_steer_angle(sedan)
    truth = simulate(sedan, M.j_turn(8 * a, start=0.5), 90 / 3.6, duration=5.0, dt=1e-3)
    assert truth.events["rollover"] is not None
    t_now = 0.8
    k = int(round(t_now / 1e-3))
    state = truth.table[list(FC.STATE_NAMES)].iloc[k].to_numpy()
    fast = FastPredictor(sedan, horizon=3.0, dt=dt, method=method, free_rolling=free_rolling)
    ttr, t_lift, peak_ltr = fast.predict(state, float(truth.table["handwheel"].iloc[k]))
    assert ttr == pytest.approx(truth.events["rollover"] - t_now, abs=tol)
    assert t_lift == pytest.approx(truth.events["two_wheel_lift"] - t_now, abs=tol)
    assert peak_ltr == pytest.approx(1.0)
    assert abs(fast.roll[fast.rows - 1]) >= sedan.critical_roll
    # no rollover ahead when driving straight, and the whole horizon is written
    ttr0, lift0, ltr0 = fast.predict(FC.initial_state(sedan, 20.0), 0.0)
    assert ttr0 == math.inf and lift0 == math.inf and ltr0 < 0.01
    assert fast.t[-1] == pytest.approx(3.0)


def test_full_state_from_separated_keeps_the_shared_states(sedan):
    from rollover.models import separated as SEP
    from rollover.physics import params as P
    from rollover.sim.prediction import full_state_from_separated

    sep = SEP.initial_state(sedan, 20.0)
    sep[SEP.ROLL], sep[SEP.ROLL_RATE], sep[SEP.VY_ROAD] = 0.05, 0.1, 0.3
    sep[SEP.SUSP_LEFT], sep[SEP.SUSP_RIGHT] = -0.01, 0.01
    p = P.pack(sedan)
    full = full_state_from_separated(sep, p)
    assert full[FC.ROLL] == 0.05 and full[FC.ROLL_RATE] == 0.1 and full[FC.VY_ROAD] == 0.3
    static = p[P.STATIC_COMPRESSION : P.STATIC_COMPRESSION + 4]
    np.testing.assert_allclose(full[FC.SPRING : FC.SPRING + 4] - static, [-0.01, 0.01, 0.01, -0.01])
    corners = np.array([0.002, np.nan, 0.003, 0.004])
    full = full_state_from_separated(sep, p, corners)
    np.testing.assert_allclose(full[FC.SPRING : FC.SPRING + 4] - static, [0.002, 0.01, 0.003, 0.004])
    # at rest the mapped state is the full car's own static equilibrium
    np.testing.assert_allclose(
        full_state_from_separated(SEP.initial_state(sedan, 20.0), p),
        FC.initial_state(sedan, 20.0),
        atol=1e-12,
    )


def test_a_held_profile_is_the_held_prediction_bit_for_bit(sedan):
    """The handwheel continuation "hold" (one breakpoint) gives today's held prediction exactly."""
    from rollover.sim.fast_predictor import FastPredictor

    a = reference_steer_angle(sedan)
    truth = simulate(sedan, M.j_turn(8 * a, start=0.5), 90 / 3.6, duration=2.0, dt=1e-3)
    k = int(round(0.8 / 1e-3))
    state = truth.table[list(FC.STATE_NAMES)].iloc[k].to_numpy()
    hw = float(truth.table["handwheel"].iloc[k])
    fast = FastPredictor(sedan, horizon=2.0)
    held = fast.predict(state, hw, 0.02)
    roll_held = fast.roll[: fast.rows].copy()
    assert fast.predict_profile(state, (0.0,), (hw,), 0.02) == held
    np.testing.assert_array_equal(fast.roll[: fast.rows], roll_held)
    # a ramp that ends where it starts is holding too, and the held call is unchanged after it
    assert fast.predict_profile(state, (0.0, 0.3), (hw, hw), 0.02) == held
    assert fast.predict(state, hw, 0.02) == held


def test_a_reversal_profile_predicts_the_fishhooks_countersteer(suv):
    """From the true state at the countersteer's start, the reversal profile (the maneuver's
    own countersteer as breakpoints) predicts the two-wheel lift of the simulated fishhook
    within 30 ms; the held handwheel does not see it."""
    from rollover.sim.fast_predictor import FastPredictor

    man = M.fishhook(6.5 * reference_steer_angle(suv))
    res = simulate(suv, man, 50 * 0.44704, duration=6.0)
    t_cs, lift = res.events["countersteer"], res.events["two_wheel_lift"]
    assert t_cs is not None and lift is not None and lift > t_cs
    table = res.table
    k = int(np.searchsorted(table["t"].to_numpy(), t_cs))
    state = table[list(FC.STATE_NAMES)].iloc[k].to_numpy()
    t0 = float(table["t"].iloc[k])
    after = man.steer_after
    fast = FastPredictor(suv, horizon=2.0)
    shift = t0 - t_cs  # the state is up to one step after the switch
    times = [0.0, *(float(x) - shift for x in after[0, 1:])]
    _, t_lift, peak = fast.predict_profile(state, times, after[1].tolist())
    assert t_lift == pytest.approx(lift - t0, abs=0.03)
    _, t_lift_held, _ = fast.predict(state, float(table["handwheel"].iloc[k]))
    assert not (t_lift_held == pytest.approx(lift - t0, abs=0.03))


def test_stop_at_lift_and_a_short_horizon(sedan):
    """``stop_at_lift`` ends the prediction at the lift (same lift time); a shorter horizon
    ends it there."""
    from rollover.sim.fast_predictor import FastPredictor

    a = reference_steer_angle(sedan)
    truth = simulate(sedan, M.j_turn(8 * a, start=0.5), 90 / 3.6, duration=2.0, dt=1e-3)
    k = int(round(0.8 / 1e-3))
    state = truth.table[list(FC.STATE_NAMES)].iloc[k].to_numpy()
    hw = float(truth.table["handwheel"].iloc[k])
    fast = FastPredictor(sedan, horizon=2.0)
    _, lift, _ = fast.predict_profile(state, (0.0,), (hw,))
    full_rows = fast.rows
    _, lift_stop, _ = fast.predict_profile(state, (0.0,), (hw,), stop_at_lift=True)
    assert lift_stop == lift and fast.rows < full_rows
    fast.predict_profile(FC.initial_state(sedan, 20.0), (0.0,), (0.0,), horizon=0.5)
    assert fast.t[-1] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="increase"):
        fast.predict_profile(state, (0.0, 0.2, 0.1), (0.0, 0.1, 0.2))
    with pytest.raises(ValueError, match="breakpoints"):
        fast.predict_profile(state, tuple(range(7)), (0.0,) * 7)


def test_a_batch_gives_each_pair_the_single_prediction_bit_for_bit(sedan):
    """``PredictionBatch`` runs pairs on several predictors in one compiled call: each pair's
    times, peak |LTR|, rows and trajectory equal the single call's exactly (held, extrapolated,
    profile, short horizon with stop at lift, a heavier predictor with its spring shift), and a
    batch past its planned size grows instead of refusing."""
    from rollover.monitor.ensemble import trajectory_side, with_mass
    from rollover.sim.fast_predictor import FastPredictor, PredictionBatch
    from rollover.sim.predictor_kernels import PAIR_LIFT, PAIR_PEAK_LTR, PAIR_ROWS, PAIR_TTR

    a = reference_steer_angle(sedan)
    truth = simulate(sedan, M.j_turn(8 * a, start=0.5), 90 / 3.6, duration=2.0, dt=1e-3)
    tab = truth.table
    light = FastPredictor(sedan, horizon=2.0)
    heavy = FastPredictor(with_mass(sedan, 1.3), horizon=2.0, state_vehicle=sedan)
    assert heavy.shifts_springs and not light.shifts_springs
    batch = PredictionBatch([light, heavy], capacity=1)
    calls = []
    for t0 in (0.5, 0.8, 1.0):
        k = int(round(t0 / 1e-3))
        state = tab[list(FC.STATE_NAMES)].iloc[k].to_numpy()
        hw = float(tab["handwheel"].iloc[k])
        for index, pred in enumerate((light, heavy)):
            calls.append((pred, "hold", (state, hw, 0.0, 0.0)))
            batch.add_hold(index, state, hw)
            calls.append((pred, "hold", (state, hw, 0.0, 0.3, 0.2)))
            batch.add_hold(index, state, hw, 0.3, 0.2)
            times, angles = (0.0, 0.2, 0.5), (hw, -hw, -hw)
            calls.append((pred, "profile", (state, times, angles, 0.0)))
            batch.add_profile(index, state, times, angles)
            calls.append((pred, "short", (state, times, angles, 0.0, 0.25, True)))
            batch.add_profile(index, state, times, angles, horizon=0.25, stop_at_lift=True)
    results = batch.run(0.0).copy()
    assert len(results) == len(calls) > 1  # grown from a capacity of one
    for k, (pred, kind, args) in enumerate(calls):
        if kind == "hold":
            state, hw, bank, *rest = args
            single = pred.predict(state, hw, bank, *rest)
        elif kind == "profile":
            single = pred.predict_profile(*args)
        else:
            state, times, angles, bank, horizon, stop = args
            single = pred.predict_profile(state, times, angles, bank, horizon=horizon, stop_at_lift=stop)
        assert (results[k, PAIR_TTR], results[k, PAIR_LIFT], results[k, PAIR_PEAK_LTR]) == single
        rows = int(results[k, PAIR_ROWS])
        assert rows == pred.rows
        assert np.array_equal(batch.roll[k, :rows], pred.roll[:rows])
        assert np.array_equal(batch.ltr[k, :rows], pred.ltr[:rows])
        assert batch.side(k) == trajectory_side(pred, single[1])
    assert np.isfinite(results[:, PAIR_LIFT]).any()  # the J-turn lifts: the side vote is exercised
