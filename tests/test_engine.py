"""The run engine (rollover.runtime.engine): the same results on one process, a pool and a Dask
cluster; resumable; keys checked. And the sweeps built on it (rollover.jobs.sweep)."""

from __future__ import annotations

import math
import operator
import pickle

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from _compare import assert_same_summary
from rollover.cli import main
from rollover.evaluation import Battery, run_battery
from rollover.jobs.sweep import SweepError, grid, monte_carlo, parse_axis, read_distributions
from rollover.runtime.engine import EngineError, Task, run_many

TASKS = [Task(f"t{i}", operator.mul, (i, i + 1)) for i in range(12)]
EXPECTED = [i * (i + 1) for i in range(12)]


def test_results_come_back_in_task_order_on_one_process_and_on_a_pool():
    assert run_many(TASKS, workers=1) == EXPECTED
    assert run_many(TASKS, workers=2, chunk=1) == EXPECTED


def test_resume_skips_finished_runs_and_writes_each_result(tmp_path):
    seen = []
    run_many(TASKS[:5], workers=1, resume_dir=tmp_path, progress=lambda d, n, eta: seen.append((d, n)))
    assert sorted(p.stem for p in tmp_path.glob("*.pkl")) == sorted(t.key for t in TASKS[:5])
    assert seen[-1] == (5, 5)
    # a stored result stands for its run: it is loaded, not recomputed
    with open(tmp_path / "t3.pkl", "wb") as fh:
        pickle.dump(-1, fh)
    seen.clear()
    out = run_many(TASKS, workers=1, resume_dir=tmp_path, progress=lambda d, n, eta: seen.append((d, n)))
    assert out[3] == -1 and out[:3] == EXPECTED[:3] and out[5:] == EXPECTED[5:]
    assert seen[0] == (5, 12) and seen[-1] == (12, 12)


def test_bad_task_sets_are_refused():
    with pytest.raises(EngineError, match="unique"):
        run_many([TASKS[0], TASKS[0]])
    with pytest.raises(EngineError, match="safe file name"):
        run_many([Task("../x", operator.mul, (1, 2))])
    with pytest.raises(EngineError, match="at least 1"):
        run_many(TASKS, workers=0)


def _tiny_battery() -> Battery:
    return Battery(
        vehicles=("tall_suv",),
        maneuvers=("fishhook",),
        banks=(0.0,),
        speed_factors=(0.9, 1.05),
        seeds=(1,),
        duration=4.0,
        mismatch=(False, True),
        normal_driving=False,
    )


def test_a_dask_local_cluster_gives_the_serial_runs_table():
    pytest.importorskip("distributed")
    b = _tiny_battery()
    serial = run_battery(b, workers=1)
    dask = run_battery(b, workers=2, scheduler="local")
    pd.testing.assert_frame_equal(serial.runs, dask.runs)
    pd.testing.assert_frame_equal(serial.samples, dask.samples)
    assert_same_summary(serial.summary, dask.summary)  # to rounding: see tests/_compare.py


def test_evaluate_resume_reuses_the_finished_runs(tmp_path):
    battery = tmp_path / "b.toml"
    battery.write_text(
        'vehicles = ["tall_suv"]\nmaneuvers = ["fishhook"]\nbanks_deg = [0.0]\nspeed_factors = [0.9, 1.1]\n'
        "seeds = [1]\nduration_s = 4.0\nmismatch = [false]\nnormal_driving = false\n"
    )
    out = tmp_path / "ev"
    args = ["evaluate", "--battery", str(battery), "--out", str(out), "--workers", "1", "--json"]
    first = CliRunner().invoke(main, args)
    assert first.exit_code == 0, first.output
    stored = sorted((out / "runs").glob("*.pkl"))
    assert len(stored) == 2
    table = pd.read_csv(out / "runs.csv")
    # a marked result proves the resumed run read it instead of running again
    row, samples = pickle.loads(stored[0].read_bytes())
    stored[0].write_bytes(pickle.dumps(({**row, "peak_roll_deg": 123.0}, samples)))
    again = CliRunner().invoke(main, [*args, "--resume"])
    assert again.exit_code == 0, again.output
    resumed = pd.read_csv(out / "runs.csv")
    assert resumed["peak_roll_deg"].iloc[0] == 123.0
    pd.testing.assert_frame_equal(resumed.drop(columns="peak_roll_deg"), table.drop(columns="peak_roll_deg"))
    # without --resume the stored runs are dropped and everything runs again
    fresh = CliRunner().invoke(main, args)
    assert fresh.exit_code == 0, fresh.output
    pd.testing.assert_frame_equal(pd.read_csv(out / "runs.csv"), table)


