"""Issue 26: the alert level as an enum comparable to the constants and the names, the lift
side every alert names, the latch that holds an alert through a lull before the lift it
predicted, and the run's answer of how close it came (issue 25's lift side, monitor half)."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover import load_vehicle
from rollover.cli import main
from rollover.jobs.log_run import LIFT_LTR, SAMPLE_VEHICLE, SUSP_COLUMNS, read_sample, suspension_lift
from rollover.monitor import (
    CAUTION,
    LEVELS,
    NONE,
    WARNING,
    AlertLevel,
    MonitorError,
    MonitorSettings,
    MonitorStatus,
    RolloverMonitor,
    replay,
    side_of,
)

STEP = 0.01  # the sample log's sample period [s]


def _mirror(log: pd.DataFrame) -> pd.DataFrame:
    """The log of the same maneuver steered the other way: every lateral signal flips sign and
    the left and right suspension deflections swap."""
    out = log.copy()
    for col in ("meas_ay", "meas_yaw_rate", "meas_roll_rate", "meas_tilt", "meas_handwheel", "roll", "ltr"):
        out[col] = -log[col]
    swap = {"meas_susp_fl": "meas_susp_fr", "meas_susp_fr": "meas_susp_fl"}
    swap |= {"meas_susp_rl": "meas_susp_rr", "meas_susp_rr": "meas_susp_rl"}
    for a, b in swap.items():
        out[a] = log[b]
    return out


def _truth_lift(log: pd.DataFrame) -> tuple[float, str]:
    """The truth's two-wheel lift (|LTR| = 1) and the side its sign lifts."""
    ltr = log["ltr"].to_numpy()
    k = int(np.argmax(np.abs(ltr) >= LIFT_LTR))
    return float(log["t"].iloc[k]), side_of(float(ltr[k]))


@pytest.fixture(scope="module")
def sample():
    log = read_sample()
    return log, replay(log, load_vehicle(SAMPLE_VEHICLE))


# -- the level --------------------------------------------------------------------------------
def test_the_level_compares_with_the_constants_the_numbers_and_the_names():
    """An IntEnum: equal to its number and to its name, ordered, the name as its text, hashed
    as its name (the tables that look a level up key it by name, as evaluate's LEVEL_RANK)."""
    from rollover.evaluation import LEVEL_RANK

    assert WARNING is AlertLevel.WARNING and (NONE, CAUTION, WARNING) == (0, 1, 2)
    w = AlertLevel.WARNING
    assert w == WARNING and w == 2 and w == "warning" and "warning" == w
    assert w != "caution" and w != 1 and not (w == "WARNING") and w != "bogus"
    assert w >= CAUTION and w > CAUTION and CAUTION >= CAUTION and NONE < CAUTION <= WARNING
    assert w >= "caution" and AlertLevel.NONE < "caution"
    with pytest.raises(TypeError):
        _ = w < "bogus"
    assert str(w) == "warning" and f"{w}" == "warning" and f"{w:>8}" == " warning" and f"{w:d}" == "2"
    assert LEVELS[w] == "warning" and int(w) == 2 and np.array([w, NONE]).tolist() == [2, 0]
    assert AlertLevel("caution") is CAUTION and AlertLevel(2) is WARNING
    with pytest.raises(ValueError):
        AlertLevel("bogus")
    # hashing: by the name, consistent among the levels themselves
    assert hash(w) == hash("warning") and LEVEL_RANK[w] == 2 and {"warning": "x"}[w] == "x"
    assert len({NONE, CAUTION, WARNING, AlertLevel(2)}) == 3 and {WARNING: 1}[AlertLevel("warning")] == 1
    assert w in ("none", "caution", "warning") and w in {"warning"}
    # pandas takes a column of levels as their numbers (an int subclass): a table writes the names
    assert pd.Series([w, NONE]).tolist() == [2, 0] and [str(v) for v in (w, NONE)] == ["warning", "none"]


