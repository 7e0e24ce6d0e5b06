"""Every ``rollover ...`` line in README.md and docs/*.md code blocks runs (exit status 0).

The commands run as written, in a temporary folder holding the files they name (a sensor
log, a steering table, a battery, CommonRoad's parameter files ...). A command that would
take minutes runs through :data:`SUBSTITUTIONS`, an explicit table of what it becomes here
(a small battery, fewer speeds); a command that needs what the test machine lacks (a Dask
cluster, an MDF or CAN file, a ROS bag) runs as ``--help`` of its subcommand. Each
substitution also runs the original's ``--help``.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
TINY_BATTERY = ROOT / "tests" / "data" / "batteries" / "tiny.toml"
SAMPLE_TIR = ROOT / "tests" / "data" / "tires" / "sample_mf61.tir"
HELP = "--help"

# the documented command -> what this test runs instead (HELP: its subcommand's --help)
SUBSTITUTIONS = {
    # the default battery is hours of CPU: the tiny battery
    "rollover evaluate --out eval/": f"rollover evaluate --battery {TINY_BATTERY} --out eval/ --workers 1",
    "rollover evaluate --battery small.toml --workers 1": None,  # as written (small.toml: the tiny battery)
    "rollover evaluate --scheduler local --resume": HELP,  # a Dask cluster
    # envelopes of hundreds of runs: two speeds, one amplitude
    "rollover sweep --vehicle tall_suv --maneuver fishhook --speed 40:90:2"
    " --amplitude 60:300:20 --out env/": "rollover sweep --vehicle tall_suv --maneuver fishhook --speed 60,80"
    " --amplitude 200 --out env/ --workers 1",
    "rollover sweep --vehicle thesis --maneuver j-turn --speed 60:120:5 --friction 0.6,0.8,1.0"
    " --bank -5,0,5": (
        "rollover sweep --vehicle thesis --maneuver j-turn --speed 80 --friction 0.8 --bank 0,5 --workers 1"
        " --duration 3 --out sweep2/"
    ),
    "rollover sweep --maneuver fishhook --samples 2000 --distributions mc.toml --scheduler local": HELP,
    # the five thesis cases: the first
    "rollover cases --out cases/": "rollover cases --case I --out cases/",
    "rollover cases --case IV --json": "rollover cases --case I --json",
    "rollover sensors rank --check": HELP,  # minutes of simulations
    # the NCAP ladder three times each side: once
    "rollover test ncap-fishhook --vehicle tall_suv --out tests_out/ --json": (
        "rollover test ncap-fishhook --vehicle tall_suv --out tests_out/ --json --repeats 1 --workers 1"
    ),
    "rollover test fmvss126 --vehicle thesis --out tests_out/": (
        "rollover test fmvss126 --vehicle thesis --out tests_out/ --repeats 1 --workers 1"
    ),
    # the ladder in closed loop with ESC: tests/test_esc.py runs it (marked slow)
    "rollover test fmvss126 --vehicle thesis --controller esc --out tests_out/": HELP,
    "rollover test fmvss126 --vehicle tall_suv --controller esc+rsc --out fmvss_esc/": HELP,
    "rollover report --vehicle thesis --out report/": HELP,  # all four procedures
    # every kernel group (minutes from an empty cache; tests/test_compile.py runs it whole): one
    "rollover compile": "rollover compile --only mf61",
    # inputs the test machine lacks
    "rollover run drive.mf4 --vehicle tall_suv --signals car.toml": HELP,
    "rollover run trace.blf --vehicle tall_suv --signals car.toml --dbc car.dbc": HELP,
    "rollover convert bag_dir --signals ros.toml --out drive.parquet": HELP,
}
# the CommonRoad batteries of docs/evaluation.md: minutes each (tests/test_truth_commonroad.py runs
# a small one end to end and one normal-driving run)
SUBSTITUTIONS.update(
    {
        f"rollover evaluate --battery docs/batteries/commonroad_{name}.toml --workers 1"
        f" --out out/commonroad_{name}": HELP
        for name in ("check", "tune", "check_margin", "normal")
    }
)
# the CG lead-in batteries of docs/estimation.md: hours each
SUBSTITUTIONS.update(
    {
        f"rollover evaluate --battery docs/batteries/cg_lead_{name}.toml --out {name} --workers 2": HELP
        for name in ("off18", "on18", "decide18", "off916", "decide916")
    }
)


def fenced_blocks(text: str) -> list[str]:
    """The shell code blocks of a Markdown text: fenced with no language or a shell's.

    Parameters
    ----------
    text : str
        Markdown.

    Returns
    -------
    list of str
        Each block's lines, joined.
    """
    blocks, current, language = [], None, None
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            if current is None:
                current, language = [], line.strip()[3:].strip()
            else:
                if language in ("", "bash", "sh", "shell", "console"):
                    blocks.append("\n".join(current) + "\n")
                current = None
        elif current is not None:
            current.append(line)
    return blocks


def doc_commands() -> list[tuple[str, str]]:
    """``(file, command)`` of every ``rollover`` line in a fenced bash block of the docs.

    Returns
    -------
    list of tuple
        The file's name and the command: continuation lines joined, the comment dropped.
    """
    found = []
    for path in DOCS:
        for block in fenced_blocks(path.read_text(encoding="utf-8")):
            joined = re.sub(r"\\\n\s*", " ", block)
            for line in joined.splitlines():
                line = line.strip().removeprefix("$ ")
                if not line.startswith("rollover "):
                    continue
                command = re.split(r"\s+#\s", line, maxsplit=1)[0].strip()
                found.append((path.name, " ".join(command.split())))
    return found


COMMANDS = doc_commands()


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    """A folder with every file the documented commands read."""
    work = tmp_path_factory.mktemp("docs")
    runner = CliRunner()
    log = work / "log.csv"
    res = runner.invoke(
        main,
        [
            "simulate",
            "--maneuver",
            "sine-with-dwell",
            "--speed",
            "60",
            "--duration",
            "3",
            "--sensors",
            "--out",
            str(log),
        ],
    )
    assert res.exit_code == 0, res.output
    shutil.copy(log, work / "my_log.csv")
    table = pd.read_csv(log)
    pd.DataFrame(
        {
            "Time": table["t"],
            "LatAcc": table["meas_ay"] / 9.80665,
            "RollRate": np.degrees(table["meas_roll_rate"]),
            "meas_vx": table["meas_vx"],
            "meas_yaw_rate": table["meas_yaw_rate"],
        }
    ).to_csv(work / "drive.csv", index=False)
    pd.DataFrame({"t": [0.0, 1.0, 1.5, 3.0], "handwheel": [0.0, 0.0, 60.0, 60.0]}).to_csv(
        work / "my_steer.csv", index=False
    )
    shutil.copy(TINY_BATTERY, work / "small.toml")
    shutil.copy(SAMPLE_TIR, work / "front.tir")
    try:
        import vehiclemodels

        params = Path(vehiclemodels.__file__).parent / "parameters"
        for name in ("parameters_vehicle2.yaml", "parameters_tire.yaml"):
            shutil.copy(params / name, work / name)
    except ImportError:
        pass
    (work / "docs").symlink_to(ROOT / "docs")
    return work


def _run(args: list[str], cwd: Path):
    """One command line in ``cwd``, ``> FILE`` writing its stdout to FILE."""
    redirect = None
    if ">" in args:
        i = args.index(">")
        args, redirect = args[:i], args[i + 1]
    here = os.getcwd()
    os.chdir(cwd)
    try:
        res = CliRunner().invoke(main, args)
    finally:
        os.chdir(here)
    if redirect and res.exit_code == 0:
        (cwd / redirect).write_text(res.stdout, encoding="utf-8")
    return res


def test_the_docs_have_commands_and_every_substitution_is_still_in_them():
    documented = {c for _, c in COMMANDS}
    assert len(documented) > 30
    assert sorted(set(SUBSTITUTIONS) - documented) == []


@pytest.mark.parametrize(("doc", "command"), COMMANDS, ids=[f"{d}: {c[:60]}" for d, c in COMMANDS])
def test_a_documented_command_runs(workdir, doc, command):
    if "parameters_vehicle2.yaml" in command and not (workdir / "parameters_vehicle2.yaml").exists():
        pytest.skip("needs CommonRoad's vehiclemodels package")
    replacement = SUBSTITUTIONS.get(command)
    args = shlex.split(command)[1:]
    if replacement is not None:
        sub = args[:2] if args[0] in ("sensors", "vehicle") else args[:1]
        res = _run([*sub, HELP], workdir)
        assert res.exit_code == 0, f"{doc}: {command} --help: {res.output}"
        if replacement == HELP:
            return
        args = shlex.split(replacement)[1:]
    res = _run(args, workdir)
    assert res.exit_code == 0, f"{doc}: {command}\n{res.output}"
