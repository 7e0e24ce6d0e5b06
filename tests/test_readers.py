"""Other loggers' files: MDF4, CAN traces + DBC, ROS 2 bags, the signal map and the aligner
(issue 15). The tests write their own files from the bundled simulated drive."""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.io.logs import LogError
from rollover.io.readers import Aligner, Signal, SignalMap, kind_of, load_signal_map, open_log
from rollover.jobs.log_run import read_sample, run_log
from rollover.units import GRAVITY
from rollover.vehicle.record import load_vehicle

sys.path.insert(0, str(Path(__file__).parent))
import _log_writers as W  # noqa: E402

DT = 0.01  # the drive's sample period [s]


@pytest.fixture(scope="module")
def drive():
    return read_sample()


@pytest.fixture(scope="module")
def files(drive, tmp_path_factory):
    d = tmp_path_factory.mktemp("loggers")
    out = {"csv": (d / "drive.csv", None, None)}
    drive.to_csv(d / "drive.csv", index=False)
    out["mdf4"] = (W.write_mdf(drive, d / "drive.mf4"), W.mdf_signal_map(d / "mdf.toml"), None)
    out["mdf3"] = (W.write_mdf(drive, d / "drive.mdf", version="3.30"), d / "mdf.toml", None)
    dbc = d / "car.dbc"
    dbc.write_text(W.dbc_text())
    can_map = W.can_signal_map(d / "can.toml")
    for suffix in ("asc", "blf", "log", "trc"):
        out[suffix] = (W.write_can(drive, d / f"drive.{suffix}"), can_map, dbc)
    bag_map = W.bag_signal_map(d / "bag.toml")
    out["bag"] = (W.write_bag(drive, d / "bag"), bag_map, None)
    out["mcap"] = (W.write_bag(drive, d / "bag_mcap", storage="mcap"), bag_map, None)
    return out


@pytest.fixture(scope="module")
def alerts(files, tmp_path_factory):
    suv = load_vehicle("tall_suv")
    out = {}
    for kind, (log, signals, dbc) in files.items():
        stream = open_log(log, signals, dbc, chunk_rows=97)  # odd chunks: boundaries everywhere
        d = tmp_path_factory.mktemp(kind)
        summary, series = run_log(stream, suv, d, black_box=False)
        t0 = series["t"][0]
        out[kind] = {k: summary[k] - t0 for k in ("first_caution_s", "first_warning_s")}
        out[kind]["samples"] = summary["samples"]
        out[kind]["sensor_set"] = summary["sensor_set"]
    return out


@pytest.mark.parametrize("kind", ["mdf4", "mdf3", "asc", "blf", "log", "trc", "bag", "mcap"])
def test_the_same_drive_from_every_logger_gives_the_same_alerts_within_one_sample(alerts, kind):
    ref = alerts["csv"]
    got = alerts[kind]
    assert ref["first_warning_s"] is not None  # the sample drive tips up: there is something to match
    for key in ("first_caution_s", "first_warning_s"):
        assert abs(got[key] - ref[key]) <= DT + 1e-9, (kind, key, got[key], ref[key])
    assert abs(got["samples"] - ref["samples"]) <= 1
    assert got["sensor_set"] == "full"


def test_the_mdf_reader_converts_units_frame_and_rates(files, drive):
    log, signals, _ = files["mdf4"]
    stream = open_log(log, signals)
    df = pd.concat(list(stream), ignore_index=True)
    n = len(drive)
    assert len(df) == n and stream.kind == "mdf"
    # 100 Hz channels land exactly on the clock: only the float round trip remains
    for column in ("meas_ay", "meas_yaw_rate", "meas_roll_rate", "meas_handwheel", "meas_susp_fl"):
        np.testing.assert_allclose(df[column], drive[column], atol=1e-9, err_msg=column)
    # the 50 Hz speed is interpolated between its samples: exact on them, between on the others
    np.testing.assert_allclose(df["meas_vx"].iloc[::2], drive["meas_vx"].iloc[::2], atol=1e-9)
    mid = 0.5 * (drive["meas_vx"].to_numpy()[:-2:2] + drive["meas_vx"].to_numpy()[2::2])
    np.testing.assert_allclose(df["meas_vx"].to_numpy()[1:-1:2], mid, atol=1e-9)
    rep = stream.report["channels"]["meas_vx"]
    assert rep["median_dt_s"] == pytest.approx(0.02) and rep["gap_ticks"] == 0