def test_a_status_takes_a_level_by_name_and_defaults_its_raw_level():
    fields = dict(
        t=0.0, roll=0.0, roll_rate=0.0, lateral_acceleration=0.0, ltr=0.0, ttr=math.inf,
        time_to_lift=math.inf, peak_ltr=0.0, probability=0.0, probability_lift=0.0,
        reachable_time_to_lift=math.inf, bank=0.0, cg_height=0.7, healthy=(True,) * 10,
        dropout=False,
    )  # fmt: skip
    s = MonitorStatus(level="caution", **fields)
    assert s.level is CAUTION and s.raw_level is CAUTION and s.lift_side == "none"
    s = MonitorStatus(level=WARNING, raw_level="none", lift_side="left", **fields)
    assert s.level == "warning" and s.raw_level is NONE
    with pytest.raises(MonitorError, match="lift_side"):
        MonitorStatus(level=NONE, lift_side="up", **fields)


# -- the lift side ----------------------------------------------------------------------------
def test_side_signs_follow_the_project_conventions():
    """Positive LTR loads the right wheels: the left ones lift; a positive roll (right side
    down) lifts the left side too."""
    assert side_of(0.9) == "left" and side_of(-1.0) == "right"
    assert side_of(0.0) == "none" and side_of(math.nan) == "none"


def test_every_alert_names_the_truths_lift_side_and_a_mirrored_run_the_other(sample):
    """The sample (a fishhook whose first steer is left, the lift on the right after the
    reversal) and its mirror image: the same alerts at the same samples, opposite sides, each
    the truth's; no side without an alert. The side is the reversal's from the first caution on:
    the ensemble's lifting members weigh the reversal, not the first steer's lean."""
    log, out = sample
    _, truth_side = _truth_lift(log)
    assert truth_side == "right"
    alert = out["level"] != "none"
    assert alert.any() and (out.loc[alert, "lift_side"] == truth_side).all()
    assert (out.loc[~alert, "lift_side"] == "none").all()
    mirrored = _mirror(log)
    _, mirror_side = _truth_lift(mirrored)
    assert mirror_side == "left"
    out_m = replay(mirrored, load_vehicle(SAMPLE_VEHICLE))
    # the same levels (exactly here; to rounding on another CPU's fast-math kernels)
    assert (out_m["level"] == out["level"]).mean() >= 0.99
    alert_m = out_m["level"] != "none"
    assert (out_m.loc[alert_m, "lift_side"] == "left").all()
    assert (out_m.loc[~alert_m, "lift_side"] == "none").all()


# -- the latch --------------------------------------------------------------------------------
def test_the_warning_holds_from_the_first_warning_to_the_lift(sample):
    """On the sample the raw warning lapses in the lull of the steering reversal (to none from
    1.65 s to 1.86 s, before the lift at 2.17 s); the latched warning holds throughout. The latch
    only raises: the level is never below the raw level, and the first alerts stay."""
    log, out = sample
    lift, _ = _truth_lift(log)
    t = out["t"].to_numpy()
    rank = {name: k for k, name in enumerate(LEVELS)}
    level, raw = out["level"].map(rank).to_numpy(), out["raw_level"].map(rank).to_numpy()
    first_warning = t[np.argmax(raw >= 2)]
    between = (t >= first_warning) & (t <= lift)
    assert (raw[between] == 0).any()  # the lull the latch is for
    assert (level[between] == 2).all()
    assert (level >= raw).all()
    for tier in (1, 2):
        assert np.argmax(level >= tier) == np.argmax(raw >= tier)


def _latch_monitor(**settings) -> RolloverMonitor:
    return RolloverMonitor(load_vehicle(SAMPLE_VEHICLE), MonitorSettings(**settings))


