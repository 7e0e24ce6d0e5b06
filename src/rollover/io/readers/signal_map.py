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

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, StringConstraints, field_validator

from ...config import ConfigModel, validate
from ..logs import COLUMNS, UNITS, LogError
from ..unit_kinds import unit_kind_problem
from .mounting import IMU_COLUMNS, IMU_YZ_RAW, Mounting, MountingTable

ALIGN_METHODS = ("interpolate", "hold")
FRAMES = ("flu", "frd")
# columns measured along the IMU's y or z axis: their sign flips between FRD and FLU
IMU_YZ = ("meas_ay", "meas_yaw_rate")

# a non-empty string, stripped
_Name = Annotated[str, StringConstraints(strip_whitespace=True, min_length=1)]
_Align = Annotated[
    Literal["interpolate", "hold"], Field(json_schema_extra={"allowed": "interpolate or hold"})
]


def _positive() -> Any:
    return Field(None, gt=0.0, json_schema_extra={"allowed": "a positive number"})


class _SignalTable(ConfigModel):
    """The schema of a ``[signals.<column>]`` table."""

    channel: _Name = Field(json_schema_extra={"allowed": "a non-empty string"})
    unit: str = Field("si", json_schema_extra={"allowed": f"one of the units {', '.join(sorted(UNITS))}"})
    sign: int = Field(1, json_schema_extra={"allowed": "1 or -1"})
    rate_hz: float | None = _positive()
    align: _Align | None = None  # None: the clock's
    topic: str | None = Field(None, min_length=1, json_schema_extra={"allowed": "a non-empty string"})
    max_gap_s: float | None = _positive()

    @field_validator("unit")
    @classmethod
    def _known_unit(cls, unit: str) -> str:
        if unit.strip().lower() not in UNITS:
            raise ValueError(f"must be one of the units {', '.join(sorted(UNITS))}, got {unit!r}")
        return unit

    @field_validator("sign")
    @classmethod
    def _unit_sign(cls, sign: int) -> int:
        if sign not in (1, -1):
            raise ValueError(f"must be 1 or -1, got {sign!r}")
        return sign


class _FrameTable(ConfigModel):
    """The schema of the ``[frame]`` table."""

    imu: Literal["flu", "frd"] = "flu"

    @field_validator("imu", mode="before")
    @classmethod
    def _lower(cls, imu: Any) -> Any:
        return imu.lower() if isinstance(imu, str) else imu


class _ClockTable(ConfigModel):
    """The schema of the ``[clock]`` table."""

    rate_hz: float | None = _positive()
    align: _Align = "interpolate"


class _SignalMapFile(ConfigModel):
    """The schema of a signal map file (see the module docstring)."""

    vehicle: _Name | None = Field(None, json_schema_extra={"allowed": "a preset name or a vehicle TOML file"})
    frame: _FrameTable = _FrameTable()
    clock: _ClockTable = _ClockTable()
    signals: dict[str, _SignalTable] = {}
    mounting: MountingTable | None = None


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
        Its unit (a :data:`rollover.io.logs.UNITS` name).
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
        doc = validate(_SignalMapFile, data, source, LogError)
        imu = doc.frame.imu
        signals = {}
        for column, spec in doc.signals.items():
            where = f"[signals.{column}]"
            if (column not in COLUMNS and column not in IMU_COLUMNS) or column == "t":
                raise LogError(
                    f"{source}: {where}: unknown column {column!r}; "
                    f"ours: {', '.join(COLUMNS[1:] + IMU_COLUMNS)}"
                )
            wrong = unit_kind_problem(column, spec.unit)
            if wrong:
                raise LogError(f"{source}: {where}: unit {spec.unit!r}: {wrong}")
            frame_sign = -1.0 if imu == "frd" and (column in IMU_YZ or column in IMU_YZ_RAW) else 1.0
            signals[column] = Signal(
                column=column,
                channel=spec.channel,
                unit=spec.unit,
                sign=float(spec.sign) * frame_sign,
                rate_hz=None if spec.rate_hz is None else float(spec.rate_hz),
                align=spec.align or doc.clock.align,
                topic=spec.topic,
                max_gap_s=None if spec.max_gap_s is None else float(spec.max_gap_s),
            )
        if not signals:
            raise LogError(f"{source}: no [signals.<column>] tables: the map feeds no column")
        raw = [c for c in IMU_COLUMNS if c in signals]
        mounting = None
        if raw or doc.mounting is not None:
            if len(raw) != len(IMU_COLUMNS):
                missing = [c for c in IMU_COLUMNS if c not in signals]
                raise LogError(
                    f"{source}: the raw IMU (and a [mounting]) needs all six of {', '.join(IMU_COLUMNS)}; "
                    f"missing {', '.join(missing)}"
                )
            clash = [c for c in ("meas_ay", "meas_roll_rate", "meas_yaw_rate") if c in signals]
            if clash:
                raise LogError(f"{source}: {', '.join(clash)} come from the raw IMU here; map them only once")
            mounting = Mounting.from_table(doc.mounting or MountingTable(rotation_deg=[0.0, 0.0, 0.0]))
        return cls(
            signals=signals,
            imu_frame=imu,
            rate_hz=None if doc.clock.rate_hz is None else float(doc.clock.rate_hz),
            source=source,
            mounting=mounting,
            vehicle=doc.vehicle,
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
