"""CLI conventions: JSON key style, tables at any width, error messages a user can act on."""

from __future__ import annotations

import json
import math
import re
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover.cli import main
from rollover.cli._common import KEY_PATTERN, UNIT_SUFFIXES, fail, json_key
from rollover.io.logs import LogError, iter_log, read_log
from rollover.units import GRAVITY, KMH

# a float (or null) whose key names one of these is a time or duration: it ends in _s
TIME_WORDS = ("time", "lift", "rollover", "caution", "warning", "countersteer", "duration", "horizon", "lead")
# dimensionless figures: no unit suffix (README, "The command line")
DIMENSIONLESS = re.compile(
    r"^(peak_abs_ltr|static_stability_factor|ltr_bound|cost|p2|speed_factor|warning_probability|friction"
    r"|[a-z_]*_rate|brier_score(_lift)?|(caution|warning)_auc|[a-z_]*peak_abs_ltr|threshold"
    r"|ssf|amplitude_factor|mass_factor|roll_stiffness_factor|yaw_ratio_1(_75)?s|peak_(lift_)?probability"
    r"|low|high|mean_predicted|observed|(informed_oracle_)?roll_prediction_error_\d+ms(_rollover_runs)?_median)$"
)


def key_problems(obj, where: str = "") -> list[str]:
    """Every key of a JSON document that breaks the CLI's key rule."""
    bad = []
    if isinstance(obj, list):
        for i, item in enumerate(obj):
            bad += key_problems(item, f"{where}[{i}]")
    elif isinstance(obj, dict):
        for key, value in obj.items():
            here = f"{where}.{key}"
            if not KEY_PATTERN.match(key):
                bad.append(f"{here}: not snake_case")
            elif key.endswith("_side") and (value is None or isinstance(value, str)):
                pass  # a category ("left", "right") or null
            elif isinstance(value, float) or value is None:
                has_unit = key.endswith(UNIT_SUFFIXES)
                if DIMENSIONLESS.match(key):
                    pass
                elif any(w in key for w in TIME_WORDS) and not has_unit:
                    bad.append(f"{here}: a time without _s")
                elif isinstance(value, float) and not has_unit:
                    bad.append(f"{here}: a quantity without a unit suffix")
            bad += key_problems(value, here)
    return bad


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    path = tmp_path_factory.mktemp("log") / "log.csv"
    res = CliRunner().invoke(
        main,
        [
            "simulate",
            "--maneuver",
            "sine-with-dwell",
            "--speed",
            "60",
            "--duration",
            "3",
            "--record-every",
            "10",
            "--sensors",
            "--out",
            str(path),
        ],
    )
    assert res.exit_code == 0, res.output
    return path


def _fake_battery_runs() -> pd.DataFrame:
    """A made-up run table of the columns rollover.evaluation.run_one writes."""
    from rollover.evaluation import THRESHOLDS
    from rollover.evaluation.scoring import judge_run

    rows = []
    events = [(None, None, None, None), (1.6, None, 1.2, 1.2), (1.5, 2.0, 1.1, 1.1), (1.4, 1.9, 1.0, 1.0)]
    factors = (0.9, 0.95, 1.05, 1.1)
    for i, ((lift, roll, caution, warning), factor) in enumerate(zip(events, factors, strict=True)):
        row = {
            "index": i,
            "kind": "threshold",
            "vehicle": "tall_suv",
            "maneuver": "fishhook",
            "speed_factor": factor,
            "near_threshold": abs(factor - 1) <= 0.05,
            "mismatched": i % 2 == 1,
            "two_wheel_lift": lift,
            "rollover": roll,
            "peak_abs_ltr": 0.95 if lift is None else 1.0,
            "first_caution": caution,
            "first_warning": warning,
            **judge_run(lift, roll, caution, warning).as_dict(),
            "caution_score": 0.0 if caution is None else 0.9,
            "warning_score": 0.0 if warning is None else 0.8,
            "oracle_first_prediction": None if roll is None else 0.9,
            "roll_error_0.5s": 0.1,
            "roll_error_1s": 0.2,
            "roll_error_2s": 0.3,
        }
        for q in THRESHOLDS:
            row[f"first_lift_p{q:g}"] = caution
            row[f"first_rollover_p{q:g}"] = warning
        rows.append(row)
    return pd.DataFrame(rows)


