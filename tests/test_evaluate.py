"""The scenario battery: its plan, mismatch and normal driving reach the runs, the figures
follow the runs, and the result does not depend on the worker count."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from _compare import assert_same_summary
from rollover.cli import main
from rollover.evaluation import (
    NEAR_HIGH,
    NEAR_LOW,
    THRESHOLDS,
    Battery,
    BatteryError,
    RunSpec,
    near_threshold,
    run_battery,
    run_one,
    simplify_profile,
    summarise,
)
from rollover.evaluation.normal_driving import scenarios
from rollover.evaluation.scoring import judge_run
from rollover.units import KMH


def test_default_battery_composition():
    b = Battery()
    # two of the eight combinations (tall_suv J-turn, both banks) never roll over: left out
    threshold = 6 * len(b.speed_factors) * len(b.seeds) * len(b.mismatch)
    normal = len(b.vehicles) * len(scenarios()) * len(b.normal_seeds) * len(b.mismatch)
    assert threshold >= 400 and normal >= 40
    assert True in b.mismatch and False in b.mismatch  # every run with and without mismatch
    near = [f for f in b.speed_factors if near_threshold(f)]
    assert len(near) / len(b.speed_factors) >= 0.45
    assert any(f < 1 for f in near) and any(f > 1 for f in near)
    assert sum(NEAR_LOW <= f <= NEAR_HIGH for f in b.speed_factors) >= 4


def _small(tmp_path, text: str) -> tuple[dict, pd.DataFrame]:
    battery = tmp_path / "b.toml"
    battery.write_text(text)
    out = tmp_path / "ev"
    result = CliRunner().invoke(
        main, ["evaluate", "--battery", str(battery), "--out", str(out), "--workers", "1", "--json"]
    )
    assert result.exit_code == 0, result.output
    return json.loads(result.output), pd.read_csv(out / "runs.csv")


def test_small_battery_end_to_end(tmp_path):
    summary, runs = _small(
        tmp_path,
        'vehicles = ["tall_suv"]\nmaneuvers = ["fishhook"]\nbanks_deg = [0.0]\nspeed_factors = [0.85, 1.1]\n'
        "seeds = [1]\nduration_s = 5.0\nmismatch = [false]\nnormal_driving = false\n",
    )
    assert summary["runs"] == len(runs) == 2
    # below the critical speed no rollover, above it a rollover -- by construction
    assert runs.sort_values("speed_factor")["rollover"].notna().tolist() == [False, True]
    for key in (
        "tip_up_detection_rate",
        "rollover_warned_before_lift_rate",
        "lead_time_median_s",
        "lead_time_p5_s",
        "nuisance_rate",
        "normal_driving_alerts",
        "over_warning_rate",
        "brier_score",
    ):
        assert key in summary
    assert summary["rollover_warned_before_rollover_rate"] == 1.0
    assert 0.0 <= summary["brier_score"] <= 1.0
    assert (tmp_path / "ev" / "evaluation.png").exists() and (tmp_path / "ev" / "calibration.png").exists()


def test_mismatched_runs_differ_from_the_nominal_and_repeat_from_the_seed():
    b = Battery(vehicles=("tall_suv",), maneuvers=("fishhook",), banks=(0.0,), duration=4.0)
    speed = 70 * KMH
    common = dict(
        kind="threshold", vehicle="tall_suv", maneuver="fishhook", bank=0.0, speed=speed, speed_factor=0.9
    )
    nominal, _ = run_one(RunSpec(0, **common, seed=3, mismatched=False), b)
    drawn, _ = run_one(RunSpec(1, **common, seed=3, mismatched=True), b)
    again, _ = run_one(RunSpec(2, **common, seed=3, mismatched=True), b)
    assert nominal["mismatch_payload_kg"] == 0.0 and drawn["mismatch_payload_kg"] != 0.0
    assert drawn["peak_roll_deg"] != nominal["peak_roll_deg"]  # the truth itself moved
    assert {k: v for k, v in drawn.items() if k != "index"} == {
        k: v for k, v in again.items() if k != "index"
    }


def test_results_do_not_depend_on_the_worker_count():
    b = Battery(
        vehicles=("tall_suv",),
        maneuvers=("fishhook",),
        banks=(0.0,),
        speed_factors=(0.9, 1.05),
        seeds=(1,),
        duration=4.0,
        normal_driving=False,
    )
    one = run_battery(b, workers=1)
    two = run_battery(b, workers=2)
    pd.testing.assert_frame_equal(one.runs, two.runs)
    pd.testing.assert_frame_equal(one.samples, two.samples)
    assert_same_summary(one.summary, two.summary)  # to rounding: see tests/_compare.py


def _row(**kw) -> dict:
    base = {
        "index": kw.pop("index"),
        "kind": "threshold",
        "speed_factor": kw.pop("speed_factor", 0.9),
        "near_threshold": False,
        "mismatched": kw.pop("mismatched", False),
        "peak_abs_ltr": kw.pop("peak_abs_ltr", 0.9),
        "caution_score": kw.pop("caution_score", 0.0),
        "warning_score": kw.pop("warning_score", 0.0),
        "oracle_first_prediction": None,
        **{f"roll_error_{h}s": 0.1 for h in ("0.5", "1", "2")},
    }
    lift, roll, caution, warning = kw["lift"], kw["roll"], kw["caution"], kw["warning"]
    base.update(two_wheel_lift=lift, rollover=roll, first_caution=caution, first_warning=warning)
    base.update(judge_run(lift, roll, caution, warning).as_dict())
    for q in THRESHOLDS:
        base[f"first_lift_p{q:g}"] = caution
        base[f"first_rollover_p{q:g}"] = warning
    return base


def test_summary_counts_on_constructed_runs():
    rows = [
        _row(index=0, lift=2.0, roll=3.0, caution=1.0, warning=1.5),  # rollover warned 0.5 s before lift
        _row(index=1, lift=2.0, roll=3.0, caution=1.9, warning=2.2),  # warned after the lift
        _row(index=2, lift=2.0, roll=None, caution=1.2, warning=1.4),  # over-warning
        _row(index=3, lift=None, roll=None, caution=2.0, warning=None, peak_abs_ltr=0.85),  # nuisance
        _row(index=4, lift=None, roll=None, caution=None, warning=None),  # peak 0.9: a near miss
        {
            **_row(index=5, lift=None, roll=None, caution=None, warning=None),
            "kind": "normal",
            "speed_factor": math.nan,
        },
    ]
    s = summarise(pd.DataFrame(rows))
    assert s["lift_runs"] == 3 and s["rollover_runs"] == 2 and s["no_lift_runs"] == 2
    assert s["tip_up_detection_rate"] == 1.0
    assert s["rollover_warned_before_lift_rate"] == 0.5 and s["rollover_warned_before_rollover_rate"] == 1.0
    # nuisance by margin (the design notes): of the runs below a peak |LTR| of 0.9, one alerted
    assert s["nuisance_rate"] == 1.0 and s["nuisance_peak_abs_ltr"] == [0.85]
    assert s["near_miss_runs"] == 1 and s["near_miss_alert_rate"] == 0.0
    assert s["no_lift_alert_rate"] == 0.5
    assert s["over_warning_rate"] == 1.0
    assert s["normal_driving_runs"] == 1 and s["normal_driving_alerts"] == 0
    np.testing.assert_allclose(s["lead_time_median_s"], 0.8)  # leads 1.0, 0.1, 0.8


def test_bad_battery_is_named(tmp_path):
    bad = tmp_path / "b.toml"
    bad.write_text('vehicles = ["tall_suv"]\nspeeds = [1]\n')
    with pytest.raises(
        BatteryError, match=r": unknown key\(s\) speeds; known: amplitudes_a, banks, banks_deg, "
    ):
        Battery.from_toml(bad)
    bad.write_text('maneuvers = ["moonwalk"]\n')
    with pytest.raises(BatteryError, match="moonwalk"):
        Battery.from_toml(bad)
    bad.write_text("mismatch = [1]\n")
    with pytest.raises(BatteryError, match=r": mismatch must be a non-empty list of true/false, got \[1\]$"):
        Battery.from_toml(bad)
    bad.write_text("[mismatch_factors]\ncg_height = 3.0\n")
    # the table named once, the field, its range and the value
    once = r": \[mismatch_factors\] cg_height must be a number in \[0, 0\.3\], got 3\.0$"
    with pytest.raises(BatteryError, match=once):
        Battery.from_toml(bad)
    bad.write_text('normal_driving = "yes"\n')
    with pytest.raises(BatteryError, match="normal_driving"):
        Battery.from_toml(bad)


def test_the_documented_battery_example_loads(tmp_path):
    import re
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "battery-format.md").read_text()
    example = re.search(r"```toml\n(.*?)```", doc, flags=re.S).group(1)
    path = tmp_path / "example.toml"
    path.write_text(example)
    b = Battery.from_toml(path)
    assert b.mismatch == (False, True) and not b.normal_driving
    spec = b.mismatch_spec
    assert spec.friction == (1.0, 1.0) and spec.cg_height == pytest.approx(0.05)
    assert b.size == 4


def test_the_drawn_road_friction_reaches_the_truth():
    """Only the friction factor on (0.5): the truth's grip falls, the monitor's vehicle stays."""
    factors = {
        k: False
        for k in (
            "mass",
            "cg_height",
            "roll_inertia",
            "roll_stiffness",
            "roll_damping",
            "cornering_stiffness",
            "accel_scale",
            "mount_roll_deg",
            "mount_pitch_deg",
        )
    }
    b = Battery(duration=4.0, mismatch_factors={**factors, "friction": [0.5, 0.5]})
    common = dict(
        kind="threshold", vehicle="tall_suv", maneuver="fishhook", bank=0.0, speed=75 * KMH, speed_factor=0.95
    )
    nominal, _ = run_one(RunSpec(0, **common, seed=2, mismatched=False), b)
    slippery, _ = run_one(RunSpec(1, **common, seed=2, mismatched=True), b)
    assert slippery["mismatch_friction"] == 0.5 and slippery["mismatch_payload_kg"] == 0.0
    assert slippery["peak_abs_ltr"] < 0.8 * nominal["peak_abs_ltr"]  # half the grip: far from lift
    assert nominal["two_wheel_lift"] is not None or nominal["peak_abs_ltr"] > 0.95


def test_simplify_profile_keeps_the_corners_of_a_piecewise_linear_profile():
    # a fishhook-like handwheel: ramp, hold, reversal, hold (5 corners)
    t = np.linspace(0.0, 2.0, 201)
    corners_t = [0.0, 0.3, 0.9, 1.4, 2.0]
    corners_v = [0.0, 4.0, 4.0, -4.0, -4.0]
    v = np.interp(t, corners_t, corners_v)
    kt, kv = simplify_profile(t, v, 6)
    np.testing.assert_allclose(np.interp(t, kt, kv), v, atol=1e-9)
    assert kt[0] == 0.0 and kt[-1] == 2.0 and len(kt) <= 6
    # with fewer breakpoints than corners, each added point lowers the largest error
    errors = []
    for breaks in (2, 3, 4):
        kt, kv = simplify_profile(t, v, breaks)
        assert len(kt) == breaks and np.all(np.diff(kt) > 0)
        errors.append(np.max(np.abs(np.interp(t, kt, kv) - v)))
    assert errors[0] > errors[1] > errors[2]


def test_the_informed_oracle_is_summarised_per_run():
    cases = [  # (lift, rollover, caution, warning, the informed oracle's first lift)
        (2.0, 3.0, 1.0, 1.5, 0.5),
        (2.0, None, 1.0, None, None),
        (None, None, None, None, 1.0),
        (None, None, None, None, None),
    ]
    rows = [
        {
            **_row(index=i, lift=lift, roll=roll, caution=c, warning=w, peak_abs_ltr=1.0 if lift else 0.5),
            "informed_oracle_first_lift": first,
        }
        for i, (lift, roll, c, w, first) in enumerate(cases)
    ]
    s = summarise(pd.DataFrame(rows))
    assert s["informed_oracle_tip_up_detection_rate"] == 0.5
    assert s["informed_oracle_lead_time_median_s"] == pytest.approx(1.5)
    assert s["informed_oracle_nuisance_rate"] == 0.5
