"""``rollover run`` and the outputs of every command: nothing half-written, no blind result,
a black box that survives SIGKILL (issue 15)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.io.tables import OutputDir, TableWriter, atomic_write, write_table
from rollover.monitor import read_black_box

SRC = Path(__file__).resolve().parents[1] / "src"
CHANNELS = ("ay", "yaw_rate", "roll_rate", "susp_fl", "susp_fr", "susp_rr", "susp_rl", "tilt", "handwheel")


def straight_drive(n: int, seed: int = 1, vx: float = 20.0, drop=()) -> pd.DataFrame:
    """A straight drive at 100 Hz with sensor noise (so no channel reads stuck)."""
    rng = np.random.default_rng(seed)
    df = pd.DataFrame({"t": np.arange(n) * 0.01, "meas_vx": vx + 0.01 * rng.standard_normal(n)})
    for c in CHANNELS:
        df[f"meas_{c}"] = 1e-3 * rng.standard_normal(n)
    return df.drop(columns=[f"meas_{c}" for c in drop])


@pytest.fixture
def runner():
    return CliRunner()


def _run(runner, log: Path, out: Path, *extra):
    return runner.invoke(
        main, ["run", str(log), "--vehicle", "thesis", "--out", str(out), "--no-plot", *extra]
    )


def _leftovers(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def test_a_log_without_the_needed_channels_is_refused_before_out_exists(runner, tmp_path):
    log = tmp_path / "sparse.csv"
    straight_drive(200, drop=("yaw_rate", "roll_rate", "handwheel")).to_csv(log, index=False)
    out = tmp_path / "a" / "b"
    res = _run(runner, log, out)
    assert res.exit_code == 1
    assert "meas_yaw_rate" in res.output and "meas_roll_rate" in res.output and "meas_handwheel" in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "a").exists()


def test_allow_degraded_runs_and_marks_every_row_and_the_summary(runner, tmp_path):
    log = tmp_path / "sparse.csv"
    straight_drive(200, drop=("roll_rate",)).to_csv(log, index=False)
    out = tmp_path / "o"
    res = _run(runner, log, out, "--allow-degraded", "--json")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["degraded"] is True and summary["degraded_channels"] == ["roll_rate"]
    assert summary["degraded_samples"] == 200
    assert "warning" in res.stderr and "meas_roll_rate" in res.stderr
    table = pd.read_csv(out / "monitor.csv")
    assert table["degraded"].all()


def test_a_finished_run_keeps_one_table_and_a_black_box_means_it_stopped_early(runner, tmp_path):
    """monitor.csv is the result; blackbox.csv is the record of a run that did not finish.

    Before issue 26 a finished run left both, byte for byte the same.
    """
    log = tmp_path / "drive.csv"
    straight_drive(300).to_csv(log, index=False)
    out = tmp_path / "o"
    (out).mkdir()
    (out / "blackbox.csv").write_text("t\n0\n")  # an earlier run's, killed
    res = _run(runner, log, out)
    assert res.exit_code == 0, res.output
    assert not (out / "blackbox.csv").exists()
    assert len(pd.read_csv(out / "monitor.csv")) == 300
    assert "blackbox.csv" not in res.output


def test_a_channel_never_healthy_is_refused_and_leaves_only_the_black_box(runner, tmp_path):
    df = straight_drive(300)
    df["meas_ay"] = 45.0  # beyond the accelerometer's range from the first sample: never healthy
    log = tmp_path / "stuck.csv"
    df.to_csv(log, index=False)
    out = tmp_path / "o"
    res = _run(runner, log, out)
    assert res.exit_code == 1
    assert "never healthy" in res.output and "meas_ay" in res.output
    assert _leftovers(tmp_path) == ["o", "o/blackbox.csv", "stuck.csv"]
    assert len(read_black_box(out / "blackbox.csv")) == 300


@pytest.mark.parametrize(
    ("vx", "words"), [(-15.0, "negative for the whole log"), (200.0, "implausible for the whole log")]
)
def test_an_implausible_speed_for_the_whole_log_is_an_error(runner, tmp_path, vx, words):
    log = tmp_path / "slip.csv"
    df = straight_drive(200, vx=vx)
    df.to_csv(log, index=False)
    # 200 m/s is also caught by the log reader's unit-slip check; go through the library
    from rollover.io.logs import normalise
    from rollover.jobs.log_run import BlindRunError, run_log
    from rollover.vehicle.record import load_vehicle

    chunk = normalise(df.assign(meas_vx=df["meas_vx"].clip(upper=100.0)))
    with pytest.raises(BlindRunError, match=words):
        run_log([chunk], load_vehicle("thesis"), tmp_path / "lib", black_box=False)
    assert not (tmp_path / "lib").exists()
    if vx < 0:
        res = _run(runner, log, tmp_path / "o", "--no-black-box")
        # the log's plausibility check (issue 26) refuses it first, naming the sign
        assert res.exit_code == 1 and "meas_vx" in res.output and "sign = -1" in res.output
        assert not (tmp_path / "o").exists()


def test_a_bad_line_late_in_the_log_leaves_no_partial_output(runner, tmp_path):
    log = tmp_path / "late.csv"
    df = straight_drive(6000).astype(object)
    df.loc[5500, "meas_ay"] = "oops"
    df.to_csv(log, index=False)
    res = _run(runner, log, tmp_path / "o", "--no-black-box")
    assert res.exit_code == 1 and "oops" in res.output
    assert _leftovers(tmp_path) == ["late.csv"]


def test_ctrl_c_mid_run_leaves_no_partial_output(runner, tmp_path, monkeypatch):
    import rollover.jobs.log_run

    calls = {"n": 0}
    real = rollover.jobs.log_run.run_over

    def interrupted(monitor, log):
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        real(monitor, log)

    monkeypatch.setattr("rollover.jobs.log_run.run_over", interrupted)
    log = tmp_path / "drive.csv"
    straight_drive(500).to_csv(log, index=False)
    res = _run(runner, log, tmp_path / "deep" / "o")
    assert res.exit_code == 130
    # the black box keeps the two seconds done; nothing else, no temporary file
    assert _leftovers(tmp_path) == ["deep", "deep/o", "deep/o/blackbox.csv", "drive.csv"]
    assert len(read_black_box(tmp_path / "deep" / "o" / "blackbox.csv")) == 200


def test_atomic_write_keeps_the_old_file_and_removes_what_it_created(tmp_path):
    target = tmp_path / "x.csv"
    target.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_write(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old\n" and _leftovers(tmp_path) == ["x.csv"]
    with pytest.raises(KeyboardInterrupt), atomic_write(tmp_path / "new" / "deeper" / "f.png") as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt
    assert _leftovers(tmp_path) == ["x.csv"]
    write_table(pd.DataFrame({"a": [1.0]}), tmp_path / "t" / "a.parquet")
    assert pd.read_parquet(tmp_path / "t" / "a.parquet")["a"].tolist() == [1.0]


def test_table_writer_and_output_dir_discard_on_error(tmp_path):
    with pytest.raises(ValueError), TableWriter(tmp_path / "n" / "big.parquet") as w:
        w.write(pd.DataFrame({"a": [1.0, 2.0]}))
        raise ValueError("late failure")
    assert _leftovers(tmp_path) == []
    with pytest.raises(ValueError), OutputDir(tmp_path / "d") as od:
        od.stage("a.json").write_text("{}")
        raise ValueError("x")
    assert _leftovers(tmp_path) == []
    with OutputDir(tmp_path / "d") as od:
        od.stage("a.json").write_text("{}")
        assert not (tmp_path / "d" / "a.json").exists()
    assert _leftovers(tmp_path) == ["d", "d/a.json"]


def test_simulate_with_a_bad_out_suffix_creates_nothing(runner, tmp_path):
    res = runner.invoke(
        main,
        ["simulate", "--duration", "0.5", "--out", str(tmp_path / "s" / "x.txt")],
    )
    assert res.exit_code in (1, 2) and ".csv or .parquet" in res.output
    assert _leftovers(tmp_path) == []


def _child_script(log: Path, out: Path, marks: Path) -> str:
    # the child records the time of every sample it has processed, unbuffered, so the test
    # knows how far it got when it was killed
    return f"""
