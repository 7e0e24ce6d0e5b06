"""The CG height from pitch under braking and acceleration (rollover.estimation.pitch), and the
monitor's combination of it with the roll regression (issue 12).

The pitch moment m a_x h is carried by the springs, which the anti-roll bars do not stiffen:
the regression must read the same whatever the roll stiffness, m_file h mu^(1 - beta) with the
springs' load exponent beta, and separate the CG height from the roll stiffness in the monitor.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _cg_draws import cg_draws
from rollover import load_vehicle, simulate
from rollover.estimation import signals as S
from rollover.estimation.pitch import (
    PitchCgHeight,
    PitchEstimateError,
    PitchGeometry,
    PitchSettings,
    estimate_pitch_cg_height,
    spring_load_exponent,
)
from rollover.evaluation import Battery, RunSpec, lead_in_prior
from rollover.evaluation.normal_driving import LEAD_IN_SPEED, STOP_AND_GO_DROP, stop_and_go
from rollover.monitor import CgHeightPrior, CgHeightSettings, MonitorError, MonitorSettings, RolloverMonitor
from rollover.monitor.cg_height_posterior import combine
from rollover.physics.mismatch import MismatchSpec
from rollover.physics.mismatch import draw as mismatch_draw
from rollover.physics.road import Road
from rollover.physics.sensors import with_measurements

SUSP = [f"meas_susp_{w}" for w in ("fl", "fr", "rr", "rl")]


def _stop_and_go_log(nominal, truth, seed: int = 7, mounting=None):
    man = stop_and_go(nominal)
    res = simulate(truth, man, LEAD_IN_SPEED, Road.flat(), duration=man.duration, record_interval=0.01)
    return res, with_measurements(res.table, seed=seed, mounting=mounting)


def _pitch_estimate(nominal, log, geometry=None):
    est = PitchCgHeight(geometry or PitchGeometry.from_vehicle(nominal))
    for t, v, ay, *d in log[["t", "meas_vx", "meas_ay", *SUSP]].itertuples(index=False):
        est.step(t, v, d, ay)
    return est


@pytest.fixture(scope="module")
def thesis():
    nominal = load_vehicle("thesis")
    return nominal, PitchGeometry.from_vehicle(nominal)


def test_the_stop_and_go_drive_sheds_and_regains_its_speed(thesis):
    """The drive decelerates at about 3 m/s^2 and accelerates at 2, straight, and ends near
    its entry speed: what the lead-in adds is a speed change, not a different car."""
    nominal, _ = thesis
    res, _ = _stop_and_go_log(nominal, nominal)
    vx = res.table["vx"].to_numpy()
    assert LEAD_IN_SPEED - vx.min() == pytest.approx(STOP_AND_GO_DROP, rel=0.05)
    assert vx[-1] == pytest.approx(LEAD_IN_SPEED, abs=0.3)
    ax = res.table["ax"].to_numpy()
    assert ax.min() == pytest.approx(-3.0, rel=0.08)
    assert ax.max() == pytest.approx(2.0, rel=0.08)
    assert res.table["ay"].abs().max() < 0.05
    assert res.events["two_wheel_lift"] is None


def test_the_load_exponent_is_the_closed_form_of_the_spring_curve(thesis):
    """For F = c1 exp(c2 (x - c3)) x, beta = F k' / k^2 = c2 x (2 + c2 x) / (1 + c2 x)^2 at the
    static compression x; a linear spring (c2 = 0) has beta = 0."""
    _, g = thesis
    for corner in range(4):
        x, c2 = g.static_compression[corner], g.params[g.spring_slots[corner] + 1]
        closed = c2 * x * (2 + c2 * x) / (1 + c2 * x) ** 2
        assert spring_load_exponent(g, corner) == pytest.approx(closed, rel=1e-4)
    p = g.params.copy()
    for corner in range(4):
        p[g.spring_slots[corner] + 1] = 0.0
    flat = PitchGeometry(**{**g.__dict__, "params": p})
    assert abs(spring_load_exponent(flat, 0)) < 1e-6


def test_the_nominal_car_reads_its_own_cg_height(thesis):
    """Told the truth, the regression reads the CG height within 1 %, and its sigma covers."""
    nominal, g = thesis
    _, log = _stop_and_go_log(nominal, nominal)
    est = _pitch_estimate(nominal, log, g)
    h, sigma = est.estimate
    assert est.updates > 300
    assert h == pytest.approx(nominal.body.cg_height, rel=0.01)
    assert abs(h - nominal.body.cg_height) <= 3 * sigma
    assert sigma < 0.03 * h


def test_the_anti_roll_bars_do_not_move_the_pitch_reading(thesis):
    """A truth whose anti-roll bars are 40 % softer or stiffer (roll stiffness +-20 %) reads the
    same CG height from pitch within 0.3 %: the separation the monitor relies on. The roll
    regression of the same cars reads very differently (h mu / kappa)."""
    nominal, g = thesis
    base = _pitch_estimate(nominal, _stop_and_go_log(nominal, nominal)[1], g).estimate[0]
    from rollover.physics.mismatch import _anti_roll_for

    for factor in (0.8, 1.2):
        truth = nominal.with_changes(suspension=_anti_roll_for(nominal, factor))
        h = _pitch_estimate(nominal, _stop_and_go_log(nominal, truth)[1], g).estimate[0]
        assert h == pytest.approx(base, rel=0.003)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_mismatched_truths_read_h_mu_to_the_one_minus_beta(thesis, seed):
    """The mismatch battery's drawn truths (payload, CG shift, bars, dampers, tires, IMU
    mounting, road friction): the regression reads m_file h mu^(1 - beta) within 2 %, the
    form :func:`combine` takes."""
    nominal, g = thesis
    d = mismatch_draw(nominal, MismatchSpec(), seed)
    truth = d.vehicle(nominal)
    man = stop_and_go(nominal)
    res = simulate(
        truth, man, LEAD_IN_SPEED, Road.constant(bank=0.0, friction=d.friction), duration=man.duration
    )
    log = with_measurements(res.table, seed=100 + seed, mounting=d.mounting())
    h, sigma = _pitch_estimate(nominal, log, g).estimate
    mu = truth.body.mass / nominal.body.mass
    expected = truth.body.cg_height * mu ** (1 - g.load_exponent)
    assert h == pytest.approx(expected, rel=0.02)
    assert abs(h - expected) <= 3 * sigma


def test_constant_speed_teaches_nothing_and_bad_samples_never_update(thesis):
    """Without a speed change no sample passes the gate: NaN and inf, not a guess. NaN
    readings and non-increasing times are skipped without harm."""
    _, g = thesis
    est = PitchCgHeight(g)
    for k in range(500):
        assert not est.step(0.01 * k, 22.0, (0.0, 0.0, 0.0, 0.0))
    h, sigma = est.estimate
    assert math.isnan(h) and math.isinf(sigma)
    # a time that does not increase is skipped, whatever the readings say
    assert not est.step(4.99, 30.0, (0.01, 0.01, -0.01, -0.01))
    assert est.updates == 0
    assert not est.step(5.0, math.nan, (0.0, 0.0, 0.0, 0.0))
    assert not est.step(5.01, 22.0, (0.0, math.nan, 0.0, 0.0))
    assert est.updates == 0
    prior = PitchCgHeight(g, prior=(0.7, 0.02))
    assert prior.estimate == (0.7, 0.02)


@pytest.mark.parametrize("fault", ["nan", "repeat", "gap"])
def test_dropouts_repeated_times_and_gaps_during_braking_do_not_bias_it(thesis, fault):
    """A NaN reading every 0.5 s, a repeated time stamp every 0.5 s, or a 0.5 s gap in the
    middle of each speed change: the reading stays within 1 % of the clean log's (a dropout
    used to restart the filters out of phase and read 10-67 % high)."""
    nominal, g = thesis
    _, log = _stop_and_go_log(nominal, nominal)
    clean = _pitch_estimate(nominal, log, g).estimate[0]
    faulty = log.copy()
    t = faulty["t"].to_numpy()
    every = (np.round(t * 100).astype(int) % 50) == 25
    if fault == "nan":
        faulty.loc[every, "meas_susp_fl"] = np.nan
    elif fault == "repeat":
        faulty.loc[every, "t"] = faulty["t"].shift(1)[every]
    else:
        gap = ((t > 2.0) & (t < 2.5)) | ((t > 6.5) & (t < 7.0))
        faulty = faulty[~gap]
    est = _pitch_estimate(nominal, faulty, g)
    assert est.updates > 150
    assert est.estimate[0] == pytest.approx(clean, rel=0.01)
    assert est.estimate[0] == pytest.approx(nominal.body.cg_height, rel=0.02)
    prior = PitchCgHeight(g, prior=(0.7, 0.02))
    assert prior.estimate == (0.7, 0.02)


@settings(max_examples=40, deadline=None)
@given(
    name=st.sampled_from(
        [
            "min_accel",
            "max_accel",
            "time_constant",
            "max_lateral",
            "max_jerk",
            "correlation_samples",
            "min_updates",
        ]
    ),
    value=st.one_of(st.just(math.nan), st.just(-1.0), st.just(0), st.just(True), st.text(max_size=3)),
)
def test_bad_pitch_settings_are_named(name, value):
    with pytest.raises(PitchEstimateError, match=name):
        PitchSettings(**{name: value})


def test_the_acceleration_gates_must_make_a_band():
    with pytest.raises(PitchEstimateError, match="max_accel must exceed min_accel"):
        PitchSettings(min_accel=3.0, max_accel=2.0)


def test_combine_with_pitch_separates_the_cg_height_from_the_stiffness():
    """Over 4000 draws of the mismatch spec's ranges, with the roll regression seeing h mu / kappa
    and the pitch regression h mu^(1 - beta), each to 2 %: the posterior covers the truth in
    at least 95 % of the draws, its CG-height RMS error is less than half that of the roll
    regression alone combined, and the roll-stiffness factor is recovered (RMS below 5 %,
    against the prior's 11.5 %)."""
    spec = MismatchSpec()
    h0, mass, beta = 0.70, 1500.0, 0.5
    rng = np.random.default_rng(5)
    n = 4000
    mu, truth, kappa = cg_draws(spec, h0, mass, n, rng)
    seen = truth * mu / kappa * (1 + 0.02 * rng.standard_normal(n))
    pitch = truth * mu ** (1 - beta) * (1 + 0.02 * rng.standard_normal(n))
    args = (h0, 0.05, 0.06, 0.115, 0.6, 0.03)
    both = [
        combine(s, 0.02 * s, *args, pitch=q, pitch_sigma=0.02 * q, pitch_exponent=beta)
        for s, q in zip(seen, pitch, strict=True)
    ]
    roll_only = [combine(s, 0.02 * s, *args) for s in seen]
    h = np.array([p.cg_height for p in both])
    sig = np.array([p.sigma for p in both])
    k = np.array([p.roll_stiffness_factor for p in both])
    rms = lambda e: float(np.sqrt(np.mean(np.square(e))))  # noqa: E731
    assert np.mean(np.abs(h - truth) <= 3 * sig) >= 0.95
    assert rms(h - truth) < 0.5 * rms(np.array([p.cg_height for p in roll_only]) - truth)
    assert rms(k - kappa) < 0.05
    # a pitch observation without information changes nothing
    same = combine(0.75, 0.02, *args, pitch=0.7, pitch_sigma=math.inf)
    assert same == combine(0.75, 0.02, *args)


def test_the_speed_change_lead_in_hands_pitch_to_the_monitor():
    """The battery's ``lead_in = "speed-change"``: the lead-in's prior carries the pitch
    estimate, and the run's monitor separates the CG height from the stiffness. On the
    thesis car's draw 4 (roll stiffness -16 %, 164 kg on the roof) the posterior CG is within
    3 % of the truth and, from pitch and roll alone (``mass = false``), the stiffness factor
    within 3 % of the draw's; with the mass the stop-and-go's torques give, the mass factor is
    within 3 % of the draw's (and the CG still within 3 %); the curves-only lead-in leaves the
    CG further off."""
    battery = Battery(lead_in="speed-change", lead_in_s=30.0, monitor={"cg_height_online": True})
    spec = RunSpec(0, "threshold", "thesis", "fishhook", 0.0, 20.0, 4, 1.0, True)
    prior = lead_in_prior(spec, battery)
    assert prior.pitch_cg_height is not None and prior.pitch_sigma < 0.03
    nominal = load_vehicle("thesis")
    d = mismatch_draw(nominal, battery.mismatch_spec, 4)
    truth = d.vehicle(nominal).body.cg_height
    assert prior.mass == pytest.approx(nominal.body.mass + d.payload, rel=0.01)
    with_mass = RolloverMonitor(nominal, MonitorSettings(cg_height_online=True), cg_height_prior=prior)
    post = with_mass.cg_tracker.posterior
    assert post.cg_height == pytest.approx(truth, rel=0.03)
    assert post.mass_factor == pytest.approx(1.0 + d.payload / nominal.body.mass, rel=0.03)
    settings_on = MonitorSettings(cg_height_online=True, cg_height_estimate=CgHeightSettings(mass=False))
    post = RolloverMonitor(nominal, settings_on, cg_height_prior=prior).cg_tracker.posterior
    assert post.cg_height == pytest.approx(truth, rel=0.03)
    assert post.roll_stiffness_factor == pytest.approx(d.roll_stiffness_factor, rel=0.03)
    curves = lead_in_prior(
        spec, Battery(lead_in="normal", lead_in_s=30.0, monitor={"cg_height_online": True})
    )
    assert curves.pitch_cg_height is None
    post_curves = RolloverMonitor(nominal, settings_on, cg_height_prior=curves).cg_tracker.posterior
    assert abs(post.cg_height - truth) < abs(post_curves.cg_height - truth)
    # without ``pitch`` the same prior's pitch part is ignored: the roll regression's alone
    no_pitch = MonitorSettings(
        cg_height_online=True, cg_height_estimate=CgHeightSettings(pitch=False, mass=False)
    )
    roll_only = CgHeightPrior(prior.cg_height, prior.sigma, prior.updates)
    assert (
        RolloverMonitor(nominal, no_pitch, cg_height_prior=prior).cg_tracker.posterior
        == RolloverMonitor(nominal, settings_on, cg_height_prior=roll_only).cg_tracker.posterior
    )


def test_the_monitor_learns_pitch_sample_by_sample(thesis):
    """A monitor observing a stop-and-go log (no cornering, so no roll regression) takes the
    pitch estimate once enough samples passed its gate, and hands it on in its prior."""
    nominal, _ = thesis
    _, log = _stop_and_go_log(nominal, nominal)
    mon = RolloverMonitor(nominal, MonitorSettings(cg_height_online=True))
    for t, z in zip(log["t"].to_numpy(), S.measurement_matrix(log), strict=True):
        mon.observe(float(t), z)
    tracker = mon.cg_tracker
    assert not tracker.roll_ready and tracker.ready
    assert tracker.posterior.cg_height == pytest.approx(nominal.body.cg_height, rel=0.02)
    prior = mon.cg_height_prior
    assert prior.pitch_cg_height == pytest.approx(nominal.body.cg_height, rel=0.01)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"pitch_cg_height": 0.7}, "go together"),
        ({"pitch_cg_height": math.nan, "pitch_sigma": 0.02}, "pitch_cg_height"),
        ({"pitch_cg_height": 7.0, "pitch_sigma": 0.02}, "pitch_cg_height"),
        ({"pitch_cg_height": 0.7, "pitch_sigma": 0.0}, "pitch_sigma"),
    ],
)
def test_a_bad_pitch_prior_is_named(kwargs, match):
    with pytest.raises(MonitorError, match=match):
        CgHeightPrior(0.7, 0.02, 100, **kwargs)


