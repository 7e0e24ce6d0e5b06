"""The standard procedures: NCAP fishhook, FMVSS 126, ISO 3888-2, ISO 4138, and their CLI."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from click.testing import CliRunner

from rollover.cli import main
from rollover.maneuvers.standard import constant_steer
from rollover.sim.simulate import simulate
from rollover.standards import fmvss126, iso3888_2, iso4138, ncap_fishhook
from rollover.standards.common import two_wheel_lift_height
from rollover.standards.tasks import run_tasks
from rollover.units import DEG, GRAVITY, INCH
from rollover.vehicle.record import load_vehicle, preset_names
from test_cli_conventions import key_problems


@pytest.fixture(scope="module")
def thesis():
    return load_vehicle("thesis")


def test_tall_suv_tips_up_in_the_fishhook_and_the_sedan_does_not():
    suv = ncap_fishhook.run(load_vehicle("tall_suv"), repeats=1, speeds_mph=(45.0, 50.0))
    assert suv.tip_up and suv.lowest_tip_up_speed_mph == 50.0
    doc = suv.as_dict()
    assert {"ssf", "reference_angle_deg", "runs", "tip_up", "lowest_tip_up_speed_mph"} <= set(doc)
    assert doc["amplitude_deg"] == pytest.approx(6.5 * doc["reference_angle_deg"])
    tipped = [r for r in doc["runs"] if r["tip_up"]]
    assert all(r["max_two_wheel_lift_mm"] >= 2 * INCH * 1000 for r in tipped)
    # each direction climbs the ladder in order and stops at its first tip-up: a tip-up is the
    # direction's last run, and a direction without one ran every speed
    for direction in ("left", "right"):
        runs = [r for r in doc["runs"] if r["direction"] == direction]
        assert [r["speed_mph"] for r in runs] == [45.0, 50.0][: len(runs)]
        assert not any(r["tip_up"] for r in runs[:-1])
        assert runs[-1]["tip_up"] or len(runs) == 2
    sedan = ncap_fishhook.run(load_vehicle("thesis"), repeats=1, speeds_mph=(50.0,))
    assert not sedan.tip_up and sedan.lowest_tip_up_speed_mph is None
    assert "no tip-up" in sedan.verdict() and "SSF 1.04" in sedan.verdict()


def test_the_lift_height_is_the_negative_tire_deflection():
    import pandas as pd

    table = pd.DataFrame(
        {
            "tire_defl_fl": [0.01, -0.06],
            "tire_defl_rl": [0.01, -0.05],
            "tire_defl_fr": [0.02, 0.03],
            "tire_defl_rr": [0.02, 0.03],
        }
    )
    np.testing.assert_allclose(two_wheel_lift_height(table), [0.0, 0.05])


def test_the_fmvss126_ladder_follows_the_rule():
    a = 20 * DEG  # 6.5 A = 130 deg < 270: steps of 0.5 A to 270 deg
    ladder = np.degrees(fmvss126.amplitude_ladder(a))
    assert ladder[0] == pytest.approx(30.0) and np.allclose(np.diff(ladder[:-1]), 10.0)
    assert ladder[-1] == pytest.approx(270.0) and ladder[-2] < 270.0
    big = np.degrees(fmvss126.amplitude_ladder(50 * DEG))  # 6.5 A = 325 deg: 300 deg at most
    assert big[-1] == pytest.approx(300.0) and all(big <= 300.0 + 1e-9)


@pytest.mark.parametrize("name", preset_names())
def test_fmvss126_runs_for_every_preset_and_explains_its_verdict(name):
    result = fmvss126.run(load_vehicle(name), repeats=1, dt=2e-3)
    doc = result.as_dict()
    assert isinstance(doc["pass"], bool) and doc["runs"]
    verdict = result.verdict()
    # FMVSS 126 tests an ESC: the bare vehicle (no controller) neither passes nor fails it
    assert doc["applicable"] is False and doc["esc_fitted"] is False
    assert verdict.startswith("not applicable: no ESC fitted")
    assert ("within the limits" if doc["pass"] else "outside the limits") in verdict
    assert f"A = {doc['reference_angle_deg']:.1f} deg" in verdict and "35 %" in verdict
    assert "nan" not in verdict and "none (" not in verdict
    for run in doc["runs"]:
        assert run["pass"] == (run["reason"] == "within the limits")
        assert "nan" not in run["reason"]
        if run["yaw_ratio_1s"] is not None and run["yaw_ratio_1s"] > 0.35:
            assert not run["pass"] and "35 %" in run["reason"]
        if run["displacement_applies"] and run["lateral_displacement_m"] is not None:
            assert run["amplitude_factor"] >= 5.0 - 1e-9


def test_iso4138_roll_gradient_matches_the_steady_state_of_simulate(thesis):
    result = iso4138.run(thesis, accelerations_g=(0.1, 0.2, 0.3, 0.4, 0.7, 0.9))
    # a steady open-loop turn at 0.3 g: roll over lateral acceleration
    speed = math.sqrt(0.3 * GRAVITY * 40.0)
    steer = 16.0 * (thesis.wheelbase / 40.0 + 0.3 * GRAVITY * 0.0005)
    ss = simulate(thesis, constant_steer(steer, start=0.2, duration=8.0), speed, record_every=10).table
    last = ss[ss["t"] > 7.0]
    gradient = np.degrees(last["roll"].mean()) / (last["ay"].mean() / GRAVITY)
    assert result.roll_gradient == pytest.approx(gradient, rel=0.02)
    assert 0.0 < result.understeer_gradient < 2.0  # the thesis sedan understeers mildly
    assert 0.4 < result.lateral_acceleration_limit < 1.0
    assert "deg/g" in result.verdict()


def test_iso3888_course_and_the_driver(thesis):
    width = iso3888_2.vehicle_width(thesis)
    lanes = iso3888_2.lanes(width)
    assert lanes[0][3] == pytest.approx(1.1 * width + 0.25) and lanes[1][3] == pytest.approx(width + 1.0)
    assert lanes[2][3] == pytest.approx(max(1.3 * width + 0.25, 3.0))
    # lane 3's right edge is 1 m left of lane 1's left edge
    assert lanes[1][2] - 0.5 * lanes[1][3] == pytest.approx(0.5 * lanes[0][3] + 1.0)
    for speed in (40.0, 60.0):  # the driver clears the course with the sedan at 60 km/h
        run = iso3888_2.run(thesis, speed_kmh=speed).as_dict()
        assert run["cleared"] and run["cones_hit"] == 0 and run["two_wheel_lift_s"] is None, speed
    assert {"peak_ay_g", "peak_roll_deg", "peak_abs_ltr", "cones_hit"} <= set(run)
    assert 0.6 < run["peak_ay_g"] < 1.0  # a severe lane change
    # at 70 km/h the course asks more than the tyres give: cones go down
    assert not iso3888_2.run(thesis, speed_kmh=70.0).run["cleared"]


def test_a_cone_inside_the_outline_is_hit(thesis):
    import pandas as pd

    width = iso3888_2.vehicle_width(thesis)
    cone = iso3888_2.cones(width)[0]
    table = pd.DataFrame({"x": [cone[0] - 1.0], "y": [cone[1]], "yaw": [0.0]})
    assert iso3888_2.cones_hit(table, thesis, width) == [tuple(cone)]
    table["y"] = cone[1] - width  # beside it, outside the lane
    assert iso3888_2.cones_hit(table, thesis, width) == []


def test_the_task_runner_keeps_the_order():
    assert run_tasks(pow, [(2, 3), (3, 2)]) == [8, 9]


def test_rollover_test_writes_json_with_unit_keys(tmp_path):
    res = CliRunner().invoke(
        main, ["test", "iso3888-2", "--vehicle", "thesis", "--speed", "40", "--out", str(tmp_path), "--json"]
    )
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert key_problems(doc) == []
    assert (tmp_path / "iso3888-2.json").exists() and (tmp_path / "iso3888-2.png").stat().st_size > 1000
    bad = CliRunner().invoke(main, ["test", "iso4138", "--speed", "40", "--out", str(tmp_path)])
    assert bad.exit_code == 2 and "iso3888-2 only" in bad.output
    missing = CliRunner().invoke(main, ["test", "iso4138", "--vehicle", "nope", "--out", str(tmp_path)])
    assert missing.exit_code == 1 and "Traceback" not in missing.output
    assert re.search(r"nope", missing.output)


def test_a_vehicle_that_drives_past_the_offset_lane_misses_its_gates(thesis):
    import pandas as pd

    width = iso3888_2.vehicle_width(thesis)
    straight_on = pd.DataFrame({"x": np.linspace(-5.0, 70.0, 200), "y": np.zeros(200)})
    assert iso3888_2.gates_missed(straight_on, width) == [25.5, 31.0, 36.5]
    assert iso3888_2.cones_hit(straight_on.assign(yaw=0.0), thesis, width) == []


def test_the_engine_runner_gives_the_serial_results_on_two_workers(thesis):
    # the same engine as the battery and the sweeps (issue 16); results in task order
    from rollover.standards import run_procedure
    from rollover.standards.tasks import engine_runner

    ladder = (0.1, 0.3, 0.5)
    seen = []
    serial = run_procedure("iso4138", thesis, runner=run_tasks, accelerations_g=ladder).as_dict()
    pooled = run_procedure(
        "iso4138", thesis, runner=engine_runner(2, progress=lambda *a: seen.append(a)), accelerations_g=ladder
    ).as_dict()
    assert [p["ay_g"] for p in pooled["points"]] == pytest.approx(
        [p["ay_g"] for p in serial["points"]], rel=1e-9
    )
    assert pooled["roll_gradient_deg_g"] == pytest.approx(serial["roll_gradient_deg_g"], rel=1e-9)
    assert seen[-1][:2] == (len(ladder), len(ladder))
    assert engine_runner(2)(pow, [(2, 3)]) == [8]  # one task: no pool


def test_rollover_test_takes_workers_and_names_a_bad_scheduler(tmp_path):
    pytest.importorskip("distributed")
    bad = CliRunner().invoke(
        main,
        ["test", "iso4138", "--out", str(tmp_path), "--workers", "2", "--scheduler", "tcp://127.0.0.1:9"],
    )
    assert bad.exit_code == 1 and "Dask scheduler" in bad.output and "Traceback" not in bad.output
    zero = CliRunner().invoke(main, ["test", "iso4138", "--out", str(tmp_path), "--workers", "0"])
    assert zero.exit_code == 2 and "--workers" in zero.output
