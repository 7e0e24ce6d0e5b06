"""The predictor: consistent with the simulation it predicts, and its time to rollover."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import maneuvers as M
from rollover import simulate
from rollover.models import full_car as FC
from rollover.prediction import predict


def test_prediction_with_the_same_model_reproduces_the_simulation(sedan):
    """From a state of a J-turn (steer held afterwards), the full-car predictor continues the
    very trajectory and predicts the rollover at the simulated time."""
    a = M.reference_steer_angle(sedan)
    man = M.j_turn(8 * a, start=0.5)
    truth = simulate(sedan, man, 90 / 3.6, duration=5.0)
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


def test_fast_predictor_agrees_with_the_separated_simulation(sedan):
    from rollover.models import separated as SEP
    from rollover.prediction import FastPredictor

    a = M.reference_steer_angle(sedan)
    man = M.j_turn(8 * a, start=0.5)
    truth = simulate(sedan, man, 90 / 3.6, model="separated", scheme="monolithic", dt=5e-3, duration=4.0)
    assert truth.events["rollover"] is not None
    k = int(round(0.8 / 5e-3))
    state = truth.table[list(SEP.STATE_NAMES)].iloc[k].to_numpy()
    fast = FastPredictor(sedan, horizon=3.0, dt=5e-3)
    ttr, t_lift, roll = fast.predict(state, float(truth.table["handwheel"].iloc[k]))
    assert ttr == pytest.approx(truth.events["rollover"] - 0.8, abs=1e-2)
    assert t_lift <= ttr
    # no rollover ahead when driving straight
    ttr0, lift0, _ = fast.predict(SEP.initial_state(sedan, 20.0), 0.0)
    assert ttr0 == math.inf and lift0 == math.inf
