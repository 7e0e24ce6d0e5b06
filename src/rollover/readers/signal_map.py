"""The signal map: which logger channel feeds which log column, in what unit, sign and rate.

A TOML file (parsed with :mod:`tomllib` only: nothing in it is ever executed)::

    vehicle = "tall_suv"   # the vehicle the log was recorded on (optional)

    [frame]
    imu = "frd"            # IMU channels in forward-right-down; "flu" (default) is ISO 8855 as is

    [clock]
    rate_hz = 100          # the common clock (default: the fastest signal's rate)
    align = "interpolate"  # or "hold" (each signal may override it)

    [signals.meas_ay]
    channel = "LatAcc"     # MDF channel, DBC signal (or "Message.Signal") or ROS field path
    unit = "g"
    [signals.meas_yaw_rate]
    channel = "YawRate"
    unit = "deg/s"
    sign = -1              # the logger counts clockwise
    rate_hz = 50           # its nominal rate (gaps are judged against it)
    [signals.meas_vx]
    topic = "/vehicle/twist"        # ROS 2 bags: the topic, with channel the message field
    channel = "twist.linear.x"

``frame.imu = "frd"`` flips the sign of the IMU's y and z axes (``meas_ay``,
``meas_yaw_rate``) into ISO 8855; an explicit ``sign`` multiplies on top.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ..logs import COLUMNS, UNITS, LogError
from ..plausibility import unit_kind_problem
from .mounting import IMU_COLUMNS, IMU_YZ_RAW, Mounting

ALIGN_METHODS = ("interpolate", "hold")
FRAMES = ("flu", "frd")
# columns measured along the IMU's y or z axis: their sign flips between FRD and FLU
IMU_YZ = ("meas_ay", "meas_yaw_rate")
_SIGNAL_KEYS = {"channel", "unit", "sign", "rate_hz", "align", "topic", "max_gap_s"}
_TOP_KEYS = {"frame", "clock", "signals", "mounting", "vehicle"}


@dataclass(frozen=True)
class Signal:
    """One log column's source.

    Attributes
    ----------
    column : str
        Our column (``meas_ay`` ...).
    channel : str
        The logger's channel, DBC signal (``Signal`` or ``Message.Signal``) or message field path.
    unit : str
        Its unit (a :data:`rollover.logs.UNITS` name).
    sign : float
        +1 or -1 (after the frame's own flip).
    rate_hz : float or None
        Nominal sample rate [Hz]; None to measure it from the data.
    align : str
        ``interpolate`` (linear between the samples around a clock tick) or ``hold`` (the
        last sample at or before it).
    topic : str or None
        ROS topic (bags only).
    max_gap_s : float or None
        Longest spacing of samples bridged [s]; None for three nominal periods.
    """

    column: str
    channel: str
    unit: str = "si"
    sign: float = 1.0
    rate_hz: float | None = None
    align: str = "interpolate"
    topic: str | None = None
    max_gap_s: float | None = None

    @property
    def factor(self) -> float:
        """Multiplier from the logger's value to SI in ISO 8855 (unit and sign)."""
        return UNITS[self.unit.strip().lower()] * self.sign


@dataclass(frozen=True)
class SignalMap:
    """The signal map (see the module docstring for the file).

    Attributes
    ----------
    signals : dict
        Our column name to its :class:`Signal`.
    imu_frame : str
        ``flu`` or ``frd``.
    rate_hz : float or None
        The common clock's rate [Hz]; None for the fastest signal's.
    source : str
        Where the map came from, for messages.
    mounting : Mounting or None
        The IMU's mounting, when the map feeds the raw three-axis IMU (``imu_*`` columns,
        :mod:`.mounting`).
    vehicle : str or None
        The vehicle the log was recorded on (a preset name or a vehicle TOML file), from the
        map's top-level ``vehicle = "..."``; ``rollover run`` takes it when ``--vehicle`` is
        not given.
    """

    signals: dict[str, Signal] = field(default_factory=dict)
    imu_frame: str = "flu"
    rate_hz: float | None = None
    source: str = "signal map"
    mounting: Mounting | None = None
    vehicle: str | None = None

    @classmethod
    def from_dict(cls, data: dict, source: str = "signal map") -> SignalMap:
        """Build and check a map from the parsed TOML.

        Parameters
        ----------
        data : dict
            The TOML document.
        source : str
            Name used in messages.

        Returns
        -------
        SignalMap

        Raises
        ------
        LogError
            Unknown tables or keys, unknown columns or units, a bad sign, rate or method.
        """
        if not isinstance(data, dict):
            raise LogError(f"{source}: a signal map is a TOML table")
        unknown = sorted(set(data) - _TOP_KEYS)
        if unknown:
            raise LogError(
                f"{source}: unknown table(s) {', '.join(unknown)}; "
                "known: vehicle, frame, clock, signals, mounting"
            )
        frame = _table(data, "frame", source)
        clock = _table(data, "clock", source)
        _only(frame, {"imu"}, "[frame]", source)
        _only(clock, {"rate_hz", "align"}, "[clock]", source)
        imu = str(frame.get("imu", "flu")).lower()
        if imu not in FRAMES:
            raise LogError(f"{source}: [frame] imu must be one of {', '.join(FRAMES)}, not {imu!r}")
        default_align = _align(clock.get("align", "interpolate"), "[clock]", source)
        rate = _positive(clock.get("rate_hz"), "[clock] rate_hz", source)
        signals = {}
        for column, spec in _table(data, "signals", source).items():
            where = f"[signals.{column}]"
            if (column not in COLUMNS and column not in IMU_COLUMNS) or column == "t":
                raise LogError(
                    f"{source}: {where}: unknown column {column!r}; "
                    f"ours: {', '.join(COLUMNS[1:] + IMU_COLUMNS)}"
                )
            if not isinstance(spec, dict):
                raise LogError(f"{source}: {where} must be a table with a channel")
            _only(spec, _SIGNAL_KEYS, where, source)
            channel = spec.get("channel")
            if not isinstance(channel, str) or not channel.strip():
                raise LogError(f"{source}: {where}: channel must be a non-empty string")
            unit = spec.get("unit", "si")
            if not isinstance(unit, str) or unit.strip().lower() not in UNITS:
                raise LogError(f"{source}: {where}: unknown unit {unit!r}; known: {', '.join(sorted(UNITS))}")
            wrong = unit_kind_problem(column, unit)
            if wrong:
                raise LogError(f"{source}: {where}: unit {unit!r}: {wrong}")
            sign = spec.get("sign", 1)
            if isinstance(sign, bool) or sign not in (1, -1):
                raise LogError(f"{source}: {where}: sign must be 1 or -1, not {sign!r}")
            topic = spec.get("topic")
            if topic is not None and (not isinstance(topic, str) or not topic):
                raise LogError(f"{source}: {where}: topic must be a non-empty string")
            frame_sign = -1.0 if imu == "frd" and (column in IMU_YZ or column in IMU_YZ_RAW) else 1.0
            signals[column] = Signal(
                column=column,
                channel=channel.strip(),
                unit=unit,
                sign=float(sign) * frame_sign,
                rate_hz=_positive(spec.get("rate_hz"), f"{where} rate_hz", source),
                align=_align(spec.get("align", default_align), where, source),
                topic=topic,
                max_gap_s=_positive(spec.get("max_gap_s"), f"{where} max_gap_s", source),
            )
        if not signals:
            raise LogError(f"{source}: no [signals.<column>] tables: the map feeds no column")
        raw = [c for c in IMU_COLUMNS if c in signals]
        mounting = None
        if raw or "mounting" in data:
            if len(raw) != len(IMU_COLUMNS):
                missing = [c for c in IMU_COLUMNS if c not in signals]
                raise LogError(
                    f"{source}: the raw IMU (and a [mounting]) needs all six of {', '.join(IMU_COLUMNS)}; "
                    f"missing {', '.join(missing)}"
                )
            clash = [c for c in ("meas_ay", "meas_roll_rate", "meas_yaw_rate") if c in signals]
            if clash:
                raise LogError(f"{source}: {', '.join(clash)} come from the raw IMU here; map them only once")
            mounting = Mounting.from_dict(
                _table(data, "mounting", source) or {"rotation_deg": [0, 0, 0]}, source
            )
        vehicle = data.get("vehicle")
        if vehicle is not None and (not isinstance(vehicle, str) or not vehicle.strip()):
            raise LogError(f"{source}: vehicle must be a preset name or a vehicle TOML file, not {vehicle!r}")
        return cls(
            signals=signals,
            imu_frame=imu,
            rate_hz=rate,
            source=source,
            mounting=mounting,
            vehicle=vehicle.strip() if vehicle else None,
        )


def load_signal_map(path: str | Path) -> SignalMap:
    """Read a signal map TOML file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    SignalMap

    Raises
    ------
    LogError
        A missing or unreadable file, invalid TOML or a bad map; the message names the file.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError as exc:
        raise LogError(f"{path}: no such signal map") from exc
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise LogError(f"{path}: not valid TOML: {exc}") from exc
    except OSError as exc:
        raise LogError(f"{path}: cannot read the signal map: {exc}") from exc
    return SignalMap.from_dict(data, source=str(path))


def _table(data: dict, key: str, source: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise LogError(f"{source}: [{key}] must be a table")
    return value


def _only(table: dict, allowed: set, where: str, source: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise LogError(
            f"{source}: {where}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(allowed))}"
        )


def _align(value, where: str, source: str) -> str:
    if value not in ALIGN_METHODS:
        raise LogError(f"{source}: {where}: align must be interpolate or hold, not {value!r}")
    return value


def _positive(value, where: str, source: str) -> float | None:
    if value is None:
        return None
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not math.isfinite(value)
        or value <= 0
    ):
        raise LogError(f"{source}: {where} must be a positive number, not {value!r}")
    return float(value)
