"""Maneuvers: the standards' timing and amplitudes, and bad user tables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover import maneuvers as M
from rollover import simulate
from rollover.maneuvers.standard import ManeuverError
from rollover.standards.procedures import reference_steer_angle
from rollover.units import DEG, GRAVITY, KMH


def test_reference_angle_gives_0p3_g(sedan, sedan_reference):
    """A quasi-static sweep (1 deg/s) finds the steady-state angle for 0.3 g; the standard
    13.5 deg/s sweep finds a larger one because the response lags the ramp."""
    quasi_static = reference_steer_angle(sedan, rate=1.0 * DEG)
    r = simulate(sedan, M.constant_steer(quasi_static, start=0.5), speed=80 * KMH, duration=8.0)
    assert r.table["ay"].iloc[-100:].mean() == pytest.approx(0.3 * GRAVITY, rel=0.03)
    assert quasi_static < sedan_reference < 1.3 * quasi_static
    assert 5 * DEG < sedan_reference < 60 * DEG


def test_reference_angle_is_not_hard_coded(sedan):
    """It comes from a run of the same vehicle: twice the steering ratio, twice the angle."""
    slower_steering = sedan.with_changes(steering={"ratio": 2 * sedan.steering.ratio})
    base = reference_steer_angle(sedan, rate=1.0 * DEG)
    assert reference_steer_angle(slower_steering, rate=2.0 * DEG) == pytest.approx(2 * base, rel=0.01)


def test_fishhook_profile_and_roll_rate_trigger(sedan_fishhook, sedan_reference):
    r = sedan_fishhook
    man = r.maneuver
    amp = 6.5 * sedan_reference
    t_peak = 1.0 + amp / (720 * DEG)
    assert man.handwheel(t_peak)[0] == pytest.approx(amp)
    tc = r.events["countersteer"]
    assert tc is not None and t_peak < tc <= t_peak + 1.0
    df = r.table
    # at the switch, the roll rate had fallen to 1.5 deg/s
    assert np.interp(tc, df["t"], df["roll_rate"]) <= 1.5 * DEG
    before = df[(df["t"] > t_peak + 0.02) & (df["t"] < tc - 0.002)]
    assert (before["roll_rate"] > 1.5 * DEG).all()
    # countersteer at 720 deg/s to the same amplitude the other way, then held
    t_cross = tc + 2 * amp / (720 * DEG)
    assert man.handwheel(tc + 0.5 * (t_cross - tc), tc)[0] == pytest.approx(0.0, abs=1e-9)
    assert man.handwheel(t_cross + 1.0, tc)[0] == pytest.approx(-amp)
    assert man.handwheel(t_cross + 3.0 + 2.0 + 0.1, tc)[0] == 0.0


def test_sine_with_dwell_timing():
    amp = 100 * DEG
    m = M.sine_with_dwell(amp, start=1.0)
    period = 1 / 0.7
    assert m.handwheel(1.0 + period / 4)[0] == pytest.approx(amp, rel=1e-4)
    # second peak at 3/4 period, held 500 ms
    for dt in (0.0, 0.25, 0.5):
        assert m.handwheel(1.0 + 0.75 * period + dt)[0] == pytest.approx(-amp, rel=1e-6)
    assert m.handwheel(1.0 + period + 0.5)[0] == pytest.approx(0.0, abs=1e-9)
    assert m.handwheel(1.0 + period + 0.5 + 1.0)[0] == 0.0


def test_mirrored_negates_steer():
    m = M.j_turn(200 * DEG)
    t = np.linspace(0, 5, 101)
    np.testing.assert_allclose(m.mirrored().handwheel(t), -m.handwheel(t))


def test_iso_lane_change_geometry():
    s, y = M.iso_lane_change_path(1.8)
    assert s[-1] == pytest.approx(61.0)
    offset = 0.5 * (1.1 * 1.8 + 0.25) + 1.0 + 0.5 * (1.8 + 1.0)
    assert y.max() == pytest.approx(offset)
    assert y[s <= 12.0].max() == 0.0 and y[s >= 49.0].max() == 0.0


def test_double_lane_change_follows_the_course_curvature(sedan):
    speed = 40 * KMH
    m = M.double_lane_change(sedan, speed, lead=0.0)
    s, y = M.iso_lane_change_path(sedan.body.track_front + 0.2)
    # handwheel = ratio * atan(L * curvature) at the time the course reaches each point
    k = np.gradient(np.gradient(y, s), s) / (1 + np.gradient(y, s) ** 2) ** 1.5
    hw = m.handwheel(1.0 + s / speed)
    asked = sedan.steering.ratio * np.arctan(sedan.wheelbase * k)
    # as a steering robot turns it: the course's curvature steps where a blend starts, the
    # handwheel ramps there at HANDWHEEL_RATE_LIMIT (centred on the step); elsewhere exact
    far = np.ones_like(s, dtype=bool)
    for edge in (12.0, 25.5, 36.5, 49.0):
        far &= np.abs(s - edge) > 0.3 * speed
    np.testing.assert_allclose(hw[far], asked[far], atol=1e-9)
    t = np.arange(0.0, m.duration, 1e-4)
    assert np.abs(np.diff(m.handwheel(t))).max() / 1e-4 <= M.HANDWHEEL_RATE_LIMIT * (1 + 1e-9)
    assert m.description == "ISO 3888-2 double lane change"  # the summary's title adds the speed
    # and the vehicle does move over toward the offset lane, to the left
    r = simulate(sedan, M.double_lane_change(sedan, speed), speed=speed)
    assert r.table["y"].max() > 0.5 * y.max()
    assert r.table["y"].min() > -0.5 * y.max()


def test_rate_limit_leaves_the_standard_inputs_as_written():
    # the fishhook's 720 deg/s, FMVSS 126's largest sine (270 deg at 0.7 Hz): unchanged tables
    times = np.array([0.0, 1.0, 1.5, 3.0])
    values = np.array([0.0, 0.0, 720 * DEG * 0.5, 720 * DEG * 0.5])
    t, v = M.rate_limited(times, values)
    assert np.array_equal(t, times) and np.array_equal(v, values)
    sine = M.sine_with_dwell(270 * DEG)
    grid = np.arange(0.0, 6.0, 1e-4)
    assert np.abs(np.diff(sine.handwheel(grid))).max() / 1e-4 < M.HANDWHEEL_RATE_LIMIT
    # a step of 250 deg in 15 ms is ramped, centred on the step, never faster than the limit
    t, v = M.rate_limited([0.0, 1.0, 1.015, 2.0], [0.0, 0.0, 250 * DEG, 250 * DEG])
    assert np.abs(np.diff(v) / np.diff(t)).max() <= M.HANDWHEEL_RATE_LIMIT * (1 + 1e-9)
    assert v[0] == 0.0 and v[-1] == pytest.approx(250 * DEG)
    assert np.interp(1.0075, t, v) == pytest.approx(125 * DEG, rel=0.02)


@pytest.mark.parametrize(
    "builder,kwargs",
    [
        (M.step_steer, {"amplitude": -1.0}),
        (M.fishhook, {"amplitude": math.nan}),
        (M.sine_with_dwell, {"amplitude": 1.0, "frequency": 0.0}),
        (M.ramp_steer, {"rate": 0.0}),
        (M.step_steer, {"amplitude": 1.0, "direction": "up"}),
    ],
)
def test_invalid_maneuver_arguments(builder, kwargs):
    with pytest.raises(ManeuverError):
        builder(**kwargs)


def test_table_maneuver_reads_degrees_and_road_wheel_angles(tmp_path):
    p = tmp_path / "steer.csv"
    p.write_text("t,handwheel_deg\n0,0\n1,90\n2,0\n")
    m = M.from_csv(p)
    assert m.handwheel(1.0)[0] == pytest.approx(math.pi / 2)
    q = tmp_path / "road_wheel.csv"
    q.write_text("time,steer\n0,0\n1,0.05\n")
    assert M.from_csv(q, steering_ratio=16).handwheel(1.0)[0] == pytest.approx(0.8)
    with pytest.raises(ManeuverError, match="steering ratio"):
        M.from_csv(q)


@pytest.mark.parametrize(
    "text,message",
    [
        ("x,y\n1,2\n", "needs a 't' or 'time' column"),
        ("t,handwheel\n0,0\n1,nan\n", "missing or non-numeric"),
        ("t,handwheel\n0,0\n0,1\n", "strictly increasing"),
        ("t,handwheel\n0,0\n1,abc\n", "missing or non-numeric"),
        ("t,speed\n0,0\n", "needs a handwheel"),
        ("", "cannot read CSV"),
    ],
)
def test_bad_tables_are_named(tmp_path, text, message):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ManeuverError, match=message):
        M.from_csv(p)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True, allow_infinity=True)
        ),
        max_size=8,
    )
)
def test_any_table_parses_or_raises_maneuver_error(tmp_path_factory, rows):
    p = tmp_path_factory.mktemp("tab") / "t.csv"
    p.write_text("t,handwheel\n" + "".join(f"{a!r},{b!r}\n" for a, b in rows))
    try:
        m = M.from_csv(p)
    except ManeuverError:
        return
    assert np.all(np.isfinite(m.steer)) and np.all(np.diff(m.steer[0]) > 0)
