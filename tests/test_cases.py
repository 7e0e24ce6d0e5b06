"""Thesis chapter 5: the cases give the thesis's verdicts, and the bank estimate rescues IV."""

from __future__ import annotations

import pytest

from rollover.analysis.cases import CASES, case_maneuver, run_cases
from rollover.standards.procedures import reference_steer_angle


@pytest.fixture(scope="module")
def cases(sedan):
    table, _ = run_cases(sedan, seed=0)
    return table.set_index(["case", "system"])


@pytest.mark.parametrize(
    ("case", "rolls", "thesis_predicts"),
    [("I", False, False), ("II", True, True), ("III", True, True), ("IV", True, False), ("V", False, False)],
)
def test_thesis_system_verdicts(cases, case, rolls, thesis_predicts):
    row = cases.loc[(case, "thesis")]
    assert row["rolled_over"] == rolls
    assert row["predicted_rollover"] == thesis_predicts


def test_case_iv_fails_without_the_bank_and_succeeds_with_its_estimate(cases):
    assert cases.loc[("IV", "thesis"), "verdict"] == "wrong"
    ours = cases.loc[("IV", "ours")]
    assert ours["verdict"] == "correct"
    assert ours["bank_used_deg"] == pytest.approx(-25.0, abs=2.0)  # estimated online, no map


def test_our_system_is_right_in_every_case_and_estimates_better(cases):
    for case in CASES:
        ours, thesis = cases.loc[(case.name, "ours")], cases.loc[(case.name, "thesis")]
        assert ours["verdict"] == "correct"
        assert ours["estimation_rms_deg"] < thesis["estimation_rms_deg"]
        assert ours["estimation_rms_deg"] < 0.1


def test_case_steering_follows_the_set_up(sedan):
    """Straight until 4 s, settled before the sensors go off at 5 s, held to 8 s."""

    a = reference_steer_angle(sedan)
    for case in CASES:
        man = case_maneuver(case, a)
        hw = man.handwheel([3.99, 4.99, 7.99, 9.0])
        assert hw[0] == 0.0 and hw[3] == 0.0
        assert hw[1] == pytest.approx(hw[2]) and abs(hw[1]) == pytest.approx(case.amplitude * a)
