"""Sensor health: each channel checked for a missing value, a value out of its physical range
and a stuck value (the same reading many samples running)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import numpy as np

from ..estimation import signals as S
from ..runtime.jit import jit
from .status import SENSORS

# physical range of each channel; beyond it a reading is a fault, not a measurement
SENSOR_RANGE = {
    "vx": (-5.0, 80.0),
    "ay": (-40.0, 40.0),
    "yaw_rate": (-8.0, 8.0),
    "roll_rate": (-8.0, 8.0),
    "susp_fl": (-0.3, 0.3),
    "susp_fr": (-0.3, 0.3),
    "susp_rr": (-0.3, 0.3),
    "susp_rl": (-0.3, 0.3),
    "tilt": (-math.pi / 2, math.pi / 2),
    "handwheel": (-4 * math.pi, 4 * math.pi),
}
NEVER_STUCK = ("handwheel",)  # a held handwheel legitimately reads the same value


class SensorHealth:
    """Per-channel checks: missing, out of range, stuck.

    Parameters
    ----------
    stuck_samples : int
        Identical consecutive readings that mark a channel stuck.
    ranges : Mapping, optional
        Channel name to its physical (low, high) range in SI units; by default
        ``SENSOR_RANGE``.
    never_stuck : iterable of str, optional
        Channels never flagged stuck; by default ``NEVER_STUCK``.
    """

    def __init__(
        self,
        stuck_samples: int = 50,
        ranges: Mapping[str, tuple[float, float]] | None = None,
        never_stuck: Iterable[str] | None = None,
    ):
        ranges = SENSOR_RANGE if ranges is None else ranges
        never_stuck = NEVER_STUCK if never_stuck is None else tuple(never_stuck)
        self.stuck_samples = stuck_samples
        self.last = np.full(S.N_MEAS, np.nan)
        self.repeats = np.zeros(S.N_MEAS, dtype=np.int64)
        self.lo = np.array([ranges[s][0] for s in SENSORS], dtype=float)
        self.hi = np.array([ranges[s][1] for s in SENSORS], dtype=float)
        self.may_stick = np.array([s not in never_stuck for s in SENSORS])

    def check(self, z: np.ndarray) -> np.ndarray:
        """Healthy flags for one measurement vector (``MEAS_NAMES`` order).

        Parameters
        ----------
        z : numpy.ndarray
            The readings.

        Returns
        -------
        numpy.ndarray
            Booleans, True for a healthy reading.
        """
        healthy = np.empty(z.shape[0], dtype=np.bool_)
        _check(
            np.asarray(z, dtype=float),
            self.last,
            self.repeats,
            self.lo,
            self.hi,
            self.may_stick,
            self.stuck_samples,
            healthy,
        )
        return healthy


@jit
def _check(z, last, repeats, lo, hi, may_stick, stuck_samples, healthy):
    """The checks of one sample, in place: a channel's repeat count rises while its reading
    equals the last one (a NaN never equals), and it is healthy when finite, within its
    range and not stuck (``may_stick`` and ``stuck_samples`` readings alike)."""
    for i in range(z.shape[0]):
        repeats[i] = repeats[i] + 1 if z[i] == last[i] else 0
        last[i] = z[i]
        in_range = z[i] >= lo[i] and z[i] <= hi[i]  # False for a NaN
        stuck = may_stick[i] and repeats[i] >= stuck_samples - 1
        healthy[i] = math.isfinite(z[i]) and in_range and not stuck
