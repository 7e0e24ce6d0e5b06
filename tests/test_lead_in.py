"""The lead-in drive and the CG-height hand-over to the monitor (issue 12).

A production monitor keeps its CG-height estimate across the drive; the battery's lead-in
(``lead_in = "normal"``) drives the run's truth through ordinary curves and lane changes
first and hands the estimate to the run's monitor.
"""

from __future__ import annotations

import math

import pytest

from rollover import load_vehicle, simulate
from rollover.estimation import signals as S
from rollover.evaluation import Battery, BatteryError, RunSpec, lead_in_prior, lead_in_seed, run_one
from rollover.evaluation.lead_in import _LEAD_IN_CACHE
from rollover.evaluation.normal_driving import LEAD_IN_SPEED, lead_in
from rollover.monitor import CgHeightPrior, CgHeightSettings, MonitorError, MonitorSettings, RolloverMonitor
from rollover.physics.road import Road
from rollover.physics.sensors import with_measurements
from rollover.sim.fast_predictor import FastPredictor

RAISE = 0.10  # m: the truth's CG above the file's
# the regression's estimate as the predictors' CG height (no combination with the mass and
# stiffness priors): the hand-over itself
# (the CG members narrow to its sigma: no floor of the file's tolerance under them)
RAW = MonitorSettings(
    # the predictors at the estimate itself: no alerts' margin (tested in tests/test_monitor.py)
    cg_height_online=True,
    cg_height_estimate=CgHeightSettings(combine=False, member_std_floor=0.0, margin_sigmas=0.0),
)


@pytest.fixture(scope="module")
def raised():
    """The thesis car, a truth with its CG 10 cm higher, and the 30 s lead-in's sensor log."""
    nominal = load_vehicle("thesis")
    truth = nominal.with_changes(body={"cg_height": nominal.body.cg_height + RAISE})
    res = simulate(
        truth, lead_in(nominal, 30.0), LEAD_IN_SPEED, Road.flat(), duration=30.0, record_interval=0.01
    )
    return nominal, truth, res, with_measurements(res.table, seed=3)


def _observe(monitor: RolloverMonitor, log) -> None:
    z_all = S.measurement_matrix(log)
    for t, z in zip(log["t"].to_numpy(), z_all, strict=True):
        monitor.observe(float(t), z)


def test_the_lead_in_is_ordinary_driving(raised):
    """The lead-in stays at 0.25-0.45 g of lateral acceleration at most and never lifts a wheel
    pair, so every run starts from a car that was driven, not pushed."""
    _, _, res, _ = raised
    peak = res.table["ay"].abs().max() / 9.81
    assert 0.3 < peak < 0.45
    assert res.events["two_wheel_lift"] is None
    assert res.table["ltr"].abs().max() < 0.8


def test_a_monitor_handed_the_lead_ins_estimate_predicts_with_it(raised):
    """After the lead-in on the raised-CG truth the estimate is within 3 % of the truth's CG
    (the file's is 12 % off), with a sigma below the fixed prior's 5 cm; a monitor handed it
    predicts with that CG from its first sample: its nominal prediction is the prediction of
    the vehicle at that CG height (``combine = false``: the regression's value as the CG height,
    which this truth, the file's mass and stiffness, bears out; tests/test_cg_combine.py has the
    default's). With online CG off the prior is ignored: the file's CG."""
    nominal, truth, res, log = raised
    settings = RAW
    before = RolloverMonitor(nominal, settings)
    _observe(before, log)
    prior = before.cg_height_prior
    h_true = truth.body.cg_height
    assert abs(prior.cg_height - h_true) / h_true < 0.03
    assert prior.sigma < settings.cg_height_std
    assert prior.updates >= settings.cg_height_estimate.min_updates

    handed = RolloverMonitor(nominal, settings, cg_height_prior=prior)
    assert handed.cg_height == pytest.approx(prior.cg_height)
    # the CG members spread over the handed sigma, not the fixed prior's
    assert handed.ensemble.high.vehicle.body.cg_height == pytest.approx(
        prior.cg_height + handed.ensemble.spread * prior.sigma
    )
    # a state from the lead-in's steady 0.4 g curve: the monitor's prediction is the one of
    # the vehicle at the handed CG height, and not the file's
    k = int(17.0 / 0.01)
    from rollover.models import full_car as FC

    x = res.table[list(FC.STATE_NAMES)].to_numpy()[k]
    hw = float(res.table["handwheel"].to_numpy()[k])
    s = settings
    kw = dict(horizon=s.horizon, dt=s.dt, method=s.method, model=s.model, rollover_roll=nominal.critical_roll)
    at_prior = FastPredictor(nominal.with_changes(body={"cg_height": prior.cg_height}), **kw)
    at_file = FastPredictor(nominal, **kw)
    got = handed.predictor.predict(x, hw, 0.0)[2]
    want = at_prior.predict(x, hw, 0.0)[2]
    assert got == pytest.approx(want, rel=1e-9)
    # and not the file's: the higher CG transfers more load (1.6 % of LTR here, a thousand
    # times the predictor's rounding)
    assert got > at_file.predict(x, hw, 0.0)[2] + 0.003

    off = RolloverMonitor(nominal, MonitorSettings(cg_height_online=False), cg_height_prior=prior)
    assert off.cg_height == nominal.body.cg_height
    assert off.cg_height_prior is None
    status = off.update(0.0, {"vx": 20.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0})
    assert status.cg_height == nominal.body.cg_height


