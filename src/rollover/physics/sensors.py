"""Sensor models: what cheap vehicle sensors would have read during a simulated run.

Each sensor samples a truth signal of the trajectory at its own rate and adds, in order: a
first-order lag, a bias (a random initial value plus a random walk, Rajamani II's
time-varying gyro bias), white noise, quantisation and saturation; dropouts blank it out
(NaN) for a while. Everything is seeded. The log comes out on one time base (the fastest
sensor's rate) with the slower sensors held between their samples; a column is named
``meas_<sensor>`` and is in SI units.

Sensors (defaults argued in docs/estimation.md):

- ``vx``: mean wheel speed times rolling radius: right while the wheels roll, wrong while they
  slip; noise 0.1 m/s.
- ``ay``: lateral accelerometer on the body, which reads g sin(roll + bank) too; noise
  0.05 m/s^2, bias up to 0.1 m/s^2.
- ``yaw_rate``, ``roll_rate``: body-fixed gyros; noise 0.2 deg/s, bias up to 1 deg/s drifting as
  a random walk.
- ``susp_fl`` ... ``susp_rl``: suspension deflection beyond static; noise 0.5 mm.
- ``tilt``: a dynamic tilt sensor: asin of the body's lateral specific force, after removing
  the centripetal term vx * yaw rate, over g, low-passed (0.3 s): right in steady turns and at
  rest (where it reads roll + bank), wrong while the sideslip changes; noise 0.1 deg.
- ``handwheel``: steering-wheel angle sensor; noise 0.05 deg, 0.1 deg steps.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field

from ..config import ConfigModel, validate, validate_record
from ..errors import RolloverError
from ..units import DEG, GRAVITY


class SensorError(RolloverError, ValueError):
    """A sensor configuration is invalid."""


@dataclass(frozen=True)
class SensorSpec:
    """One sensor.

    Parameters
    ----------
    truth : str
        Column of the trajectory (or a derived signal: ``wheel_speed``, ``tilt``).
    rate : float
        Sample rate [Hz].
    noise : float
        White-noise standard deviation (SI units of the signal).
    bias : float
        Bound of the initial bias, drawn uniformly in [-bias, bias].
    bias_walk : float
        Random-walk density of the bias [unit / sqrt(s)].
    lag : float
        Time constant of a first-order low-pass [s] (0: none).
    quantization : float
        Quantisation step (0: none).
    saturation : float
        Largest magnitude the sensor reports (inf: none).
    dropout_rate : float
        Dropouts starting per second (0: none).
    dropout_length : float
        Length of each dropout [s].
    """

    truth: str
    rate: float = 100.0
    noise: float = 0.0
    bias: float = 0.0
    bias_walk: float = 0.0
    lag: float = 0.0
    quantization: float = 0.0
    saturation: float = math.inf
    dropout_rate: float = 0.0
    dropout_length: float = 0.0

    def __post_init__(self) -> None:
        validate_record(_SensorSchema, self, f"sensor {self.truth}", SensorError)


def _amount(default: float = 0.0) -> Any:
    """A non-negative amount (infinity allowed: a sensor that saturates nowhere)."""
    return Field(default, ge=0.0, allow_inf_nan=True)


class _SensorSchema(ConfigModel):
    """The schema of :class:`SensorSpec`."""

    truth: str
    rate: float = Field(100.0, gt=0.0, le=10000.0, json_schema_extra={"allowed": "in (0, 10000] Hz"})
    noise: float = _amount()
    bias: float = _amount()
    bias_walk: float = _amount()
    lag: float = _amount()
    quantization: float = _amount()
    saturation: float = Field(math.inf, gt=0.0, allow_inf_nan=True)
    dropout_rate: float = _amount()
    dropout_length: float = _amount()


class _SensorTable(_SensorSchema):
    """The schema of one sensor's table in a sensor config file (absent keys keep the defaults)."""

    truth: str | None = None  # type: ignore[assignment]
    enabled: bool = True


