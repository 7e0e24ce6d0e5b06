"""The lean install: a feature whose extra is missing refuses in one line, exit 1 (issue 28).

Each command runs in a fresh interpreter whose import system finds nothing of the blocked
packages (a meta path finder raising ModuleNotFoundError, as if they were not installed: pandas,
numba and the rest then take their own paths without them).
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from rollover.errors import MissingExtraError, RolloverError
from rollover.runtime.optional import require

ROOT = Path(__file__).resolve().parents[1]
TINY_BATTERY = ROOT / "tests" / "data" / "batteries" / "tiny.toml"

_RUN_BLOCKED = textwrap.dedent(
    """
    import sys

    BLOCKED = set(sys.argv[1].split(","))

    class NotInstalled:
        # finds the blocked packages first and says they are not there
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in BLOCKED:
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, NotInstalled())
    from rollover.cli import main

    main(sys.argv[2:], prog_name="rollover")
    """
)


def _without(packages: str, args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, "-c", _RUN_BLOCKED, packages, *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> Path:
    """A folder of inputs: which bytes the logs hold does not matter, the refusal comes first."""
    work = tmp_path_factory.mktemp("extras")
    (work / "drive.mf4").write_bytes(b"MDF     4.10")
    (work / "trace.asc").write_text("date Mon Jan 1 00:00:00 2024\n")
    (work / "car.dbc").write_text('VERSION ""\n')
    (work / "bag").mkdir()
    (work / "bag" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (work / "log.parquet").write_bytes(b"PAR1")
    (work / "log.csv").write_text("t,meas_ay\n0.0,0.0\n0.01,0.0\n")
    (work / "car.toml").write_text('[signals.meas_ay]\nchannel = "LatAcc"\n')
    (work / "ros.toml").write_text('[signals.meas_ay]\nchannel = "linear_acceleration.y"\ntopic = "/imu"\n')
    (work / "vehicle.yaml").write_text("l: 2.5\n")
    (work / "commonroad.toml").write_text(
        'truth = "commonroad"\ncommonroad_vehicles = [1]\namplitudes_a = [5.0]\nspeeds_mph = [50]\n'
    )
    return work


LOGS = 'pip install "rollover[logs]"'
CASES = {
    "mdf": (
        "asammdf",
        ["run", "drive.mf4", "--vehicle", "tall_suv", "--signals", "car.toml"],
        f"reading MDF files needs asammdf: {LOGS}",
    ),
    "dbc": (
        "cantools",
        ["run", "trace.asc", "--vehicle", "tall_suv", "--signals", "car.toml", "--dbc", "car.dbc"],
        f"decoding CAN traces with a DBC needs cantools: {LOGS}",
    ),
    "can": (
        "can",
        ["convert", "trace.asc", "--signals", "car.toml", "--dbc", "car.dbc", "--out", "x.csv"],
        # cantools needs python-can itself: the DBC is the first to find it missing
        f"decoding CAN traces with a DBC needs cantools (it could not import can): {LOGS}",
    ),
    "ros2-bag": (
        "rosbags",
        ["convert", "bag", "--signals", "ros.toml", "--out", "x.csv"],
        f"reading ROS 2 bags needs rosbags: {LOGS}",
    ),
    "parquet-read": (
        "pyarrow",
        ["run", "log.parquet", "--vehicle", "thesis"],
        'reading Parquet logs needs pyarrow: pip install "rollover[parquet]"',
    ),
    "parquet-write": (
        "pyarrow",
        ["convert", "log.csv", "--out", "x.parquet"],
        'reading and writing Parquet files needs pyarrow: pip install "rollover[parquet]"',
    ),
    "parquet-simulate": (
        "pyarrow",
        ["simulate", "--maneuver", "straight", "--out", "x.parquet"],
        'writing Parquet files needs pyarrow: pip install "rollover[parquet]"',
    ),
    "commonroad-import": (
        "yaml",
        ["vehicle", "import", "vehicle.yaml", "--from", "commonroad", "--out", "car_out.toml"],
        'reading CommonRoad\'s parameter files needs pyyaml: pip install "rollover[commonroad]"',
    ),
    "commonroad-truth": (
        "vehiclemodels",
        ["evaluate", "--battery", "commonroad.toml", "--workers", "1", "--out", "o"],
        'the CommonRoad truth needs commonroad-vehicle-models: pip install "rollover[commonroad]"',
    ),
    "dask-scheduler": (
        "distributed",
        ["evaluate", "--battery", str(TINY_BATTERY), "--scheduler", "local", "--workers", "1", "--out", "o"],
        '--scheduler (a Dask cluster) needs dask[distributed]: pip install "rollover[dask]"',
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_missing_extra_is_one_line_and_exit_1(inputs, case):
    blocked, args, message = CASES[case]
    done = _without(blocked, args, inputs)
    assert done.returncode == 1, (done.stdout, done.stderr)
    assert done.stderr.strip().splitlines() == [f"Error: {message}"]
    assert "Traceback" not in done.stdout + done.stderr


def test_require_names_the_package_extra_and_purpose(monkeypatch):
    monkeypatch.setitem(sys.modules, "no_such_package_here", None)
    with pytest.raises(MissingExtraError) as err:
        require("no_such_package_here", extra="logs", purpose="doing a thing")
    assert str(err.value) == 'doing a thing needs no_such_package_here: pip install "rollover[logs]"'
    # a library error a user can cause, and an ImportError for callers that catch that
    assert isinstance(err.value, RolloverError) and isinstance(err.value, ImportError)
    assert require("json", extra="logs", purpose="x") is sys.modules["json"]


def test_the_core_runs_csv_logs_without_any_extra(inputs):
    """The lean install's promise: CSV logs, the vehicles and the help need no extra."""
    every_extra = "asammdf,can,cantools,rosbags,pyarrow,yaml,vehiclemodels,distributed,dask"
    done = _without(every_extra, ["vehicle", "show", "tall_suv", "--toml"], inputs)
    assert done.returncode == 0, done.stderr
    assert "[body]" in done.stdout
