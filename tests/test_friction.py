"""Road friction: the factor mu on the road, the tire's lambda_mu scaling, the models and the CLI."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rollover import Road, simulate
from rollover.cli import main
from rollover.maneuvers import standard as M
from rollover.maneuvers.record import Maneuver, profile
from rollover.models import full_car as FC
from rollover.physics import params as P
from rollover.physics.road import FRICTION_MAX, FRICTION_MIN, ROAD_BANK, ROAD_FRICTION, RoadError
from rollover.physics.tire import (
    cornering_stiffness,
    lateral_curve,
    longitudinal_curve,
    tire_forces,
    tire_forces_mu,
)
from rollover.units import DEG, GRAVITY, KMH

ALPHAS = np.radians(np.linspace(0.0, 25.0, 251))
SLIPS = np.linspace(-1.0, 1.0, 401)


# -- the road ---------------------------------------------------------------------------------
def test_friction_is_a_road_row_defaulting_to_one():
    for road in (Road.flat(), Road.constant(bank=0.1), Road.piecewise([0, 10], bank=[0, 0.1])):
        table = road.table()
        assert table.shape[0] == 5
        assert np.all(table[ROAD_FRICTION] == 1.0)
        assert road.friction_at(5.0) == 1.0 and road.uniform_friction == 1.0
    tilt = Road.tilt_table(rate=1 * DEG)
    assert tilt.by_time and np.all(tilt.table()[ROAD_FRICTION] == 1.0)
    # the existing rows keep their indices and values
    road = Road.constant(bank=0.1, grade=0.02, curvature=0.003, friction=0.6)
    np.testing.assert_array_equal(road.table(), [[0.0], [0.1], [0.02], [0.003], [0.6]])
    assert road.at(0.0) == (0.1, 0.02, 0.003)


def test_piecewise_friction_is_linear_between_breakpoints_and_held_beyond():
    road = Road.piecewise([0.0, 100.0, 200.0], friction=[1.0, 0.4, 0.8])
    assert road.friction_at(-5.0) == 1.0
    assert road.friction_at(50.0) == pytest.approx(0.7)
    assert road.friction_at(150.0) == pytest.approx(0.6)
    assert road.friction_at(500.0) == 0.8
    assert road.uniform_friction is None


@pytest.mark.parametrize("bad", [0.0, 0.049, 2.01, -1.0, math.nan, math.inf, -math.inf])
def test_bad_friction_is_refused_with_the_value_named(bad):
    with pytest.raises(RoadError, match=f"road friction {bad!r} is outside \\[0.05, 2\\]"):
        Road.constant(friction=bad)
    with pytest.raises(RoadError, match=f"road friction {bad!r}"):
        Road.piecewise([0.0, 10.0, 20.0], friction=[1.0, bad, 1.0])


def test_friction_limits_are_accepted():
    assert Road.constant(friction=FRICTION_MIN).friction == (0.05,)
    assert Road.constant(friction=FRICTION_MAX).friction == (2.0,)


def test_friction_of_the_wrong_length_is_refused():
    with pytest.raises(RoadError, match="friction has 1 values for 2 breakpoints"):
        Road.piecewise([0.0, 10.0], friction=[1.0])


def test_road_file_friction_column(tmp_path):
    path = tmp_path / "road.csv"
    path.write_text("distance,bank_deg,friction\n0,0,1.0\n50,2,0.5\n100,0,0.5\n")
    road = Road.from_csv(path)
    assert road.friction == (1.0, 0.5, 0.5)
    assert road.bank[1] == pytest.approx(2 * DEG)
    # without the column: 1 everywhere
    path.write_text("distance,bank_deg\n0,0\n50,2\n")
    assert Road.from_csv(path).friction == (1.0, 1.0)


@pytest.mark.parametrize(
    "cell,shown", [("3", "3.0"), ("0", "0.0"), ("-0.5", "-0.5"), ("inf", "inf"), ("0.01", "0.01")]
)
def test_road_file_bad_friction_names_row_and_value(tmp_path, cell, shown):
    path = tmp_path / "road.csv"
    path.write_text(f"distance,friction\n0,1\n10,{cell}\n")
    with pytest.raises(RoadError, match=f"friction {shown} at row 3 is outside"):
        Road.from_csv(path)


_MU = st.one_of(
    st.floats(min_value=FRICTION_MIN, max_value=FRICTION_MAX),
    st.floats(min_value=-5.0, max_value=FRICTION_MIN, exclude_max=True),
    st.floats(min_value=FRICTION_MAX, max_value=100.0, exclude_min=True),
    st.sampled_from([math.inf, -math.inf]),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=st.lists(_MU, min_size=1, max_size=8))
def test_road_file_friction_parser_property(tmp_path, values):
    """Every in-range column reads back exactly; otherwise the first bad row is named."""
    path = tmp_path / "prop.csv"
    rows = "\n".join(f"{10.0 * i},{v!r}" for i, v in enumerate(values))
    path.write_text(f"distance,friction\n{rows}\n")
    bad = [i for i, v in enumerate(values) if not (FRICTION_MIN <= v <= FRICTION_MAX)]
    if bad:
        with pytest.raises(RoadError, match=f"at row {bad[0] + 2} is outside"):
            Road.from_csv(path)
    else:
        road = Road.from_csv(path)
        assert road.friction == tuple(values)
        np.testing.assert_array_equal(road.table()[ROAD_FRICTION], values)


# -- the tire ---------------------------------------------------------------------------------
@pytest.mark.parametrize("fz", [2500.0, 4500.0, 7000.0])
@pytest.mark.parametrize("mu", [0.3, 0.5, 1.5])
def test_slip_stiffness_at_small_slip_is_unchanged_by_friction(sedan, fz, mu):
    """lambda_mu moves the grip limit only: dFy/dalpha and dFx/dlambda at zero slip stay."""
    h = 1e-5
    own = lateral_curve(sedan, fz, [h])[0] / h
    assert own == pytest.approx(cornering_stiffness(sedan, fz), rel=1e-4)
    assert lateral_curve(sedan, fz, [h], friction=mu)[0] / h == pytest.approx(own, rel=1e-6)
    for s in (h, -h):  # the tracking and the braking set
        own_x = longitudinal_curve(sedan, fz, [s])[0] / s
        assert longitudinal_curve(sedan, fz, [s], friction=mu)[0] / s == pytest.approx(own_x, rel=1e-6)


@pytest.mark.parametrize("mu", [0.25, 0.5, 0.8, 1.3])
def test_peak_forces_scale_with_friction(sedan, mu):
    fz = 4500.0
    # the curve is the tire's own, stretched by mu in both force and slip
    np.testing.assert_allclose(
        lateral_curve(sedan, fz, mu * ALPHAS, friction=mu), mu * lateral_curve(sedan, fz, ALPHAS), rtol=1e-12
    )
    np.testing.assert_allclose(
        longitudinal_curve(sedan, fz, mu * SLIPS, friction=mu),
        mu * longitudinal_curve(sedan, fz, SLIPS),
        rtol=1e-12,
    )
    fine = np.radians(np.linspace(0.0, 30.0, 3001))
    assert lateral_curve(sedan, fz, fine, friction=mu).max() == pytest.approx(
        mu * lateral_curve(sedan, fz, fine).max(), rel=1e-3
    )


def test_friction_ellipse_uses_the_scaled_peaks(sedan):
    p = P.pack(sedan)
    assert p[P.FRICTION_ELLIPSE] > 0.5  # the preset has the ellipse on
    fz, lam, alpha, mu = 4500.0, -0.15, 8 * DEG, 0.5
    fa1, fb1 = tire_forces(p, fz, lam, alpha, 0.0)
    # both slips past the peak: the ellipse is active (the pure forces would lie outside it)
    pure_x = longitudinal_curve(sedan, fz, [lam])[0]
    pure_y = lateral_curve(sedan, fz, [alpha])[0]
    assert abs(fa1) < abs(pure_x) and abs(fb1) < abs(pure_y)
    fa, fb = tire_forces_mu(p, fz, mu * lam, mu * alpha, 0.0, mu)
    assert fa == pytest.approx(mu * fa1, rel=1e-12) and fb == pytest.approx(mu * fb1, rel=1e-12)


def test_friction_one_is_the_tire_itself_bit_for_bit(sedan):
    p = P.pack(sedan)
    cases = [(4500.0, 0.05, 0.1, 0.02), (3000.0, -0.3, -0.2, -0.01), (0.0, 0.1, 0.1, 0.0)]
    for fz, lam, alpha, camber in cases:
        assert tire_forces_mu(p, fz, lam, alpha, camber, 1.0) == tire_forces(p, fz, lam, alpha, camber)


# -- the models -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def low_cg_sedan(sedan):
    """The thesis sedan with its CG at 0.45 m: grip-limited, not roll-limited, on mu = 1."""
    return dataclasses.replace(sedan, body=dataclasses.replace(sedan.body, cg_height=0.45))


SKIDPAD = M.ramp_steer(10 * DEG, start=0.5, maximum=400 * DEG, duration=20.0)


def test_limit_lateral_acceleration_on_a_skidpad_scales_with_friction(low_cg_sedan):
    """Slowly increasing steer at 60 km/h: the peak |ay| at mu 0.5 is half that at 1 (+-12 %).

    Not exactly half: the tire's peak D is degressive in load (quadratic in Fz), so the larger
    load transfer at mu = 1 costs it a few per cent more of its grip.
    """
    peaks = {}
    for mu in (1.0, 0.5):
        r = simulate(low_cg_sedan, SKIDPAD, 60 * KMH, Road.constant(friction=mu))
        assert r.summary()["two_wheel_lift_s"] is None  # grip, not rollover, limits it
        peaks[mu] = r.table["ay"].abs().max()
    assert 0.85 * GRAVITY < peaks[1.0] < 1.1 * GRAVITY
    assert peaks[0.5] / peaks[1.0] == pytest.approx(0.5, rel=0.12)


@pytest.mark.parametrize("model", ["separated", "roll-plane"])
def test_reduced_models_feel_the_friction_at_their_imaginary_tires(sedan, model):
    peaks = {}
    for mu in (0.5, 0.25):
        r = simulate(sedan, SKIDPAD, 60 * KMH, Road.constant(friction=mu), model=model)
        peaks[mu] = r.table["ay"].abs().max()
    assert peaks[0.5] < 0.6 * GRAVITY
    assert peaks[0.25] / peaks[0.5] == pytest.approx(0.5, rel=0.12)


BRAKE = Maneuver("brake", brake=profile([0.0, 0.2, 0.3], [0.0, 0.0, 10000.0]), duration=2.5)


@pytest.mark.parametrize("model", ["full", "separated"])
def test_peak_deceleration_under_a_hard_brake_scales_with_friction(sedan, model):
    """10 kN m at the wheels locks them on any road: the peak deceleration is mu times the
    tire's (+-12 %; the same load degression as the skidpad, through the pitch transfer)."""
    peaks = {}
    for mu in (1.0, 0.5):
        r = simulate(sedan, BRAKE, 80 * KMH, Road.constant(friction=mu), model=model)
        peaks[mu] = -r.table["ax"].min()
    assert peaks[1.0] > 0.9 * GRAVITY
    assert peaks[0.5] / peaks[1.0] == pytest.approx(0.5, rel=0.12)