DEFAULT_SENSORS: dict[str, SensorSpec] = {
    "vx": SensorSpec("wheel_speed", noise=0.1, quantization=0.01),
    "ay": SensorSpec("ay_body", noise=0.05, bias=0.1, bias_walk=0.002, saturation=2.5 * GRAVITY),
    "yaw_rate": SensorSpec(
        "yaw_rate_body", noise=0.2 * DEG, bias=1.0 * DEG, bias_walk=0.02 * DEG, saturation=300 * DEG
    ),
    "roll_rate": SensorSpec(
        "roll_rate_body", noise=0.2 * DEG, bias=1.0 * DEG, bias_walk=0.02 * DEG, saturation=300 * DEG
    ),
    "susp_fl": SensorSpec("susp_defl_fl", noise=0.5e-3, quantization=0.1e-3),
    "susp_fr": SensorSpec("susp_defl_fr", noise=0.5e-3, quantization=0.1e-3),
    "susp_rr": SensorSpec("susp_defl_rr", noise=0.5e-3, quantization=0.1e-3),
    "susp_rl": SensorSpec("susp_defl_rl", noise=0.5e-3, quantization=0.1e-3),
    "tilt": SensorSpec("tilt", noise=0.1 * DEG, lag=0.3, saturation=60 * DEG),
    "handwheel": SensorSpec("handwheel", noise=0.05 * DEG, quantization=0.1 * DEG),
}


def derived_truth(table: pd.DataFrame, name: str) -> np.ndarray:
    """A truth signal: a trajectory column, or one of the derived ``wheel_speed`` and ``tilt``.

    Parameters
    ----------
    table : pandas.DataFrame
        Full-car trajectory.
    name : str
        Column or derived-signal name.

    Returns
    -------
    numpy.ndarray
    """
    if name == "wheel_speed":
        # reference speed from the four wheels' surface speeds; the static rolling radius
        # is implied by the trajectory's wheel speeds against vx at the start
        w = table[[f"wheel_speed_{c}" for c in ("fl", "fr", "rr", "rl")]].to_numpy().mean(axis=1)
        v0, w0 = float(table["vx"].iloc[0]), float(w[0])
        radius = v0 / w0 if w0 > 1e-6 else float(table.attrs.get("rolling_radius", 0.3))
        return w * radius
    if name == "tilt":
        # the lateral specific force less the centripetal part is g sin(tilt) in a steady turn
        centripetal = table["vx"].to_numpy() * table["yaw_rate_body"].to_numpy()
        return np.arcsin(np.clip((table["ay_body"].to_numpy() - centripetal) / GRAVITY, -1.0, 1.0))
    if name not in table:
        raise SensorError(f"no truth column {name!r} in the trajectory")
    return table[name].to_numpy(dtype=float)


@dataclass(frozen=True)
class ImuMounting:
    """How the inertial sensors sit on the body: a small misalignment and a scale error.

    The sensor frame is the body frame turned by ``roll`` about x, then ``pitch`` about the
    turned y; the accelerometers and gyros read the body's specific force and angular rate
    in that frame, and the accelerometers are off by the factor ``accel_scale``.

    Parameters
    ----------
    roll : float
        Misalignment about the body x axis [rad].
    pitch : float
        Misalignment about the body y axis [rad].
    accel_scale : float
        Accelerometer scale factor (1: exact).
    """

    roll: float = 0.0
    pitch: float = 0.0
    accel_scale: float = 1.0

    def __post_init__(self) -> None:
        validate_record(_MountingSchema, self, "IMU mounting", SensorError)

    def rotation(self) -> np.ndarray:
        """The body-to-sensor rotation matrix: ``v_s = R v_b``.

        Returns
        -------
        numpy.ndarray
            3 x 3.
        """
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        # body -> sensor: v_s = Ry(pitch)^T Rx(roll)^T v_b
        return np.array([[cp, 0.0, -sp], [0.0, 1.0, 0.0], [sp, 0.0, cp]]) @ np.array(
            [[1.0, 0.0, 0.0], [0.0, cr, sr], [0.0, -sr, cr]]
        )

    def apply(self, table: pd.DataFrame) -> pd.DataFrame:
        """The trajectory with its body-frame inertial signals as this mounting reads them.

        Parameters
        ----------
        table : pandas.DataFrame
            Full-car trajectory with ``ax_body, ay_body, az_body`` and
            ``roll_rate_body, pitch_rate_body, yaw_rate_body``.

        Returns
        -------
        pandas.DataFrame
            A copy; the six columns turned into the sensor frame, the accelerations scaled.
        """
        out = table.copy()
        rot = self.rotation()
        for cols, scale in (
            (IMU_ACCEL_COLUMNS, self.accel_scale),
            (IMU_GYRO_COLUMNS, 1.0),
        ):
            if not all(c in table for c in cols):
                continue
            body = table[list(cols)].to_numpy(dtype=float)
            out[list(cols)] = scale * body @ rot.T
        return out