def test_the_cli_runs_and_converts_a_can_trace(files, tmp_path, drive):
    log, signals, dbc = files["blf"]
    runner = CliRunner()
    res = runner.invoke(
        main,
        [
            "run",
            str(log),
            "--vehicle",
            "tall_suv",
            "--signals",
            str(signals),
            "--dbc",
            str(dbc),
            "--out",
            str(tmp_path / "r"),
            "--no-plot",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["first_warning_s"] is not None
    res = runner.invoke(
        main,
        [
            "convert",
            str(log),
            "--signals",
            str(signals),
            "--dbc",
            str(dbc),
            "--out",
            str(tmp_path / "c.parquet"),
        ],
    )
    assert res.exit_code == 0, res.output
    back = pd.read_parquet(tmp_path / "c.parquet")
    assert len(back) == len(drive)
    np.testing.assert_allclose(back["meas_ay"].iloc[:5], drive["meas_ay"].iloc[:5], atol=2e-6)


def test_a_can_trace_without_a_dbc_or_a_bag_without_a_map_is_a_one_line_error(files, tmp_path):
    runner = CliRunner()
    for args, words in (
        ([str(files["asc"][0]), "--signals", str(files["asc"][1])], "needs a DBC"),
        ([str(files["bag"][0])], "needs a signal map"),
        ([str(files["asc"][0]), "--signals", str(files["asc"][1]), "--map", "meas_ay=x"], "--map"),
    ):
        res = runner.invoke(main, ["run", *args, "--out", str(tmp_path / "o")])
        assert res.exit_code == 1 and words in res.output and "Traceback" not in res.output
        assert not (tmp_path / "o").exists()


def test_kind_of_picks_the_reader_by_file_type(files, tmp_path):
    assert [kind_of(files[k][0]) for k in ("csv", "mdf4", "asc", "bag")] == ["table", "mdf", "can", "bag"]
    odd = tmp_path / "x.xyz"
    odd.write_text("")
    with pytest.raises(LogError, match="unknown log type"):
        kind_of(odd)
    with pytest.raises(LogError, match="not a ROS 2 bag"):
        kind_of(tmp_path)


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ('[signals.meas_ay]\nchannel = "A"\nunit = "furlong"', "unit must be one of the units"),
        ('[signals.meas_zz]\nchannel = "A"', "unknown column"),
        ('[signals.meas_ay]\nchannel = "A"\nsign = 2', "sign must be"),
        ('[signals.meas_ay]\nchannel = "A"\ncode = "import os"', "unknown key"),
        ('[frame]\nimu = "nwu"\n[signals.meas_ay]\nchannel = "A"', "imu must be"),
        ('[clock]\nrate_hz = -1\n[signals.meas_ay]\nchannel = "A"', "positive"),
        ('[clock]\nalign = "cubic"\n[signals.meas_ay]\nchannel = "A"', "interpolate or hold"),
        ("[frame]\n", "no [signals"),
        ("signals = 3", "must be a table"),
        ("[signals.meas_ay\n", "not valid TOML"),
    ],
)
def test_a_bad_signal_map_is_a_one_line_error(tmp_path, text, words):
    path = tmp_path / "map.toml"
    path.write_text(text)
    with pytest.raises(LogError, match=re.escape(words)) as info:
        load_signal_map(path)
    assert "\n" not in str(info.value)


def test_frd_flips_the_lateral_and_yaw_axes_only():
    m = SignalMap.from_dict(
        {
            "frame": {"imu": "frd"},
            "signals": {
                "meas_ay": {"channel": "a", "unit": "g"},
                "meas_yaw_rate": {"channel": "r", "unit": "deg/s", "sign": -1},
                "meas_roll_rate": {"channel": "p"},
            },
        }
    )
    assert m.signals["meas_ay"].factor == pytest.approx(-GRAVITY)
    assert m.signals["meas_yaw_rate"].factor == pytest.approx(math.pi / 180)  # frd flip then sign -1
    assert m.signals["meas_roll_rate"].factor == 1.0


def _aligned(aligner, pieces):
    out = []
    for column, t, v, watermark in pieces:
        aligner.push(column, np.asarray(t, float), np.asarray(v, float))
        out += list(aligner.emit(watermark))
    aligner.finish()
    out += list(aligner.emit(math.inf, final=True))
    return pd.concat(out, ignore_index=True)