import os, sys
sys.path.insert(0, {str(SRC)!r})
import rollover.monitor.core as core
fd = os.open({str(marks)!r}, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
real = core.RolloverMonitor.update
def update(self, t, z, inputs=None):
    status = real(self, t, z, inputs)
    os.write(fd, f"{{t:.2f}}\\n".encode())
    return status
core.RolloverMonitor.update = update
from rollover.cli import main
main(["run", {str(log)!r}, "--vehicle", "thesis", "--out", {str(out)!r}, "--no-plot"])
"""


def test_the_black_box_survives_sigkill_losing_at_most_one_second(tmp_path):
    log = tmp_path / "long.csv"
    straight_drive(30000).to_csv(log, index=False)
    out, marks = tmp_path / "o", tmp_path / "marks.txt"
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    child = subprocess.Popen([sys.executable, "-c", _child_script(log, out, marks)], env=env)
    box = out / "blackbox.csv"
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline:
            if box.exists() and box.stat().st_size > 200_000:  # a few seconds of samples in
                break
            assert child.poll() is None, "the run ended before it could be killed"
            time.sleep(0.05)
        time.sleep(0.37)  # somewhere between two flushes
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == -signal.SIGKILL
    processed = float(marks.read_text().split()[-1])
    table = read_black_box(box)
    n = len(table)
    assert n > 100
    # a complete prefix of the log, sample by sample, no row cut or invented
    np.testing.assert_allclose(table["t"].to_numpy(), np.arange(n) * 0.01, atol=1e-9)
    assert table.notna().all().all()
    assert processed - table["t"].iloc[-1] <= 1.0 + 1e-9
    # the outputs that are renamed at the end were never there
    assert not (out / "monitor.csv").exists() and not (out / "summary.json").exists()