@pytest.fixture
def fake_battery(monkeypatch):
    """run_battery replaced by the summary of a made-up table (the summary code is the real one)."""
    import rollover.evaluation as E

    def run_battery(battery, progress=None, workers=None, scheduler=None, resume_dir=None, planned=None):
        table = _fake_battery_runs()
        summary = E.summarise(table)
        summary["left_out_never_roll_over"] = ["tall_suv j-turn bank 0 deg"]
        samples = pd.DataFrame({"run": [2], "t": [1.0], "p_lift": [0.5], "p_rollover": [0.4]})
        return E.BatteryResult(runs=table, summary=summary, samples=samples)

    monkeypatch.setattr(E, "run_battery", run_battery)
    monkeypatch.setattr(E, "plan_battery", lambda *args, **kwargs: ([], []))  # no critical-speed search


@pytest.fixture
def quick_ranking(monkeypatch):
    """The sensor ranking over one short maneuver instead of two long ones."""
    import rollover.analysis.sensor_ranking as SR
    from rollover.standards.procedures import build

    monkeypatch.setattr(SR, "ranking_maneuvers", lambda v: [(build("step", v, 60 * KMH), 60 * KMH)])


def _json_outputs(runner, log, tmp_path) -> dict[str, str]:
    commands = {
        "vehicles": ["vehicles"],
        "simulate": ["simulate", "--maneuver", "fishhook", "--duration", "2"],
        "compare-models": [
            "compare-models",
            "--maneuver",
            "step",
            "--duration",
            "1",
            "--models",
            "full,yaw-roll",
        ],
        "estimate": [
            "estimate",
            str(log),
            "--vehicle",
            "thesis",
            "--observer",
            "dynamic",
            "--out",
            str(tmp_path / "e.csv"),
        ],
        "estimate-cg": ["estimate-cg", str(log), "--vehicle", "thesis", "--out", str(tmp_path / "cg.csv")],
        "run": ["run", str(log), "--vehicle", "thesis", "--out", str(tmp_path / "run")],
        "cases": ["cases", "--case", "I"],
        "lyapunov": ["lyapunov"],
        "observability": ["observability"],
        "sensors rank": ["sensors", "rank"],
        "evaluate": ["evaluate", "--out", str(tmp_path / "ev")],
    }
    out = {}
    for name, args in commands.items():
        res = runner.invoke(main, [*args, "--json"])
        assert res.exit_code == 0, f"{name}: {res.output}"
        out[name] = res.stdout
    return out


def test_every_json_key_is_snake_case_with_its_unit(runner, log, tmp_path, fake_battery, quick_ranking):
    outputs = _json_outputs(runner, log, tmp_path)
    for name, text in outputs.items():
        assert "\\/" not in text, name
        doc = json.loads(text)
        assert key_problems(doc) == [], name
    # the summary file the run writes is the --json summary, both through rollover.io.tables.json_text
    assert json.loads((tmp_path / "run" / "summary.json").read_text()) == json.loads(outputs["run"])
    sim = json.loads(outputs["simulate"])
    assert {"peak_roll_deg", "duration_s", "speed_kmh", "two_wheel_lift_s"} <= set(sim)
    cmp = json.loads(outputs["compare-models"])
    assert "rms_ay_error_m_s2" in cmp[0] and "rms_roll_rate_error_deg_s" in cmp[0] and "verdict" in cmp[0]


def test_the_key_rule_catches_what_it_should():
    assert key_problems({"lead_time": 0.3}) == [".lead_time: a time without _s"]
    assert key_problems({"peak_ay": 3.0}) == [".peak_ay: a quantity without a unit suffix"]
    assert key_problems({"rms_roll [deg]": 3.0}) == [".rms_roll [deg]: not snake_case"]
    assert key_problems({"roll_prediction_error_0.5s_median": 0.1}) != []
    assert key_problems({"lead_time_s": None, "peak_abs_ltr": 0.5, "detection_rate": 1.0, "runs": 3}) == []
    assert json_key("rms_roll_rate [deg/s]") == "rms_roll_rate_deg_s"
    assert json_key("peak_ay [m/s^2]") == "peak_ay_m_s2"


UNITS_IN_HEADERS = re.compile(r"\[[^\]\s]+\]")


def _check_readable(text: str, headers: list[str], cells: list[str] = ()) -> None:
    assert "…" not in text and "..." not in text
    for h in headers:
        for unit in UNITS_IN_HEADERS.findall(h):
            assert unit in text, f"{unit} of {h!r} lost"
    for c in cells:
        assert c in text, f"cell {c!r} cut"