def test_the_aligner_interpolates_holds_and_leaves_gaps_empty():
    fast = Signal("meas_ay", "a")
    held = Signal("meas_handwheel", "h", align="hold", rate_hz=10.0)
    aligner = Aligner([fast, held], rate_hz=100.0, chunk_rows=7)
    t = np.arange(0, 1.0001, 0.01)
    keep = (t < 0.3) | (t > 0.6)  # a 0.3 s gap in the fast channel
    th = np.arange(0, 1.0001, 0.1)
    df = _aligned(
        aligner,
        [("meas_ay", t[keep], 2 * t[keep], 0.0), ("meas_handwheel", th, th, 0.5), ("meas_ay", [], [], 1.0)],
    )
    assert len(df) == 101
    np.testing.assert_allclose(df["t"], t, atol=1e-12)
    gap = (df["t"] > 0.295) & (df["t"] < 0.605)
    assert df.loc[gap, "meas_ay"].isna().all()
    np.testing.assert_allclose(df.loc[~gap, "meas_ay"], 2 * df.loc[~gap, "t"], atol=1e-12)
    # held: the last 10 Hz sample at or before the tick, never a blend
    np.testing.assert_allclose(df["meas_handwheel"], np.floor(df["t"] * 10 + 1e-9) / 10, atol=1e-12)
    rep = aligner.report
    assert rep["meas_ay"]["gap_ticks"] == int(gap.sum()) == 31 and rep["meas_handwheel"]["gap_ticks"] == 0


def test_the_aligner_drops_duplicated_and_backward_samples_and_measures_jitter():
    aligner = Aligner([Signal("meas_ay", "a")], rate_hz=100.0)
    rng = np.random.default_rng(3)
    t = np.arange(0, 2, 0.01) + rng.uniform(-1e-3, 1e-3, 200)
    t = np.concatenate([t[:50], t[49:51], t[40:45], t[51:]])  # a duplicate, a step back
    df = _aligned(aligner, [("meas_ay", t, np.ones_like(t), math.inf)])
    rep = aligner.report["meas_ay"]
    assert rep["dropped_samples"] == 6
    assert 3e-4 < rep["jitter_s"] < 1.5e-3
    assert np.all(np.diff(df["t"]) > 0) and df["meas_ay"].notna().all()


def _imu_mdf(path: Path, t, acc_body, w_body, roll, pitch, yaw, lever=(0.0, 0.0, 0.0), extra=None):
    """Write the body-frame IMU as a sensor turned by (roll, pitch, yaw) would read it."""
    from asammdf import MDF
    from asammdf import Signal as MdfSignal

    from rollover.io.readers.mounting import rotation

    rot = rotation(roll, pitch, yaw)  # body <- sensor
    acc_s = acc_body @ rot  # (R^T v)^T = v^T R
    w_s = w_body @ rot
    names = ["AccX", "AccY", "AccZ", "GyrX", "GyrY", "GyrZ"]
    sigs = [MdfSignal(col, t, name=n) for n, col in zip(names, [*acc_s.T, *w_s.T], strict=True)]
    for name, values in (extra or {}).items():
        sigs.append(MdfSignal(values, t, name=name))
    mdf = MDF(version="4.10")
    mdf.append(sigs)
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def _imu_map(path: Path, mounting: str, extra: str = "") -> Path:
    cols = zip(
        ["imu_ax", "imu_ay", "imu_az", "imu_roll_rate", "imu_pitch_rate", "imu_yaw_rate"],
        ["AccX", "AccY", "AccZ", "GyrX", "GyrY", "GyrZ"],
        strict=True,
    )
    body = "".join(f'[signals.{c}]\nchannel = "{n}"\n' for c, n in cols)
    path.write_text(f"[clock]\nrate_hz = 100\n[mounting]\n{mounting}\n{body}{extra}")
    return path


