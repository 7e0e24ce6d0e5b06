"""The joint state-and-parameter EKF (CG height and mass augmented) against the simulated truth."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover import simulate
from rollover.cli import main
from rollover.estimation.joint import CG_HEIGHT, MASS, JointCgMassFilter, estimate_cg_height_joint
from rollover.maneuvers import standard as M
from rollover.physics.mismatch import MismatchDraw
from rollover.physics.sensors import with_measurements
from rollover.units import DEG, KMH
from rollover.vehicle.record import load_vehicle


@pytest.fixture(scope="module")
def thesis():
    return load_vehicle("thesis")


@pytest.fixture(scope="module")
def raised_turn(thesis):
    """A steady turn of the thesis car with its CG 8 cm above the file's (mass nominal)."""
    truth = MismatchDraw(cg_shift=0.08).vehicle(thesis)
    r = simulate(truth, M.constant_steer(40 * DEG, duration=8), 60 * KMH)
    return truth, with_measurements(r.table, seed=3)


@pytest.fixture(scope="module")
def joint_turn(thesis, raised_turn):
    _, log = raised_turn
    return estimate_cg_height_joint(log, thesis, mass=thesis.body.mass, mass_sigma=0.02 * thesis.body.mass)


def test_the_joint_filter_finds_a_raised_cg_it_was_not_told_about(thesis, raised_turn, joint_turn):
    truth, log = raised_turn
    h = truth.body.cg_height
    est = joint_turn
    assert est["cg_height"].notna().all() and est["valid"].all()
    # the file is 10 % low; the joint filter's last sample is within 4 % (measured: -1.5 %)
    final = est["cg_height"].iloc[-1]
    assert abs(final - h) / h < 0.04
    assert abs(final - h) < abs(thesis.body.cg_height - h) / 2
    # its sigma shrinks from the prior's 10 cm and still covers the truth at the end
    assert est["cg_height_sigma"].iloc[-1] < 0.05
    assert abs(final - h) <= 3 * est["cg_height_sigma"].iloc[-1]
    assert est["ssf"].iloc[-1] == pytest.approx(thesis.track / (2 * final))


def test_straight_driving_leaves_the_cg_at_the_prior(thesis):
    log = with_measurements(simulate(thesis, M.straight(1.5), 60 * KMH).table, seed=1)
    est = estimate_cg_height_joint(log, thesis)
    # no lateral excitation: the filter still updates on every sample (the start-up transient
    # moves it 2.3 cm, measured), but its sigma stays wide and covers the truth
    err = abs(est["cg_height"].iloc[-1] - thesis.body.cg_height)
    sigma = est["cg_height_sigma"].iloc[-1]
    assert err < 0.04 and sigma > 0.05 and err < 3 * sigma
    assert not est["excited"].any()


def test_the_parameters_stay_physical(thesis):
    f = JointCgMassFilter(thesis)
    z = np.full(10, np.nan)
    z[0] = 16.0
    f.step(0.0, z)
    f.x[CG_HEIGHT], f.x[MASS] = 50.0, 1e6  # a runaway; the next sample projects it back
    f.step(0.01, z)
    assert f.low <= f.cg_height <= f.high
    assert f.mass_bounds[0] <= f.mass <= f.mass_bounds[1]


def test_bad_settings_are_refused(thesis):
    with pytest.raises(ValueError, match="cg_height_walk"):
        JointCgMassFilter(thesis, cg_height_walk=float("nan"))
    with pytest.raises(ValueError, match="prior mass"):
        JointCgMassFilter(thesis, mass=-1.0)


def test_cli_method_joint_ekf(tmp_path, raised_turn):
    _, log = raised_turn
    path = tmp_path / "turn.csv"
    log.iloc[:300].to_csv(path, index=False)
    res = CliRunner().invoke(
        main,
        [
            "estimate-cg",
            str(path),
            "--vehicle",
            "thesis",
            "--method",
            "joint-ekf",
            "--out",
            str(tmp_path / "cg.csv"),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert 0.3 < summary["final_cg_height_m"] < 1.5
    cg = pd.read_csv(tmp_path / "cg.csv")
    assert {"cg_height", "cg_height_sigma", "excited", "mass", "mass_sigma"} <= set(cg.columns)
    assert cg["cg_height"].notna().all()
