"""Issue 11's alerts: the driver model's continuation weights, the reachable-set bound and the
probabilities of lift and rollover at their extremes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import simulate
from rollover.maneuvers import standard as M
from rollover.models import full_car as FC
from rollover.monitor import MonitorError, MonitorSettings, RolloverMonitor, replay
from rollover.monitor.driver_model import DriverModel
from rollover.monitor.reachable import ReachableSet, bang_bang
from rollover.monitor.settings import DriverModelSettings, ReachableSettings
from rollover.physics.sensors import with_measurements
from rollover.sim.fast_predictor import FastPredictor
from rollover.standards.procedures import reference_steer_angle
from rollover.units import DEG

DT = 0.01


def _feed(model: DriverModel, angles: np.ndarray, t0: float = 0.0) -> float:
    """Feed a handwheel signal sampled at 100 Hz (the rate by finite differences)."""
    t = t0
    last = angles[0]
    for a in angles:
        model.step(t, float(a), (float(a) - last) / DT)
        last = a
        t += DT
    return t - DT


def test_a_steady_small_angle_is_cornering():
    """Eased in slowly and held for seconds: no large steer, holding has all the weight."""
    model = DriverModel(DriverModelSettings())
    angles = np.concatenate([np.linspace(0.0, 20 * DEG, 200), np.full(300, 20 * DEG)])
    t = _feed(model, angles)
    assert model.weights(t) == (1.0, 0.0, 0.0)
    conts = model.continuations(t, float(angles[-1]))
    assert [c.name for c in conts] == ["hold"] and conts[0].weight == 1.0


def test_a_slam_to_a_large_angle_is_likely_reversed_and_the_weight_fades():
    """At 720 deg/s to 150 deg and held: right after, reversal gets reverse_weight and return
    to centre centre_weight; they fade with ``memory``; the reversal goes to the largest angle
    seen at the rate the driver used, after the dwell."""
    s = DriverModelSettings()
    model = DriverModel(s)
    ramp = np.arange(0.0, 150 * DEG, 720 * DEG * DT)
    angles = np.concatenate([np.zeros(50), ramp, np.full(5, 150 * DEG)])
    t = _feed(model, angles)
    hold, centre, reverse = model.weights(model.steer_end)
    assert (centre, reverse) == pytest.approx((s.centre_weight, s.reverse_weight))
    assert hold == pytest.approx(1.0 - s.centre_weight - s.reverse_weight)
    assert model.steer_rate == pytest.approx(720 * DEG, rel=0.01)
    conts = {c.name: c for c in model.continuations(t, 150 * DEG)}
    assert set(conts) == {"hold", "centre", "reverse"}
    assert sum(c.weight for c in conts.values()) == pytest.approx(1.0)
    rev = conts["reverse"]
    assert rev.angles[-1] == pytest.approx(-model.peak_angle)
    assert rev.times[1] == pytest.approx(model.steer_end + s.reversal_dwell - t)  # the dwell left
    ramp_time = rev.times[-1] - rev.times[-2]
    assert (rev.angles[-2] - rev.angles[-1]) / ramp_time == pytest.approx(model.steer_rate)
    # one memory later the reversal's weight has fallen by e; after seconds it is holding again
    _, _, later = model.weights(model.steer_end + s.memory)
    assert later == pytest.approx(s.reverse_weight / math.e)
    assert [c.name for c in model.continuations(model.steer_end + 10.0, 150 * DEG)] == ["hold"]


def test_a_slow_large_steer_is_not_an_evasive_one():
    """To 150 deg at 100 deg/s (below fast_rate): cornering, not a slam."""
    model = DriverModel(DriverModelSettings())
    angles = np.concatenate([np.arange(0.0, 150 * DEG, 100 * DEG * DT), np.full(50, 150 * DEG)])
    t = _feed(model, angles)
    assert model.weights(t) == (1.0, 0.0, 0.0)


def test_bang_bang_profiles_respect_the_bounds():
    for sign in (1.0, -1.0):
        for switch in (math.inf, 0.0, 0.05, 0.1, 0.3):
            assert set(bang_bang(0.0, 0.0, 5.0, sign, switch)[1]) == {0.0}  # nothing seen yet: hold
            times, angles = bang_bang(0.5, 1.0, 5.0, sign, switch)
            assert all(b > a for a, b in zip(times, times[1:], strict=False))
            assert max(abs(a) for a in angles) <= 1.0 + 1e-12
            rates = np.abs(np.diff(angles)) / np.maximum(np.diff(times), 1e-12)
            assert np.all(rates <= 5.0 + 1e-9)


@pytest.fixture(scope="module")
def j_turn_state(sedan):
    a = reference_steer_angle(sedan)
    truth = simulate(sedan, M.j_turn(6 * a, start=0.5), 70 / 3.6, duration=2.0, dt=1e-3)
    k = int(round(0.9 / 1e-3))
    state = truth.table[list(FC.STATE_NAMES)].iloc[k].to_numpy()
    return state, float(truth.table["handwheel"].iloc[k])


def test_the_reachable_bound_is_never_later_than_holding(sedan, j_turn_state):
    """From the same state the bound includes holding: never later than the held lift, and
    the bang-bang family finds lifts the held handwheel does not reach."""
    state, hw = j_turn_state
    fast = FastPredictor(sedan, horizon=2.0)
    ttr, lift, peak = fast.predict(state, hw)
    settings = ReachableSettings(gate_ltr=0.0, horizon=1.0)
    for bound in (hw, 1.5 * hw, 3.0 * hw):
        reach = ReachableSet(settings)
        t_reach = reach.step(0.0, FastPredictor(sedan), state, hw, 0.0, bound, 0.0, lift, peak)
        assert t_reach <= lift
    reach = ReachableSet(settings)
    wide = reach.step(0.0, FastPredictor(sedan), state, hw, 0.0, 3.0 * hw, 0.0, math.inf, peak)
    assert math.isfinite(wide) and wide <= settings.horizon
    # below the gate the bound is the held prediction's own lift
    shut = ReachableSet(ReachableSettings(gate_ltr=1.0))
    assert shut.step(0.0, FastPredictor(sedan), state, hw, 0.0, 3.0 * hw, 0.0, lift, 0.5) == lift


def test_probabilities_are_zero_far_from_lift_and_one_deep_in_a_rollover(sedan):
    """Driving straight: both probabilities 0 at every sample, no alert; in a J-turn far
    above the rollover speed both are 1 in the last 0.15 s before the rollover, with a warning."""
    a = reference_steer_angle(sedan)
    straight = simulate(sedan, M.j_turn(0.0), 80 / 3.6, duration=3.0, dt=1e-3, record_every=10)
    out = replay(with_measurements(straight.table, seed=5), sedan)
    assert (out["probability"] == 0).all() and (out["probability_lift"] == 0).all()
    assert (out["level"] == "none").all()
    res = simulate(sedan, M.j_turn(8 * a, start=0.5), 110 / 3.6, duration=4.0, dt=1e-3, record_every=10)
    t_roll = res.events["rollover"]
    assert t_roll is not None
    out = replay(with_measurements(res.table, seed=5), sedan)
    before = out[(out["t"] < t_roll) & (out["t"] > t_roll - 0.15)]
    assert (before["probability"] >= 1.0 - 1e-9).all() and (before["probability_lift"] >= 1.0 - 1e-9).all()
    assert (before["level"] == "warning").all()


def test_probability_lift_is_at_least_the_rollover_probability(suv):
    """Every member that rolls over lifted first."""
    from rollover.jobs.log_run import read_sample

    out = replay(read_sample(), suv)
    assert (out["probability_lift"] >= out["probability"] - 1e-12).all()
    assert out["probability"].max() > 0.5


def test_friction_members_drive_on_their_own_friction(suv):
    from rollover.monitor import Ensemble
    from rollover.physics.road import ROAD_FRICTION

    settings = MonitorSettings()
    assert settings.friction_std > 0  # the road friction is part of the prior by default
    ens = Ensemble(suv, settings, suv.body.cg_height)
    frictions = sorted(float(p.road[ROAD_FRICTION, 0]) for p in ens.parameter_members)
    d = ens.spread * settings.friction_std
    assert frictions[0] == pytest.approx(1.0 - d) and frictions[-1] == pytest.approx(1.0 + d)
    assert float(ens.nominal.road[ROAD_FRICTION, 0]) == 1.0
    off = Ensemble(suv, MonitorSettings(friction_std=0.0), suv.body.cg_height)
    assert off.n_members == ens.n_members - 2


def test_the_monitor_status_carries_the_new_fields(suv):
    mon = RolloverMonitor(suv)
    s = mon.update(0.0, {"vx": 20.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0, "handwheel": 0.0})
    assert s.probability_lift == 0.0 and s.reachable_time_to_lift == math.inf


def test_the_priors_are_axes_of_the_ensemble(suv):
    """Each prior is one axis (two members); a zero sigma leaves its axis out; a bad one is refused."""
    from rollover.monitor.ensemble import Ensemble

    # roll, roll rate, lateral velocity; CG height, mass, road friction
    assert Ensemble(suv, MonitorSettings(), suv.body.cg_height).n_members == 2 * (3 + 3)
    with_stiffness = MonitorSettings(roll_stiffness_std=0.1)
    assert Ensemble(suv, with_stiffness, suv.body.cg_height).n_members == 2 * (3 + 4)
    for name in ("mass_std", "roll_stiffness_std", "friction_std"):
        with pytest.raises(MonitorError, match=name):
            MonitorSettings(**{name: -0.1})
    # the stiffness members are two vehicles other than the nominal one
    ens = Ensemble(suv, with_stiffness, suv.body.cg_height)
    stiff, soft = ens.parameter_members[4:6]
    assert stiff.vehicle != suv and soft.vehicle != suv and stiff.vehicle != soft.vehicle