def test_a_turned_imu_with_a_lever_arm_reads_the_body_motion_at_the_cg(tmp_path):
    t = np.arange(0, 4, 0.01)
    w_body = np.stack([0.3 * np.sin(2 * t), 0.05 * np.cos(3 * t), 0.4 * np.sin(1.5 * t)], axis=1)
    w_dot = np.stack([0.6 * np.cos(2 * t), -0.15 * np.sin(3 * t), 0.6 * np.cos(1.5 * t)], axis=1)
    a_cg = np.stack([0.5 * np.sin(t), 4.0 * np.sin(1.5 * t), GRAVITY + 0.2 * np.cos(2 * t)], axis=1)
    r = np.array([0.8, -0.3, 0.5])
    a_point = a_cg + np.cross(w_dot, r) + np.cross(w_body, np.cross(w_body, r))
    log = _imu_mdf(tmp_path / "imu.mf4", t, a_point, w_body, *np.radians([5.0, -3.0, 12.0]))
    smap = _imu_map(tmp_path / "m.toml", "rotation_deg = [5.0, -3.0, 12.0]\nlever_arm_m = [0.8, -0.3, 0.5]")
    stream = open_log(log, smap)
    df = pd.concat(list(stream), ignore_index=True)
    np.testing.assert_allclose(df["meas_roll_rate"], w_body[:, 0], atol=1e-9)
    np.testing.assert_allclose(df["meas_yaw_rate"], w_body[:, 2], atol=1e-9)
    # the lever arm's correction differences the rates backwards: an error of order w'' dt |r|
    np.testing.assert_allclose(df["meas_ay"].iloc[1:], a_cg[1:, 1], atol=0.01)
    assert "imu_ax" not in df.columns
    assert stream.report["mounting"]["yaw_deg"] == pytest.approx(12.0)


def test_the_mounting_is_calibrated_from_the_first_still_and_straight_segments(tmp_path):
    t = np.arange(0, 6, 0.01)
    n = t.size
    rng = np.random.default_rng(5)
    acc = np.zeros((n, 3))
    acc[:, 2] = GRAVITY
    acc[(t >= 2) & (t < 3), 0] = 2.0  # a straight start: 2 m/s^2 forward
    w = np.zeros((n, 3))
    turn = t >= 3.5
    w[turn, 2] = 0.3
    acc[turn, 1] = 0.3 * 15.0
    acc += 0.01 * rng.standard_normal((n, 3))
    vx = np.concatenate([np.zeros(200), np.linspace(0, 2, 100), np.full(n - 300, 2.0)])
    log = _imu_mdf(tmp_path / "cal.mf4", t, acc, w, *np.radians([3.0, -2.0, 25.0]), extra={"Speed": vx})
    smap = _imu_map(tmp_path / "m.toml", "calibrate = true", '[signals.meas_vx]\nchannel = "Speed"\n')
    stream = open_log(log, smap)
    df = pd.concat(list(stream), ignore_index=True)
    rep = stream.report["mounting"]
    assert rep["roll_deg"] == pytest.approx(3.0, abs=0.05)
    assert rep["pitch_deg"] == pytest.approx(-2.0, abs=0.05)
    assert rep["yaw_deg"] == pytest.approx(25.0, abs=0.3)
    assert "acceleration" in rep["yaw_from"]
    np.testing.assert_allclose(df["meas_yaw_rate"][t >= 3.6], 0.3, atol=0.002)
    np.testing.assert_allclose(df["meas_ay"][t >= 3.6], 4.5, atol=0.1)


def test_a_mounting_needs_the_whole_raw_imu_and_a_still_second(tmp_path):
    with pytest.raises(LogError, match="all six"):
        SignalMap.from_dict({"mounting": {"calibrate": True}, "signals": {"imu_ax": {"channel": "a"}}})
    with pytest.raises(LogError, match="either rotation_deg or calibrate"):
        SignalMap.from_dict(
            {
                "mounting": {"calibrate": True, "rotation_deg": [0, 0, 0]},
                "signals": {
                    c: {"channel": c}
                    for c in ("imu_ax", "imu_ay", "imu_az", "imu_roll_rate", "imu_pitch_rate", "imu_yaw_rate")
                },
            }
        )
    t = np.arange(0, 3, 0.01)
    moving = np.stack([np.sin(t), np.cos(t), GRAVITY + np.sin(3 * t)], axis=1)
    log = _imu_mdf(tmp_path / "busy.mf4", t, moving, 0.1 + 0 * moving, 0.0, 0.0, 0.0)
    with pytest.raises(LogError, match="no still second"):
        list(open_log(log, _imu_map(tmp_path / "m.toml", "calibrate = true")))


def test_convert_json_follows_the_key_rule_and_reports_the_channels(files, tmp_path):
    from test_cli_conventions import key_problems

    log, signals, _ = files["mdf4"]
    res = CliRunner().invoke(
        main, ["convert", str(log), "--signals", str(signals), "--out", str(tmp_path / "c.csv"), "--json"]
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert key_problems(doc) == []
    assert doc["clock_rate_per_s"] == 100 and doc["channels"]["meas_vx"]["median_dt_s"] == pytest.approx(0.02)