def test_a_low_friction_patch_brakes_weakly_only_where_the_car_is(sedan):
    """Distance-keyed: mu 0.3 between 15 and 25 m of a straight road, 1 elsewhere."""
    road = Road.piecewise([0.0, 15.0, 15.01, 25.0, 25.01], friction=[1.0, 1.0, 0.3, 0.3, 1.0])
    df = simulate(sedan, BRAKE, 100 * KMH, road).table
    decel = -df["ax"] / GRAVITY

    def band(lo, hi):
        return decel[(df["x"] > lo) & (df["x"] < hi)]

    assert band(10.0, 14.5).min() > 0.8
    assert band(16.0, 24.5).max() < 0.35
    assert band(27.0, 35.0).min() > 0.8  # grip back after the patch


def test_a_low_friction_patch_in_a_curve_limits_the_lateral_acceleration_there(sedan, sedan_reference):
    speed = 60 * KMH
    man = Maneuver.held(2.0 * sedan_reference, duration=12.0, speed_hold=True)
    ay = simulate(sedan, man, speed, Road.flat()).table["ay"].iloc[-1]
    assert ay > 0.35 * GRAVITY
    curvature = ay / speed**2  # the road follows the car's circle
    road = Road.piecewise(
        [0.0, 100.0, 101.0, 130.0, 131.0], curvature=[curvature] * 5, friction=[1.0, 1.0, 0.3, 0.3, 1.0]
    )
    df = simulate(sedan, man, speed, road).table
    before = df["ay"][(df["x"] > 60) & (df["x"] < 99)]
    inside = df["ay"][(df["x"] > 110) & (df["x"] < 129)]
    np.testing.assert_allclose(before, ay, rtol=1e-3)
    assert inside.max() < 0.33 * GRAVITY  # at the patch's grip limit
    assert df["y"][df["x"] > 129].abs().max() > 2.0  # and the car slid out of its lane


