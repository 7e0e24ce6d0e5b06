"""The model registry: a model registered inside a test runs through simulate() like the
production models; unknown names raise; the records keep model options out of the vehicle
vector."""

from __future__ import annotations

import math

import numpy as np
import pytest

import _test_models as TM
from rollover import simulate
from rollover.integration.records import model_options, rhs_arguments
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import N_SETTINGS, Maneuver
from rollover.models import full_car as FC
from rollover.physics import params as P
from rollover.physics.road import Road
from rollover.sim.model_specs import (
    MODELS,
    UnknownModelError,
    get_model,
    register_model,
    registered,
    unregister_model,
)
from rollover.sim.prediction import predict
from rollover.sim.simulate import SimulationError
from rollover.units import KMH

HANDWHEEL = 0.1


def test_a_model_registered_in_a_test_simulates_like_a_production_model(sedan):
    spec = TM.roll_pendulum_spec()
    assert spec.name not in MODELS
    with registered(spec):
        assert get_model(spec.name) is spec
        res = simulate(sedan, Maneuver.held(HANDWHEEL, duration=8.0), 0.0, model=spec.name, dt=1e-3)
    assert spec.name not in MODELS
    df = res.table
    assert list(df.columns[:3]) == ["t", "roll", "roll_rate"]
    # second-order step response: steady roll GAIN hw / W^2, first overshoot exp(-zeta pi / sqrt(1 - zeta^2))
    steady = TM.GAIN * HANDWHEEL / TM.W**2
    assert df["roll"].iloc[-1] == pytest.approx(steady, rel=1e-4)
    overshoot = math.exp(-TM.ZETA * math.pi / math.sqrt(1 - TM.ZETA**2))
    assert df["roll"].max() == pytest.approx(steady * (1 + overshoot), rel=1e-4)
    np.testing.assert_allclose(df["handwheel"], HANDWHEEL)
    # the events come from the spec's side deflections: no lift below the lift angle ...
    assert df["roll"].max() < TM.ROLL_AT_LIFT and res.events["two_wheel_lift"] is None
    assert res.summary()["model"] == spec.name
    # ... and a lift when the roll passes it
    with registered(spec):
        res = simulate(sedan, Maneuver.held(5 * HANDWHEEL, duration=3.0), 0.0, model=spec.name, dt=1e-3)
    t = res.table["t"].to_numpy()
    first = t[np.argmax(res.table["roll"].to_numpy() >= TM.ROLL_AT_LIFT)]
    assert res.events["two_wheel_lift"] == pytest.approx(first, abs=1e-3)


def test_an_extra_model_runs_the_switching_scheme_on_the_generic_runner(sedan):
    spec = TM.roll_pendulum_spec("test-roll-pendulum-split", group=np.array([1.0, 0.0]))
    man = Maneuver.held(HANDWHEEL, duration=4.0)
    with registered(spec):
        mono = simulate(sedan, man, 0.0, model=spec.name, scheme="monolithic", dt=1e-3).table
        split = simulate(sedan, man, 0.0, model=spec.name, dt=1e-3).table  # switching by default
    assert np.max(np.abs(split["roll"] - mono["roll"])) < 1e-3 * TM.GAIN * HANDWHEEL / TM.W**2 * 10


def test_unknown_model_names_raise_and_name_the_known_ones(sedan):
    with pytest.raises(UnknownModelError, match="unknown model 'bicycle'.*full"):
        get_model("bicycle")
    with pytest.raises(SimulationError, match="unknown model 'bicycle'"):
        simulate(sedan, M.straight(), 20.0, model="bicycle")
    x0 = FC.initial_state(sedan, 20.0)
    with pytest.raises(ValueError, match="unknown model 'bicycle'"):
        predict(sedan, x0, 0.0, model="bicycle")
    with pytest.raises(UnknownModelError):
        unregister_model("bicycle")


def test_filter_functions_belong_to_their_model_and_unknown_ones_raise():
    from rollover.estimation import kernels as K

    assert get_model("separated").filter("separated") == (K.fx_full, K.hx_full)
    assert get_model("full").filter("full-car") == (K.fx_full_car, K.hx_full_car)
    with pytest.raises(KeyError, match="no filter 'pendulum'"):
        get_model("separated").filter("pendulum")
    assert not hasattr(K, "pendulum_fx") and not hasattr(K, "model_fx")  # test models live in tests/


def test_registering_a_taken_name_raises_unless_replacing():
    spec = TM.roll_pendulum_spec("full")
    with pytest.raises(ValueError, match="already registered"):
        register_model(spec)
    assert get_model("full").n_states == FC.N_STATES


def test_a_spec_checks_its_layout():
    with pytest.raises(ValueError, match="roll"):
        TM.roll_pendulum_spec().__class__(
            **{**TM.roll_pendulum_spec().__dict__, "roll_slot": 5, "fixed": None, "switching": None}
        )


def test_model_options_are_not_vehicle_data_nor_driver_settings(sedan):
    p = P.pack(sedan)
    assert p.shape == (P.N_PARAMS,) and not p.flags.writeable and np.all(np.isfinite(p))
    assert not hasattr(P, "PITCH_LOCKED") and not hasattr(P, "ROLL_PLANE")
    args = rhs_arguments(p, Road.flat(), M.straight(), 20.0, model_options(pitch_locked=True))
    assert args.settings.shape == (N_SETTINGS,) and args.p is p
    assert args.options.pitch_locked and not args.options.free_rolling
    # the yaw-roll model is the full car with the pitch lock in its options
    res = simulate(sedan, M.fishhook(1.5), 80 * KMH, model="yaw-roll", duration=2.0)
    assert np.all(res.table["pitch"] == 0.0) and np.all(res.table["pitch_rate"] == 0.0)
    assert get_model("yaw-roll").options(sedan).pitch_locked
    assert not get_model("full").options(sedan).pitch_locked
