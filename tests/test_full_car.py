"""The full-car model against first principles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollover import Road, load_vehicle, preset_names, simulate
from rollover.maneuvers import standard as M
from rollover.models import full_car as FC
from rollover.standards.procedures import reference_steer_angle
from rollover.units import DEG, GRAVITY, KMH, MPH

RATES = ["vx_road", "vy_road", "vz", "yaw_rate", "pitch_rate", "roll_rate"]


@pytest.mark.parametrize("name", preset_names())
def test_at_rest_stays_at_rest(name):
    v = load_vehicle(name)
    r = simulate(v, M.straight(speed_hold=False), speed=0.0, duration=10.0)
    df = r.table
    assert df[RATES].abs().to_numpy().max() < 1e-6
    wheel = df[[f"wheel_speed_{w}" for w in ("fl", "fr", "rr", "rl")]].abs().to_numpy().max()
    assert wheel < 1e-6
    assert df["z"].abs().max() < 1e-9 and df["roll"].abs().max() < 1e-9 and df["pitch"].abs().max() < 1e-9
    # normal loads are the static loads: weight carried, no load transfer
    np.testing.assert_allclose(df[["fz_fl", "fz_fr", "fz_rr", "fz_rl"]].iloc[-1], v.static_loads, rtol=1e-9)


def test_straight_running_keeps_speed_and_attitude(sedan):
    r = simulate(sedan, M.straight(speed_hold=False), speed=25.0, duration=5.0)
    df = r.table
    assert df["vx"].iloc[-1] == pytest.approx(25.0, abs=1e-6)  # no drag in the thesis model
    assert df[["roll", "yaw", "y"]].abs().to_numpy().max() < 1e-9


def test_left_and_right_turns_mirror(sedan, sedan_reference):
    man = M.step_steer(2.0 * sedan_reference, start=0.5)
    left = simulate(sedan, man, speed=22.0, duration=4.0).table
    right = simulate(sedan, man.mirrored(), speed=22.0, duration=4.0).table
    odd = ["y", "vy", "ay", "ay_body", "yaw", "yaw_rate", "roll", "roll_rate", "ltr", "handwheel"]
    even = ["x", "vx", "z", "pitch", "ax"]
    scale = left[odd + even].abs().max() + 1e-12
    np.testing.assert_allclose(right[odd] / scale[odd], -left[odd] / scale[odd], atol=1e-9)
    np.testing.assert_allclose(right[even] / scale[even], left[even] / scale[even], atol=1e-9)
    for a, b in (("fl", "fr"), ("rl", "rr")):
        np.testing.assert_allclose(right[f"fz_{a}"], left[f"fz_{b}"], rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("name", ["thesis", "tall_suv", "rajamani_suv"])
def test_steady_state_cornering_kinematics_and_outward_roll(name, request):
    v = load_vehicle(name)
    a_ref = reference_steer_angle(v)
    r = simulate(v, M.constant_steer(a_ref, start=0.5), speed=80 * KMH, duration=8.0)
    last = r.table.iloc[-200:]
    # steady: a_y = v r (2 %), in the range the reference angle is made for
    ay, vr = last["ay"].mean(), (last["vx"] * last["yaw_rate"]).mean()
    assert ay == pytest.approx(vr, rel=0.02)
    assert 0.25 * GRAVITY < ay < 0.45 * GRAVITY
    assert last["ay"].std() < 1e-3 * abs(ay)
    # a left turn rolls the body right side down (positive roll), outward, and loads the right
    assert last["roll"].mean() > 0 and last["ltr"].mean() > 0
    # roll gradient in the range of real cars (2-12 deg/g with no roll centre above ground)
    gradient = math.degrees(last["roll"].mean()) / (ay / GRAVITY)
    assert 2.0 < gradient < 12.0
    # load transfer of a rigid vehicle 2 a h / (T g) plus the roll's CG shift, not less
    rigid = 2 * ay * v.body.cg_height / (v.track * GRAVITY)
    assert rigid <= last["ltr"].mean() < 1.25 * rigid


@pytest.mark.parametrize("name", ["thesis", "tall_suv"])
def test_tilt_table_tips_just_below_static_angle(name):
    v = load_vehicle(name)
    road = Road.tilt_table(rate=-1.0 * DEG, max_bank=60 * DEG, start=0.5)
    r = simulate(v, M.Maneuver("tilt"), speed=0.0, road=road, duration=60.0, record_every=5)
    t2 = r.events["two_wheel_lift"]
    assert t2 is not None
    bank = abs(np.interp(t2, r.table["t"], r.table["bank"]))
    static = math.atan(v.track / (2 * v.body.cg_height))
    assert 0.9 * static <= bank <= static
    # the high side lifts (bank negative lowers the left edge: right wheels lift)
    assert r.events["wheel_lift_fr"] is not None and r.events["wheel_lift_fl"] is None


def test_bank_at_rest_loads_the_low_side(sedan):
    road = Road.constant(bank=10 * DEG)
    r = simulate(sedan, M.Maneuver("parked"), speed=0.0, road=road, duration=3.0)
    last = r.table.iloc[-1]
    assert last["fz_fr"] > last["fz_fl"] and last["ltr"] > 0
    # the body leans further toward the low side on its springs (positive roll), and the
    # accelerometer on it reads the gravity component of bank + roll, leftward
    assert last["roll"] > 0
    assert last["ay_body"] == pytest.approx(GRAVITY * math.sin(10 * DEG + last["roll"]), rel=0.01)


def test_wheel_lift_zeroes_load_and_force(sedan_fishhook):
    df = sedan_fishhook.table
    assert sedan_fishhook.events["two_wheel_lift"] is not None
    for w in ("fl", "fr", "rr", "rl"):
        lifted = df[f"wheel_lift_{w}"]
        if lifted.any():
            assert (df.loc[lifted, f"fz_{w}"] == 0.0).all()
            assert (df.loc[lifted, f"fx_{w}"] == 0.0).all()
            assert (df.loc[lifted, f"fy_{w}"] == 0.0).all()
            assert (df.loc[lifted, f"tire_defl_{w}"] <= 0.0).all()
    # LTR is exactly +-1 while both wheels of one side are off the ground
    two = df["two_wheel_lift"]
    assert two.any()
    np.testing.assert_array_equal(df.loc[two, "ltr"].abs(), 1.0)
    assert (df[["fz_fl", "fz_fr", "fz_rr", "fz_rl"]] >= 0).all().all()


def test_tall_suv_rolls_over_in_a_fishhook_near_50_mph(suv):
    a = reference_steer_angle(suv)
    verdicts = {}
    for mph in (35.0, 50.0):
        r = simulate(suv, M.fishhook(6.5 * a), speed=mph * MPH)
        verdicts[mph] = r.events["rollover"] is not None
        if verdicts[mph]:
            assert r.events["two_wheel_lift"] < r.events["rollover"]
    assert verdicts == {35.0: False, 50.0: True}


def test_grade_decelerates_a_coasting_car(sedan):
    r = simulate(
        sedan, M.straight(speed_hold=False), speed=20.0, road=Road.constant(grade=5 * DEG), duration=2.0
    )
    decel = (20.0 - r.table["vx"].iloc[-1]) / 2.0
    # (m + 4 I_wheel / r_e^2) a = m g sin(grade): the wheels' rotary inertia adds to the mass
    re = sedan.tire.radius - np.array(sedan.static_loads) / sedan.tire.vertical_stiffness
    m_eff = sedan.body.mass + (sedan.tire.wheel_inertia / re**2).sum()
    assert decel == pytest.approx(GRAVITY * math.sin(5 * DEG) * sedan.body.mass / m_eff, rel=0.01)


def test_curved_road_rotates_the_road_frame(sedan):
    """Following a curve of radius 200 m: the road yaw rate is v * curvature (2.41)."""
    r = simulate(
        sedan, M.straight(speed_hold=False), speed=20.0, road=Road.constant(curvature=1 / 200), duration=1.0
    )
    d = r.table.iloc[-1]
    assert d["road_yaw"] == pytest.approx(20.0 * 1.0 / 200, rel=0.01)


def test_state_names_are_unique_and_complete():
    assert len(FC.STATE_NAMES) == FC.N_STATES == 21
    assert len(set(FC.STATE_NAMES)) == 21
    assert len(set(FC.AUX_NAMES.values())) == len(FC.AUX_NAMES)
    assert max(FC.AUX_NAMES.values()) < FC.N_AUX


def test_nonfinite_state_is_reported_not_returned(sedan):
    from rollover.sim.simulate import SimulationError

    x0 = FC.initial_state(sedan, 20.0)
    x0[FC.ROLL] = math.nan
    with pytest.raises(SimulationError, match="x0"):
        simulate(sedan, M.straight(), speed=20.0, x0=x0)
