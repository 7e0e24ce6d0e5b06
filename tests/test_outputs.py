"""Outputs: checked before the work, tidied after a failure, exit codes as the README states,
units in messages, JSON without float noise, a warning before a run too large for memory."""

from __future__ import annotations

import json
import time

import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.cli._common import RunFolder, echo_json
from rollover.io.tables import OutputError, check_writable, json_text, plain


@pytest.fixture
def runner():
    return CliRunner()


@pytest.fixture
def afile(tmp_path):
    path = tmp_path / "afile"
    path.write_text("not a folder\n", encoding="utf-8")
    return path


def test_simulate_out_under_a_file_is_ours_not_pandas(runner, afile):
    result = runner.invoke(main, ["simulate", "--duration", "0.5", "--out", str(afile / "x.csv")])
    assert result.exit_code == 2, result.output
    assert "--out" in result.output and "is a file, not a directory" in result.output
    assert "Cannot save file" not in result.output


@pytest.mark.parametrize(
    "args",
    [
        ["test", "fmvss126", "--out"],
        ["report", "--quick", "--out"],
        ["sweep", "--speed", "40:60:10", "--out"],
        ["cases", "--out"],
    ],
    ids=["test", "report", "sweep", "cases"],
)
def test_unwritable_out_is_found_before_the_work(runner, afile, args):
    start = time.monotonic()
    result = runner.invoke(main, [*args, str(afile / "sub")])
    assert result.exit_code == 2, result.output
    assert "'--out'" in result.output and "is a file, not a directory" in result.output
    assert ".partial-" not in result.output and "write-check" not in result.output
    assert time.monotonic() - start < 10.0  # refused at once, not after the runs


def test_check_writable_names_the_path_not_a_temporary_file(tmp_path, afile):
    check_writable(tmp_path / "new" / "deeper", directory=True)  # creatable: fine
    assert not (tmp_path / "new").exists()  # nothing created
    with pytest.raises(OutputError, match="is a file, not a directory"):
        check_writable(afile, directory=True)
    with pytest.raises(OutputError, match="is a directory, not a file"):
        check_writable(tmp_path, directory=False)
    with pytest.raises(OutputError) as err:
        check_writable("/proc/rollover-out/x.csv")
    assert "/proc/rollover-out/x.csv" in str(err.value) and "write-check" not in str(err.value)
    assert list(tmp_path.glob(".rollover-write-check-*")) == []


def test_run_folder_removed_after_a_failure(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(ValueError), RunFolder(out, resume=False) as runs:
        (runs / "k1.pkl").write_bytes(b"x")
        raise ValueError("a run failed")
    assert not out.exists()


def test_run_folder_kept_on_ctrl_c_with_finished_runs(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt) as err, RunFolder(out, resume=False) as runs:
        (runs / "k1.pkl").write_bytes(b"x")
        raise KeyboardInterrupt
    assert (out / "runs" / "k1.pkl").exists()
    assert "1 finished runs kept" in str(err.value) and "--resume" in str(err.value)
    # nothing finished: nothing kept
    other = tmp_path / "other"
    with pytest.raises(KeyboardInterrupt), RunFolder(other, resume=False):
        raise KeyboardInterrupt
    assert not other.exists()


def test_run_folder_already_there_is_kept(tmp_path):
    out = tmp_path / "out"
    (out / "runs").mkdir(parents=True)
    (out / "runs" / "old.pkl").write_bytes(b"x")
    with pytest.raises(ValueError), RunFolder(out, resume=True):
        raise ValueError("failed")
    assert (out / "runs" / "old.pkl").exists()


def test_bad_sweep_range_exits_2_like_other_bad_options(runner, tmp_path):
    result = runner.invoke(main, ["sweep", "--speed", "90:40:5", "--out", str(tmp_path / "s")])
    assert result.exit_code == 2, result.output
    assert "Invalid value for '--speed'" in result.output
    assert not (tmp_path / "s").exists()


def test_test_speed_names_its_unit(runner, tmp_path):
    result = runner.invoke(main, ["test", "iso3888-2", "--speed", "300", "--out", str(tmp_path / "o")])
    assert result.exit_code == 2
    assert "300 km/h" in result.output and "[1, 250] km/h" in result.output


def test_long_run_warns_with_the_estimated_memory(capsys):
    from rollover.cli.simulate import _warn_memory
    from rollover.sim.simulate import estimated_memory

    assert estimated_memory("full", 3600.0) > 1e9  # 3600 s took 1.08 GB
    assert estimated_memory("full", 3600.0, record_every=10) < 0.2e9
    _warn_memory("full", 36000.0, None, 1, None, None)
    err = capsys.readouterr().err
    assert "warning:" in err and "GB" in err and "--record-every" in err
    _warn_memory("full", 60.0, None, 1, None, None)
    assert capsys.readouterr().err == ""


def test_json_numbers_without_float_noise(capsys):
    assert plain(2.2800000000000002) == 2.28
    assert plain(0.1 + 0.2) == 0.3
    assert plain([float("nan"), float("inf")]) == [None, None]
    assert plain(1e-300) == 1e-300 and plain(123456.789012) == 123456.789012
    assert json_text({"a": 2.2800000000000002}) == '{"a": 2.28}'
    echo_json({"x_m": 1.0000000000000002})
    assert capsys.readouterr().out.strip() == '{"x_m": 1.0}'


def test_simulate_json_has_no_float_noise(runner):
    result = runner.invoke(main, ["simulate", "--duration", "1", "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.output)

    def floats(v):
        if isinstance(v, dict):
            for x in v.values():
                yield from floats(x)
        elif isinstance(v, list):
            for x in v:
                yield from floats(x)
        elif isinstance(v, float):
            yield v

    for v in floats(doc):
        assert len(repr(v).lstrip("-").replace(".", "").split("e")[0].lstrip("0")) <= 12, v


def test_an_os_error_names_the_file_asked_for_not_its_temporary_name():
    import click

    from rollover.cli._common import fail
    from rollover.io.tables import temporary_name

    tmp = temporary_name("/x/out/report.html")
    with pytest.raises(click.ClickException) as err:
        fail(PermissionError(13, "Permission denied", str(tmp)))
    assert "/x/out/report.html" in err.value.message and ".partial-" not in err.value.message
