"""The monitor's settings: every heuristic a validated field, TOML round trip, noise by name,
the observer protocol and its registry."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest
import tomli_w

from rollover.estimation import signals as S
from rollover.jobs.log_run import read_sample
from rollover.models import full_car as FC
from rollover.monitor import (
    FULL_CAR_MEASUREMENTS,
    FULL_CAR_STATES,
    OBSERVER_KINDS,
    BankSettings,
    CgHeightSettings,
    MonitorError,
    MonitorSettings,
    NoiseSettings,
    Observer,
    ObserverKind,
    RolloverMonitor,
    default_noise,
    make_observer,
    register_observer,
    replay,
)
from rollover.monitor.observer import FullCarObserver, SeparatedObserver
from rollover.physics.params import pack

GOOD = {"vx": 20.0, "ay": 0.0, "yaw_rate": 0.0, "roll_rate": 0.0, "handwheel": 0.0}


# -- every new field refuses a bad value, naming the field ----------------------------------
BAD = [
    ("bank_estimate", "max_roll_rate", -0.1),
    ("bank_estimate", "limit", 2.0),
    ("bank_estimate", "max_step", 0.0),
    ("bank_estimate", "steady_time_constant", math.inf),
    ("bank_estimate", "steady_lateral_acceleration", -1.0),
    ("bank_estimate", "steady_yaw_acceleration", "fast"),
    ("bank_estimate", "steady_roll_rate", math.nan),
    ("handwheel", "rate_time_constant", 0.0),
    ("handwheel", "hold_after", -1.0),
    ("driver_model", "fast_rate", 0.0),
    ("driver_model", "large_steer", -1.0),
    ("driver_model", "memory", math.inf),
    ("driver_model", "reverse_weight", 1.5),
    ("driver_model", "centre_weight", -0.1),
    ("driver_model", "reversal_dwell", -0.1),
    ("driver_model", "min_rate", 0.0),
    ("driver_model", "min_weight", 2.0),
    ("driver_model", "same_angle", math.nan),
    ("reachable", "horizon", 0.0),
    ("reachable", "rate", -1.0),
    ("reachable", "angle", "largest"),
    ("reachable", "angle_limit", 0.0),
    ("reachable", "switch_times", [0.2, -0.1]),
    ("reachable", "per_update", 0),
    ("reachable", "gate_ltr", 1.5),
    ("cg_height_estimate", "min_updates", 0),
    ("cg_height_estimate", "min_height", -0.2),
    ("cg_height_estimate", "max_height", 0.1),  # below min_height
    ("cg_height_estimate", "rebuild_step", 0.0),
    ("cg_height_estimate", "mount_margin", -0.01),
    ("cg_height_estimate", "combine", "yes"),
    ("cg_height_estimate", "roll_stiffness_std", -0.1),
    ("cg_height_estimate", "roll_stiffness_std", math.nan),
    ("cg_height_estimate", "payload_height", 3.0),
    ("cg_height_estimate", "model_std", math.inf),
    ("health", "ranges", {"vx": [80.0, -5.0]}),
    ("health", "ranges", {"speed": [0.0, 1.0]}),
    ("health", "ranges", {"ay": [0.0, math.inf]}),
    ("health", "never_stuck", ["steering"]),
    ("noise", "initial", {"rol": 0.01}),
    ("noise", "process", {"roll": -1.0}),
    ("noise", "measurement", {"ay": 0.0}),
    ("noise", "measurement", {"roll": 0.1}),  # a state, not a measurement
]


def _naming(record: str, name: str) -> str:
    """The start of the message that names the field at fault."""
    if record == "noise":  # the observer's names and sigmas: check_noise's words
        return rf"^noise\.{name}[:.]"
    if (record, name) == ("health", "ranges"):  # a channel is a key of the sub-table
        return r"^\[monitor\.health\.ranges\](: unknown key\(s\)| \w+ must be \[low, high\])"
    return rf"^\[monitor\.{record}\] {name} must "


@pytest.mark.parametrize("record,name,value", BAD, ids=[f"{r}.{n}={v!r}" for r, n, v in BAD])
def test_a_bad_value_is_refused_naming_the_field(record, name, value):
    with pytest.raises(MonitorError, match=_naming(record, name)):
        MonitorSettings.from_dict({record: {name: value}})


@pytest.mark.parametrize(
    "record",
    ["bank_estimate", "handwheel", "driver_model", "reachable", "cg_height_estimate", "health", "noise"],
)
def test_an_unknown_nested_key_is_refused_with_the_known_ones(record):
    with pytest.raises(MonitorError, match=rf"^\[monitor\.{record}\]: unknown key\(s\) bogus; known: "):
        MonitorSettings.from_dict({record: {"bogus": 1.0}})


def test_unknown_noise_names_list_the_known_ones():
    with pytest.raises(MonitorError, match="known: x, vx_road, y") as err:
        MonitorSettings(noise=NoiseSettings(process={"rol_rate": 0.1}))
    assert "roll_rate_bias" in str(err.value)
    with pytest.raises(MonitorError, match="known: vx, ay, yaw_rate, roll_rate, susp_fl"):
        MonitorSettings(noise={"measurement": {"tilt": 0.1}})
    # the separated observer has its own names
    with pytest.raises(MonitorError, match="known: .*wheel_speed_front"):
        MonitorSettings(observer="separated", noise={"initial": {"wheel_speed_fl": 1.0}})
    with pytest.raises(MonitorError, match="known: vx, ay, yaw_rate, roll_rate, susp_left"):
        MonitorSettings(observer="separated", noise={"measurement": {"susp_fl": 1e-3}})


def test_the_separated_observer_takes_its_q_and_r_by_name():
    from rollover import load_vehicle
    from rollover.physics.params import pack

    v = load_vehicle("thesis")
    plain = make_observer("separated", v, pack(v))
    tuned = make_observer(
        "separated", v, pack(v), noise={"process": {"roll_rate": 0.7}, "measurement": {"ay": 0.2}}
    )
    i = tuned.state_names.index("roll_rate")
    assert tuned.inner.q_rate[i] == pytest.approx(0.49) and plain.inner.q_rate[i] != pytest.approx(0.49)
    j = tuned.measurement_names.index("ay")
    assert tuned.inner.r[j, j] == pytest.approx(0.04)
    others = [k for k in range(len(plain.inner.q_rate)) if k != i]
    np.testing.assert_array_equal(tuned.inner.q_rate[others], plain.inner.q_rate[others])


def test_toml_round_trip():
    s = MonitorSettings(
        horizon=1.5,
        bank=0.02,
        bank_estimate=BankSettings(steady_roll_rate=0.02),
        handwheel={"hold_after": 0.2},
        cg_height_estimate=CgHeightSettings(max_height=2.0),
        health={"ranges": {"vx": [-1.0, 60.0]}, "never_stuck": ["handwheel", "tilt"]},
        noise={"initial": {"roll": 0.05}, "process": {"roll_rate": 0.2}, "measurement": {"ay": 0.1}},
    )
    text = tomli_w.dumps({"monitor": s.to_dict()})
    back = MonitorSettings.from_dict(tomllib.loads(text)["monitor"])
    assert back == s
    assert hash(back) == hash(s)
    assert back.health.ranges["vx"] == (-1.0, 60.0) and back.health.ranges["ay"] == (-40.0, 40.0)
    assert MonitorSettings.from_dict(tomllib.loads(tomli_w.dumps(MonitorSettings().to_dict()))) == (
        MonitorSettings()
    )


# -- the fields do what they say ---------------------------------------------------------------
def test_a_narrower_range_flags_the_channel(suv):
    narrow = RolloverMonitor(suv, MonitorSettings(health={"ranges": {"vx": [-5.0, 10.0]}}))
    default = RolloverMonitor(suv)
    assert set(narrow.update(0.0, GOOD).unhealthy) - set(default.update(0.0, GOOD).unhealthy) == {"vx"}


def test_never_stuck_channels_are_not_flagged(suv):
    held = {**GOOD, "tilt": 0.01}
    flagged = RolloverMonitor(suv, MonitorSettings(stuck_samples=3))
    spared = RolloverMonitor(suv, MonitorSettings(stuck_samples=3, health={"never_stuck": ["tilt", "ay"]}))
    for k in range(4):
        a, b = flagged.update(0.01 * k, held), spared.update(0.01 * k, held)
    assert "tilt" in a.unhealthy and "ay" in a.unhealthy
    assert "tilt" not in b.unhealthy and "ay" not in b.unhealthy


def test_the_handwheel_rate_drops_after_hold_after(suv):
    short = RolloverMonitor(suv, MonitorSettings(handwheel={"hold_after": 0.02}))
    default = RolloverMonitor(suv)
    for mon in (short, default):
        mon.update(0.0, GOOD)
        mon.update(0.01, {**GOOD, "handwheel": 0.1})
        mon.update(0.04, {**GOOD, "handwheel": None})  # no reading for 30 ms
    assert default.handwheel_rate > 1.0 and short.handwheel_rate == 0.0


def test_a_strict_steady_state_holds_the_bank(suv):
    """With an impossible steady-state roll-rate limit the bank estimate keeps its seed (the
    second sample's, when the fresh observer's roll rate is still exactly 0)."""
    log = read_sample()
    strict = replay(log, suv, MonitorSettings(bank_estimate={"steady_roll_rate": 1e-9}))
    assert strict["bank"].iloc[1:].nunique() == 1
    assert replay(log, suv)["bank"].iloc[1:].nunique() > 10


def test_online_cg_height_stays_a_valid_vehicle(suv):
    """Regression: the online CG estimate was clamped at 0.2 m, below every preset's
    suspension mounts, and a wild estimate (a noisy, gapped log) raised VehicleError
    ('body.mount_below_cg must be less than body.cg_height') mid-run."""
    log = read_sample()
    log.loc[50:60, "meas_ay"] = np.nan
    log.loc[80:160, "meas_roll_rate"] = log.loc[80, "meas_roll_rate"]
    log.loc[100:103, "meas_susp_fl"] = 5.0
    log = log.drop(index=range(30, 90)).reset_index(drop=True)
    out = replay(log, suv, MonitorSettings(cg_height_online=True))
    floor = suv.body.mount_below_cg + 0.01
    assert (out["cg_height"] >= floor - 1e-12).all()
    # the gated estimator (issue 12) no longer runs wild on this log; the clamp still holds
    # an estimate forced below the mounts
    from rollover.estimation.cg_height import THETA, UPDATES
    from rollover.monitor.cg_height import CgHeightTracker
    from rollover.monitor.settings import CgHeightSettings

    class _Still:
        roll = roll_rate = lateral_acceleration = 0.0

    # the regression's value taken as the CG height (combine off): clamped to the floor; combined
    # with the priors (the default) it moves only part of the way, and stays above the floor
    for combine in (False, True):
        tracker = CgHeightTracker(suv, CgHeightSettings(combine=combine))
        tracker.estimator.state[THETA], tracker.estimator.state[UPDATES] = 0.05, 1000.0
        post = tracker.step(0.0, _Still(), suv.body.cg_height)
        assert post.sigma > 0
        if combine:
            assert floor < post.cg_height < suv.body.cg_height
        else:
            assert post.cg_height == pytest.approx(floor)


# -- noise by name -------------------------------------------------------------------------------
def test_noise_lands_in_the_named_slot(suv):
    p = pack(suv)
    base = FullCarObserver(suv, p).inner
    obs = FullCarObserver(
        suv, p, process={"yaw_rate": 0.7}, measurement={"roll_rate": 0.02}, initial={"roll": 0.1}
    ).inner
    assert obs.cov[FC.ROLL, FC.ROLL] == pytest.approx(0.01)
    assert obs.q_rate[FC.YAW_RATE] == pytest.approx(0.49)
    assert obs.r[FULL_CAR_MEASUREMENTS.index("roll_rate"), FULL_CAR_MEASUREMENTS.index("roll_rate")] == (
        pytest.approx(4e-4)
    )
    # nothing else moved: a name left out keeps the default
    changed_cov = np.flatnonzero(np.diag(obs.cov) != np.diag(base.cov))
    assert changed_cov.tolist() == [FC.ROLL]
    assert np.flatnonzero(obs.q_rate != base.q_rate).tolist() == [FC.YAW_RATE]
    assert np.flatnonzero(np.diag(obs.r) != np.diag(base.r)).tolist() == [3]
    assert FULL_CAR_STATES[FC.ROLL] == "roll" and FULL_CAR_STATES[-2:] == ("roll_rate_bias", "yaw_rate_bias")
    assert FULL_CAR_MEASUREMENTS[3] == "roll_rate" and S.MEAS_NAMES[S.ROLL_RATE] == "meas_roll_rate"


def test_default_noise_gives_back_the_same_observer(suv):
    """Feeding the listed defaults back sets every slot to what it was (to rounding)."""
    p = pack(suv)
    defaults = default_noise("full", suv)
    assert set(defaults) == {"process", "measurement", "initial"}
    assert list(defaults["initial"]) == list(FULL_CAR_STATES)
    assert defaults["initial"]["roll"] == pytest.approx(math.radians(2))
    base = FullCarObserver(suv, p).inner
    again = FullCarObserver(suv, p, **defaults).inner
    np.testing.assert_allclose(np.diag(again.cov), np.diag(base.cov), rtol=1e-12)
    np.testing.assert_allclose(again.q_rate, base.q_rate, rtol=1e-12)
    np.testing.assert_allclose(np.diag(again.r), np.diag(base.r), rtol=1e-12)
    assert list(default_noise("separated", suv)) == ["process", "measurement", "initial"]


def test_measurement_noise_changes_the_estimate(suv):
    log = read_sample().iloc[:120]
    trusting = replay(log, suv, MonitorSettings(noise={"measurement": {"susp_fl": 1.0, "susp_fr": 1.0}}))
    default = replay(log, suv)
    assert not np.array_equal(trusting["roll"].to_numpy(), default["roll"].to_numpy())


# -- the observer protocol and registry --------------------------------------------------------
def test_the_adapters_satisfy_the_protocol(suv):
    p = pack(suv)
    for obs in (FullCarObserver(suv, p), SeparatedObserver(suv, p), make_observer("full", suv, p)):
        assert isinstance(obs, Observer)
        obs.step(0.0, np.array([20.0, 0, 0, 0, 0, 0, 0, 0, 0, 0]), 0.0)
        obs.step(0.01, np.array([20.0, 0, 0, 0, 0, 0, 0, 0, 0, 0]), 0.0)
        assert obs.full_state().shape == (FC.N_STATES,)
        assert obs.roll_covariance().shape == (3, 3) and obs.finite


class _HeldObserver:
    """A toy observer: the car drives straight at the first speed reading, exactly known."""

    name = "held"
    state_names = FC.STATE_NAMES
    measurement_names = ("vx",)

    def __init__(self, vehicle, p, process=None, measurement=None, initial=None):
        self.vehicle, self.x, self.t_last, self.lateral_acceleration = vehicle, None, None, 0.0
        self.p = p

    roll = 0.0
    roll_rate = 0.0
    finite = True

    def step(self, t, z, bank):
        if self.x is None:
            self.x = FC.initial_state(self.vehicle, float(z[S.VX]), pack(self.vehicle))
        self.t_last = t

    def full_state(self, z=None):
        return self.x.copy()

    def roll_covariance(self):
        return np.zeros((3, 3))


def test_an_observer_registered_in_a_test_runs_the_monitor(suv):
    """Adding an observer is a class with the protocol's members and one registry entry."""
    register_observer(ObserverKind("held", _HeldObserver, FC.STATE_NAMES, ("vx",), settable=()))
    try:
        mon = RolloverMonitor(suv, MonitorSettings(observer="held"))
        assert isinstance(mon.observer, Observer)
        for k in range(5):
            status = mon.update(0.01 * k, GOOD)
        assert status.level == "none" and status.roll == 0.0 and math.isfinite(status.ltr)
        with pytest.raises(MonitorError, match="noise.initial: the held observer fixes"):
            MonitorSettings(observer="held", noise={"initial": {"roll": 0.1}})
    finally:
        del OBSERVER_KINDS["held"]
    with pytest.raises(MonitorError, match="observer must be one of full, separated"):
        MonitorSettings(observer="held")


def test_rollover_run_reads_nested_settings_from_toml(tmp_path):
    """``rollover run --settings`` takes the nested tables; a bad nested value names its field."""
    from click.testing import CliRunner

    from rollover.cli import main

    good = tmp_path / "monitor.toml"
    good.write_text(
        "[monitor]\nhorizon = 1.5\n[monitor.bank_estimate]\nsteady_roll_rate = 0.02\n"
        "[monitor.noise.measurement]\nay = 0.06\n"
    )
    result = CliRunner().invoke(
        main, ["run", "--settings", str(good), "--out", str(tmp_path / "o"), "--no-plot", "--json"]
    )
    assert result.exit_code == 0, result.output
    bad = tmp_path / "bad.toml"
    bad.write_text("[monitor.handwheel]\nhold_after = -1.0\n")
    result = CliRunner().invoke(
        main, ["run", "--settings", str(bad), "--out", str(tmp_path / "b"), "--no-plot"]
    )
    message = f"{bad}: [monitor.handwheel] hold_after must be a number in (0, 10], got -1.0"
    assert result.exit_code != 0 and message in result.output
