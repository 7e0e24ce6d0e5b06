"""Synthetic truths drawn from a mismatch spec's uniform ranges, for the CG combination's tests."""

from __future__ import annotations

import numpy as np

from rollover.physics.mismatch import MismatchSpec


def cg_draws(spec: MismatchSpec, h0: float, mass: float, n: int, rng: np.random.Generator):
    """(mu, truth CG height, kappa) of ``n`` draws: a payload placed ``spec.payload_height``
    above the CG, a further CG shift, and a roll-stiffness factor, each uniform in its range."""
    payload = spec.mass * rng.uniform(-1, 1, n) * mass
    mu = (mass + payload) / mass
    truth = h0 + payload * spec.payload_height / (mass + payload) + spec.cg_height * rng.uniform(-1, 1, n)
    kappa = 1 + spec.roll_stiffness * rng.uniform(-1, 1, n)
    return mu, truth, kappa
