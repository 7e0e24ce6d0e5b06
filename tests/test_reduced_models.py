"""Reduced models and the switching scheme (thesis 3.4, 4.1, 4.2; Rajamani III)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from rollover import simulate
from rollover.analysis.switching import switching_error_study
from rollover.cli import main
from rollover.maneuvers import standard as M
from rollover.models.roll_plane import RollPlaneParams, constant_lateral_acceleration_response
from rollover.sim.model_specs import MODELS
from rollover.units import KMH

REDUCED = ["yaw-roll", "separated", "separated-pitch", "roll-plane"]


@pytest.mark.parametrize("model", REDUCED)
def test_reduced_model_at_rest_stays_at_rest(sedan, model):
    r = simulate(sedan, M.straight(speed_hold=False), speed=0.0, duration=5.0, model=model)
    cols = ["vx", "vy", "yaw_rate", "roll", "roll_rate", "z", "vz"]
    assert r.table[cols].abs().to_numpy().max() < 1e-9
    assert r.table["ltr"].abs().max() < 1e-9


@pytest.mark.parametrize("model", REDUCED)
def test_reduced_model_mirror_symmetry(sedan, sedan_reference, model):
    man = M.step_steer(1.5 * sedan_reference, start=0.5)
    left = simulate(sedan, man, speed=22.0, duration=3.0, model=model).table
    right = simulate(sedan, man.mirrored(), speed=22.0, duration=3.0, model=model).table
    for col in ("roll", "yaw_rate", "ay", "ltr"):
        np.testing.assert_allclose(right[col], -left[col], atol=1e-9 * (left[col].abs().max() + 1))


def test_yaw_roll_model_keeps_pitch_at_zero(sedan, sedan_reference):
    r = simulate(sedan, M.sine_with_dwell(3 * sedan_reference), speed=22.0, model="yaw-roll")
    assert (r.table[["pitch", "pitch_rate"]] == 0.0).all().all()
    full = simulate(sedan, M.sine_with_dwell(3 * sedan_reference), speed=22.0)
    assert full.table["pitch"].abs().max() > 1e-3  # the full car does pitch


@pytest.mark.parametrize(
    "params", [RollPlaneParams.table_i(), RollPlaneParams(2205, 5512.5, 0.7, 200000, 39000, 1.5, 1.75)]
)
@pytest.mark.parametrize("a_y", [0.5, 2.0, -1.0])
def test_roll_plane_reaches_steady_state_of_eq_18(params, a_y):
    t, roll = constant_lateral_acceleration_response(params, a_y, duration=60.0)
    exact = params.steady_state_roll(a_y, exact=True)  # balance (26)
    assert roll[-1] == pytest.approx(exact, rel=1e-6)
    # (18) is its small-angle form: within the angle's cube
    assert roll[-1] == pytest.approx(params.steady_state_roll(a_y), abs=abs(exact) ** 3 + 1e-9)
    # and in the direction of a_y (a left-turn acceleration rolls the body outward, positive)
    assert np.sign(roll[-1]) == np.sign(a_y)


def test_roll_plane_as_printed_is_soft():
    """errata R1: 12 deg per m/s^2 as printed; the vehicle equivalents are 0.4-1 deg/(m/s^2)."""
    assert math.degrees(RollPlaneParams.table_i().steady_state_roll(1.0)) == pytest.approx(12.0, abs=0.1)


def test_switching_scheme_orders_and_stability(sedan, sedan_reference):
    study = switching_error_study(
        sedan,
        M.sine_with_dwell(2 * sedan_reference, start=0.5),
        80 * KMH,
        taus=(0.001, 0.002, 0.004, 0.008),
        duration=3.0,
    )
    assert study.stable.all()
    # thesis 4.2.4: local error O(tau^2), hence global O(tau)
    assert study.local_order == pytest.approx(2.0, abs=0.2)
    assert study.global_order == pytest.approx(1.0, abs=0.15)
    # at the default tau of 1 ms the roll error stays below 0.01 deg
    assert math.degrees(study.global_error[0]) < 0.01


def test_explicit_euler_switching_is_stable_at_default_tau(sedan, sedan_reference):
    """(4.7): Euler with switching at tau = 1 ms stays bounded and near the RK4 solution."""
    man = M.sine_with_dwell(2 * sedan_reference, start=0.5)
    euler = simulate(sedan, man, 80 * KMH, model="separated", method="euler", tau=1e-3, duration=4.0)
    rk4 = simulate(sedan, man, 80 * KMH, model="separated", method="rk4", tau=1e-3, duration=4.0)
    diff = np.abs(euler.table["roll"].to_numpy() - rk4.table["roll"].to_numpy())
    assert np.isfinite(diff).all() and diff.max() < math.radians(0.2)


def test_separated_model_approaches_integrated_as_tau_shrinks(sedan, sedan_reference):
    man = M.sine_with_dwell(2 * sedan_reference, start=0.5)
    ref = simulate(sedan, man, 80 * KMH, model="yaw-roll", duration=4.0).table
    errs = []
    for tau in (0.008, 0.004, 0.002, 0.001):
        r = simulate(sedan, man, 80 * KMH, model="separated", tau=tau, duration=4.0).table
        d = np.interp(ref["t"], r["t"], r["roll"]) - ref["roll"]
        errs.append(float(np.sqrt(np.mean(d**2))))
    assert all(a >= b for a, b in zip(errs, errs[1:], strict=False))  # shrinks with tau
    assert errs[-2] - errs[-1] < 0.05 * errs[-1]  # converged: the rest is the model reduction
    assert errs[-1] < math.radians(0.3)


def test_separated_pitch_converges_to_full_car(sedan, sedan_reference):
    man = M.sine_with_dwell(3 * sedan_reference, start=0.5)
    full = simulate(sedan, man, 80 * KMH, duration=3.0, dt=5e-4).table
    errs = []
    for tau in (0.004, 0.002, 0.001):
        r = simulate(
            sedan,
            man,
            80 * KMH,
            model="separated-pitch",
            tau=tau,
            n_inner=max(1, int(tau / 5e-4)),
            duration=3.0,
        ).table
        d = np.interp(full["t"], r["t"], r["roll"]) - full["roll"]
        errs.append(float(np.max(np.abs(d))))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 0.8), (errs, orders)


def test_models_registry_is_consistent():
    for name, spec in MODELS.items():
        assert len(set(spec.state_names)) == spec.n_states, name
        assert max(spec.aux_names.values()) < spec.n_aux
        assert spec.state_names[spec.roll_slot] == "roll"
        assert spec.state_names[spec.roll_rate_slot] == "roll_rate"
        if spec.group is not None:
            assert spec.group.shape == (spec.n_states,) and 0 < spec.group.sum() < spec.n_states


def test_unknown_model_and_scheme_are_named(sedan):
    from rollover.sim.simulate import SimulationError

    with pytest.raises(SimulationError, match="unknown model"):
        simulate(sedan, M.straight(), 20.0, model="bicycle")
    with pytest.raises(SimulationError, match="no switching split"):
        simulate(sedan, M.straight(), 20.0, model="full", scheme="switching")
    with pytest.raises(SimulationError, match="tau must be"):
        simulate(sedan, M.straight(), 20.0, model="separated", tau=-1.0)


def test_cli_model_option_and_compare_models():
    runner = CliRunner()
    res = runner.invoke(
        main,
        [
            "simulate",
            "--model",
            "separated",
            "--maneuver",
            "step",
            "--amplitude",
            "40",
            "--duration",
            "2",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["model"] == "separated"
    res = runner.invoke(
        main,
        [
            "compare-models",
            "--maneuver",
            "step",
            "--amplitude",
            "40",
            "--duration",
            "2",
            "--models",
            "full,yaw-roll,roll-plane",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)
    assert [r["model"] for r in rows] == ["full", "yaw-roll", "roll-plane"]
    assert rows[0]["rms_roll_error_deg"] == 0.0
    assert [r["verdict"] for r in rows][0] == "reference"
    res = runner.invoke(main, ["compare-models", "--models", "full"])
    assert res.exit_code != 0 and "two or more" in res.output


def test_separated_two_wheel_lift_is_the_side_losing_all_its_load(suv):
    from rollover import reference_steer_angle

    r = simulate(suv, M.fishhook(6.5 * reference_steer_angle(suv)), 80 * KMH, model="separated")
    t_lift = r.events["two_wheel_lift"]
    df = r.table
    side = "left" if np.interp(t_lift, df["t"], df["roll"]) > 0.0 else "right"  # the raised side
    t_unloaded = float(df["t"].to_numpy()[np.flatnonzero(df[f"fz_{side}"].to_numpy() <= 0.0)[0]])
    # both tires of the side off the ground: the side carries no load (to a step)
    assert t_lift == pytest.approx(t_unloaded, abs=2e-3)
