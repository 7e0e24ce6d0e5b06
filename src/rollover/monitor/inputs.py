"""A sample's readings as the measurement vector, and the handwheel rate the predictor holds."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..estimation import signals as S
from .status import SENSORS, MonitorError


def measurement_vector(measurements, inputs: Mapping | None = None) -> np.ndarray:
    """One sample's readings as a vector in ``signals.MEAS_NAMES`` order (NaN where missing).

    Parameters
    ----------
    measurements : Mapping or array_like
        Readings by name (``vx``, ``ay`` ...; ``meas_`` prefixes accepted) or a vector in
        ``MEAS_NAMES`` order.
    inputs : Mapping, optional
        Driver inputs known to the system: ``handwheel`` [rad] (overrides the reading).

    Returns
    -------
    numpy.ndarray
    """
    if isinstance(measurements, Mapping):
        z = np.full(S.N_MEAS, np.nan)
        for key, value in measurements.items():
            name = key if key.startswith("meas_") else f"meas_{key}"
            if name not in S.MEAS_NAMES:
                raise MonitorError(f"unknown measurement {key!r}; known: {', '.join(SENSORS)}")
            z[S.MEAS_NAMES.index(name)] = np.nan if value is None else float(value)
    else:
        z = np.array(measurements, dtype=float).reshape(-1)
        if z.shape[0] != S.N_MEAS:
            raise MonitorError(
                f"a measurement vector has {S.N_MEAS} entries ({', '.join(SENSORS)}), got {z.shape[0]}"
            )
    if inputs:
        for key, value in inputs.items():
            if key != "handwheel":
                raise MonitorError(f"unknown input {key!r}; the monitor takes 'handwheel' [rad]")
            z[S.HANDWHEEL] = float(value)
    return z


class HandwheelTracker:
    """The last healthy handwheel angle and its low-passed rate.

    Parameters
    ----------
    rate_time_constant : float
        Low-pass time constant of the rate [s].
    hold_after : float
        With no fresh reading this long [s], the rate drops to 0 (the angle is held).
    """

    def __init__(self, rate_time_constant: float = 0.03, hold_after: float = 0.1):
        self.rate_time_constant = rate_time_constant
        self.hold_after = hold_after
        self.angle = 0.0
        self.rate = 0.0
        self.t: float | None = None

    def step(self, t: float, reading: float, healthy: bool) -> float:
        """Take one sample's reading; returns the angle to use [rad].

        Parameters
        ----------
        t : float
            Time [s].
        reading : float
            Handwheel reading [rad].
        healthy : bool
            Whether the reading passed the health checks.

        Returns
        -------
        float
        """
        if healthy:
            if self.t is not None and t > self.t:
                rate = (float(reading) - self.angle) / (t - self.t)
                self.rate += min((t - self.t) / self.rate_time_constant, 1.0) * (rate - self.rate)
            self.angle = float(reading)
            self.t = t
        elif self.t is not None and t - self.t > self.hold_after:
            self.rate = 0.0  # no fresh handwheel reading: hold the angle
        return self.angle
