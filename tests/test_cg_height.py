"""The CG-height estimator against the simulated truth, and its guards."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from rollover import maneuvers as M
from rollover import simulate
from rollover.cli import main
from rollover.estimation.cg_height import CgHeightEstimator, RlsSettings
from rollover.estimation.runner import cg_height_bounds, cg_height_summary, estimate_cg_height
from rollover.models.roll_plane import RollPlaneParams
from rollover.sensors import with_measurements
from rollover.units import DEG, KMH
from rollover.vehicle import load_vehicle

COLUMNS = ["t", "cg_height", "cg_height_sigma", "cg_height_above_roll_axis", "ssf", "excited", "valid"]


@pytest.fixture(scope="module")
def thesis():
    return load_vehicle("thesis")


@pytest.fixture(scope="module")
def raised_turn(thesis):
    """A steady turn of the thesis car with its CG 10 cm above the file's."""
    truth = thesis.with_changes(body={"cg_height": thesis.body.cg_height + 0.1})
    r = simulate(truth, M.constant_steer(40 * DEG, duration=14), 60 * KMH)
    return truth, with_measurements(r.table, seed=3)


def _seconds_of(mask, t):
    return np.cumsum(np.diff(t, prepend=t[0]) * mask)


def test_steady_cornering_tracks_a_raised_cg_the_estimator_was_not_told_about(thesis, raised_turn):
    truth, log = raised_turn
    est = estimate_cg_height(log, thesis)
    assert list(est.columns[:3]) == ["t", "cg_height", "cg_height_sigma"]
    assert est.attrs["roll_axis_source"] == "geometry"
    h = truth.body.cg_height
    after = _seconds_of(np.abs(log["ay"].to_numpy()) > 2.0, log["t"].to_numpy()) >= 5.0
    err = np.abs(est["cg_height"].to_numpy()[after] - h) / h
    # measured: 10 % low 5 s into the turn (the gyro-bias loop settling), +0.5 % at the end
    # of 12 s; the nominal file is 12.5 % low
    assert err.max() < 0.13 and err[-1] < 0.03
    assert abs(est["cg_height"].iloc[-1] - h) < abs(thesis.body.cg_height - h)
    assert est["ssf"].iloc[-1] == pytest.approx(thesis.track / (2 * est["cg_height"].iloc[-1]))
    assert est["valid"].all() and est["excited"].sum() > 500


def test_truth_roll_gives_the_cg_above_ground_not_above_a_roll_axis(thesis):
    r = simulate(thesis, M.constant_steer(30 * DEG, duration=12), 60 * KMH)
    log = with_measurements(r.table, seed=1)
    est = estimate_cg_height(log, thesis, RlsSettings(prior=0.5, prior_covariance=0.1), roll_source="truth")
    assert est["cg_height"].iloc[-1] == pytest.approx(thesis.body.cg_height, rel=0.03)
    assert (est["cg_height"] == est["cg_height_above_roll_axis"] + est["roll_axis_height"]).all()


def test_straight_driving_is_not_informative_and_holds_the_prior(thesis):
    r = simulate(thesis, M.straight(3.0), 60 * KMH)
    log = with_measurements(r.table, seed=2)
    est = estimate_cg_height(log, thesis)
    assert not est["excited"].any()
    assert (est["cg_height"] == thesis.body.cg_height).all()
    s = cg_height_summary(est, thesis)
    assert s["informative_s"] == 0.0 and s["updates"] == 0 and not s["informative"]


def test_excitation_gates():
    rls = CgHeightEstimator(RollPlaneParams.table_i(), RlsSettings())
    assert rls.is_excited(2 * DEG, 0.0, 3.0)
    assert not rls.is_excited(2 * DEG, 0.0, 1.0)  # too little a_y
    assert not rls.is_excited(0.2 * DEG, 0.0, 3.0)  # too little roll
    assert not rls.is_excited(5 * DEG, 0.0, 8.0)  # beyond the lift-off ceiling
    assert not rls.is_excited(2 * DEG, 1.0, 3.0)  # fast roll transient
    assert not rls.is_excited(math.nan, 0.0, 3.0)


def test_an_impossible_update_is_rejected_and_the_estimate_holds():
    params = RollPlaneParams(2000.0, 800.0, 0.8, 150000.0, 10000.0, 1.5, 1.5)
    rls = CgHeightEstimator(
        params, RlsSettings(prior=0.7, prior_covariance=1.0, forgetting=0.9, min_height=0.3, max_height=2.0)
    )
    # data that drive the regression far below ground: the roll has the wrong sign
    for k in range(300):
        rls.step(0.01 * k, -2 * DEG, 0.0, 3.0)
        assert 0.3 <= rls.cg_height <= 2.0
    assert rls.rejected > 0


def test_bounds_are_the_wheel_centre_and_the_roof(thesis):
    low, high = cg_height_bounds(thesis)
    assert low == thesis.tire.radius
    assert high == pytest.approx(min(2.5 * thesis.track, thesis.body.cg_height + 1.0))


def test_settings_are_checked():
    with pytest.raises(ValueError):
        RlsSettings(min_height=1.0, max_height=0.5)
    with pytest.raises(ValueError):
        RlsSettings(max_roll_rate=0.0)


def test_cli_writes_the_columns_and_warns_when_never_informative(tmp_path, thesis, raised_turn):
    runner = CliRunner()
    _, log = raised_turn
    path = tmp_path / "turn.csv"
    log.to_csv(path, index=False)
    res = runner.invoke(
        main, ["estimate-cg", str(path), "--vehicle", "thesis", "--out", str(tmp_path / "cg.csv")]
    )
    assert res.exit_code == 0, res.output
    assert "informative" in res.output and "above the ground" in res.output
    cg = pd.read_csv(tmp_path / "cg.csv")
    assert list(cg.columns) == COLUMNS and cg["cg_height"].notna().all()
    straight = with_measurements(simulate(thesis, M.straight(2.0), 60 * KMH).table, seed=1)
    path = tmp_path / "straight.csv"
    straight.to_csv(path, index=False)
    res = runner.invoke(
        main, ["estimate-cg", str(path), "--vehicle", "thesis", "--out", str(tmp_path / "s.csv"), "--json"]
    )
    assert res.exit_code == 0, res.output
    assert "never informative" in res.stderr
