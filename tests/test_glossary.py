"""docs/glossary.md names every column and JSON key the commands write, once each."""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from rollover.cli import main
from test_cli_conventions import _fake_battery_runs

ROOT = Path(__file__).resolve().parents[1]
GLOSSARY = ROOT / "docs" / "glossary.md"
TINY_BATTERY = ROOT / "tests" / "data" / "batteries" / "tiny.toml"

# names a command writes only in a setting these tests do not make: a log with an absolute
# clock, the CommonRoad truth family
WRITTEN_ELSEWHERE = {"clock_start_s", "clock_start_utc", "commonroad"}

PLACEHOLDERS = {"{w}": "(fl|fr|rr|rl)", "{q}": r"[0-9.]+", "{h}": r"[0-9.]+", "{n}": r"[0-9]+"}


def glossary_names(text: str) -> list[str]:
    """The names a glossary table row defines (its first cell's backticked names), in order.

    Parameters
    ----------
    text : str
        The glossary's Markdown.

    Returns
    -------
    list of str
        Every name, placeholders (``{w}``, ``{q}`` ...) kept.
    """
    names = []
    for line in text.splitlines():
        if not line.startswith("| `"):
            continue
        first_cell = line.split("|")[1]
        names += re.findall(r"`([^`]+)`", first_cell)
    return names


def name_pattern(name: str) -> re.Pattern[str]:
    """The regular expression a glossary name (with its placeholders) stands for."""
    pattern = re.escape(name)
    for placeholder, regex in PLACEHOLDERS.items():
        pattern = pattern.replace(re.escape(placeholder), regex)
    return re.compile(f"^{pattern}$")


def json_keys(obj, acc: set[str]) -> set[str]:
    """Every key of a JSON document, at any depth."""
    if isinstance(obj, list):
        for item in obj:
            json_keys(item, acc)
    elif isinstance(obj, dict):
        for key, value in obj.items():
            acc.add(key)
            json_keys(value, acc)
    return acc


def csv_columns(path: Path) -> set[str]:
    """The header of a CSV file."""
    with path.open(newline="") as fh:
        return set(next(csv.reader(fh)))


def _invoke(runner: CliRunner, args: list[str]) -> str:
    res = runner.invoke(main, args)
    assert res.exit_code == 0, f"{args}: {res.output}"
    return res.stdout


