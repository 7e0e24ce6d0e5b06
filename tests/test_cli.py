"""The command line: outputs, round trips and clear errors on bad input."""

from __future__ import annotations

import json

import pandas as pd
import pytest
from click.testing import CliRunner

from rollover import load_vehicle
from rollover.cli import main

REQUIRED_COLUMNS = [
    "t",
    "x",
    "y",
    "vx",
    "vy",
    "ay",
    "yaw",
    "yaw_rate",
    "roll",
    "roll_rate",
    "pitch",
    "steer",
    "fz_fl",
    "fz_fr",
    "fz_rr",
    "fz_rl",
    "ltr",
    "two_wheel_lift",
]


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


def test_simulate_writes_table_plot_and_json_summary(runner, tmp_path):
    out, plot = tmp_path / "run.parquet", tmp_path / "run.png"
    res = runner.invoke(
        main,
        [
            "simulate",
            "--maneuver",
            "fishhook",
            "--speed",
            "80",
            "--out",
            str(out),
            "--plot",
            str(plot),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    for key in (
        "peak_roll_deg",
        "peak_abs_ltr",
        "peak_ay_m_s2",
        "first_wheel_lift_s",
        "two_wheel_lift_s",
        "rollover_s",
    ):
        assert key in summary
    assert summary["two_wheel_lift_s"] is not None and summary["rollover_s"] is None
    df = pd.read_parquet(out)
    assert set(REQUIRED_COLUMNS) <= set(df.columns)
    assert plot.stat().st_size > 10_000


def test_simulate_csv_on_a_bank_and_a_human_summary(runner, tmp_path):
    out = tmp_path / "bank.csv"
    res = runner.invoke(
        main,
        [
            "simulate",
            "--maneuver",
            "constant",
            "--bank",
            "-25",
            "--speed",
            "90",
            "--duration",
            "3",
            "--out",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "peak roll" in res.output
    df = pd.read_csv(out)
    assert df["bank"].iloc[0] == pytest.approx(-25 * 3.141592653589793 / 180)


def test_vehicles_json_lists_track_cg_and_ssf(runner):
    res = runner.invoke(main, ["vehicles", "--json"])
    assert res.exit_code == 0
    rows = json.loads(res.stdout)
    thesis = next(r for r in rows if r["name"] == "thesis")
    assert thesis["default"] and thesis["track_m"] == 1.45 and thesis["cg_height_m"] == 0.7
    assert thesis["static_stability_factor"] == pytest.approx(1.45 / 1.4)


def test_vehicle_show_toml_is_what_vehicle_file_loads(runner, tmp_path):
    res = runner.invoke(main, ["vehicle", "show", "tall_suv", "--toml"])
    assert res.exit_code == 0
    path = tmp_path / "suv.toml"
    path.write_text(res.output)
    assert load_vehicle(path) == load_vehicle("tall_suv")
    res = runner.invoke(
        main,
        [
            "simulate",
            "--vehicle",
            str(path),
            "--maneuver",
            "step",
            "--amplitude",
            "30",
            "--duration",
            "2",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["vehicle"] == "tall_suv"
    res = runner.invoke(main, ["vehicle", "show"])
    assert res.exit_code == 0 and "thesis" in res.output


@pytest.mark.parametrize(
    "args,message",
    [
        (["--vehicle", "no_such_car"], "no preset or file named"),
        (["--speed", "-10"], "'--speed': must be in [0, 360] km/h, got -10 km/h"),
        (["--speed", "nan"], "must be finite"),
        (["--dt", "0.5"], "'--dt': must be in [1e-06, 0.02] s, got 0.5 s"),
        (["--amplitude", "-5"], "'--amplitude': must be in [0, 1080] deg, got -5 deg"),
        (["--amplitude", "inf"], "'--amplitude': must be finite, got inf deg"),
        (["--out", "x.txt"], "must end in .csv or .parquet"),
        (["--maneuver", "table"], "needs a CSV file"),
        (["--bank", "80"], "'--bank': must be in [-60, 60] deg, got 80 deg"),
    ],
)
def test_bad_input_gives_a_clear_error(runner, tmp_path, args, message):
    res = runner.invoke(main, ["simulate", "--duration", "1", *args])
    assert res.exit_code != 0
    assert message in res.output
    assert "Traceback" not in res.output


def test_broken_vehicle_file_is_named(runner, tmp_path):
    path = tmp_path / "broken.toml"
    text = load_vehicle("thesis").to_toml().replace("track_front = 1.45", "track_front = 0.0")
    path.write_text(text)
    res = runner.invoke(main, ["simulate", "--vehicle", str(path)])
    assert res.exit_code != 0
    assert f"{path}: [body] track_front must be a number in [0.5, 3.5], got 0.0" in res.output


@pytest.mark.parametrize(
    "content,message",
    [
        ("distance,bank_deg\n0,0\n100,abc\n", "non-numeric value at row 3"),
        ("distance,bank_deg\n0,0\n0,5\n", "strictly increasing"),
        ("x\n1\n", "needs a 'distance' or 'time' column"),
    ],
)
def test_bad_road_files_are_named(runner, tmp_path, content, message):
    road = tmp_path / "road.csv"
    road.write_text(content)
    res = runner.invoke(main, ["simulate", "--road", str(road), "--duration", "0.5"])
    assert res.exit_code != 0 and message in res.output


def test_rollover_angle_is_checked(runner):
    res = runner.invoke(main, ["simulate", "--rollover-angle", "-5", "--duration", "0.5"])
    assert res.exit_code == 2 and "'--rollover-angle': must be in (0, 90] deg, got -5 deg" in res.output