def test_the_latch_holds_for_the_hold_time_or_past_the_predicted_lift_and_escalates_at_once():
    """A warning whose sample predicted no lift holds for ``alert_hold`` of clear raw samples;
    one that predicted a lift 1 s ahead holds until that lift plus ``alert_lift_margin``; a
    held caution steps up to a raw warning at once; ``alert_hold = 0`` is no latch."""
    mon = _latch_monitor(alert_hold=0.5, alert_lift_margin=0.2)
    assert mon._latch(0.0, WARNING, math.inf) is WARNING
    assert mon._latch(0.49, NONE, math.inf) is WARNING
    assert mon._latch(0.5, NONE, math.inf) is NONE  # a warning lapses to none, no caution left
    mon = _latch_monitor(alert_hold=0.5, alert_lift_margin=0.2)
    assert mon._latch(0.0, WARNING, 1.0) is WARNING
    assert mon._latch(1.19, NONE, math.inf) is WARNING
    assert mon._latch(1.2, NONE, math.inf) is NONE
    mon = _latch_monitor()
    assert mon._latch(0.0, CAUTION, math.inf) is CAUTION
    assert mon._latch(0.1, NONE, math.inf) is CAUTION
    assert mon._latch(0.2, WARNING, math.inf) is WARNING
    assert mon._latch(0.3, CAUTION, math.inf) is WARNING  # held: a warning does not drop to caution
    off = _latch_monitor(alert_hold=0.0)
    assert off._latch(0.0, WARNING, 1.0) is WARNING and off._latch(0.01, NONE, math.inf) is NONE


@pytest.mark.parametrize("name", ["alert_hold", "alert_lift_margin"])
@pytest.mark.parametrize("bad", [-0.1, math.nan, math.inf, "0.5", True])
def test_the_latch_settings_are_validated(name, bad):
    with pytest.raises(MonitorError, match=name):
        MonitorSettings(**{name: bad})
    with pytest.raises(MonitorError, match=name):
        MonitorSettings.from_dict({name: bad})


def test_the_latch_settings_round_trip():
    s = MonitorSettings(alert_hold=0.8, alert_lift_margin=0.3)
    back = MonitorSettings.from_dict(s.to_dict())
    assert (back.alert_hold, back.alert_lift_margin) == (0.8, 0.3)
    back = MonitorSettings.from_dict({**s.to_dict(), "alert_hold": 0.0, "alert_lift_margin": 0.0})
    assert (back.alert_hold, back.alert_lift_margin) == (0.0, 0.0)


# -- how close it came ------------------------------------------------------------------------
def _run(tmp_path, log: pd.DataFrame | None, name: str) -> dict:
    args = ["run", "--out", str(tmp_path / name), "--json", "--no-plot", "--no-black-box"]
    if log is not None:
        path = tmp_path / f"{name}.csv"
        log.to_csv(path, index=False)
        args[1:1] = [str(path), "--vehicle", SAMPLE_VEHICLE]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_the_summary_says_how_close_the_sample_came_against_the_truth(tmp_path):
    """Peak |LTR| 1 where the truth lifts, the lift at the truth's sample and side, the lead
    of each tier from it, the alert episodes (the warning one unbroken to the lift), the least
    times and peak probabilities within their ranges; monitor.csv carries the side and the
    raw level, its level column the names it always had."""
    log = read_sample()
    s = _run(tmp_path, None, "sample")
    lift, side = _truth_lift(log)
    assert s["lift_evidence"] == "truth" and s["lifted"] == "yes"
    assert s["two_wheel_lift_s"] == pytest.approx(lift, abs=STEP + 1e-9)
    assert s["two_wheel_lift_side"] == side == "right"
    assert s["truth_peak_abs_ltr"] >= LIFT_LTR and s["peak_abs_ltr"] >= LIFT_LTR
    assert s["peak_ltr_side"] == "right" and s["peak_roll_side"] == "right"
    assert s["peak_abs_ltr_at_s"] == pytest.approx(lift, abs=2 * STEP)
    assert s["peak_abs_roll_deg"] > math.degrees(load_vehicle(SAMPLE_VEHICLE).critical_roll)
    assert s["first_alert_side"] == "right"
    assert s["lead_time_caution_s"] == pytest.approx(s["two_wheel_lift_s"] - s["first_caution_s"])
    assert s["lead_time_warning_s"] == pytest.approx(s["two_wheel_lift_s"] - s["first_warning_s"])
    assert s["lead_time_warning_s"] > 0 and "lead_time_s" not in s
    assert s["least_time_to_lift_s"] == 0.0 and s["least_time_to_lift_at_s"] == pytest.approx(lift, abs=STEP)
    assert s["least_time_to_rollover_s"] >= 0 and s["least_time_to_rollover_at_s"] <= s["rollover_s"] + STEP
    assert 0 < s["peak_probability"] <= 1 and 0 < s["peak_lift_probability"] <= 1
    episodes = s["alert_episodes"]
    assert episodes[0]["start_s"] == s["first_alert_s"]
    assert all(a["end_s"] < b["start_s"] for a, b in zip(episodes, episodes[1:], strict=False))
    assert {e["side"] for e in episodes} == {"right"}
    warning = [e for e in episodes if e["level"] == "warning"]
    assert warning[0]["start_s"] == s["first_warning_s"] and warning[0]["end_s"] >= lift
    table = pd.read_csv(tmp_path / "sample" / "monitor.csv")
    assert set(table["level"]) <= set(LEVELS) and set(table["raw_level"]) <= set(LEVELS)
    assert set(table["lift_side"]) == {"right", "none"}


