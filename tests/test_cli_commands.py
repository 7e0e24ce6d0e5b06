"""The commands a new user tries first: cases, python -m, a car at rest, a quiet log, Ctrl-C."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _env() -> dict:
    return {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", "")}


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


@pytest.fixture(scope="module")
def quiet_log(tmp_path_factory):
    """A gentle constant steer at 60 km/h, with sensors: nothing happens."""
    path = tmp_path_factory.mktemp("quiet") / "quiet.csv"
    res = CliRunner().invoke(
        main,
        [
            "simulate",
            "--maneuver",
            "constant",
            "--amplitude",
            "20",
            "--speed",
            "60",
            "--duration",
            "3",
            "--record-every",
            "10",
            "--sensors",
            "--out",
            str(path),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["two_wheel_lift_s"] is None
    return path


def test_cases_json_lists_each_case_and_system(runner, tmp_path):
    res = runner.invoke(main, ["cases", "--case", "I", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)
    assert [(r["case"], r["system"]) for r in rows] == [("I", "thesis"), ("I", "ours")]
    for r in rows:
        for key in ("case", "system", "rolled_over", "predicted", "verdict", "estimation_rms_deg"):
            assert key in r
        # Case I: no rollover, and both systems say so (thesis ch. 5)
        assert r["rolled_over"] is False and r["predicted"] is False and r["verdict"] == "correct"
        assert r["rollover_s"] is None
    assert (tmp_path / "cases.csv").exists() and (tmp_path / "case_I.png").stat().st_size > 10_000
    human = runner.invoke(main, ["cases", "--case", "I"])
    assert human.exit_code == 0 and "correct" in human.stdout and "[deg]" in human.stdout


def test_python_dash_m_rollover_is_the_command():
    res = subprocess.run(
        [sys.executable, "-m", "rollover", "--help"], capture_output=True, text=True, env=_env(), timeout=120
    )
    assert res.returncode == 0, res.stderr
    assert "Usage: rollover" in res.stdout
    for command in ("run", "cases", "simulate", "estimate", "evaluate", "vehicle"):
        assert f"  {command}" in res.stdout
    assert "..." not in res.stdout.split("Commands:")[1]  # no cut short help
    res = subprocess.run(
        [sys.executable, "-m", "rollover.cli", "vehicles", "--json"],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    assert any(r["name"] == "thesis" for r in json.loads(res.stdout))


def test_a_car_at_rest_stays_at_rest(runner, tmp_path):
    out = tmp_path / "rest.csv"
    args = ["simulate", "--maneuver", "constant", "--amplitude", "0", "--speed", "0", "--duration", "10"]
    res = runner.invoke(main, [*args, "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["speed_kmh"] == 0 and s["duration_s"] == pytest.approx(10.0)
    assert abs(s["peak_roll_deg"]) < 1e-3 and s["peak_abs_ltr"] < 1e-3
    assert s["first_wheel_lift_s"] is None and s["rollover_s"] is None
    df = pd.read_csv(out)
    # static equilibrium: no speed picked up, no roll, no yaw
    assert df["vx"].abs().max() < 1e-3
    assert df["roll"].abs().max() < 1e-5 and df["yaw_rate"].abs().max() < 1e-6
    assert df["handwheel"].abs().max() == 0.0
    human = runner.invoke(main, args)
    assert human.exit_code == 0 and "constant steer 0.0 deg" in human.stdout


@pytest.mark.parametrize("maneuver", ["step", "fishhook", "ramp"])
def test_amplitude_zero_drives_straight(runner, maneuver):
    res = runner.invoke(
        main,
        [
            "simulate",
            "--maneuver",
            maneuver,
            "--amplitude",
            "0",
            "--speed",
            "80",
            "--duration",
            "2",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert abs(s["peak_roll_deg"]) < 1e-3 and s["peak_ay_m_s2"] < 1e-3
    assert s["speed_kmh"] == pytest.approx(80.0)


@pytest.mark.parametrize("builder", ["step_steer", "constant_steer", "j_turn", "sine_with_dwell", "fishhook"])
def test_the_library_builders_take_amplitude_zero_and_refuse_negative(builder):
    from rollover.maneuvers import standard as M

    man = getattr(M, builder)(0.0)
    assert np.all(man.steer[1] == 0.0) and np.all(man.steer_after[1] == 0.0)
    assert np.all(np.diff(man.steer[0]) > 0)
    with pytest.raises(M.ManeuverError, match="amplitude"):
        getattr(M, builder)(-0.1)


def test_run_on_a_quiet_log_is_warning_free(runner, quiet_log, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = runner.invoke(
            main, ["run", str(quiet_log), "--vehicle", "thesis", "--out", str(tmp_path / "run"), "--json"]
        )
    assert res.exit_code == 0, res.output
    assert res.exception is None
    assert "Warning" not in res.stderr
    s = json.loads(res.stdout)
    assert s["first_warning_s"] is None and s["two_wheel_lift_s"] is None and s["lead_time_warning_s"] is None
    assert (tmp_path / "run" / "monitor.png").stat().st_size > 10_000


def test_run_on_a_quiet_log_under_python_w_error(quiet_log, tmp_path):
    res = subprocess.run(
        [
            sys.executable,
            "-W",
            "error",
            "-m",
            "rollover",
            "run",
            str(quiet_log),
            "--vehicle",
            "thesis",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    assert "Warning" not in res.stderr and "Traceback" not in res.stderr
    assert "first warning" in res.stdout


def test_the_quiet_figure_says_what_it_cannot_draw(quiet_log, tmp_path, sedan):
    from rollover.io.logs import iter_log
    from rollover.jobs.log_run import run_log
    from rollover.plotting.monitor import monitor_figure

    summary, series = run_log(iter_log(quiet_log), sedan, tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fig = monitor_figure(series, summary)
    texts = [t.get_text() for ax in fig.axes for t in ax.texts]
    assert any("nothing to draw" in t and "fan" in t for t in texts)
    assert any("nothing to draw" in t and "horizon" in t for t in texts)
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_ctrl_c_exits_130(runner, monkeypatch):
    import rollover.vehicle.record

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(rollover.vehicle.record, "load_vehicle", interrupted)
    res = runner.invoke(main, ["vehicle", "show", "thesis"])
    assert res.exit_code == 130
    assert "interrupted" in res.stderr and "Traceback" not in res.output


def test_exit_codes_bad_option_2_bad_input_1(runner, tmp_path):
    assert runner.invoke(main, ["simulate", "--speed", "-50"]).exit_code == 2
    assert runner.invoke(main, ["simulate", "--no-such-option"]).exit_code == 2
    assert runner.invoke(main, ["simulate", "--vehicle", "no_such_car", "--duration", "1"]).exit_code == 1
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    assert runner.invoke(main, ["run", str(empty), "--out", str(tmp_path / "o")]).exit_code == 1


def test_tilt_table_reports_the_bank_at_lift(runner):
    res = runner.invoke(main, ["simulate", "--maneuver", "tilt-table", "--rate", "3", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["two_wheel_lift_s"] is not None
    assert 0 < abs(s["bank_at_two_wheel_lift_deg"]) < 60
    assert math.isclose(
        abs(s["bank_at_two_wheel_lift_deg"]), 3.0 * (s["two_wheel_lift_s"] - 1.0), rel_tol=0.05
    )
