"""The scenario battery: its plan straddles the threshold, and the figures follow the runs."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.evaluate import Battery, BatteryError, near_threshold, summarise


def test_default_battery_has_at_least_200_runs_half_near_the_threshold():
    b = Battery()
    # two of the eight combinations (tall_suv J-turn, both banks) never roll over: left out
    assert b.size * 6 / 8 >= 200
    near = [f for f in b.speed_factors if near_threshold(f)]
    assert len(near) / len(b.speed_factors) >= 0.5
    assert any(f < 1 for f in near) and any(f > 1 for f in near)


def test_small_battery_end_to_end(tmp_path):
    battery = tmp_path / "b.toml"
    battery.write_text(
        'vehicles = ["tall_suv"]\nmaneuvers = ["fishhook"]\nbanks = [0.0]\nspeed_factors = [0.9, 1.1]\n'
        "seeds = [1]\nduration = 5.0\n"
    )
    out = tmp_path / "ev"
    result = CliRunner().invoke(main, ["evaluate", "--battery", str(battery), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    summary = json.loads(result.output)
    runs = pd.read_csv(out / "runs.csv")
    assert summary["runs"] == len(runs) == 2
    # below the critical speed no rollover, above it a rollover -- by construction
    assert runs.sort_values("speed_factor")["rollover"].notna().tolist() == [False, True]
    assert summary["detection_rate"] == 1.0 and summary["false_alarm_rate"] == 0.0
    assert summary["lead_time_median_s"] > 0
    assert (out / "evaluation.png").exists()


def test_bad_battery_is_named(tmp_path):
    bad = tmp_path / "b.toml"
    bad.write_text('vehicles = ["tall_suv"]\nspeeds = [1]\n')
    with pytest.raises(BatteryError, match="unknown battery key"):
        Battery.from_toml(bad)
    bad.write_text('maneuvers = ["moonwalk"]\n')
    with pytest.raises(BatteryError, match="moonwalk"):
        Battery.from_toml(bad)


def test_summary_counts():
    runs = pd.DataFrame(
        {
            "rollover": [3.0, None, 2.0, None],
            "two_wheel_lift": [2.0, 1.5, 1.5, None],
            "detected": [True, False, False, False],
            "false_alarm": [False, True, False, False],
            "lead_time": [0.5, None, None, None],
            "near_threshold": [True, True, False, False],
            "roll_error_0.5s": [0.1] * 4,
            "roll_error_1s": [0.2] * 4,
            "roll_error_2s": [0.3] * 4,
        }
    )
    s = summarise(runs)
    assert s["detection_rate"] == 0.5 and s["false_alarm_rate"] == 0.5
    assert s["lead_time_median_s"] == 0.5 and s["tip_up_runs_without_rollover"] == 1
