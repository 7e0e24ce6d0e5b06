"""The compare-models verdict: a stated criterion on event times and peak roll error."""

from __future__ import annotations

import json
import math
import re
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover import reference_steer_angle
from rollover.analysis.comparison import (
    EVENT_TIME_TOLERANCE_S,
    PEAK_ROLL_ERROR_DEG,
    PEAK_ROLL_ERROR_FRACTION,
    VerdictCriterion,
    compare_models,
    verdict,
)
from rollover.cli import main
from rollover.maneuvers import standard as M
from rollover.units import KMH


@pytest.fixture(scope="module")
def suv_fishhook_80(suv):
    """The issue's run: tall SUV, 6.5 A fishhook at 80 km/h, full car and separated model."""
    man = M.fishhook(6.5 * reference_steer_angle(suv))
    return compare_models(suv, man, 80 * KMH, models=("full", "separated", "separated-pitch"))


def _row(comp, model: str) -> pd.Series:
    return comp.errors.set_index("model").loc[model]


def test_separated_model_in_the_80_kmh_fishhook_does_not_agree(suv_fishhook_80):
    """issue 10: it rolls over toward the other side about 1.3 s earlier; never "agrees"."""
    full, sep = _row(suv_fishhook_80, "full"), _row(suv_fishhook_80, "separated")
    assert full["verdict"] == "reference"
    assert full["rollover_side"] == "left" and sep["rollover_side"] == "right"
    assert sep["verdict"] == "differs"
    assert "rollover toward the other side" in sep["reason"]
    assert re.search(r"rollover 1\.\d\d s earlier", sep["reason"])
    assert sep["peak_roll_error_deg"] > 60.0
    # the contradiction comes first in the reason
    assert sep["reason"].index("other side") < sep["reason"].index("earlier")


def test_separated_model_never_countersteers_in_the_80_kmh_fishhook(suv_fishhook_80):
    """The mechanism (docs/models.md): its roll rate never falls to the 1.5 deg/s trigger."""
    full, sep = _row(suv_fishhook_80, "full"), _row(suv_fishhook_80, "separated")
    assert full["countersteer_s"] == pytest.approx(1.413, abs=0.01)
    assert math.isnan(sep["countersteer_s"])
    assert sep["two_wheel_lift_s"] < full["countersteer_s"]  # lifted during the first steer


def test_separated_pitch_model_agrees_in_the_80_kmh_fishhook(suv_fishhook_80):
    row = _row(suv_fishhook_80, "separated-pitch")
    assert row["verdict"] == "agrees", row["reason"]
    assert row["rollover_side"] == "left"


def test_mild_run_agrees(suv):
    man = M.step_steer(reference_steer_angle(suv), start=0.5)
    comp = compare_models(suv, man, 80 * KMH, models=("full", "yaw-roll", "separated", "separated-pitch"))
    rows = comp.errors.set_index("model")
    assert (rows.loc[["yaw-roll", "separated", "separated-pitch"], "verdict"] == "agrees").all()
    assert rows["rollover_s"].isna().all() and rows["two_wheel_lift_s"].isna().all()
    assert "no lift or rollover in either" in rows.loc["separated", "reason"]


def _swap_sides(text: str) -> str:
    return text.replace("left", "\0").replace("right", "left").replace("\0", "right")


@pytest.mark.parametrize(
    ("label", "amplitude", "models"),
    [
        ("fishhook 6.5 A", 6.5, ("full", "separated", "roll-plane")),
        ("fishhook 3 A", 3.0, ("full", "yaw-roll", "separated", "roll-plane")),
    ],
)
def test_mirrored_maneuver_gives_the_same_verdict(suv, label, amplitude, models):
    man = M.fishhook(amplitude * reference_steer_angle(suv))
    left = compare_models(suv, man, 80 * KMH, models=models).errors
    right = compare_models(suv, man.mirrored(), 80 * KMH, models=models).errors
    assert list(left["verdict"]) == list(right["verdict"]), label
    for side in ("two_wheel_lift_side", "rollover_side"):
        assert [_swap_sides(s) if isinstance(s, str) else s for s in left[side]] == list(right[side])
    assert [_swap_sides(r) for r in left["reason"][1:]] == list(right["reason"][1:])


def test_error_table_columns_are_snake_case_with_units(suv_fishhook_80):
    cols = list(suv_fishhook_80.errors.columns)
    assert all(re.fullmatch(r"[a-z0-9_]+", c) for c in cols), cols
    for col in (
        "peak_roll_error_deg",
        "rms_ay_error_m_s2",
        "two_wheel_lift_s",
        "rollover_s",
        "verdict",
        "reason",
    ):
        assert col in cols


# -- the criterion on synthetic runs ---------------------------------------------------------


def _fake(events: dict, peak_roll_deg: float = 10.0):
    """A stand-in run: roll a ramp from -peak to +peak over 0-4 s, the given event times."""
    t = np.linspace(0.0, 4.0, 401)
    roll = np.radians(peak_roll_deg) * (t / 2.0 - 1.0)
    full = {"two_wheel_lift": None, "rollover": None, **events}
    return SimpleNamespace(table=pd.DataFrame({"t": t, "roll": roll}), events=full)


