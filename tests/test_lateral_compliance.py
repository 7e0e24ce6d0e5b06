"""The tire's lateral compliance: each load point moves c F_y toward the lateral force.

docs/model.md, "Lateral compliance": with ``tire.lateral_compliance`` c the load point of
tire i sits c F_b,i along the wheel's lateral axis from below its mount (LC1), which moves
the normal loads' arms in the roll moment (LC2); in a steady turn the load transfer gains
c sum F_b,i F_z,i (LC3). c = 0 (every preset) is the rigid patch, exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import load_vehicle, simulate
from rollover.maneuvers import standard as M
from rollover.physics import params as P
from rollover.sim.model_specs import get_model
from rollover.sim.prediction import predict
from rollover.units import DEG
from rollover.vehicle.record import VehicleError

SPEED = 20.0
COMPLIANCE = 2.0e-5  # [m/N]: CommonRoad's vehicles carry 1.0-1.6e-5 (tire, wheel and suspension)
STEER = 2.5 * DEG  # road wheel: about 0.6 g on the thesis sedan at 20 m/s


def _steady(vehicle, steer: float = STEER, direction: str = "left"):
    """The last 0.5 s of a 4 s constant-steer hold, averaged."""
    man = M.constant_steer(steer * vehicle.steering.ratio, start=0.5, direction=direction)
    t = simulate(vehicle, man, speed=SPEED, duration=5.5).table
    return t[t["t"] >= t["t"].iloc[-1] - 0.5].mean()


@pytest.fixture(scope="module")
def sedan():
    # the thesis sedan: equal tracks (1.45 m), the rigid-body balance below needs one track
    return load_vehicle("thesis")


@pytest.fixture(scope="module")
def turns(sedan):
    compliant = sedan.with_changes(tire={"lateral_compliance": COMPLIANCE})
    return {0.0: _steady(sedan), COMPLIANCE: _steady(compliant)}


def _balance_ltr(vehicle, row, compliance: float) -> float:
    """LTR from the rigid body's steady roll-moment balance with the narrowed track (LC3).

    About the CG, the loads' moments balance the lateral forces' (at the ground, h + z below
    it): (T/2) cos(phi) (F_R - F_L) = (h + z) sum F_y + h_m sin(phi) W + c sum F_y,i F_z,i,
    W the total load; each load point at its mount's rolled arm plus c F_y,i.
    """
    b = vehicle.body
    wheels = ("fl", "fr", "rr", "rl")
    fz = np.array([row[f"fz_{w}"] for w in wheels])
    fy = np.array([row[f"fy_{w}"] for w in wheels])
    w, phi = fz.sum(), row["roll"]
    moment = (b.cg_height + row["z"]) * fy.sum() + b.mount_below_cg * math.sin(phi) * w
    moment += compliance * float(fy @ fz)
    return moment / (0.5 * b.track_front * math.cos(phi) * w)


@pytest.mark.parametrize("compliance", [0.0, COMPLIANCE])
def test_steady_turn_ltr_is_the_moment_balance_with_the_narrowed_track(sedan, turns, compliance):
    row = turns[compliance]
    assert 0.5 < row["ay"] / 9.80665 < 0.7  # a hard, steady turn, well below lift
    predicted = _balance_ltr(sedan, row, compliance)
    # 2e-3: what the balance leaves out, Euler's (I_y - I_z) r^2 phi (about 2 N m of about
    # 4 kN m), the steady pitch, and the steered front wheels' lateral force taken across
    # the heading instead of the wheel (measured: 4-6e-4); the compliance moves it by 0.1
    assert row["ltr"] == pytest.approx(predicted, abs=2e-3)


def test_compliance_moves_load_to_the_outer_tires_as_the_narrowed_track_predicts(sedan, turns):
    rigid, compliant = turns[0.0], turns[COMPLIANCE]
    gain = compliant["ltr"] - rigid["ltr"]
    # the loaded (right) tires' load points move inward: more transfer, more roll
    assert gain > 0.01 and compliant["roll"] > rigid["roll"]
    # the narrowed track's own share, c sum F_y F_z / (W T/2), at the compliant turn
    wheels = ("fl", "fr", "rr", "rl")
    fz = np.array([compliant[f"fz_{w}"] for w in wheels])
    fy = np.array([compliant[f"fy_{w}"] for w in wheels])
    direct = COMPLIANCE * float(fy @ fz) / (0.5 * sedan.body.track_front * fz.sum())
    # the rest of the gain is the extra roll's weight shift, h_m dphi W / (W T/2), and the
    # slightly different lateral force of the two turns (the same steer, not the same a_y)
    b = sedan.body
    rest = b.mount_below_cg * (compliant["roll"] - rigid["roll"]) / (0.5 * b.track_front)
    rest += b.cg_height * (compliant["ay"] - rigid["ay"]) / 9.80665 / (0.5 * b.track_front)
    assert gain == pytest.approx(direct + rest, rel=0.05)
    assert direct > 0.7 * gain


def test_the_shift_follows_the_turn_direction(sedan):
    compliant = sedan.with_changes(tire={"lateral_compliance": COMPLIANCE})
    left, right = _steady(compliant, direction="left"), _steady(compliant, direction="right")
    # mirror images: the load point moves toward each turn's inside
    assert right["ltr"] == pytest.approx(-left["ltr"], abs=1e-3)
    assert right["roll"] == pytest.approx(-left["roll"], abs=1e-4)


def test_zero_compliance_is_the_rigid_patch_bit_for_bit(sedan):
    # the default is off; an explicit 0 packs the same vector and runs the same bits
    # (tests/test_monitor_replay.py's fixtures, recorded before the term existed, pass untouched)
    assert sedan.tire.lateral_compliance == 0.0
    explicit = sedan.with_changes(tire={"lateral_compliance": 0.0})
    assert np.array_equal(P.pack(sedan), P.pack(explicit))
    man = M.fishhook(200.0 * DEG)
    a = simulate(sedan, man, speed=SPEED, duration=3.0).table
    b = simulate(explicit, man, speed=SPEED, duration=3.0).table
    assert np.array_equal(a.to_numpy(), b.to_numpy())
    # a zero compliance is not written to a vehicle file (presets stay as they were)
    assert "lateral_compliance" not in sedan.to_toml()


def test_the_field_is_packed_named_and_round_trips(sedan, tmp_path):
    v = sedan.with_changes(tire={"lateral_compliance": COMPLIANCE})
    assert P.pack(v)[P.LATERAL_COMPLIANCE] == COMPLIANCE
    path = tmp_path / "car.toml"
    v.save(path)
    assert "lateral_compliance = 2e-05" in path.read_text()
    assert load_vehicle(path) == v


@pytest.mark.parametrize("bad", [-1e-6, math.nan, math.inf, 0.01, "1e-5", True])
def test_bad_compliance_is_refused_naming_the_field(sedan, bad):
    with pytest.raises(
        VehicleError, match=r"^\[tire\] lateral_compliance must be a number in \[0, 0\.001\], got "
    ):
        sedan.with_changes(tire={"lateral_compliance": bad})


def test_the_predictor_runs_the_same_term(sedan, turns):
    # the monitor's own model: a vehicle file with compliance predicts more load transfer
    # from the same state (the yaw-roll predictor is the full car with pitch held)
    compliant = sedan.with_changes(tire={"lateral_compliance": COMPLIANCE})
    man = M.constant_steer(STEER * sedan.steering.ratio, start=0.0)
    table = simulate(sedan, man, speed=SPEED, duration=1.0, model="yaw-roll").table
    x = table[list(get_model("yaw-roll").state_names)].iloc[-1].to_numpy()
    hw = STEER * sedan.steering.ratio
    rigid = predict(sedan, x, hw, horizon=2.0)
    soft = predict(compliant, x, hw, horizon=2.0)
    assert soft.ltr[-1] > rigid.ltr[-1] + 0.01


def _ltr_at(vehicle, model: str, ay_g: float) -> float:
    """Steady |LTR| at ``ay_g`` g, interpolated between constant-steer holds of ``model``."""
    ay, ltr = [], []
    for steer in (2.0 * DEG, 2.5 * DEG, 3.0 * DEG):
        man = M.constant_steer(steer * vehicle.steering.ratio, start=0.5)
        t = simulate(vehicle, man, speed=SPEED, duration=5.5, model=model).table
        tail = t[t["t"] >= 5.0].mean()
        ay.append(tail["ay"] / 9.80665)
        ltr.append(tail["ltr"])
    assert min(ay) < ay_g < max(ay)
    return float(np.interp(ay_g, ay, ltr))


def test_the_separated_model_carries_the_term_from_the_load_shares(sedan):
    # the observers' separated model knows only the total lateral force: it shares it out
    # by the tires' loads. At the same lateral acceleration its gain in load transfer is
    # the full car's within 15 % (measured +9 %: the full car's front tires use more of
    # their friction than the rear ones, and its loads split front/rear as they move)
    compliant = sedan.with_changes(tire={"lateral_compliance": COMPLIANCE})
    gains = {}
    for model in ("full", "separated"):
        gains[model] = _ltr_at(compliant, model, 0.55) - _ltr_at(sedan, model, 0.55)
    assert gains["full"] > 0.05
    assert gains["separated"] == pytest.approx(gains["full"], rel=0.15)