@pytest.mark.parametrize("columns", ["60", "80", "200"])
def test_tables_stay_readable_at_any_width_when_piped(runner, columns, monkeypatch):
    monkeypatch.setenv("COLUMNS", columns)
    res = runner.invoke(main, ["vehicles"])
    assert res.exit_code == 0
    _check_readable(
        res.stdout, ["mass [kg]", "track [m]", "CG height [m]", "tip angle [deg]"], ["thesis_as_printed"]
    )
    res = runner.invoke(main, ["vehicle", "show", "tall_suv"])
    assert res.exit_code == 0
    _check_readable(res.stdout, [], ["kg m^2", "N s/m", "cg_to_front_axle", "rolling_radius_load_share"])
    res = runner.invoke(
        main, ["compare-models", "--maneuver", "step", "--duration", "1", "--models", "full,separated-pitch"]
    )
    assert res.exit_code == 0
    _check_readable(
        res.stdout,
        ["rms roll error [deg]", "peak roll error [deg]", "peak ay error [m/s^2]", "two wheel lift [s]"],
        ["separated-pitch"],
    )
    res = runner.invoke(main, ["observability"])
    assert res.exit_code == 0
    _check_readable(res.stdout, [], ["1.77e+03"])
    assert max(len(line) for line in res.stdout.splitlines()) <= int(columns)


@pytest.mark.parametrize("columns", ["60", "200"])
def test_evaluate_and_ranking_tables_keep_their_units(capsys, monkeypatch, columns):
    import rollover.evaluation as E
    from rollover.cli.analysis import print_ranking
    from rollover.cli.evaluate import print_evaluation

    monkeypatch.setenv("COLUMNS", columns)
    summary = E.summarise(_fake_battery_runs())
    print_evaluation(summary)
    out = capsys.readouterr().out
    _check_readable(out, [], ["lead_time_median_s", "roll_prediction_error_1000ms_rollover_runs_median"])
    if columns == "200":  # a table row: figure, value, unit
        assert re.search(r"lead_time_median_s\W+0\.4\W.*\bs\W*$", out, flags=re.M)
    ranking = [
        {
            "name": "ay + roll rate + suspension",
            "cost": 3.0,
            "roll_bound_deg": 0.01,
            "ltr_bound": 0.02,
            "achieved_roll_rms_deg": 0.1,
        }
    ]
    print_ranking(ranking, "thesis", check=True)
    _check_readable(
        capsys.readouterr().out, ["roll bound [deg]", "achieved roll RMS [deg]"], ["suspension", "0.0100"]
    )


def test_vehicle_show_and_simulate_print_their_units(runner):
    res = runner.invoke(main, ["vehicle", "show", "thesis"])
    assert re.search(r"mass\W+1740\W+kg", res.stdout)
    assert re.search(r"static tip angle\W+46\.0\W+deg", res.stdout)
    res = runner.invoke(main, ["simulate", "--maneuver", "step", "--duration", "2"])
    assert "deg" in res.stdout and "m/s^2" in res.stdout


# -- error messages ---------------------------------------------------------------------------


def test_errors_echo_the_users_units_and_name_the_option(runner, log, tmp_path):
    res = runner.invoke(main, ["simulate", "--speed", "-50"])
    assert res.exit_code == 2 and "--speed" in res.output and "-50 km/h" in res.output
    assert "13.89" not in res.output and "m/s" not in res.output
    res = runner.invoke(main, ["simulate", "--speed", "inf"])
    assert "must be finite, got inf km/h" in res.output
    res = runner.invoke(
        main, ["estimate-cg", str(log), "--forgetting", "abc", "--out", str(tmp_path / "c.csv")]
    )
    assert res.exit_code == 2 and "'--forgetting'" in res.output and "'abc'" in res.output
    res = runner.invoke(
        main, ["estimate-cg", str(log), "--forgetting", "1.5", "--out", str(tmp_path / "c.csv")]
    )
    assert res.exit_code == 2 and "'--forgetting'" in res.output and "1.5" in res.output
    res = runner.invoke(main, ["run", "--bank-mode", "flat"])
    assert res.exit_code == 2 and "'--bank-mode'" in res.output
    res = runner.invoke(main, ["compare-models", "--models", "full"])
    assert res.exit_code == 2 and "'--models'" in res.output and "two or more" in res.output