def test_a_stated_criterion_is_the_one_applied_and_described():
    """A criterion other than the default reaches the verdict and its sentence (not the module's
    constants): 0.3 s, 2 deg or 5 % of the reference's peak |roll|."""
    crit = VerdictCriterion(
        event_time_tolerance_s=0.3, peak_roll_error_deg=2.0, peak_roll_error_fraction=0.05
    )
    assert crit.roll_error_limit_deg(30.0) == 2.0  # the floor: 5 % of 30 deg is 1.5 deg
    assert crit.roll_error_limit_deg(-60.0) == pytest.approx(3.0)  # 5 % of |peak|, either side
    ref = _fake({"two_wheel_lift": 3.0}, peak_roll_deg=10.0)
    late = _fake({"two_wheel_lift": 3.25}, peak_roll_deg=10.0)
    assert verdict(ref, late, 1.9, criterion=crit)[0] == "agrees"  # the default (0.1 s, 1 deg) differs
    assert verdict(ref, late, 1.9)[0] == "differs"
    result, reason = verdict(ref, late, 2.1, criterion=crit)
    assert result == "differs" and reason == "peak roll error 2.10 deg above 2.00 deg"
    assert "within 0.3 s" in crit.text and "at most 2 deg or 5 % of" in crit.text


@pytest.mark.parametrize(
    ("ref_events", "run_events", "fragment"),
    [
        ({"rollover": 3.0}, {}, "no rollover where the full car has one at 3.00 s"),
        ({}, {"rollover": 3.0}, "rollover at 3.00 s where the full car has none"),
        ({"two_wheel_lift": 3.0}, {}, "no two-wheel lift"),
        ({"rollover": 3.0}, {"rollover": 1.0}, "rollover toward the other side (left; the full car right)"),
        ({"rollover": 3.0}, {"rollover": 3.2}, "rollover 0.20 s later"),
        ({"two_wheel_lift": 3.0}, {"two_wheel_lift": 2.8}, "two-wheel lift 0.20 s earlier"),
    ],
)
def test_contradicting_or_late_event_differs_even_with_no_roll_error(ref_events, run_events, fragment):
    verdict_, reason = verdict(_fake(ref_events), _fake(run_events), peak_roll_error_deg=0.0)
    assert verdict_ == "differs"
    assert fragment in reason


def test_roll_error_limit_is_the_larger_of_absolute_and_relative():
    small = _fake({}, peak_roll_deg=3.0)  # limit 1 deg
    assert verdict(small, small, 0.99)[0] == "agrees"
    assert verdict(small, small, 1.01) == ("differs", "peak roll error 1.01 deg above 1.00 deg")
    big = _fake({}, peak_roll_deg=60.0)  # limit 6 deg
    assert verdict(big, big, 5.9)[0] == "agrees"
    assert verdict(big, big, 6.1)[0] == "differs"


_event_time = st.one_of(st.none(), st.floats(0.1, 3.9))


@settings(max_examples=200, deadline=None)
@given(
    ref_lift=_event_time,
    ref_roll=_event_time,
    run_lift=_event_time,
    run_roll=_event_time,
    err=st.floats(0.0, 100.0),
    peak=st.floats(0.5, 80.0),
)
def test_agrees_only_with_the_same_events_on_the_same_side_in_time(
    ref_lift, ref_roll, run_lift, run_roll, err, peak
):
    ref = _fake({"two_wheel_lift": ref_lift, "rollover": ref_roll}, peak)
    run = _fake({"two_wheel_lift": run_lift, "rollover": run_roll}, peak)
    result, reason = verdict(ref, run, err)
    same = True
    for a, b in ((ref_lift, run_lift), (ref_roll, run_roll)):
        if (a is None) != (b is None):
            same = False
        elif a is not None and ((a > 2.0) != (b > 2.0) or abs(a - b) > EVENT_TIME_TOLERANCE_S):
            same = False  # the fake's roll changes sign at 2 s: the side flips there
    within = err <= max(PEAK_ROLL_ERROR_DEG, PEAK_ROLL_ERROR_FRACTION * peak)
    assert (result == "agrees") == (same and within), reason
    assert result in ("agrees", "differs") and reason


# -- the command line --------------------------------------------------------------------------


def test_cli_json_has_verdict_and_reason():
    res = CliRunner().invoke(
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
            "full,separated-pitch",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)
    assert [r["verdict"] for r in rows] == ["reference", "agrees"]
    assert rows[1]["rollover_s"] is None and "peak roll error" in rows[1]["reason"]


def test_cli_table_prints_verdict_and_reason():
    res = CliRunner().invoke(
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
            "full,yaw-roll",
        ],
        env={"COLUMNS": "200"},
    )
    assert res.exit_code == 0, res.output
    assert "verdict" in res.output and "agrees" in res.output
    assert "[deg]" in res.output and "reason" in res.output  # units stay in the headers


def test_summary_is_the_terminal_table(suv_fishhook_80):
    from rollover.analysis.comparison import SUMMARY_COLUMNS

    summary = suv_fishhook_80.summary()
    assert tuple(summary.columns) == SUMMARY_COLUMNS
    assert list(summary["verdict"]) == ["reference", "differs", "agrees"]