IMU_ACCEL_COLUMNS = ("ax_body", "ay_body", "az_body")
IMU_GYRO_COLUMNS = ("roll_rate_body", "pitch_rate_body", "yaw_rate_body")


def measure(
    table: pd.DataFrame,
    sensors: dict[str, SensorSpec] | None = None,
    seed: int = 0,
    mounting: ImuMounting | None = None,
) -> pd.DataFrame:
    """Sample a trajectory through the sensor models.

    Parameters
    ----------
    table : pandas.DataFrame
        Full-car trajectory (``rollover simulate`` table), time column ``t``.
    sensors : dict, optional
        Sensor name to spec; the defaults by default.
    seed : int
        Random seed: the same seed gives the same log.
    mounting : ImuMounting, optional
        Misalignment and scale error of the inertial sensors; exact by default.

    Returns
    -------
    pandas.DataFrame
        Columns ``t`` and ``meas_<sensor>``, on the fastest sensor's time base.
    """
    sensors = DEFAULT_SENSORS if sensors is None else sensors
    if not sensors:
        raise SensorError("no sensors configured")
    if mounting is not None:
        table = mounting.apply(table)
    rng = np.random.default_rng(seed)
    t_truth = table["t"].to_numpy()
    rate = max(s.rate for s in sensors.values())
    t_log = np.arange(t_truth[0], t_truth[-1] + 0.5 / rate, 1.0 / rate)
    t_log = t_log[t_log <= t_truth[-1] + 1e-12]
    out = {"t": t_log}
    for name, spec in sensors.items():
        out[f"meas_{name}"] = _sample(spec, t_truth, derived_truth(table, spec.truth), t_log, rng)
    return pd.DataFrame(out)


def _sample(spec: SensorSpec, t_truth, truth, t_log, rng) -> np.ndarray:
    dt = 1.0 / spec.rate
    t_s = np.arange(t_log[0], t_log[-1] + 0.5 * dt, dt)
    # first-order lag on the fine truth grid (exact for piecewise-linear input to first order)
    if spec.lag > 0:
        filtered = np.empty_like(truth)
        filtered[0] = truth[0]
        alpha = 1.0 - np.exp(-np.diff(t_truth) / spec.lag)
        for k in range(1, len(truth)):
            filtered[k] = filtered[k - 1] + alpha[k - 1] * (truth[k] - filtered[k - 1])
        truth = filtered
    x = np.interp(t_s, t_truth, truth)
    bias = rng.uniform(-spec.bias, spec.bias) if spec.bias > 0 else 0.0
    if spec.bias_walk > 0:
        bias = bias + np.cumsum(rng.normal(0.0, spec.bias_walk * math.sqrt(dt), len(t_s)))
    x = x + bias + (rng.normal(0.0, spec.noise, len(t_s)) if spec.noise > 0 else 0.0)
    if spec.quantization > 0:
        x = np.round(x / spec.quantization) * spec.quantization
    if math.isfinite(spec.saturation):
        x = np.clip(x, -spec.saturation, spec.saturation)
    if spec.dropout_rate > 0 and spec.dropout_length > 0:
        starts = t_s[rng.random(len(t_s)) < spec.dropout_rate * dt]
        for t0 in starts:
            x[(t_s >= t0) & (t_s < t0 + spec.dropout_length)] = np.nan
    # hold each sample until the next on the log's time base
    idx = np.clip(np.searchsorted(t_s, t_log + 1e-9, side="right") - 1, 0, len(t_s) - 1)
    return x[idx]


