"""The sensor models one sample at a time, for a closed loop.

``rollover.physics.sensors.measure`` samples a finished trajectory; a controller in the loop needs
each sample as the truth reaches it. :class:`SensorStream` draws its random numbers in the
order ``measure`` does (per sensor: the initial bias, the bias walk, the white noise, the
dropouts, over the same number of samples), so that a closed-loop run of a given duration
and seed hands the controller the values a log of that run with the same seed would hold.
The one difference is the first-order lag, filtered here at the loop's step instead of on
the recorded truth grid.
"""

from __future__ import annotations

import math

import numpy as np

from ..models import full_car as FC
from ..physics.sensors import (
    DEFAULT_SENSORS,
    IMU_ACCEL_COLUMNS,
    IMU_GYRO_COLUMNS,
    ImuMounting,
    SensorError,
    SensorSpec,
)
from ..units import GRAVITY

_STATE_SLOTS = {name: i for i, name in enumerate(FC.STATE_NAMES)}


class SensorStream:
    """Sensor samples from the truth, one at a time.

    Parameters
    ----------
    duration : float
        Length of the run [s] (sets how many random numbers each sensor draws).
    sensors : dict, optional
        Sensor name to spec; ``rollover.physics.sensors.DEFAULT_SENSORS`` by default.
    seed : int
        Random seed (as ``rollover.physics.sensors.measure``).
    mounting : ImuMounting, optional
        Misalignment and scale error of the inertial sensors.
    """

    def __init__(
        self,
        duration: float,
        sensors: dict[str, SensorSpec] | None = None,
        seed: int = 0,
        mounting: ImuMounting | None = None,
    ):
        self.sensors = dict(DEFAULT_SENSORS if sensors is None else sensors)
        if not self.sensors:
            raise SensorError("no sensors configured")
        self.rate = max(s.rate for s in self.sensors.values())
        self.rotation = None if mounting is None else mounting.rotation()
        self.accel_scale = 1.0 if mounting is None else mounting.accel_scale
        rng = np.random.default_rng(seed)
        t_end = float(duration)
        self._draws: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        for name, spec in self.sensors.items():
            dt = 1.0 / spec.rate
            t_s = np.arange(0.0, t_end + 0.5 * dt, dt)
            n = len(t_s)
            bias = rng.uniform(-spec.bias, spec.bias) if spec.bias > 0 else 0.0
            bias = np.full(n, bias)
            if spec.bias_walk > 0:
                bias = bias + np.cumsum(rng.normal(0.0, spec.bias_walk * math.sqrt(dt), n))
            noise = rng.normal(0.0, spec.noise, n) if spec.noise > 0 else np.zeros(n)
            blank = np.zeros(n, dtype=bool)
            if spec.dropout_rate > 0 and spec.dropout_length > 0:
                starts = t_s[rng.random(n) < spec.dropout_rate * dt]
                for t0 in starts:
                    blank |= (t_s >= t0) & (t_s < t0 + spec.dropout_length)
            self._draws[name] = (bias, noise, blank)
        self._filtered: dict[str, float] = {}
        self._t_filter: float | None = None
        self._radius: float | None = None
        self._held: dict[str, float] = {}
        self._last_index: dict[str, int] = {}

    # -- the truth signals ------------------------------------------------------------------
    def _truth(self, state: np.ndarray, outputs: np.ndarray) -> dict[str, float]:
        aux = FC.AUX_NAMES
        values = {name: float(outputs[slot]) for name, slot in aux.items()}
        values.update({name: float(state[slot]) for name, slot in _STATE_SLOTS.items()})
        if self.rotation is not None:
            acc = self.accel_scale * self.rotation @ np.array([values[c] for c in IMU_ACCEL_COLUMNS])
            gyro = self.rotation @ np.array([values[c] for c in IMU_GYRO_COLUMNS])
            values.update(zip(IMU_ACCEL_COLUMNS, acc, strict=True))
            values.update(zip(IMU_GYRO_COLUMNS, gyro, strict=True))
        wheels = float(np.mean(state[FC.WHEEL_SPEED : FC.WHEEL_SPEED + 4]))
        if self._radius is None:  # as rollover.physics.sensors.derived_truth: from the first sample
            self._radius = values["vx"] / wheels if wheels > 1e-6 else 0.3
        values["wheel_speed"] = wheels * self._radius
        centripetal = values["vx"] * values["yaw_rate_body"]
        values["tilt"] = math.asin(min(max((values["ay_body"] - centripetal) / GRAVITY, -1.0), 1.0))
        return values

    def follow(self, t: float, state: np.ndarray, outputs: np.ndarray) -> None:
        """Advance the sensors' lags to time ``t`` with the truth there.

        Call it at every step of the loop (the lag is filtered at that step).

        Parameters
        ----------
        t : float
            Time [s].
        state : numpy.ndarray
            Full-car state.
        outputs : numpy.ndarray
            Full-car outputs (``rollover.models.full_car.AUX_*`` slots).
        """
        values = self._truth(state, outputs)
        for name, spec in self.sensors.items():
            if spec.truth not in values:
                raise SensorError(f"no truth signal {spec.truth!r} for sensor {name!r}")
            x = values[spec.truth]
            if spec.lag > 0 and self._t_filter is not None:
                alpha = 1.0 - math.exp(-(t - self._t_filter) / spec.lag)
                x = self._filtered[name] + alpha * (x - self._filtered[name])
            self._filtered[name] = x
        self._t_filter = t

    def sample(self, t: float) -> dict[str, float]:
        """The readings at time ``t`` (after :meth:`follow` at ``t``), by log column name.

        A sensor slower than the fastest holds its last sample, as in a log.

        Parameters
        ----------
        t : float
            Time [s], on the fastest sensor's grid.

        Returns
        -------
        dict
            ``meas_<sensor>`` to the reading (NaN in a dropout).
        """
        out: dict[str, float] = {}
        for name, spec in self.sensors.items():
            bias, noise, blank = self._draws[name]
            j = min(int(math.floor(t * spec.rate + 1e-6)), len(noise) - 1)
            if self._last_index.get(name) != j:
                x = self._filtered[name] + bias[j] + noise[j]
                if spec.quantization > 0:
                    x = round(x / spec.quantization) * spec.quantization
                if math.isfinite(spec.saturation):
                    x = min(max(x, -spec.saturation), spec.saturation)
                self._held[name] = math.nan if blank[j] else x
                self._last_index[name] = j
            out[f"meas_{name}"] = self._held[name]
        return out
