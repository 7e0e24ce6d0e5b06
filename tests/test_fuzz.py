"""The fault and fuzz battery (issue 15): every reader and the signal map fed broken files,
the monitor fed sensor faults. Each case ends in a one-line error or a flagged, finite
result, never a traceback, a NaN in the output or a silent wrong answer. A few hundred
cases here; ``python tools/validation/fuzz_logs.py`` runs 10,000 and more."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).parent))
import _fuzz_cases as F  # noqa: E402
import _log_writers as W  # noqa: E402
from rollover.io.logs import LogError  # noqa: E402
from rollover.io.readers import SignalMap, open_log  # noqa: E402
from rollover.vehicle.record import load_vehicle  # noqa: E402


@pytest.fixture(scope="module")
def bases(tmp_path_factory):
    return F.Bases(tmp_path_factory.mktemp("fuzz") / "base", F.short_drive())


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzzwork")


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(seed=st.integers(0, 2**32 - 1))
def test_every_reader_survives_broken_files(bases, work, seed):
    case = F.make_case(bases, np.random.default_rng(seed), work / "case")
    assert F.check_reader_case(case) is None


@settings(max_examples=4, deadline=None, suppress_health_check=list(HealthCheck))
@given(seed=st.integers(0, 2**32 - 1))
def test_the_monitor_flags_sensor_faults_and_stays_finite(tmp_path_factory, seed):
    from rollover.jobs.log_run import read_sample

    log, what, channel, flagged = F.sensor_fault(read_sample().iloc[:200], np.random.default_rng(seed))
    out = tmp_path_factory.mktemp("faults") / "o"
    assert F.check_monitor_case(log, channel, flagged, load_vehicle("tall_suv"), out, what) is None


@pytest.mark.parametrize("fault", ["stuck", "dies"])
def test_a_needed_sensor_dying_mid_run_marks_the_rest_degraded(tmp_path, fault):
    from rollover.io.logs import normalise
    from rollover.jobs.log_run import read_sample, run_log

    log = read_sample()
    k = 150
    log.loc[k:, "meas_roll_rate"] = np.nan if fault == "dies" else log["meas_roll_rate"].iloc[k]
    summary, _ = run_log([normalise(log)], load_vehicle("tall_suv"), tmp_path / "o", black_box=False)
    import pandas as pd

    table = pd.read_csv(tmp_path / "o" / "monitor.csv")
    start = k if fault == "dies" else k + 49
    assert table["degraded"].iloc[start:].all() and not table["degraded"].iloc[:k].any()
    assert summary["degraded_samples"] == len(table) - start
    assert np.isfinite(table[["roll", "probability"]].to_numpy()).all()


def test_a_bad_dbc_is_one_line(bases, tmp_path):
    dbc = tmp_path / "bad.dbc"
    dbc.write_text(W.dbc_text().replace("SG_ LatAcc : 32|32@1-", "SG_ LatAcc : 16|32@1-"))
    log, signals, _ = bases.files("asc")
    with pytest.raises(LogError, match="not a valid DBC") as info:
        list(open_log(log, signals, dbc))
    assert "\n" not in str(info.value)


def test_frames_of_the_wrong_length_are_skipped_and_counted(bases, tmp_path):
    frames = list(W.can_frames(bases.drive))
    bad = [
        (t, fid, data[:5]) if i % 7 == 0 and fid == 0x102 else (t, fid, data)
        for i, (t, fid, data) in enumerate(frames)
    ]
    log = W.write_can(bases.drive, tmp_path / "dlc.blf", frames=bad)
    stream = open_log(log, bases.files("blf")[1], bases.files("blf")[2])
    chunks = list(stream)
    assert stream.report["skipped_frames"] == sum(
        1 for i, (_, fid, _) in enumerate(frames) if i % 7 == 0 and fid == 0x102
    )
    assert all(np.isfinite(c["t"]).all() for c in chunks)


def test_a_truncated_mdf_and_a_bag_without_a_topic_are_one_line_errors(bases, tmp_path):
    mdf, mdf_map, _ = bases.files("mdf")
    cut = tmp_path / "cut.mf4"
    cut.write_bytes(mdf.read_bytes()[:2000])
    with pytest.raises(LogError, match="cut.mf4"):
        list(open_log(cut, mdf_map))
    bag = W.write_bag(bases.drive, tmp_path / "bag", skip_topics=("/imu/data",))
    with pytest.raises(LogError, match="topic.*/imu/data"):
        list(open_log(bag, bases.files("bag")[1]))


def test_no_field_path_reaches_private_attributes_and_the_map_is_data_only(bases, tmp_path):
    # a ROS field path is a chain of public attribute names: nothing is called or evaluated
    m = tmp_path / "evil.toml"
    m.write_text('[signals.meas_ay]\ntopic = "/imu/data"\nchannel = "__class__.__init__.__globals__"\n')
    with pytest.raises(LogError, match="no number"):
        list(open_log(bases.files("bag")[0], m))
    with pytest.raises(LogError, match="unknown key"):
        SignalMap.from_dict({"signals": {"meas_ay": {"channel": "a", "eval": "__import__('os')"}}})


@pytest.fixture(scope="module")
def cornering():
    from rollover.jobs.log_run import read_sample

    return read_sample()


@settings(max_examples=50, deadline=None, suppress_health_check=list(HealthCheck))
@given(seed=st.integers(0, 2**32 - 1))
def test_every_unit_and_clock_slip_is_refused_with_its_cause_or_flagged(cornering, work, seed):
    """Issue 26: a unit or clock slip over CSV, MDF and CAN never gives a silent result
    (``python tools/validation/fuzz_logs.py --cases 0 --monitor-cases 0`` runs 1,000)."""
    case = F.make_slip_case(cornering, np.random.default_rng(seed), work / "slip")
    outcome, said = F.check_slip_case(case)
    assert outcome in ("refused", "flagged", "absorbed"), f"{case.name}: {outcome}: {said}"