# a misalignment beyond 20 deg is a mounting, not an error
_MISALIGNMENT = Field(
    0.0,
    ge=-0.35,
    le=0.35,
    json_schema_extra={"allowed": "within +-0.35 rad (20 deg; more is a mounting, not an error)"},
)


class _MountingSchema(ConfigModel):
    """The schema of :class:`ImuMounting`."""

    roll: float = _MISALIGNMENT
    pitch: float = _MISALIGNMENT
    accel_scale: float = Field(1.0, ge=0.5, le=1.5)


def load_sensor_config(path: str | Path) -> dict[str, SensorSpec]:
    """Sensor specs from a TOML file: one table a sensor, keys as :class:`SensorSpec`.

    Sensors not in the file keep their defaults; ``enabled = false`` removes one.

    Parameters
    ----------
    path : str or Path
        TOML file.

    Returns
    -------
    dict
        Sensor name to spec.
    """
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SensorError(f"{path}: cannot read sensor config: {exc}") from exc
    sensors = dict(DEFAULT_SENSORS)
    tables = data.get("sensors", data)
    prefix = "sensors." if "sensors" in data else ""
    for name, table in tables.items():
        spec = validate(_SensorTable, table, str(path), SensorError, table=f"{prefix}{name}")
        given = {key: getattr(spec, key) for key in spec.model_fields_set - {"enabled"}}
        if not spec.enabled:
            sensors.pop(name, None)
            continue
        base = sensors.get(name)
        if base is None and "truth" not in given:
            raise SensorError(f"{path}: new sensor [{prefix}{name}] needs a 'truth' column")
        sensors[name] = replace(base, **given) if base else SensorSpec(**given)
    return sensors


def sensor_table(sensors: dict[str, SensorSpec] | None = None) -> list[dict]:
    """The sensor specs as plain rows (for reports).

    Parameters
    ----------
    sensors : dict, optional
        Sensor name to spec; the defaults by default.

    Returns
    -------
    list of dict
    """
    sensors = DEFAULT_SENSORS if sensors is None else sensors
    return [{"sensor": name, **asdict(spec)} for name, spec in sensors.items()]


def with_measurements(
    table: pd.DataFrame,
    sensors: dict[str, SensorSpec] | None = None,
    seed: int = 0,
    mounting: ImuMounting | None = None,
) -> pd.DataFrame:
    """The trajectory on the sensors' time base with the ``meas_*`` columns beside the truth.

    Parameters
    ----------
    table : pandas.DataFrame
        Full-car trajectory.
    sensors : dict, optional
        Sensor specs; the defaults by default.
    seed : int
        Random seed.
    mounting : ImuMounting, optional
        Misalignment and scale error of the inertial sensors (the truth columns stay in the
        body frame); exact by default.

    Returns
    -------
    pandas.DataFrame
        One row a log sample: ``t``, the truth columns (interpolated; booleans held) and the
        measurements. Dropping the truth columns leaves a valid log.
    """
    log = measure(table, sensors, seed, mounting)
    t_truth = table["t"].to_numpy()
    idx = np.clip(np.searchsorted(t_truth, log["t"].to_numpy() - 1e-9), 0, len(t_truth) - 1)
    truth = table.iloc[idx].reset_index(drop=True).drop(columns=["t"])
    for col in truth.columns:
        if truth[col].dtype.kind == "f":
            truth[col] = np.interp(log["t"], t_truth, table[col].to_numpy())
    return pd.concat([log[["t"]], truth, log.drop(columns=["t"])], axis=1)
