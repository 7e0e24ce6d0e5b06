"""Alert tiers judged on constructed runs; calibration and ROC against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rollover.evaluation.scoring import auc, brier_score, judge_run, reliability, roc_curve


def test_rollover_warned_before_lift_is_detected_with_lead_time():
    j = judge_run(two_wheel_lift=2.0, rollover=3.0, first_caution=1.2, first_warning=1.5)
    assert j.lifted and j.rolled_over
    assert j.first_alert == 1.2 and j.lead_time == pytest.approx(0.8)
    assert j.tip_up_detected and j.rollover_warned_before_lift and j.rollover_warned_before_rollover
    assert j.warning_lead_time == pytest.approx(0.5)
    assert not j.nuisance and not j.over_warning


def test_warning_after_lift_but_before_rollover_is_not_warned_before_lift():
    j = judge_run(2.0, 3.0, first_caution=1.9, first_warning=2.4)
    assert j.tip_up_detected  # the caution came before the lift
    assert j.rollover_warned_before_lift is False
    assert j.rollover_warned_before_rollover is True
    assert j.warning_lead_time == pytest.approx(-0.4)


def test_alert_in_a_run_that_never_lifts_is_a_nuisance():
    j = judge_run(None, None, first_caution=1.0, first_warning=None)
    assert j.nuisance and not j.over_warning
    assert j.tip_up_detected is None and j.rollover_warned_before_lift is None and j.lead_time is None


def test_warning_in_a_run_that_lifts_and_falls_back_is_over_warning_not_nuisance():
    j = judge_run(2.0, math.nan, first_caution=1.0, first_warning=1.1)
    assert j.over_warning and not j.nuisance and j.tip_up_detected
    assert j.rollover_warned_before_lift is None


def test_quiet_run_without_lift_is_clean():
    j = judge_run(None, None, None, None)
    assert not j.nuisance and not j.over_warning and j.first_alert is None


def test_warning_without_caution_still_counts_as_the_first_alert():
    j = judge_run(2.0, None, first_caution=None, first_warning=1.7)
    assert j.first_alert == 1.7 and j.lead_time == pytest.approx(0.3)


def test_late_alert_misses_the_tip_up():
    j = judge_run(2.0, None, first_caution=2.05, first_warning=None)
    assert j.tip_up_detected is False and j.lead_time == pytest.approx(-0.05)


def test_rollover_without_lift_is_refused():
    with pytest.raises(ValueError, match="lift"):
        judge_run(None, 3.0, None, None)


def test_brier_score_by_hand():
    # (0.9-1)^2 + (0.2-0)^2 + (0.6-1)^2 + (0-0)^2 = 0.01 + 0.04 + 0.16 + 0 = 0.21; / 4
    assert brier_score([0.9, 0.2, 0.6, 0.0], [1, 0, True, False]) == pytest.approx(0.0525)


def test_reliability_by_hand():
    p = [0.05, 0.08, 0.15, 0.95, 1.0, 0.91]
    o = [0, 1, 0, 1, 1, 0]
    t = reliability(p, o, bins=10)
    assert list(t["runs"]) == [2, 1, 0, 0, 0, 0, 0, 0, 0, 3]
    assert t.loc[0, "mean_predicted"] == pytest.approx(0.065) and t.loc[0, "observed"] == 0.5
    assert t.loc[9, "mean_predicted"] == pytest.approx((0.95 + 1.0 + 0.91) / 3)
    assert t.loc[9, "observed"] == pytest.approx(2 / 3)
    assert math.isnan(t.loc[4, "observed"])


def test_roc_and_auc_by_hand():
    # positives score 0.9, 0.4; negatives 0.6, 0.1: of the four pairs three are ordered
    roc = roc_curve([0.9, 0.6, 0.4, 0.1], [True, False, True, False])
    assert auc(roc) == pytest.approx(0.75)
    perfect = roc_curve([0.9, 0.8, 0.2, 0.1], [1, 1, 0, 0])
    assert auc(perfect) == pytest.approx(1.0)


@given(st.lists(st.tuples(st.floats(0, 1), st.booleans()), min_size=2, max_size=60))
def test_scores_stay_in_their_ranges(pairs):
    p = np.array([a for a, _ in pairs])
    o = np.array([b for _, b in pairs])
    assert 0.0 <= brier_score(p, o) <= 1.0
    table = reliability(p, o)
    assert table["runs"].sum() == len(p)
    if o.any() and (~o).any():
        assert 0.0 <= auc(roc_curve(p, o)) <= 1.0 + 1e-12


@pytest.mark.parametrize(
    ("p", "o", "match"),
    [
        ([0.5, 1.2], [0, 1], "in \\[0, 1\\]"),
        ([0.5, math.nan], [0, 1], "finite"),
        ([0.5], [2], "0 or 1"),
        ([], [], "no"),
    ],
)
def test_bad_probabilities_are_named(p, o, match):
    with pytest.raises(ValueError, match=match):
        brier_score(p, o)
