"""Issue 26: a log is checked for what physics ties together before any result.

Each defect of the issue has a test here that fails without the fix: a clock in ms, a speed
in km/h, an acceleration in g, a unit of the wrong kind, a missing --vehicle, an absolute
clock. Correct logs (the bundled sample, simulated sensor logs of several maneuvers) must
pass without a single warning: a false positive is a defect too.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rollover.cli import main
from rollover.io.logs import LogError, PlausibilityError, iter_log, normalise, read_log
from rollover.io.plausibility import PlausibilityCheck, check_table
from rollover.io.readers import SignalMap, open_log
from rollover.io.unit_kinds import COLUMN_KINDS, UNIT_KINDS, allowed_units, unit_kind_problem
from rollover.jobs.log_run import read_sample
from rollover.units import GRAVITY, KMH

sys.path.insert(0, str(Path(__file__).parent))
import _fuzz_cases as F  # noqa: E402
import _log_writers as W  # noqa: E402

OURS = ["t", *(c for c in read_sample().columns if c.startswith("meas_"))]


@pytest.fixture(scope="module")
def sample() -> pd.DataFrame:
    return read_sample()[[*OURS, "roll", "ltr"]]


@pytest.fixture
def runner():
    return CliRunner()


def _write(df: pd.DataFrame, path: Path) -> Path:
    df.to_csv(path, index=False)
    return path


def _run(runner, log, *extra):
    return runner.invoke(main, ["run", str(log), *extra, "--no-plot", "--no-black-box", "--json"])


# --- units of the wrong kind -------------------------------------------------------------


@given(column=st.sampled_from(sorted(COLUMN_KINDS)), unit=st.sampled_from(sorted(UNIT_KINDS)))
def test_a_unit_is_refused_exactly_when_its_kind_is_not_the_columns(column, unit):
    problem = unit_kind_problem(column, unit)
    fits = UNIT_KINDS[unit] in ("any", COLUMN_KINDS[column])
    assert (problem is None) == fits
    if problem:
        assert column in problem and COLUMN_KINDS[column] in problem and unit in problem
        assert all(u in problem for u in allowed_units(COLUMN_KINDS[column]))


def test_unit_of_the_wrong_kind_is_a_bad_option(runner, tmp_path, sample):
    log = _write(sample, tmp_path / "log.csv")
    out = str(tmp_path / "o.csv")
    for args in (
        ["run", str(log), "--vehicle", "tall_suv"],
        ["estimate", str(log), "--vehicle", "tall_suv", "--out", out],
        ["estimate-cg", str(log), "--vehicle", "tall_suv", "--out", out],
        ["convert", str(log), "--out", out],
    ):
        res = runner.invoke(main, [*args, "--unit", "meas_ay=km/h"])
        command = args[0]
        text = " ".join(res.output.split())
        assert res.exit_code == 2, (command, res.output)
        assert "meas_ay" in text and "acceleration" in text and "m/s^2, g" in text and "km/h" in text
    with pytest.raises(LogError, match="meas_ay is an acceleration"):
        normalise(sample, units={"meas_ay": "km/h"})
    with pytest.raises(LogError, match=r"\[signals.meas_vx\].*meas_vx is a speed"):
        SignalMap.from_dict({"signals": {"meas_vx": {"channel": "V", "unit": "deg/s"}}})


# --- the clock -------------------------------------------------------------------------


@settings(max_examples=25, deadline=None, suppress_health_check=list(HealthCheck))
@given(unit=st.sampled_from([("ms", 1e3), ("us", 1e6), ("ns", 1e9)]), jitter=st.floats(0.5, 2.0))
def test_a_clock_in_ms_us_or_ns_is_refused_naming_the_fix(sample, unit, jitter):
    name, factor = unit
    slipped = sample.assign(t=sample["t"] * factor * jitter)
    with pytest.raises(PlausibilityError, match=rf"t: the median sample interval .*--unit t={name}"):
        list(iter_log_frame(slipped))


def iter_log_frame(df: pd.DataFrame, chunk: int = 97):
    """A table through the same checked iteration as iter_log."""
    from rollover.io.logs import CheckedLog

    pieces = [normalise(df.iloc[i : i + chunk], min_rows=1) for i in range(0, len(df), chunk)]
    return CheckedLog(pieces, "log")


def test_ms_clock_is_refused_by_run_before_any_output(runner, tmp_path, sample):
    log = _write(sample.assign(t=sample["t"] * 1000), tmp_path / "ms.csv")
    res = runner.invoke(main, ["run", str(log), "--vehicle", "tall_suv", "--out", str(tmp_path / "o")])
    assert res.exit_code == 1, res.output
    text = " ".join(res.output.split())
    assert str(log) in text and "10 s" in text and "--unit t=ms" in text
    assert not (tmp_path / "o").exists()
    ok = runner.invoke(
        main,
        ["run", str(log), "--vehicle", "tall_suv", "--unit", "t=ms", "--out", str(tmp_path / "o"), "--json"],
    )
    assert ok.exit_code == 0, ok.output
    assert json.loads(ok.stdout)["plausibility_warnings"] == []


def test_declared_s_clock_as_ms_is_refused(sample):
    with pytest.raises(PlausibilityError, match="drop --unit t=ms"):
        read_log_frame(sample, units={"t": "ms"})


def read_log_frame(df, units=None):
    check = PlausibilityCheck(units)
    check.feed(normalise(df, units=units))
    check.finish()
    if check.errors:
        raise PlausibilityError("; ".join(f.message for f in check.errors), check.errors)
    return check


# --- speed, acceleration and yaw rate against each other ---------------------------------


def test_speed_in_kmh_is_refused(runner, tmp_path, sample):
    log = _write(sample.assign(meas_vx=sample["meas_vx"] / KMH), tmp_path / "kmh.csv")
    res = runner.invoke(main, ["run", str(log), "--vehicle", "tall_suv", "--out", str(tmp_path / "o")])
    text = " ".join(res.output.split())
    assert res.exit_code == 1 and "meas_vx" in text and "--unit meas_vx=km/h" in text, res.output


def test_acceleration_in_g_is_refused(runner, tmp_path, sample):
    log = _write(sample.assign(meas_ay=sample["meas_ay"] / GRAVITY), tmp_path / "g.csv")
    res = runner.invoke(main, ["run", str(log), "--vehicle", "tall_suv", "--out", str(tmp_path / "o")])
    text = " ".join(res.output.split())
    assert res.exit_code == 1 and "--unit meas_ay=g" in text and "in g read as m/s^2" in text, res.output


@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    slip=st.sampled_from(
        [
            ("meas_vx", 1 / KMH, "meas_vx"),
            ("meas_ay", 1 / GRAVITY, "meas_ay"),
            ("meas_ay", -1.0, "meas_ay"),
            ("meas_yaw_rate", -1.0, "meas_yaw_rate"),
            ("meas_roll_rate", -1.0, "meas_roll_rate"),
            ("meas_roll_rate", 1 / 57.2958, "meas_roll_rate"),
        ]
    ),
    wobble=st.floats(0.85, 1.15),
    chunk=st.integers(40, 400),
)
def test_slips_between_channels_are_errors_naming_the_channel(sample, slip, wobble, chunk):
    column, factor, named = slip
    slipped = sample.assign(**{column: sample[column] * factor * wobble})
    with pytest.raises(PlausibilityError) as info:
        list(iter_log_frame(slipped, chunk))
    assert named in str(info.value) and "likely fix" in str(info.value)
    assert "\n" not in str(info.value)


@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
@given(
    scale=st.fixed_dictionaries(
        {c: st.floats(0.9, 1.1) for c in ("meas_vx", "meas_ay", "meas_yaw_rate", "meas_roll_rate")}
    ),
    chunk=st.integers(40, 400),
)
def test_a_correct_log_with_modest_calibration_errors_passes_clean(sample, scale, chunk):
    # a sensor 10 % off is a calibration matter, not a unit slip: no warning (three channels
    # off together move the ratio by up to a third; the sample sits at 0.66)
    log = sample.assign(**{c: sample[c] * k for c, k in scale.items()})
    checked = iter_log_frame(log, chunk)
    assert sum(len(c) for c in checked) == len(log)
    assert checked.report["plausibility_warnings"] == []


def test_a_frd_imu_read_as_flu_is_refused(sample):
    frd = sample.assign(meas_ay=-sample["meas_ay"], meas_yaw_rate=-sample["meas_yaw_rate"])
    with pytest.raises(PlausibilityError, match='frame.imu = "frd"'):
        list(iter_log_frame(frd))


def test_mm_suspension_is_refused(sample):
    with pytest.raises(PlausibilityError, match="--unit meas_susp_fr=mm"):
        list(iter_log_frame(sample.assign(meas_susp_fr=sample["meas_susp_fr"] * 1000)))


def test_a_borderline_log_is_flagged_in_the_summary(runner, tmp_path, sample):
    # mph read as m/s: the median speed is 48 m/s (173 km/h), a warning, not a refusal
    log = _write(sample.assign(meas_vx=sample["meas_vx"] / 0.44704), tmp_path / "mph.csv")
    check = check_table(normalise(pd.read_csv(log)))
    assert any(f.severity == "warning" and f.channel == "meas_vx" for f in check)


def test_accept_implausible_runs_and_flags_itself(runner, tmp_path, sample):
    log = _write(sample.assign(meas_ay=sample["meas_ay"] / GRAVITY), tmp_path / "g.csv")
    res = runner.invoke(
        main,
        [
            "run",
            str(log),
            "--vehicle",
            "tall_suv",
            "--accept-implausible",
            "--out",
            str(tmp_path / "o"),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["plausibility_overridden"] is True and summary["degraded"] is True
    assert any("overridden" in w and "meas_ay" in w for w in summary["plausibility_warnings"])
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["plausibility_overridden"] is True
    df = read_log(log, accept_implausible=True)
    assert df.attrs["plausibility_overridden"] is True
    with pytest.raises(PlausibilityError):
        read_log(log)


# --- the vehicle is never guessed --------------------------------------------------------


def test_a_log_without_vehicle_is_refused_listing_the_presets(runner, tmp_path, sample):
    log = _write(sample, tmp_path / "log.csv")
    for args in (
        ["run", str(log), "--out", str(tmp_path / "o")],
        ["estimate", str(log), "--out", str(tmp_path / "e.csv")],
        ["estimate-cg", str(log), "--out", str(tmp_path / "c.csv")],
    ):
        res = runner.invoke(main, args)
        assert res.exit_code == 2, (args, res.output)
        line = [x for x in res.output.splitlines() if x.startswith("Error:")]
        assert len(line) == 1 and "--vehicle" in line[0] and "tall_suv, thesis" in line[0]
    assert not (tmp_path / "o").exists()


def test_the_sample_keeps_its_vehicle_and_a_signal_map_may_name_one(runner, tmp_path, sample):
    res = runner.invoke(main, ["run", "--out", str(tmp_path / "s"), "--no-plot", "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["vehicle"] == "tall_suv" and summary["plausibility_warnings"] == []
    log = _write(sample, tmp_path / "log.csv")
    smap = tmp_path / "map.toml"
    lines = ['vehicle = "tall_suv"'] + [f'[signals.{c}]\nchannel = "{c}"' for c in OURS[1:]]
    smap.write_text("\n".join(lines) + "\n")
    res = _run(runner, log, "--signals", str(smap), "--out", str(tmp_path / "m"))
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["vehicle"] == "tall_suv"


# --- absolute clocks ---------------------------------------------------------------------


def test_an_absolute_clock_is_made_relative_and_its_start_kept(runner, tmp_path, sample):
    plain = _run(
        runner, _write(sample, tmp_path / "a.csv"), "--vehicle", "tall_suv", "--out", str(tmp_path / "a")
    )
    start = 1_700_000_000.0
    shifted = _write(sample.assign(t=sample["t"] + start), tmp_path / "b.csv")
    wall = _run(runner, shifted, "--vehicle", "tall_suv", "--out", str(tmp_path / "b"))
    assert plain.exit_code == 0 and wall.exit_code == 0, wall.output
    p, w = json.loads(plain.stdout), json.loads(wall.stdout)
    assert w["clock_start_s"] == start and w["clock_start_utc"].startswith("2023-11-14T22:13:20")
    assert w["first_caution_s"] == pytest.approx(p["first_caution_s"], abs=1e-6)
    assert w["first_warning_s"] < 10.0
    table = pd.read_csv(tmp_path / "b" / "monitor.csv")
    assert table["t"].iloc[0] == 0.0
    assert read_log(shifted).attrs["clock_start_s"] == start


def test_a_can_trace_on_a_wall_clock_reads_from_zero(tmp_path, sample):
    log = W.write_can(sample.assign(t=sample["t"] + 1_700_000_001.0), tmp_path / "wall.blf")
    dbc = tmp_path / "car.dbc"
    dbc.write_text(W.dbc_text())
    stream = open_log(log, W.can_signal_map(tmp_path / "can.toml"), dbc)
    chunks = list(stream)
    assert chunks[0]["t"].iloc[0] == pytest.approx(0.0, abs=1e-3)
    assert stream.report["clock_start_s"] == pytest.approx(1_700_000_001.0, abs=1e-3)
    assert stream.report["plausibility_warnings"] == []


def test_convert_and_a_ros_bag_on_a_wall_clock_keep_the_start(runner, tmp_path, sample, monkeypatch):
    log = W.write_can(sample.assign(t=sample["t"] + 1_700_000_001.0), tmp_path / "wall.blf")
    dbc = tmp_path / "car.dbc"
    dbc.write_text(W.dbc_text())
    smap = W.can_signal_map(tmp_path / "can.toml")
    out = tmp_path / "c.csv"
    res = runner.invoke(
        main, ["convert", str(log), "--signals", str(smap), "--dbc", str(dbc), "--out", str(out), "--json"]
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["clock_start_s"] == pytest.approx(1_700_000_001.0, abs=1e-3)
    assert summary["clock_start_utc"].startswith("2023-11-14T22:13:21")
    assert summary["plausibility_warnings"] == [] and pd.read_csv(out)["t"].iloc[0] == pytest.approx(0.0)
    monkeypatch.setattr(W, "BAG_T0", 1_700_000_100.0)
    bag = W.write_bag(sample.iloc[:120], tmp_path / "bag")
    stream = open_log(bag, W.bag_signal_map(tmp_path / "bag.toml"))
    first = next(iter(stream))
    assert first["t"].iloc[0] == pytest.approx(0.0, abs=1e-6)
    assert stream.report["clock_start_s"] == pytest.approx(1_700_000_100.0, abs=1e-3)


def test_a_channel_off_its_declared_rate_is_refused(tmp_path, sample):
    log = W.write_mdf(sample.assign(t=sample["t"] * 2.0), tmp_path / "slow.mf4")
    smap = F._declared_map(tmp_path / "mdf.toml", "mdf")
    with pytest.raises(PlausibilityError, match="declared rate_hz"):
        list(open_log(log, smap))


# --- no false positives ------------------------------------------------------------------


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """``rollover simulate --sensors`` logs: straight, at rest, a J-turn and a fishhook that lifts."""
    root = tmp_path_factory.mktemp("sims")
    runs = {
        "straight": ["--maneuver", "straight", "--duration", "4"],
        "rest": ["--maneuver", "straight", "--speed", "0", "--duration", "4"],
        "j-turn": ["--maneuver", "j-turn", "--duration", "4"],
        "fishhook": ["--vehicle", "tall_suv", "--maneuver", "fishhook", "--speed", "80"],
    }
    out = {}
    for name, args in runs.items():
        path = root / f"{name}.csv"
        res = CliRunner().invoke(main, ["simulate", *args, "--sensors", "--out", str(path)])
        assert res.exit_code == 0, res.output
        out[name] = path
    return out


def test_correct_logs_pass_without_a_warning(simulated, sample):
    assert check_table(normalise(sample)) == []
    for name, path in simulated.items():
        df = read_log(path)
        assert df.attrs["plausibility_warnings"] == [], name
        for rows in (97, 5000):
            checked = iter_log(path, chunk_rows=rows)
            list(checked)
            assert checked.report["plausibility_warnings"] == [], (name, rows)
    lift = pd.read_csv(simulated["fishhook"])
    assert (lift["ltr"].abs() >= 1.0 - 1e-9).any()  # the fishhook does lift: the hard case is in


def test_a_simulated_log_runs_clean_end_to_end(runner, simulated, tmp_path):
    res = _run(runner, simulated["fishhook"], "--vehicle", "tall_suv", "--out", str(tmp_path / "f"))
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["plausibility_warnings"] == [] and "clock_start_s" not in summary
    assert "warning: plausibility" not in res.stderr


def test_a_banked_road_is_not_a_unit_slip(tmp_path):
    """A steady turn on an 8 deg bank: the accelerometer reads g sin(bank) on top of v_x r."""
    path = tmp_path / "bank.csv"
    res = CliRunner().invoke(
        main,
        [
            "simulate",
            "--maneuver",
            "constant",
            "--bank",
            "8",
            "--speed",
            "60",
            "--sensors",
            "--out",
            str(path),
        ],
    )
    assert res.exit_code == 0, res.output
    assert read_log(path).attrs["plausibility_warnings"] == []
    # with the bank known (road_bank) the check takes it out exactly
    log = pd.read_csv(path)
    log = log[[c for c in log.columns if c == "t" or c.startswith("meas_")]].assign(road_bank=log["bank"])
    assert check_table(normalise(log)) == []


def test_the_relations_need_evidence_and_keep_memory_bounded(sample):
    # straight driving says nothing about a_y against v_x r: no finding either way
    straight = sample.iloc[:100]
    assert check_table(normalise(straight.assign(meas_ay=straight["meas_ay"] / GRAVITY))) == []
    check = PlausibilityCheck()
    long = pd.concat([sample.iloc[:100]] * 50, ignore_index=True)
    long["t"] = np.arange(len(long)) * 0.01
    for i in range(0, len(long), 500):
        check.feed(long.iloc[i : i + 500])
        assert len(check._tail) <= 20 and check._window_rows <= 2500
    check.finish()
    assert check.findings == []