def test_the_fishhook_that_lifts_the_sedan_does_not_on_half_the_friction(sedan, sedan_reference):
    man = M.fishhook(6.5 * sedan_reference, duration=6.0)
    dry = simulate(sedan, man, 80 * KMH, Road.constant(friction=1.0)).summary()
    wet = simulate(sedan, man, 80 * KMH, Road.constant(friction=0.5)).summary()
    assert dry["two_wheel_lift_s"] is not None
    assert wet["two_wheel_lift_s"] is None and wet["peak_abs_ltr"] < 0.7
    assert wet["peak_ay_g"] < 0.55


def test_friction_one_road_is_the_flat_road_bit_for_bit(sedan_fishhook, sedan, sedan_reference):
    again = simulate(sedan, M.fishhook(6.5 * sedan_reference), 80 * KMH, Road.constant(friction=1.0))
    np.testing.assert_array_equal(again.table.to_numpy(), sedan_fishhook.table.to_numpy())


# -- the predictor ----------------------------------------------------------------------------
def test_fast_predictor_road_has_friction_one_and_a_member_can_set_its_own(sedan, sedan_fishhook):
    from rollover.sim.fast_predictor import FastPredictor

    pred = FastPredictor(sedan, horizon=2.0, dt=0.005)
    assert pred.road[ROAD_FRICTION, 0] == 1.0 and pred.road.shape[0] == 5
    df = sedan_fishhook.table
    t_lift = sedan_fishhook.summary()["two_wheel_lift_s"]
    row = df[df["t"] <= t_lift - 0.4].iloc[-1]
    state = row[list(FC.STATE_NAMES)].to_numpy(float)
    _, lift_dry, ltr_dry = pred.predict(state, float(row["handwheel"]))
    pred.road[ROAD_FRICTION, :] = 0.3
    _, lift_wet, ltr_wet = pred.predict(state, float(row["handwheel"]))
    assert pred.road[ROAD_BANK, 0] == 0.0 and pred.road[ROAD_FRICTION, 0] == 0.3  # bank write keeps it
    assert math.isfinite(lift_dry) and ltr_dry >= 0.99
    assert math.isinf(lift_wet) and ltr_wet < ltr_dry