@pytest.mark.parametrize(("value", "match"), [("yes", "pitch"), (-0.1, "pitch_model_std")])
def test_bad_pitch_monitor_settings_are_named(value, match):
    key = "pitch" if match == "pitch" else "pitch_model_std"
    with pytest.raises(MonitorError, match=match):
        CgHeightSettings(**{key: value})


def test_a_log_without_the_channels_or_with_a_bad_mass_is_refused_by_name(thesis):
    nominal, _ = thesis
    _, log = _stop_and_go_log(nominal, nominal)
    with pytest.raises(PitchEstimateError, match="meas_susp_rl"):
        estimate_pitch_cg_height(log.drop(columns=["meas_susp_rl"]), nominal)
    with pytest.raises(PitchEstimateError, match="meas_vx"):
        estimate_pitch_cg_height(log.drop(columns=["meas_vx"]), nominal)
    for mass in (0.0, -5.0, math.nan, "heavy"):
        with pytest.raises(PitchEstimateError, match="mass"):
            estimate_pitch_cg_height(log, nominal, mass=mass)
    told = estimate_pitch_cg_height(log, nominal, mass=nominal.body.mass)
    assert told.cg_height == pytest.approx(nominal.body.cg_height, rel=0.01)
    assert told.at_file_mass == told.cg_height and told.informative_s > 2.0