def test_a_prior_short_of_the_gate_waits_for_it(raised):
    """A prior from a drive with fewer updates than ``min_updates`` is not used at once: the
    predictors keep the file's CG until the updates behind the estimate pass the gate."""
    nominal, _, _, _ = raised
    settings = RAW
    prior = CgHeightPrior(nominal.body.cg_height + 0.1, 0.03, updates=0)
    mon = RolloverMonitor(nominal, settings, cg_height_prior=prior)
    assert mon.cg_height == nominal.body.cg_height
    trusted = RolloverMonitor(nominal, settings, cg_height_prior=(nominal.body.cg_height + 0.1, 0.03))
    assert trusted.cg_height == pytest.approx(nominal.body.cg_height + 0.1)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ((math.nan, 0.02), "cg_height must be a finite number"),
        ((7.0, 0.02), r"cg_height must be in \(0, 5\)"),
        ((0.7, 0.0), r"sigma must be in \(0, 1\]"),
        ((0.7,), "cg_height_prior must be"),
        ("0.7", "cg_height_prior must be"),
    ],
)
def test_a_bad_prior_is_named(value, match):
    with pytest.raises(MonitorError, match=match):
        RolloverMonitor(load_vehicle("thesis"), MonitorSettings(cg_height_online=True), cg_height_prior=value)


def _spec(**kw) -> RunSpec:
    base = dict(
        index=0,
        kind="threshold",
        vehicle="thesis",
        maneuver="fishhook",
        bank=0.0,
        speed=18.0,
        seed=2,
        speed_factor=0.9,
        mismatched=True,
    )
    return RunSpec(**{**base, **kw})


def test_the_lead_in_is_deterministic_and_leaves_the_run_alone():
    """The lead-in's estimate repeats from the run's seed (recomputed, not cached), its sensor
    seed is its own, and the run itself (truth, log, monitor with online CG off) is the same
    with the lead-in as without it."""
    battery = Battery(duration=4.0, lead_in="normal", lead_in_s=10.0, monitor={"cg_height_online": True})
    spec = _spec()
    _LEAD_IN_CACHE.clear()
    first = lead_in_prior(spec, battery)
    _LEAD_IN_CACHE.clear()
    again = lead_in_prior(spec, battery)
    assert again.cg_height == pytest.approx(first.cg_height, abs=1e-9)
    assert again.sigma == pytest.approx(first.sigma, abs=1e-9)
    assert again.updates == first.updates
    assert lead_in_seed(2) == lead_in_seed(2) != lead_in_seed(3)
    assert lead_in_seed(2) != 2
    # another seed draws another truth: another estimate
    assert lead_in_prior(_spec(seed=3), battery).cg_height != pytest.approx(first.cg_height, abs=1e-6)

    off = {"cg_height_online": False}
    row_lead, _ = run_one(spec, Battery(duration=4.0, lead_in="normal", lead_in_s=10.0, monitor=off))
    row_none, _ = run_one(spec, Battery(duration=4.0, monitor=off))
    for key, value in row_none.items():
        other = row_lead[key]
        if isinstance(value, float) and math.isnan(value):
            assert isinstance(other, float) and math.isnan(other), key
        else:
            assert other == pytest.approx(value, abs=1e-9) if isinstance(value, float) else other == value, (
                key
            )
    assert math.isnan(row_lead["lead_in_cg_height_m"])  # online CG off: no lead-in estimate
    assert math.isnan(row_lead["lead_in_mass_kg"])
    assert row_lead["truth_mass_kg"] == pytest.approx(
        load_vehicle(spec.vehicle).body.mass + row_lead["mismatch_payload_kg"]
    )
    assert "lead_in_cg_height_m" not in row_none


def _write(tmp_path, text: str):
    path = tmp_path / "b.toml"
    path.write_text(text)
    return path


def test_the_lead_in_option_is_read_and_checked(tmp_path):
    b = Battery.from_toml(_write(tmp_path, 'lead_in = "normal"\nlead_in_s = 45\n'))
    assert (b.lead_in, b.lead_in_s) == ("normal", 45.0)
    b = Battery.from_toml(_write(tmp_path, 'lead_in = "normal"\n'))
    assert b.lead_in_s == Battery().lead_in_s  # a lead-in without its length takes the default
    b = Battery.from_toml(_write(tmp_path, 'lead_in = "speed-change"\nlead_in_s = 20\n'))
    assert (b.lead_in, b.lead_in_s) == ("speed-change", 20.0)
    bad = [
        ('lead_in = "highway"\n', "lead_in must be one of 'none', 'normal', 'speed-change'"),
        ("lead_in = true\n", "lead_in must be one of 'none', 'normal', 'speed-change', got True"),
        ('lead_in = "normal"\nlead_in_s = -3\n', r"lead_in_s must be a number of seconds in \[5, 600\]"),
        ('lead_in = "normal"\nlead_in_s = 3600\n', r"lead_in_s must be a number of seconds in \[5, 600\]"),
        ('lead_in = "normal"\nlead_in_s = "30"\n', "lead_in_s must be a finite number"),
        ("lead_in_s = 30\n", 'lead_in_s needs lead_in = "normal"'),
    ]
    for text, match in bad:
        with pytest.raises(BatteryError, match=match):
            Battery.from_toml(_write(tmp_path, text))