def test_an_unreachable_scheduler_is_one_line_error(tmp_path):
    pytest.importorskip("distributed")
    result = CliRunner().invoke(
        main,
        ["sweep", "--speed", "50", "--out", str(tmp_path), "--scheduler", "tcp://127.0.0.1:9"],
    )
    assert result.exit_code == 1
    assert "Dask scheduler" in result.output and "Traceback" not in result.output


# -- sweeps ---------------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    start=st.floats(0.0, 200.0),
    span=st.floats(0.0, 150.0),
    step=st.floats(0.1, 50.0),
)
def test_a_range_axis_holds_its_ends_and_steps(start, span, step):
    values = parse_axis("speed", f"{start!r}:{start + span!r}:{step!r}")
    assert values[0] == pytest.approx(start, abs=1e-9)  # values are rounded to 1e-10
    assert len(values) == math.floor(span / step + 1e-9) + 1
    assert np.allclose(np.diff(values), step) and values[-1] <= start + span + 1e-6


@pytest.mark.parametrize(
    "text, match",
    [("40:30:2", "stop >= start"), ("40:90:0", "step > 0"), ("fast", "expected"), ("400", "outside")],
)
def test_bad_axes_are_named(text, match):
    with pytest.raises(SweepError, match=match):
        parse_axis("speed", text)


def test_the_grid_is_the_product_of_its_axes():
    runs = grid({"speed": (40.0, 50.0, 60.0), "amplitude": (100.0, 200.0), "friction": (0.8, 1.0)})
    assert len(runs) == 12 and [r.index for r in runs] == list(range(12))
    assert {(r.speed_kmh, r.amplitude_deg, r.friction) for r in runs} == {
        (s, a, f) for s in (40.0, 50.0, 60.0) for a in (100.0, 200.0) for f in (0.8, 1.0)
    }
    assert all(r.bank_deg == 0.0 and math.isnan(r.cg_height_m) for r in runs)


def test_monte_carlo_draws_repeat_run_by_run(tmp_path):
    path = tmp_path / "mc.toml"
    path.write_text(
        "seed = 5\n[speed]\ndistribution = 'uniform'\nlow = 40\nhigh = 90\n"
        "[cg_height]\ndistribution = 'normal'\nmean = 0.75\nsd = 0.03\n"
        "[friction]\ndistribution = 'triangular'\nlow = 0.8\nmode = 1.0\nhigh = 1.0\n"
    )
    d = read_distributions(path)
    few, many = monte_carlo(d, 3), monte_carlo(d, 200)
    assert few == many[:3]  # a run's draw does not depend on how many runs there are
    speeds = np.array([r.speed_kmh for r in many])
    assert speeds.min() >= 40 and speeds.max() <= 90 and abs(speeds.mean() - 65) < 3
    assert abs(np.mean([r.cg_height_m for r in many]) - 0.75) < 0.01
    path.write_text("[speed]\ndistribution = 'lognormal'\n")
    with pytest.raises(SweepError, match="distribution"):
        read_distributions(path)


def test_sweep_command_writes_the_envelope(tmp_path):
    out = tmp_path / "sw"
    args = ["sweep", "--vehicle", "tall_suv", "--maneuver", "fishhook", "--speed", "40:100:30"]
    result = CliRunner().invoke(main, [*args, "--amplitude", "150,300", "--out", str(out), "--workers", "1"])
    assert result.exit_code == 0, result.output
    table = pd.read_csv(out / "sweep.csv")
    assert len(table) == 6 and (out / "envelope.png").exists()
    for _, runs in table.groupby("amplitude_deg"):
        ltr = runs.sort_values("speed_kmh")["peak_abs_ltr"].to_numpy()
        assert np.all(np.diff(ltr) >= -0.02)  # load transfer grows with speed
    # a rollover is a lift that went on: never one without the other, and the lift first
    rolled = table[table["rollover"]]
    assert rolled["two_wheel_lift"].all() and (rolled["two_wheel_lift_s"] < rolled["rollover_s"]).all()
    assert table["rollover"].any() and not table["rollover"].all()
    assert np.allclose(table.loc[table["two_wheel_lift"], "peak_abs_ltr"], 1.0)