def test_an_absurd_pitch_prior_cannot_push_the_stiffness_past_the_bars():
    """A prior whose pitch CG is far below the roll regression's (a sensor fault, a wrong file)
    would move the roll-stiffness factor far below what the anti-roll bars can give: the
    posterior clamps it, and the monitor builds its predictors."""
    nominal = load_vehicle("tall_suv")
    prior = CgHeightPrior(0.80, 0.01, 500, pitch_cg_height=0.45, pitch_sigma=0.005)
    mon = RolloverMonitor(nominal, MonitorSettings(cg_height_online=True), cg_height_prior=prior)
    post = mon.cg_tracker.posterior
    low, high = mon.cg_tracker.stiffness_bounds
    assert low <= post.roll_stiffness_factor <= high and low > 0.6
    assert all(math.isfinite(v) for v in (post.cg_height, post.sigma, post.mass_factor))
    status = mon.update(0.0, {"vx": 22.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0})
    assert status.level in ("none", "caution", "warning") and math.isfinite(mon.cg_height)
    # the ensemble's own stiffness members on top: still a valid car for every member
    with_members = MonitorSettings(cg_height_online=True, roll_stiffness_std=0.1)
    RolloverMonitor(nominal, with_members, cg_height_prior=prior).update(
        0.0, {"vx": 22.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0}
    )


@pytest.mark.parametrize("pitch", [0.05, 4.9])
def test_an_absurd_pitch_prior_cannot_make_an_absurd_mass(pitch):
    """A pitch prior far off in either direction moves the mass factor at most 3 mass sigmas
    (a 536 kg or 4468 kg thesis car before the clamp), and the CG clamped to its bounds is
    given at least the distance the clamp moved it as its sigma."""
    nominal = load_vehicle("thesis")
    settings_on = MonitorSettings(cg_height_online=True)
    prior = CgHeightPrior(0.70, 0.01, 500, pitch_cg_height=pitch, pitch_sigma=0.001)
    tracker = RolloverMonitor(nominal, settings_on, cg_height_prior=prior).cg_tracker
    post = tracker.posterior
    low, high = tracker.mass_bounds
    assert low <= post.mass_factor <= high
    assert high == pytest.approx(1 + 3 * settings_on.mass_std)
    # the clamped CG (the unclamped posterior is 0.12 m or 2.9 m) claims no more than
    # the file's own tolerance
    assert post.sigma >= settings_on.cg_height_std
