"""The predictor's lift with a model-structure margin (MonitorSettings.lift_margin)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import load_vehicle
from rollover.monitor import MonitorError, MonitorSettings, RolloverMonitor
from rollover.sim.fast_predictor import FastPredictor

DEG = math.pi / 180


@pytest.fixture(scope="module")
def vehicle():
    return load_vehicle("thesis")


def test_margin_lifts_where_the_ltr_reaches_one_minus_m(vehicle):
    mon = RolloverMonitor(vehicle, MonitorSettings(record=0))
    mon.update(0.0, {"vx": 25.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0}, {"handwheel": 0.0})
    x = mon.observer.full_state()
    tires = FastPredictor(vehicle)
    margin = FastPredictor(vehicle, lift_ltr=0.9)
    hw = 200 * DEG  # a J-turn's held angle: the prediction lifts within the horizon
    _, lift_tires, peak = tires.predict(x, hw)
    _, lift_margin, _ = margin.predict(x, hw)
    assert math.isfinite(lift_tires) and peak >= 0.9
    assert lift_margin < lift_tires
    # the margin's lift is the first row at or past |LTR| 0.9
    k = int(np.argmax(np.abs(tires.ltr[: tires.rows]) >= 0.9))
    assert lift_margin == pytest.approx(k * tires.dt)


def test_no_margin_is_the_tires_alone(vehicle):
    mon = RolloverMonitor(vehicle, MonitorSettings(record=0))
    mon.update(0.0, {"vx": 25.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0}, {"handwheel": 0.0})
    x = mon.observer.full_state()
    a = FastPredictor(vehicle).predict(x, 120 * DEG)
    b = FastPredictor(vehicle, lift_ltr=math.inf).predict(x, 120 * DEG)
    assert a == b
    # a margin the trajectory never reaches changes nothing either
    _, _, peak = FastPredictor(vehicle).predict(x, 20 * DEG)
    assert FastPredictor(vehicle, lift_ltr=peak + 0.01).predict(x, 20 * DEG)[1] == math.inf


@pytest.mark.parametrize("bad", [-0.1, 0.6, math.nan, True])
def test_lift_margin_is_validated(bad):
    with pytest.raises(MonitorError):
        MonitorSettings(lift_margin=bad)


def test_predictor_refuses_a_bad_lift_ltr(vehicle):
    with pytest.raises(ValueError):
        FastPredictor(vehicle, lift_ltr=math.nan)
    with pytest.raises(ValueError):
        FastPredictor(vehicle, lift_ltr=0.0)


def test_monitor_predictors_take_the_margin(vehicle):
    mon = RolloverMonitor(vehicle, MonitorSettings(lift_margin=0.05, record=0))
    e = mon.ensemble
    for pred in (e.nominal, e.members_predictor, *e.parameter_members):
        assert pred.lift_ltr == pytest.approx(0.95)
    assert RolloverMonitor(vehicle, MonitorSettings(record=0)).predictor.lift_ltr == math.inf
    assert RolloverMonitor(vehicle, MonitorSettings(lift_margin=0.0, record=0)).predictor.lift_ltr == math.inf
    assert MonitorSettings.from_dict(MonitorSettings(lift_margin=0.05).to_dict()).lift_margin == 0.05