def _fake_run_battery(battery, progress=None, workers=None, scheduler=None, resume_dir=None, planned=None):
    import pandas as pd

    import rollover.evaluation as E

    table = _fake_battery_runs()
    summary = E.summarise(table)
    summary["left_out_never_roll_over"] = ["tall_suv j-turn bank 0 deg"]
    samples = pd.DataFrame({"run": [2], "t": [1.0], "p_lift": [0.5], "p_rollover": [0.4]})
    return E.BatteryResult(runs=table, summary=summary, samples=samples)


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> dict[str, set[str]]:
    """Every output's names: output -> the columns or keys the commands wrote."""
    tmp = tmp_path_factory.mktemp("glossary")
    runner = CliRunner()
    log = tmp / "log.csv"
    # the simulate table, with sensors: a log
    _invoke(
        runner,
        ["simulate", "--maneuver", "sine-with-dwell", "--speed", "80", "--duration", "3"]
        + ["--record-every", "10", "--sensors", "--out", str(log)],
    )
    out: dict[str, set[str]] = {"simulate table": csv_columns(log)}
    jsons = {
        "simulate --json": ["simulate", "--maneuver", "fishhook", "--duration", "2"],
        "compare-models --json": ["compare-models", "--maneuver", "step", "--duration", "1"]
        + ["--models", "full,yaw-roll"],
        "estimate --json": ["estimate", str(log), "--vehicle", "thesis", "--observer", "dynamic"]
        + ["--out", str(tmp / "e.csv")],
        "estimate-cg --json": ["estimate-cg", str(log), "--vehicle", "thesis", "--out", str(tmp / "cg.csv")],
        "run --json": ["run", str(log), "--vehicle", "thesis", "--out", str(tmp / "run"), "--no-plot"],
        "cases --json": ["cases", "--case", "I"],
        "vehicles --json": ["vehicles"],
        # the kernels of one small group, in the cache by now (an empty cache compiles them)
        "compile --json": ["compile", "--only", "tilt-table"],
    }
    for procedure in ("ncap-fishhook", "fmvss126", "iso3888-2", "iso4138"):
        jsons[f"test {procedure} --json"] = ["test", procedure, "--out", str(tmp / "std"), "--repeats", "1"]
    for name, args in jsons.items():
        out[name] = json_keys(json.loads(_invoke(runner, [*args, "--json"])), set())
    out["estimate table"] = csv_columns(tmp / "e.csv")
    out["estimate-cg table"] = csv_columns(tmp / "cg.csv")
    # a finished run keeps monitor.csv; blackbox.csv (the same columns) only outlives a run
    # that stopped early (tests/test_run_outputs.py)
    assert not (tmp / "run" / "blackbox.csv").exists()
    out["run monitor.csv"] = csv_columns(tmp / "run" / "monitor.csv")
    out["run summary.json"] = json_keys(json.loads((tmp / "run" / "summary.json").read_text()), set())
    _invoke(
        runner,
        ["sweep", "--maneuver", "fishhook", "--speed", "60,80", "--duration", "3", "--workers", "1"]
        + ["--out", str(tmp / "sweep")],
    )
    out["sweep.csv"] = csv_columns(tmp / "sweep" / "sweep.csv")
    # evaluate's summary code over a made-up run table (the real battery: the test below)
    import rollover.evaluation as E

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(E, "run_battery", _fake_run_battery)
        mp.setattr(E, "plan_battery", lambda *args, **kwargs: ([], []))  # no critical-speed search
        _invoke(runner, ["evaluate", "--out", str(tmp / "ev")])
    summary = json.loads((tmp / "ev" / "evaluation.json").read_text())
    out["evaluation.json (made-up runs)"] = json_keys(summary, set())
    out["calibration.csv"] = csv_columns(tmp / "ev" / "calibration.csv")
    return out


@pytest.fixture(scope="module")
def glossary() -> list[str]:
    return glossary_names(GLOSSARY.read_text(encoding="utf-8"))


def _undefined(names: set[str], glossary: list[str]) -> set[str]:
    patterns = [name_pattern(g) for g in glossary]
    return {n for n in names if not any(p.match(n) for p in patterns)}


def test_the_glossary_defines_each_name_once(glossary):
    seen, twice = set(), set()
    for name in glossary:
        (twice if name in seen else seen).add(name)
    assert twice == set()


def test_every_written_name_is_in_the_glossary(written, glossary):
    missing = {output: sorted(_undefined(names, glossary)) for output, names in written.items()}
    assert {k: v for k, v in missing.items() if v} == {}


def test_a_real_battery_writes_only_glossary_names_and_the_glossary_no_stale_one(written, glossary, tmp_path):
    """The tiny battery through the real run_one, and driven by esc+rsc through the real
    control_run: runs.csv, control_runs.csv and evaluation.json; then the reverse."""
    out = tmp_path / "ev"
    _invoke(
        CliRunner(),
        ["evaluate", "--battery", str(TINY_BATTERY), "--out", str(out), "--workers", "1"]
        + ["--controller", "esc+rsc"],
    )
    real = {
        "runs.csv": csv_columns(out / "runs.csv"),
        "control_runs.csv": csv_columns(out / "control_runs.csv"),
        "evaluation.json": json_keys(json.loads((out / "evaluation.json").read_text()), set()),
    }
    missing = {output: sorted(_undefined(names, glossary)) for output, names in real.items()}
    assert {k: v for k, v in missing.items() if v} == {}
    every = set().union(*written.values(), *real.values()) | WRITTEN_ELSEWHERE
    stale = [g for g in glossary if not any(name_pattern(g).match(n) for n in every)]
    assert stale == []
