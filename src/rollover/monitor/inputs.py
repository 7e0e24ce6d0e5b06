"""A sample's readings as the measurement vector, and the handwheel rate the predictor holds."""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping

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
        Driver inputs known to the system: ``handwheel`` [rad] (overrides the reading);
        ``drive_torque`` and ``brake_torque`` are checked here and read by :func:`torques`.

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
            if key not in INPUTS:
                raise MonitorError(
                    f"unknown input {key!r}; the monitor takes 'handwheel' [rad], "
                    "'drive_torque' and 'brake_torque' [N m]"
                )
            if key == "handwheel":
                z[S.HANDWHEEL] = float(value)
        torques(inputs)  # refuses a torque that is no number before any estimator moves
    return z


INPUTS = ("handwheel", "drive_torque", "brake_torque")


def log_inputs(log) -> Iterator[dict | None]:
    """A log's drive and brake torques as the monitor's inputs, row by row.

    Parameters
    ----------
    log : pandas.DataFrame
        The log; ``drive_torque`` and ``brake_torque`` [N m] where it has both.

    Yields
    ------
    dict or None
        ``{"drive_torque": ..., "brake_torque": ...}`` a row, or None a row without them.
    """
    if not {"drive_torque", "brake_torque"} <= set(log.columns):
        yield from (None for _ in range(len(log)))
        return
    drive = log["drive_torque"].to_numpy(dtype=float)
    brake = log["brake_torque"].to_numpy(dtype=float)
    for k in range(len(log)):
        yield {"drive_torque": drive[k], "brake_torque": brake[k]}


def torques(inputs: Mapping | None) -> tuple[float, float] | None:
    """The total drive and brake torques at the wheels among the inputs [N m], or None.

    Parameters
    ----------
    inputs : Mapping, optional
        The sample's inputs (``drive_torque``, ``brake_torque``; a missing one, None or NaN:
        not known this sample).

    Returns
    -------
    tuple of float or None
        ``(drive, brake)`` when both are finite numbers, else None.
    """
    if not inputs:
        return None
    out = []
    for key in ("drive_torque", "brake_torque"):
        value = inputs.get(key)
        if isinstance(value, bool):
            raise MonitorError(f"input {key!r} must be a number of N m, got {value!r}")
        try:
            value = math.nan if value is None else float(value)
        except (TypeError, ValueError):
            raise MonitorError(f"input {key!r} must be a number of N m, got {value!r}") from None
        if not math.isfinite(value):
            return None
        out.append(value)
    return out[0], out[1]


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
