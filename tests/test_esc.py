"""Electronic stability control from first principles: the yaw moment of one braked wheel, the
bicycle model's references, the textbook wheel choice, the arbitration with roll stability
control, the hysteresis and the speed floor, the settings file, and FMVSS 126 in closed loop."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover.cli import main
from rollover.control import (
    CONTROLLERS,
    BicycleModel,
    ControlRequest,
    Esc,
    EscSettings,
    EscSettingsError,
    RollBeforeYaw,
    arbitrate,
    make_controller,
    run_closed_loop,
)
from rollover.control.arbitration import outer_side, roll_priority
from rollover.control.esc import brake_torque_for_moment, yaw_moment_wheel
from rollover.control.request import FL, FR, RL, RR
from rollover.maneuvers.standard import constant_steer, sine_with_dwell, straight
from rollover.monitor.status import AlertLevel, MonitorStatus
from rollover.physics import command as C
from rollover.physics.command import NO_LIMIT
from rollover.sim.simulate import simulate
from rollover.standards import fmvss126
from rollover.units import DEG, GRAVITY, KMH
from rollover.vehicle.record import load_vehicle

SPEED = 80 * KMH


@pytest.fixture(scope="module")
def car():
    return load_vehicle("thesis")


@pytest.fixture(scope="module")
def model(car):
    return BicycleModel.of(car)


# -- the plant: what a brake on one wheel and a steer do -----------------------------------
def test_one_braked_wheel_yaws_the_car_by_its_force_times_half_the_track(car, model):
    """A brake torque T on the front-left wheel of a car driving straight: the tire's force
    F_x = T / r_wheel acts half a track left of the CG, a yaw moment F_x T_f / 2 to the left.
    Once the car yaws, the tires' lateral forces resist in proportion to the yaw rate (their
    slip angles -a r / v, b r / v), so I_z dr/dt = M - k r: the intercept of the yaw
    acceleration against the yaw rate is M / I_z, whatever k."""
    torque = 800.0  # N m: far below what the tire can take (the wheel does not lock)

    def brake(t, x, out, cmd):
        cmd[C.BRAKE + FL] = torque if t >= 0.5 - 1e-9 else 0.0

    tab = simulate(
        car, straight(1.0, speed_hold=False), SPEED, controller=brake, control_dt=1e-3, dt=1e-3
    ).table
    t, r = tab["t"].to_numpy(), tab["yaw_rate"].to_numpy()
    acceleration = np.gradient(r, t)
    window = (t > 0.52) & (t < 0.58)  # the wheel's slip has settled (a few ms), r is still small
    slope, intercept = np.polyfit(r[window], acceleration[window], 1)
    moment = torque / model.wheel_radius * car.body.track_front / 2
    assert intercept * car.body.yaw_inertia == pytest.approx(moment, rel=0.03)
    assert slope < 0  # the tires resist the yaw
    assert (r[t > 0.55] > 0).all()  # a left wheel braked: the car yaws to the left


@pytest.mark.parametrize("g_level", [0.2, 0.3])
def test_the_reference_yaw_rate_is_the_skid_pads_steady_state(car, model, g_level):
    """A constant steer of the full car at low lateral acceleration settles on the yaw rate of
    the steady single-track model, r = v delta / (L + K v^2), within a few percent (the full car
    has roll steer, Ackermann and load transfer; the reference has none)."""
    v = 60 * KMH
    handwheel = (
        model.steering_ratio
        * (model.wheelbase + model.understeer_gradient * v * v)
        * g_level
        * GRAVITY
        / v**2
    )
    tab = simulate(car, constant_steer(handwheel, start=0.2, duration=6.0), v, record_every=10).table
    steady = tab[tab["t"] > 5.0]
    assert steady["ay"].mean() / GRAVITY == pytest.approx(g_level, abs=0.02)
    reference = float(model.yaw_rate_reference(steady["vx"].mean(), handwheel))
    assert steady["yaw_rate"].mean() == pytest.approx(reference, rel=0.03)


def test_the_bicycle_models_lag_is_its_transfer_functions_low_frequency_delay(model):
    """The delay of :func:`yaw_rate_lag` against the transfer function of the linear
    single-track model built from its state matrices: its steady gain is the steady state's,
    and its phase at a low frequency is minus the frequency times the delay."""
    m, iz, a, b, cf, cr = (
        model.mass,
        model.yaw_inertia,
        model.cg_to_front_axle,
        model.cg_to_rear_axle,
        model.cornering_front,
        model.cornering_rear,
    )
    for v in (10.0, 22.0, 30.0):
        A = np.array(
            [
                [-(cf + cr) / (m * v), -1.0 - (cf * a - cr * b) / (m * v * v)],
                [-(cf * a - cr * b) / iz, -(cf * a * a + cr * b * b) / (iz * v)],
            ]
        )
        B = np.array([cf / (m * v), cf * a / iz])

        def gain(s, A=A, B=B):
            return np.linalg.solve(s * np.eye(2) - A, B)[1]

        steady = float(model.yaw_rate_reference(v, model.steering_ratio))  # delta = 1 rad
        assert gain(0.0).real == pytest.approx(steady, rel=1e-9)
        w = 1e-3
        phase = np.angle(gain(1j * w))
        assert -phase / w == pytest.approx(float(model.yaw_rate_lag(v)), rel=1e-3)


# -- the wheel choice: outer front in oversteer, inner rear in understeer ------------------
def test_the_textbook_wheel_for_a_yaw_moment():
    # a left turn (positive reference): oversteer asks a moment to the right -> front right
    assert yaw_moment_wheel(-1000.0, True, 0.3) == FR
    # understeer asks a moment to the left -> rear left, the inner rear
    assert yaw_moment_wheel(1000.0, False, 0.3) == RL
    # mirrored: a right turn
    assert yaw_moment_wheel(1000.0, True, -0.3) == FL
    assert yaw_moment_wheel(-1000.0, False, -0.3) == RR
    # understeer: a moment away from the turn asks nothing of the inner rear
    assert yaw_moment_wheel(-1000.0, False, 0.3) is None
    assert yaw_moment_wheel(0.0, True, 0.3) is None
    assert brake_torque_for_moment(-1450.0, 1.45, 0.3) == pytest.approx(600.0)


def _sample(speed, handwheel, yaw_rate, ay, susp=0.0):
    return {
        "meas_vx": speed,
        "meas_ay": ay,
        "meas_yaw_rate": yaw_rate,
        "meas_handwheel": handwheel,
        "meas_roll_rate": 0.0,
        "meas_susp_fl": -susp,
        "meas_susp_fr": susp,
        "meas_susp_rr": susp,
        "meas_susp_rl": -susp,
        "meas_tilt": 0.0,
    }


def _drive(esc, samples, t0=0.0, dt=0.01):
    request = None
    for k, z in enumerate(samples):
        request = esc.step(t0 + k * dt, z, None)
    return request


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["left", "right"])
def test_an_oversteering_car_gets_its_outer_front_braked(car, model, sign):
    """The car yaws well beyond the reference (the lateral acceleration does not keep up: its
    slip grows): the outer front wheel, the right one in a left turn, and the engine cut."""
    esc = Esc(car)
    v, handwheel = 20.0, sign * 30 * DEG
    r_ref = float(model.yaw_rate_reference(v, handwheel))
    steady = [_sample(v, handwheel, r_ref, v * r_ref)] * 50  # on the reference: nothing
    assert not _drive(esc, steady).active and esc.mode == "none"
    spinning = [_sample(v, handwheel, 1.8 * r_ref, v * r_ref)] * 30
    request = _drive(esc, spinning, t0=0.5)
    outer_front = FR if sign > 0 else FL
    assert esc.mode == "oversteer"
    assert request.brake[outer_front] > 0 and np.count_nonzero(request.brake) == 1
    assert request.engine_limit == esc.settings.engine_limit


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["left", "right"])
def test_an_understeering_car_gets_its_inner_rear_braked(car, model, sign):
    """The car yaws well below the reference: the inner rear wheel, the left one in a left
    turn (the side of the turn's centre), the engine left alone."""
    esc = Esc(car)
    v, handwheel = 20.0, sign * 30 * DEG
    r_ref = float(model.yaw_rate_reference(v, handwheel))
    _drive(esc, [_sample(v, 0.0, 0.0, 0.0)] * 20)
    plowing = [_sample(v, handwheel, 0.4 * r_ref, v * 0.4 * r_ref)] * 60
    request = _drive(esc, plowing, t0=0.2)
    inner_rear = RL if sign > 0 else RR
    assert esc.mode == "understeer"
    assert request.brake[inner_rear] > 0 and np.count_nonzero(request.brake) == 1
    assert request.engine_limit == NO_LIMIT


def test_the_esc_is_mirror_symmetric(car, model):
    """The same run mirrored (handwheel, yaw rate, lateral acceleration and roll negated)
    brakes the mirrored wheel with the same torque, sample by sample."""
    rng = np.random.default_rng(3)
    left, right = Esc(car), Esc(car)
    mirror = [FR, FL, RL, RR]  # FL <-> FR, RR <-> RL
    acted = set()
    for k in range(300):
        t = 0.01 * k
        hw = 60 * DEG * math.sin(2.0 * t)
        r = float(model.yaw_rate_reference(20.0, hw)) * (1.0 + 0.9 * math.sin(3.0 * t)) + rng.normal(0, 0.01)
        ay = 20.0 * r
        a = left.step(t, _sample(20.0, hw, r, ay, 0.01), None)
        b = right.step(t, _sample(20.0, -hw, -r, -ay, -0.01), None)
        np.testing.assert_allclose(b.brake[mirror], a.brake, rtol=1e-9, atol=1e-9)
        assert a.engine_limit == b.engine_limit
        acted |= {int(w) for w in np.flatnonzero(a.brake)}
    # the run and its mirror braked every wheel in turn: outer fronts and inner rears both ways
    assert acted | {mirror.index(w) for w in acted} == {FL, FR, RR, RL}


def test_the_esc_enters_above_the_band_and_stays_until_below_the_exit(car, model):
    """Hysteresis: an error between the exit and the entry band engages nothing from rest, and
    once engaged (beyond the band) the ESC stays until the error is below the exit band."""
    s = EscSettings(error_filter=0.0, delay_uncertainty=0.0)
    esc = Esc(car, s)
    v, handwheel = 20.0, 30 * DEG
    r_ref = float(model.yaw_rate_reference(v, handwheel))
    band = s.yaw_rate_threshold + s.yaw_rate_threshold_share * abs(r_ref)
    # understeer errors (the car yaws less than asked: no slip gate)
    _drive(esc, [_sample(v, handwheel, r_ref, v * r_ref)] * 50)
    between = r_ref - 0.75 * band
    _drive(esc, [_sample(v, handwheel, between, v * between)] * 30, t0=0.5)
    assert not esc.engaged
    beyond = r_ref - 1.3 * band
    _drive(esc, [_sample(v, handwheel, beyond, v * beyond)] * 5, t0=0.8)
    assert esc.engaged and esc.mode == "understeer"
    request = _drive(esc, [_sample(v, handwheel, between, v * between)] * 30, t0=0.85)
    assert esc.engaged and request.brake[RL] > 0  # still in: above the exit band
    inside = r_ref - 0.3 * band  # below the exit (half the band)
    request = _drive(esc, [_sample(v, handwheel, inside, v * inside)] * 3, t0=1.15)
    assert not esc.engaged and not request.active


def test_below_the_speed_floor_the_esc_does_nothing(car, model):
    s = EscSettings()
    for kmh, acts in ((9.0, False), (12.0, True)):
        esc = Esc(car, s)
        v, handwheel = kmh * KMH, 200 * DEG
        r_ref = float(model.yaw_rate_reference(v, handwheel))
        _drive(esc, [_sample(v, 0.0, 0.0, 0.0)] * 10)
        request = _drive(esc, [_sample(v, handwheel, 0.2 * r_ref, v * 0.2 * r_ref)] * 40, t0=0.1)
        assert request.active is acts and esc.engaged is acts


def test_a_dropout_holds_the_last_request(car, model):
    esc = Esc(car)
    v, handwheel = 20.0, 30 * DEG
    r_ref = float(model.yaw_rate_reference(v, handwheel))
    first = _drive(esc, [_sample(v, handwheel, 0.4 * r_ref, v * 0.4 * r_ref)] * 40)
    held = esc.step(0.4, {**_sample(v, handwheel, 0.4 * r_ref, 0.0), "meas_yaw_rate": math.nan}, None)
    assert held is first and held.active


# -- the settings file -------------------------------------------------------------------
def test_esc_settings_load_from_the_esc_table_and_refuse_an_unknown_key(tmp_path):
    good = tmp_path / "esc.toml"
    good.write_text("[esc]\nyaw_rate_threshold = 0.06\nside_slip_limit = 0.1\nfriction_cap = false\n")
    s = EscSettings.from_toml(good)
    assert s.yaw_rate_threshold == 0.06 and s.side_slip_limit == 0.1 and s.friction_cap is False
    assert s.speed_floor == EscSettings().speed_floor  # absent keys at their defaults
    assert EscSettings.from_dict(s.to_dict()) == s
    assert EscSettings.from_toml(tmp_path / "esc.toml") == s
    bad = tmp_path / "bad.toml"
    bad.write_text("[esc]\nyaw_rate_treshold = 0.06\n")
    with pytest.raises(EscSettingsError) as err:
        EscSettings.from_toml(bad)
    message = str(err.value)
    assert "\n" not in message and str(bad) in message
    assert "unknown key(s) yaw_rate_treshold" in message and "yaw_rate_threshold" in message
    worse = tmp_path / "worse.toml"
    worse.write_text("[esc]\nexit_fraction = 1.5\n")
    with pytest.raises(EscSettingsError, match=r"\[esc\] exit_fraction must be"):
        EscSettings.from_toml(worse)
    with pytest.raises(ValueError):  # an InputError: a ValueError too
        EscSettings(response_time=-1.0)


# -- the arbitration ---------------------------------------------------------------------
_torque = st.one_of(st.just(0.0), st.floats(1.0, 3000.0))
_brakes = st.lists(_torque, min_size=4, max_size=4).map(np.array)
_limits = st.one_of(st.just(NO_LIMIT), st.floats(0.0, 400.0))


@settings(max_examples=300, deadline=None)
@given(_brakes, _limits, _brakes, _limits, st.booleans(), st.sampled_from([-1, 0, 1]))
def test_the_arbitration_never_gives_a_wheel_two_torques(roll_b, roll_e, yaw_b, yaw_e, priority, side):
    roll, yaw = ControlRequest(roll_b, roll_e), ControlRequest(yaw_b, yaw_e)
    out = arbitrate(roll, yaw, priority, side)
    for w in range(4):
        # one controller's request for the wheel, or nothing: never a sum, never a blend
        assert out.brake[w] in (0.0, roll_b[w], yaw_b[w])
        if roll_b[w] > 0 and yaw_b[w] > 0 and roll_b[w] != yaw_b[w]:
            assert out.brake[w] == (roll_b[w] if priority else yaw_b[w])
    assert out.engine_limit == min(roll_e, yaw_e)
    if not priority:
        np.testing.assert_array_equal(out.brake, yaw_b)
    else:
        for w in range(4):
            if roll_b[w] > 0:
                assert out.brake[w] == roll_b[w]  # roll before yaw
        inner = (FL, RL) if side > 0 else (FR, RR) if side < 0 else (FL, FR, RR, RL)
        for w in inner:
            if roll_b[w] == 0:
                assert out.brake[w] == 0.0  # ESC's brake on the inner side is dropped


def _status(level=AlertLevel.NONE, lift_side="none", roll=0.0):
    inf = math.inf
    return MonitorStatus(
        0.0, roll, 0.0, 0.0, 0.0, inf, inf, 0.5, 0.0, 0.0, inf, level, 0.0, 0.7, (), False, level, lift_side
    )


class _Fixed:
    """A controller that asks the same each sample."""

    def __init__(self, request, name):
        self.request, self.name = request, name

    def step(self, t, sample, status):
        return self.request


def test_roll_comes_before_yaw_when_the_monitor_predicts_a_lift():
    esc_inner = ControlRequest(np.array([0.0, 0.0, 0.0, 900.0]))  # understeer: rear left
    esc_outer = ControlRequest(np.array([0.0, 1200.0, 0.0, 0.0]), 0.0)  # oversteer: front right
    rsc = ControlRequest(np.array([0.0, 2000.0, 800.0, 0.0]), 0.0)  # the right side outer
    quiet = ControlRequest()
    # no alert, RSC quiet: the ESC's request as it is
    both = RollBeforeYaw(_Fixed(quiet, "rsc"), _Fixed(esc_inner, "esc"))
    assert np.array_equal(both.step(0.0, {}, _status()).brake, esc_inner.brake)
    assert not both.roll_priority
    # a caution predicting the left wheels lift (the right ones outer): the inner rear dropped
    caution = _status(AlertLevel.CAUTION, "left")
    assert roll_priority(quiet, caution) and outer_side(quiet, caution) == 1
    assert not both.step(0.1, {}, caution).active
    # RSC braking the right side: its torque wins the front right, ESC keeps nothing else there
    both = RollBeforeYaw(_Fixed(rsc, "rsc"), _Fixed(esc_outer, "esc"))
    out = both.step(0.2, {}, _status())
    np.testing.assert_array_equal(out.brake, rsc.brake)
    assert out.engine_limit == 0.0
    # the outer side from the roll alone: positive roll leans right
    assert outer_side(quiet, _status(AlertLevel.CAUTION, "none", roll=0.05)) == 1
    assert outer_side(quiet, None) == 0


def test_the_controllers_are_registered_and_esc_runs_without_the_monitor(car):
    assert {"none", "rsc", "reactive", "esc", "esc+rsc"} <= set(CONTROLLERS)
    esc = make_controller("esc", car)
    both = make_controller("esc+rsc", car)
    assert esc.esc_fitted and both.esc_fitted and not make_controller("rsc").esc_fitted
    assert esc.needs_monitor is False and both.needs_monitor is True
    with pytest.raises(ValueError, match="needs the vehicle"):
        make_controller("esc")
    man = straight(1.0, speed_hold=False)
    seen = []

    class Spy(Esc):
        def step(self, t, sample, status):
            seen.append(status)
            return super().step(t, sample, status)

    alone = run_closed_loop(car, man, SPEED, controller=Spy(car))
    assert seen and all(s is None for s in seen)  # no monitor ran: ESC gets no status
    assert "level" not in alone.log.columns
    together = run_closed_loop(car, man, SPEED, controller="esc+rsc")
    assert "level" in together.log.columns and together.controller == "esc+rsc"
    assert not alone.log["active"].any() and not together.log["active"].any()  # straight on


# -- FMVSS 126 in closed loop ------------------------------------------------------------
def test_a_sine_with_dwell_that_fails_open_loop_passes_with_esc(car):
    """The sedan's sine with dwell at 5.5 A spins past the regulation's yaw-rate limits open
    loop; with ESC its yaw rate 1 s and 1.75 s after the completion of steer is within 35 %
    and 20 % of its peak, and it still moves sideways as far as S5.2.3 asks."""
    bare = fmvss126.run(car, repeats=1, factors=(5.5,))
    assert not bare.passed and not bare.applicable
    assert bare.verdict().startswith("not applicable: no ESC fitted")
    fitted = fmvss126.run(car, repeats=1, factors=(5.5,), controller="esc")
    assert fitted.applicable and fitted.esc_fitted and fitted.controller == "esc"
    assert fitted.passed and fitted.verdict().startswith("pass: ")
    for run in fitted.runs:
        assert run["yaw_ratio_1s"] <= 0.35 and run["yaw_ratio_1_75s"] <= 0.20
        assert run["lateral_displacement_m"] >= 1.83
        assert run["intervention_start_s"] is not None and run["max_brake_torque_nm"] > 0
    doc = fitted.as_dict()
    assert doc["applicable"] is True and doc["controller"] == "esc"


def test_the_sine_with_dwell_in_closed_loop_without_a_controller_is_the_open_loop_run(car):
    """The closed loop's actuators with the throttle released leave the coasting run as it
    is open loop: the ESC's figures are measured on the same car."""
    a = 5.0 * 17.6 * DEG
    man = sine_with_dwell(a, fmvss126.START, fmvss126.FREQUENCY, fmvss126.DWELL, "left", duration=4.9)
    open_loop = simulate(car, man, fmvss126.TEST_SPEED, dt=1e-3, record_every=5).table  # as swd_run
    closed = run_closed_loop(car, man, fmvss126.TEST_SPEED, controller="none").result.table
    t = open_loop["t"].to_numpy()
    for col, tol in (("yaw_rate", 0.01 * DEG), ("y", 1e-3), ("vx", 1e-3)):
        np.testing.assert_allclose(np.interp(t, closed["t"], closed[col]), open_loop[col], atol=tol)


@pytest.mark.slow
def test_rollover_test_fmvss126_with_esc_passes_the_sedan(tmp_path):
    out = tmp_path / "fmvss"
    args = ["test", "fmvss126", "--vehicle", "thesis", "--controller", "esc", "--repeats", "1"]
    res = CliRunner().invoke(main, [*args, "--workers", "1", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.output)
    assert doc["esc_fitted"] is True and doc["applicable"] is True and doc["pass"] is True
    assert doc["verdict"].startswith("pass: A = ")
    assert len(doc["runs"]) == 2 * len(fmvss126.amplitude_ladder(doc["reference_angle_deg"] * DEG))
    assert (out / "fmvss126.json").exists() and (out / "fmvss126.png").exists()


def test_the_controller_option_is_for_fmvss126_only(tmp_path):
    res = CliRunner().invoke(main, ["test", "iso4138", "--controller", "esc", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "--controller applies to fmvss126 only" in res.output
