"""Sensor health (``rollover.monitor.health``): the compiled checks against their definition."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from rollover.estimation import signals as S
from rollover.monitor.health import SENSOR_RANGE, SensorHealth
from rollover.monitor.status import SENSORS


def _reference(readings: np.ndarray, stuck_samples: int) -> np.ndarray:
    """The definition, in numpy: missing, out of range, or the same reading ``stuck_samples``
    samples running on a channel that may stick (not the handwheel)."""
    lo = np.array([SENSOR_RANGE[s][0] for s in SENSORS])
    hi = np.array([SENSOR_RANGE[s][1] for s in SENSORS])
    may_stick = np.array([s != "handwheel" for s in SENSORS])
    last = np.full(S.N_MEAS, np.nan)
    repeats = np.zeros(S.N_MEAS, dtype=np.int64)
    out = []
    for z in readings:
        repeats = np.where(z == last, repeats + 1, 0)
        last = z.copy()
        with np.errstate(invalid="ignore"):
            in_range = (z >= lo) & (z <= hi)
        out.append(np.isfinite(z) & in_range & ~(may_stick & (repeats >= stuck_samples - 1)))
    return np.array(out)


# few distinct values, so that runs of equal readings (stuck channels) are common
_reading = st.sampled_from([0.0, 0.01, -0.2, 0.5, 50.0, -50.0, np.nan, np.inf, -np.inf, 1e-3])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.lists(_reading, min_size=S.N_MEAS, max_size=S.N_MEAS), min_size=1, max_size=30),
    st.integers(min_value=1, max_value=6),
)
def test_the_compiled_checks_are_the_definition(rows, stuck_samples):
    readings = np.array(rows, dtype=float)
    health = SensorHealth(stuck_samples=stuck_samples)
    got = np.array([health.check(z) for z in readings])
    assert np.array_equal(got, _reference(readings, stuck_samples))


def test_a_stuck_gyro_is_flagged_and_recovers():
    """The roll-rate gyro reading the same value ``stuck_samples`` samples running is unhealthy
    from that sample until it moves; the handwheel held as long stays healthy."""
    health = SensorHealth(stuck_samples=5)
    z = np.zeros(S.N_MEAS)
    z[S.VX] = 20.0
    flags = []
    for k in range(8):
        z[S.VX] = 20.0 + 0.01 * k  # the speed moves, the gyro and the handwheel do not
        flags.append(health.check(z.copy()))
    flags = np.array(flags)
    assert flags[:4, S.ROLL_RATE].all() and not flags[4:, S.ROLL_RATE].any()
    assert flags[:, S.HANDWHEEL].all() and flags[:, S.VX].all()
    z[S.ROLL_RATE] = 0.05
    assert health.check(z.copy())[S.ROLL_RATE]
