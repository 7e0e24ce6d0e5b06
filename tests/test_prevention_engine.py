"""The control battery on the project's engine (rollover.runtime.engine.run_many): the same rows as
the runs one by one, in any worker count, and resumable."""

from __future__ import annotations

import pandas as pd
import pytest

import rollover.evaluation.control as prev
from _compare import assert_same_summary
from rollover.evaluation import Battery, control_run, plan, run_control_battery
from rollover.evaluation.normal_driving import scenarios

BATTERY = Battery(
    vehicles=("tall_suv",),
    maneuvers=("fishhook",),
    banks=(0.0,),
    speed_factors=(0.9, 1.2),
    seeds=(1,),
    duration=4.0,
    mismatch=(True,),
    normal_driving=False,
)


def _records(table: pd.DataFrame) -> list[dict]:
    return [{k: (None if pd.isna(v) else v) for k, v in row.items()} for row in table.to_dict("records")]


def test_control_battery_rows_are_the_runs_one_by_one_in_any_worker_count(tmp_path, monkeypatch):
    runs, _ = plan(BATTERY)
    direct = pd.DataFrame([row for spec in runs for row in control_run(spec, BATTERY, ("rsc",))])
    direct = direct.sort_values(["index", "controller"]).reset_index(drop=True)
    # 0.9 of the critical speed: no lift, one uncontrolled row; 1.2: lifts, an rsc row
    assert sorted(direct["controller"]) == ["none", "rsc"]
    pooled = run_control_battery(BATTERY, ("rsc",), workers=2, resume_dir=tmp_path / "runs")
    assert list(pooled.columns) == list(direct.columns)
    # another process may load the kernels from numba's cache: floats to a relative 1e-9
    assert_same_summary(_records(direct), _records(pooled))
    assert len(list((tmp_path / "runs").iterdir())) == len(runs)

    # resumed: nothing is run again, the rows come from the resume directory
    def refuse(*args, **kwargs):
        raise AssertionError("a finished run was run again")

    monkeypatch.setattr(prev, "control_run", refuse)
    resumed = run_control_battery(BATTERY, ("rsc",), workers=1, resume_dir=tmp_path / "runs")
    pd.testing.assert_frame_equal(resumed, pooled)


def test_mismatched_only_by_kind_keeps_the_nominal_normal_driving_runs(monkeypatch):
    b = Battery(
        vehicles=("tall_suv",), maneuvers=("fishhook",), banks=(0.0,), speed_factors=(1.2,), seeds=(1,)
    )

    def mark(spec, battery, controllers):  # no simulation: which runs are asked for
        return [{"index": spec.index, "controller": "rsc", "kind": spec.kind, "mismatched": spec.mismatched}]

    monkeypatch.setattr(prev, "control_run", mark)
    table = run_control_battery(b, ("rsc",), mismatched_only=("threshold",), workers=1)
    got = table.groupby(["kind", "mismatched"]).size().to_dict()
    n_normal = len(scenarios()) * len(b.normal_seeds)  # one vehicle
    assert got == {("threshold", True): 1, ("normal", False): n_normal, ("normal", True): n_normal}
    every = run_control_battery(b, ("rsc",), mismatched_only=True, workers=1)
    assert every["mismatched"].all() and len(every) == 1 + n_normal
    with pytest.raises(Exception, match="no runs"):
        run_control_battery(b, ("rsc",), kinds=("none",), workers=1)