def test_without_truth_the_suspension_tells_the_lift_and_without_it_nobody_does(tmp_path):
    """The sample without its truth columns: the suspension's force balance finds the lift
    within two samples of the truth's, on its side; without the deflections too, the lift is
    unknown and so is the lead."""
    log = read_sample()
    lift, side = _truth_lift(log)
    t_susp, side_susp, ltr = suspension_lift(
        log["t"].to_numpy(), log[list(SUSP_COLUMNS)].to_numpy(), load_vehicle(SAMPLE_VEHICLE)
    )
    assert t_susp == pytest.approx(lift, abs=2 * STEP + 1e-9) and side_susp == side
    assert np.nanmax(np.abs(ltr - log["ltr"].to_numpy())) < 0.06  # the balance follows the truth's LTR
    s = _run(tmp_path, log.drop(columns=["roll", "ltr"]), "no_truth")
    assert s["lift_evidence"] == "suspension" and s["lifted"] == "yes"
    assert s["two_wheel_lift_s"] == t_susp and s["two_wheel_lift_side"] == side
    assert s["lead_time_caution_s"] == pytest.approx(t_susp - s["first_caution_s"])
    blind = _run(tmp_path, log.drop(columns=["roll", "ltr", *SUSP_COLUMNS]), "blind")
    assert blind["lift_evidence"] == "none" and blind["lifted"] == "unknown"
    assert blind["two_wheel_lift_s"] is None and blind["two_wheel_lift_side"] is None
    assert blind["lead_time_warning_s"] is None and blind["lead_time_caution_s"] is None


def test_the_suspension_reads_no_lift_on_a_quiet_drive():
    """A straight drive (deflections at static): both wheels of each side keep their load."""
    n = 200
    t = np.arange(n) * STEP
    rng = np.random.default_rng(3)
    lift, side, ltr = suspension_lift(t, 1e-4 * rng.standard_normal((n, 4)), load_vehicle(SAMPLE_VEHICLE))
    assert lift is None and side is None and np.nanmax(np.abs(ltr)) < 0.1


@pytest.mark.parametrize("direction", ["left", "right"])
def test_a_left_j_turn_lifts_the_left_wheels_and_the_monitor_says_so(sedan, direction):
    """Simulated, not mirrored: a J-turn to the left (positive handwheel) far above the
    rollover speed rolls the body right and lifts the left (inner) wheels, and every alert the
    monitor raises names the left side; the same turn to the right, the right side."""
    from rollover import reference_steer_angle, simulate
    from rollover.maneuvers import standard as M
    from rollover.physics.sensors import with_measurements

    a = reference_steer_angle(sedan)
    res = simulate(
        sedan,
        M.j_turn(8 * a, start=0.5, direction=direction),
        110 / 3.6,
        duration=3.0,
        dt=1e-3,
        record_every=10,
    )
    expected = direction
    log = res.table
    assert res.events["two_wheel_lift"] is not None and _truth_lift(log)[1] == expected
    out = replay(with_measurements(log, seed=5), sedan)
    alert = out["level"] != "none"
    assert alert.any() and (out.loc[alert, "lift_side"] == expected).all()
