"""The battery runner (rollover.evaluation.runner): ``rollover evaluate --controller`` plans
the battery once for the monitor and the control battery, and ``--resume`` reruns neither."""

from __future__ import annotations

import dataclasses
import json

import pytest
from click.testing import CliRunner

import rollover.evaluation.control as C
import rollover.evaluation.runner as R
from rollover.cli import main

BATTERY = (
    'vehicles = ["tall_suv"]\nmaneuvers = ["fishhook"]\nbanks_deg = [0.0]\nspeed_factors = [1.2]\n'
    "seeds = [1]\nduration_s = 4.0\nmismatch = [false]\nnormal_driving = false\n"
)


def test_evaluate_with_a_controller_plans_once_and_resumes_both_batteries(tmp_path, monkeypatch):
    battery = tmp_path / "b.toml"
    battery.write_text(BATTERY)
    out = tmp_path / "ev"
    calls = []
    plan = R.plan

    def counted(*args, **kwargs):
        calls.append(args)
        return plan(*args, **kwargs)

    monkeypatch.setattr(R, "plan", counted)
    args = ["evaluate", "--battery", str(battery), "--out", str(out), "--workers", "1"]
    args += ["--controller", "rsc", "--json"]
    first = CliRunner().invoke(main, args)
    assert first.exit_code == 0, first.output
    assert len(calls) == 1  # one plan: the monitor and the control battery share it
    summary = json.loads(first.stdout)
    assert "_samples" not in summary and "rollovers_prevented_rate" in summary
    control_csv = (out / "control_runs.csv").read_bytes()
    kept = sorted(p.name for p in (out / "runs").glob("*.pkl"))
    assert any(k.startswith("control-rsc-") for k in kept) and any(k.startswith("run-") for k in kept)

    # resumed: neither battery runs anything again
    def refuse(*args, **kwargs):
        raise AssertionError("a finished run was run again")

    monkeypatch.setattr(R, "run_one", refuse)
    monkeypatch.setattr(C, "control_run", refuse)
    again = CliRunner().invoke(main, [*args, "--resume"])
    assert again.exit_code == 0, again.output
    assert len(calls) == 2
    assert json.loads(again.stdout) == summary
    assert (out / "control_runs.csv").read_bytes() == control_csv
    assert sorted(p.name for p in (out / "runs").glob("*.pkl")) == kept


def test_run_battery_returns_a_typed_result_and_plans_once(monkeypatch):
    from rollover.evaluation import Battery, BatteryResult, run_battery

    calls = []
    plan = R.plan
    monkeypatch.setattr(R, "plan", lambda *a, **k: calls.append(a) or plan(*a, **k))
    b = Battery(
        vehicles=("tall_suv",),
        maneuvers=("fishhook",),
        banks=(0.0,),
        speed_factors=(1.2,),
        seeds=(1,),
        duration=4.0,
        mismatch=(False,),
        normal_driving=False,
    )
    result = run_battery(b, workers=1)
    assert isinstance(result, BatteryResult) and len(calls) == 1
    assert len(result.runs) == 1 and result.summary["runs"] == 1
    assert "_samples" not in result.summary and set(result.samples["run"]) == {0}
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.summary = {}  # type: ignore[misc]