# -- the command line -------------------------------------------------------------------------
@pytest.fixture(scope="module")
def runner():
    return CliRunner()


SHORT = ["simulate", "--maneuver", "constant", "--amplitude", "120", "--speed", "60", "--duration", "3"]


def test_cli_friction_option_reaches_the_model_and_the_summary(runner):
    dry = json.loads(runner.invoke(main, [*SHORT, "--json"]).stdout)
    res = runner.invoke(main, [*SHORT, "--friction", "0.4", "--bank", "2", "--grade", "1", "--json"])
    assert res.exit_code == 0, res.output
    wet = json.loads(res.stdout)
    assert dry["friction"] == 1.0 and wet["friction"] == 0.4
    assert wet["peak_ay_m_s2"] < 0.45 * GRAVITY < dry["peak_ay_m_s2"]
    human = runner.invoke(main, [*SHORT, "--friction", "0.4"])
    assert human.exit_code == 0 and "road friction factor" in human.output


@pytest.mark.parametrize("value", ["3", "0.01", "nan", "-1"])
def test_cli_bad_friction_is_refused_with_the_value(runner, value):
    res = runner.invoke(main, [*SHORT, "--friction", value])
    assert res.exit_code == 2
    assert "'--friction': must be a finite friction factor in [0.05, 2]" in res.output
    assert f"got {value}" in res.output and "Traceback" not in res.output


def test_cli_road_file_with_friction_and_the_option_together(runner, tmp_path):
    with_col = tmp_path / "wet.csv"
    with_col.write_text("distance,friction\n0,0.6\n100,0.4\n")
    res = runner.invoke(main, [*SHORT, "--road", str(with_col), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["friction"] == 0.4  # the lowest on the road
    res = runner.invoke(main, [*SHORT, "--road", str(with_col), "--friction", "0.5"])
    assert res.exit_code == 2 and "not both" in res.output
    without = tmp_path / "bank.csv"
    without.write_text("distance,bank_deg\n0,0\n100,3\n")
    res = runner.invoke(main, [*SHORT, "--road", str(without), "--friction", "0.5", "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["friction"] == 0.5
    bad = tmp_path / "bad.csv"
    bad.write_text("distance,friction\n0,1\n10,2.5\n")
    res = runner.invoke(main, [*SHORT, "--road", str(bad)])
    assert res.exit_code != 0 and "friction 2.5 at row 3" in res.output


def test_cli_help_documents_friction(runner):
    text = runner.invoke(main, ["simulate", "--help"]).output
    assert "--friction" in text and "'friction'" in text
