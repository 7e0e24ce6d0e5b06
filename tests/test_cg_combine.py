"""The monitor's online CG height read as what steady roll identifies (issue 12).

Told the file's mass and roll stiffness, the regression sees h (m / m_file) (k_file / k);
:func:`rollover.monitor.cg_height_posterior.combine` combines that with the priors of all three, so the
CG height moves only as far as the data justify and its sigma covers the truth.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from _cg_draws import cg_draws
from rollover import load_vehicle, simulate
from rollover.estimation import signals as S
from rollover.evaluation.normal_driving import LEAD_IN_SPEED, lead_in
from rollover.monitor import CgHeightSettings, MonitorSettings, RolloverMonitor
from rollover.monitor.cg_height_posterior import combine
from rollover.physics.mismatch import MismatchSpec
from rollover.physics.mismatch import draw as mismatch_draw
from rollover.physics.road import Road
from rollover.physics.sensors import with_measurements

SPEC = MismatchSpec()
SETTINGS = MonitorSettings(cg_height_online=True)
C = SETTINGS.cg_height_estimate


def _combine(seen: float, sigma: float, nominal: float):
    return combine(
        seen,
        sigma,
        nominal,
        SETTINGS.cg_height_std,
        SETTINGS.mass_std,
        C.roll_stiffness_std,
        C.payload_height,
        C.model_std,
    )


def test_combine_is_the_prior_without_information_and_the_data_without_confounds():
    """No information: the prior. No mass or stiffness uncertainty and an exact regression:
    the regression's value, with a sigma that shrinks to 0. The mass and stiffness factors
    the posterior gives reproduce what the regression saw (their product explains the roll)."""
    h0 = 0.70
    assert _combine(0.8, math.inf, h0).cg_height == h0
    exact = combine(0.8, 1e-9, h0, 0.05, 0.0, 0.0, 0.6, 0.0)
    assert exact.cg_height == pytest.approx(0.8, rel=1e-6) and exact.sigma < 1e-6
    post = _combine(0.8, 0.02, h0)
    assert h0 < post.cg_height < 0.8
    assert post.sigma < SETTINGS.cg_height_std
    seen_again = post.cg_height * post.mass_factor / post.roll_stiffness_factor
    assert seen_again == pytest.approx(0.8, rel=0.01)  # within the regression's own 2.5 %


def test_combine_covers_the_mismatch_specs_truths_and_beats_the_file():
    """Over the mismatch spec's own (uniform) draws of payload, CG shift and roll stiffness,
    with the regression seeing h mu / kappa to 3 %: the truth lies within 3 sigma of the
    posterior in at least 95 % of the draws (the raw regression's 3 % sigma covers far fewer),
    and the posterior's RMS error is below the file's (the fixed nominal's) and the raw
    regression's."""
    h0, mass = 0.70, 1500.0
    rng = np.random.default_rng(12)
    n = 4000
    mu, truth, kappa = cg_draws(SPEC, h0, mass, n, rng)
    seen = truth * mu / kappa * (1 + 0.03 * rng.standard_normal(n))
    sigma_seen = 0.03 * seen
    post = [_combine(s, sg, h0) for s, sg in zip(seen, sigma_seen, strict=True)]
    h = np.array([p.cg_height for p in post])
    sig = np.array([p.sigma for p in post])
    assert np.mean(np.abs(h - truth) <= 3 * sig) >= 0.95
    assert np.mean(np.abs(seen - truth) <= 3 * sigma_seen) < 0.8
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    assert rms(h - truth) < rms(h0 - truth)
    assert rms(h - truth) < 0.6 * rms(seen - truth)


def _lead_in_posterior(seed: int):
    """The thesis car's drawn truth driving 14 s of the battery's lead-in (its first curve):
    the truth's CG height, the file's, the regression's and the monitor's posterior."""
    nominal = load_vehicle("thesis")
    d = mismatch_draw(nominal, SPEC, seed)
    truth = d.vehicle(nominal)
    res = simulate(
        truth, lead_in(nominal, 14.0), LEAD_IN_SPEED, Road.flat(), duration=14.0, record_interval=0.01
    )
    log = with_measurements(res.table, seed=100 + seed, mounting=d.mounting())
    mon = RolloverMonitor(nominal, SETTINGS)
    z_all = S.measurement_matrix(log)
    for t, z in zip(log["t"].to_numpy(), z_all, strict=True):
        mon.observe(float(t), z)
    tracker = mon.cg_tracker
    assert tracker.ready
    return truth.body.cg_height, nominal.body.cg_height, tracker.estimate, tracker.posterior, d


@pytest.mark.parametrize("seed", [4, 5])
def test_the_posterior_covers_a_softer_and_a_stiffer_truth(seed):
    """Seed 4 draws a roll stiffness 16 % below the file's and a payload, seed 5 one 13 %
    above: the regression reads the CG 28 % high and 10 % low (docs/estimation.md), outside
    its own 3 sigma. The posterior covers the truth within 3 sigma, its error is below the
    regression's and no larger than the prior's sigma (the file's CG, fixed, is that far off
    by construction), and its sigma is no larger than the prior's."""
    h_true, h_file, (h_seen, s_seen), post, d = _lead_in_posterior(seed)
    assert abs(d.roll_stiffness_factor - 1) > 0.1  # the draws these tests are about
    assert abs(h_seen - h_true) > 3 * s_seen  # the raw regression does not cover
    assert abs(post.cg_height - h_true) <= 3 * post.sigma
    assert abs(post.cg_height - h_true) < abs(h_seen - h_true)
    assert abs(post.cg_height - h_true) <= SETTINGS.cg_height_std
    assert post.sigma <= SETTINGS.cg_height_std
    # the stiffness moves the way the draw went
    assert (post.roll_stiffness_factor - 1) * (d.roll_stiffness_factor - 1) > 0


def test_without_combine_the_predictors_take_the_regression(monkeypatch):
    """``combine = false``: the posterior is the regression's estimate, file mass and stiffness."""
    nominal = load_vehicle("thesis")
    raw = CgHeightSettings(combine=False, margin_sigmas=0.0)  # the predictors at the estimate itself
    settings = MonitorSettings(cg_height_online=True, cg_height_estimate=raw)
    mon = RolloverMonitor(nominal, settings, cg_height_prior=(0.8, 0.02))
    assert mon.cg_height == pytest.approx(0.8)
    assert mon.cg_tracker.posterior.mass_factor == 1.0
    combined = RolloverMonitor(nominal, SETTINGS, cg_height_prior=(0.8, 0.02))
    assert nominal.body.cg_height < combined.cg_height < 0.8