def test_an_empty_csv_is_named(runner, tmp_path):
    empty = tmp_path / "empty.csv"
    empty.write_text("")
    for args in (
        ["run", str(empty), "--out", str(tmp_path / "o")],
        ["estimate", str(empty), "--out", str(tmp_path / "e.csv")],
        ["estimate-cg", str(empty), "--out", str(tmp_path / "c.csv")],
    ):
        res = runner.invoke(main, args)
        assert res.exit_code == 1 and str(empty) in res.output and "empty" in res.output, args
        assert "Traceback" not in res.output
    header_only = tmp_path / "header.csv"
    header_only.write_text("t,meas_ay\n")
    res = runner.invoke(main, ["run", str(header_only), "--out", str(tmp_path / "o")])
    assert res.exit_code == 1 and str(header_only) in res.output


def test_messages_print_plain_numbers(runner, tmp_path):
    bad = tmp_path / "dup.csv"
    bad.write_text("t,meas_ay\n0,0\n0.1,0\n0.1,0\n")
    res = runner.invoke(main, ["run", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 1
    assert "line 4" in res.output and "t = 0.1 after 0.1" in res.output and "np." not in res.output
    with pytest.raises(Exception, match=r"^probability 0\.94 is too high$") as info:
        fail(ValueError(f"probability {np.float64(0.94)!r} is too high"))
    assert "np.float64" not in str(info.value)


def test_inf_is_called_infinite_not_a_unit_slip(runner, tmp_path):
    bad = tmp_path / "inf.csv"
    bad.write_text("t,meas_ay\n0,0\n0.01,inf\n0.02,0\n")
    res = runner.invoke(main, ["run", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 1 and "infinite" in res.output and "line 3" in res.output
    assert "declare its unit" not in res.output
    slip = tmp_path / "slip.csv"
    slip.write_text("t,meas_roll_rate\n0,0\n0.01,45\n")
    with pytest.raises(LogError, match="line 3: meas_roll_rate reaches 45, .*declare its unit"):
        read_log(slip)


def test_map_refuses_an_unknown_target_and_unit_uses_our_names(runner, log, tmp_path):
    out = str(tmp_path / "e.csv")
    res = runner.invoke(main, ["estimate", str(log), "--out", out, "--map", "meas_lat=meas_ay"])
    assert res.exit_code == 1 and "'meas_lat'" in res.output and "meas_ay" in res.output
    assert str(log) in res.output
    df = pd.read_csv(log).rename(columns={"meas_ay": "LatAcc"})
    df["LatAcc"] = df["LatAcc"] / GRAVITY
    theirs = tmp_path / "theirs.csv"
    df.to_csv(theirs, index=False)
    res = runner.invoke(
        main, ["estimate", str(theirs), "--out", out, "--map", "meas_ay=LatAcc", "--unit", "LatAcc=g"]
    )
    assert res.exit_code == 1 and "our name of a mapped column" in res.output
    res = runner.invoke(
        main,
        [
            "estimate",
            str(theirs),
            "--vehicle",
            "thesis",
            "--out",
            out,
            "--map",
            "meas_ay=LatAcc",
            "--unit",
            "meas_ay=g",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    for command in ("run", "estimate", "estimate-cg"):
        text = " ".join(runner.invoke(main, [command, "--help"]).output.split())
        assert "Read our column COLUMN from the log's column NAME" in text
        assert "the same names as --map" in text


def test_help_documents_the_battery_and_the_steering_table(runner):
    text = " ".join(runner.invoke(main, ["evaluate", "--help"]).output.split())
    for key in (
        "vehicles",
        "maneuvers",
        "banks_deg",
        "speed_factors",
        "seeds",
        "duration_s",
        "min_speed_kmh",
    ):
        assert key in text
    text = " ".join(runner.invoke(main, ["simulate", "--help"]).output.split())
    for col in ("'t'", "'handwheel_deg'", "'steer_deg'", "'brake_torque'"):
        assert col in text


def test_battery_speeds_carry_their_unit(tmp_path):
    from rollover.evaluation import Battery, BatteryError

    path = tmp_path / "b.toml"
    path.write_text(
        'vehicles = ["thesis"]\nbanks_deg = [2.0]\nduration_s = 4.0\n'
        "min_speed_kmh = 36\nmax_speed_kmh = 108\n"
    )
    b = Battery.from_toml(path)
    assert b.min_speed == pytest.approx(10.0) and b.max_speed == pytest.approx(30.0)
    assert b.banks == (2.0,) and b.duration == 4.0
    path.write_text("max_speed = 40\n")
    with pytest.raises(
        BatteryError, match=r"max_speed is gone \(it was in m/s\); give max_speed_kmh .* = 144"
    ):
        Battery.from_toml(path)
    path.write_text("banks = [0.0]\nbanks_deg = [1.0]\n")
    with pytest.raises(BatteryError, match=r"banks given twice \(as banks_deg and banks\)$"):
        Battery.from_toml(path)
    path.write_text("min_speed_kmh = 100\nmax_speed_kmh = 50\n")
    with pytest.raises(BatteryError, match="min_speed_kmh < max_speed_kmh"):
        Battery.from_toml(path)
    path.write_text("seeds = 3\n")
    with pytest.raises(BatteryError, match=r": seeds must be a list of integers, got 3$"):
        Battery.from_toml(path)


# -- log errors name the file line, whole or in chunks ------------------------------------


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(min_value=2, max_value=25),
    data=st.data(),
    chunk_rows=st.integers(min_value=1, max_value=8),
    kind=st.sampled_from(["text", "inf", "no time", "repeat", "slip"]),
)
def test_a_log_error_names_the_line_from_the_top_of_the_file(n, data, chunk_rows, kind):
    bad = data.draw(st.integers(min_value=1 if kind == "repeat" else 0, max_value=n - 1))
    t = [f"{0.01 * i:.2f}" for i in range(n)]
    ay = ["0.5"] * n
    if kind == "text":
        ay[bad] = "abc"
    elif kind == "inf":
        ay[bad] = "-inf"
    elif kind == "no time":
        t[bad] = ""
    elif kind == "repeat":
        t[bad] = t[bad - 1]
    else:
        ay[bad] = "600"
    text = "t,meas_ay\n" + "".join(f"{a},{b}\n" for a, b in zip(t, ay, strict=True))
    line = f"line {bad + 2}"  # the header is line 1
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "log.csv"
        path.write_text(text)
        with pytest.raises(LogError) as whole:
            read_log(path)
        assert str(path) in str(whole.value) and line in str(whole.value)
        with pytest.raises(LogError) as chunked:
            for _ in iter_log(path, chunk_rows=chunk_rows):
                pass
        assert str(path) in str(chunked.value) and line in str(chunked.value)
        assert "np." not in str(chunked.value)


def test_chunk_boundary_disorder_names_the_line(tmp_path):
    path = tmp_path / "log.csv"
    rows = [0.0, 0.1, 0.2, 0.15, 0.3]
    path.write_text("t,meas_ay\n" + "".join(f"{r},0\n" for r in rows))
    with pytest.raises(LogError, match=r"line 5 \(t = 0\.15 after 0\.2\)"):
        list(iter_log(path, chunk_rows=3))
    with pytest.raises(LogError, match=r"line 5 \(t = 0\.15 after 0\.2\)"):
        read_log(path)


def test_parquet_rows_count_from_one(tmp_path):
    path = tmp_path / "log.parquet"
    pd.DataFrame({"t": [0.0, 0.1, math.inf], "meas_ay": [0.0, 0.0, 0.0]}).to_parquet(path)
    with pytest.raises(LogError, match="line 3: time is infinite"):
        read_log(path)
    with pytest.raises(LogError, match="line 3: time is infinite"):
        list(iter_log(path, chunk_rows=2))


def test_an_empty_battery_or_a_broken_settings_file_is_named(runner, tmp_path):
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    res = runner.invoke(main, ["evaluate", "--battery", str(empty), "--out", str(tmp_path / "ev")])
    assert res.exit_code == 1 and str(empty) in res.output and "empty" in res.output
    broken = tmp_path / "broken.toml"
    broken.write_text("horizon = [")
    res = runner.invoke(main, ["run", "--settings", str(broken), "--out", str(tmp_path / "o")])
    assert res.exit_code == 1 and str(broken) in res.output and "not valid TOML" in res.output
    res = runner.invoke(main, ["evaluate", "--battery", str(broken), "--out", str(tmp_path / "ev")])
    assert res.exit_code == 1 and str(broken) in res.output and "not valid TOML" in res.output
    bad = tmp_path / "bad.toml"
    bad.write_text("[monitor]\nhorizon = -1.0\n")
    res = runner.invoke(main, ["run", "--settings", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 1 and str(bad) in res.output and "Traceback" not in res.output
