"""The ensemble's members of another mass start from the observer's deflections, not from
springs pushed off their own static state (the observer runs on the vehicle file's springs)."""

from __future__ import annotations

import numpy as np
import pytest

from rollover import load_vehicle, simulate
from rollover.maneuvers import standard as M
from rollover.models import full_car as FC
from rollover.monitor.ensemble import with_mass
from rollover.physics import params as P
from rollover.sim.fast_predictor import FastPredictor
from rollover.units import DEG


@pytest.fixture(scope="module")
def turning():
    """The file's car in a steady turn at |LTR| 0.89: its full-car state and handwheel."""
    nominal = load_vehicle("thesis")
    res = simulate(nominal, M.constant_steer(70 * DEG, duration=6.0), 22.2, dt=1e-3, record_every=10)
    row = res.table.iloc[-1]
    assert 0.85 < abs(row["ltr"]) < 0.93
    return nominal, np.array([row[n] for n in FC.STATE_NAMES], dtype=float), 70 * DEG


@pytest.mark.parametrize("mass_factor", [0.9, 1.1])
def test_a_member_of_another_mass_starts_from_the_same_deflections(turning, mass_factor):
    """Handed the file's state with ``state_vehicle`` the file, a 10 % lighter or heavier
    member predicts what it predicts from the same deflections on its own static compression;
    handed the state as it is, the lighter one's springs sit 12 mm over-compressed and it
    'lifts' at once (the defect this guards against)."""
    nominal, x, handwheel = turning
    member = with_mass(nominal, mass_factor)
    offset = (
        P.pack(member)[P.STATIC_COMPRESSION : P.STATIC_COMPRESSION + 4]
        - P.pack(nominal)[P.STATIC_COMPRESSION : P.STATIC_COMPRESSION + 4]
    )
    assert np.all(np.abs(offset) > 0.008)  # a centimetre: not a rounding matter
    mapped = FastPredictor(member, state_vehicle=nominal)
    own = FastPredictor(member)
    rebased = x.copy()
    rebased[FC.SPRING : FC.SPRING + 4] += offset
    assert mapped.predict(x, handwheel) == own.predict(rebased, handwheel)
    same = FastPredictor(nominal, state_vehicle=nominal)
    assert same.predict(x, handwheel) == FastPredictor(nominal).predict(x, handwheel)
    if mass_factor < 1:
        _, lift_raw, _ = own.predict(x, handwheel)
        _, lift_mapped, _ = mapped.predict(x, handwheel)
        assert lift_raw < 0.05 and not np.isfinite(lift_mapped)
