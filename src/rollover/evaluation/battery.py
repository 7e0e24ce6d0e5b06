"""A battery's description: the :class:`Battery` record, its checks and its TOML file
(docs/battery-format.md)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, model_validator

from ..config import ConfigModel, validate
from ..errors import RolloverError
from ..monitor import SENSOR_SETS, MonitorSettings
from ..physics.mismatch import MismatchError, MismatchSpec
from ..sim import commonroad as CR
from ..standards.procedures import MANEUVERS
from ..units import KMH, MPH
from . import scenarios as SC

TRUTHS = ("ours", "commonroad")  # the truth families (the design notes): our full car, CommonRoad's MB
COMMONROAD_MANEUVERS = ("fishhook", "j-turn")
DIRECTIONS = ("left", "right")


LEAD_INS = ("none", "normal", "speed-change")  # the battery's lead-in drives
LEAD_IN_MIN, LEAD_IN_MAX = 5.0, 600.0  # s: the lead-in's length


class BatteryError(RolloverError, ValueError):
    """An invalid battery description."""


@dataclass(frozen=True)
class Battery:
    """A scenario battery.

    Parameters
    ----------
    vehicles : tuple of str
        Presets or TOML files.
    maneuvers : tuple of str
        Maneuver names (``rollover.standards.procedures.MANEUVERS``), at their standard amplitudes.
    banks : tuple of float
        Road banks [deg].
    speed_factors : tuple of float
        Entry speeds as factors of the combination's critical speed.
    seeds : tuple of int
        Sensor-noise seeds.
    duration : float
        Simulated time a run [s].
    min_speed, max_speed : float
        Search range of the critical speed [m/s]; a combination that does not roll over
        below ``max_speed`` is left out (and listed in the summary).
    monitor : dict
        Monitor settings (``rollover.monitor.MonitorSettings`` fields).
    mismatch : tuple of bool
        The mismatch axis: each threshold and normal-driving run once for every entry, the
        truth the nominal vehicle (False) or one drawn from the run's seed (True).
    mismatch_factors : dict
        The mismatch ranges (``rollover.physics.mismatch.MismatchSpec.from_dict``; a factor set to
        ``false`` is off); the defaults of ``MismatchSpec`` when empty.
    normal_driving : bool
        Add the normal-driving runs (``rollover.evaluation.normal_driving.scenarios()``) per vehicle.
    normal_seeds : tuple of int
        Seeds of the normal-driving runs.
    sensor_set : str
        The monitor's sensors (``rollover.monitor.SENSOR_SETS``): ``full`` (every channel) or
        ``production`` (the ESC cluster: no suspension or tilt sensors).
    lead_in : str
        ``"none"``, ``"normal"`` or ``"speed-change"``: before each run the same truth drives
        ``lead_in_s`` of ordinary driving (:func:`rollover.evaluation.normal_driving.lead_in`; with
        ``"speed-change"`` followed by a straight slow-down and speed-up,
        :func:`rollover.evaluation.normal_driving.stop_and_go`), its log runs through the monitor's
        estimators and, with ``cg_height_online``, the CG-height estimate and its sigma start
        the run's monitor (:func:`lead_in_prior`); without it the monitor keeps the file's CG
        height and the lead-in is not driven.
    lead_in_s : float
        Length of the lead-in drive [s], in [``LEAD_IN_MIN``, ``LEAD_IN_MAX``].
    truth : str
        The truth family (``TRUTHS``): ``"ours"`` (our full car, the vehicles above, the
        critical-speed grid) or ``"commonroad"`` (CommonRoad's multibody model,
        :mod:`rollover.sim.commonroad`, over ``commonroad_vehicles`` x maneuvers x
        ``amplitudes`` x ``commonroad_speeds`` x ``directions`` x seeds, the monitor told the
        vehicle our importer makes of the same file; no mismatch draw, no normal driving, no
        lead-in, the production sensors).
    commonroad_vehicles : tuple of int
        CommonRoad vehicle numbers (1-3) of a ``"commonroad"`` battery.
    amplitudes : tuple of float
        Handwheel amplitudes of a ``"commonroad"`` battery, as multiples of the truth's 0.3 g
        reference angle A (:func:`rollover.sim.commonroad.reference_handwheel_angle`).
    commonroad_speeds : tuple of float
        Entry speeds of a ``"commonroad"`` battery [m/s].
    directions : tuple of str
        Sides of the first steer of a ``"commonroad"`` battery (``"left"``, ``"right"``).
    """

    vehicles: tuple = ("tall_suv", "thesis")
    maneuvers: tuple = ("fishhook", "j-turn")
    banks: tuple = (0.0, 4.0)
    speed_factors: tuple = (0.8, 0.85, 0.9, 0.95, 0.97, 0.99, 1.01, 1.03, 1.05, 1.1, 1.2)
    seeds: tuple = (1, 2, 3, 4)
    duration: float = 6.0
    min_speed: float = 10.0
    max_speed: float = 40.0
    monitor: dict = field(default_factory=dict)
    mismatch: tuple = (False, True)
    mismatch_factors: dict = field(default_factory=dict)
    normal_driving: bool = True
    normal_seeds: tuple = (1, 2)
    sensor_set: str = "full"
    lead_in: str = "none"
    lead_in_s: float = 30.0
    truth: str = "ours"
    commonroad_vehicles: tuple = (1,)
    amplitudes: tuple = (3.0, 4.0, 5.0, 6.5)
    commonroad_speeds: tuple = tuple(v * MPH for v in (30.0, 40.0, 50.0, 60.0))
    directions: tuple = ("left",)

    def __post_init__(self) -> None:
        if self.truth not in TRUTHS:
            raise BatteryError(f"truth must be one of {', '.join(map(repr, TRUTHS))}, got {self.truth!r}")
        if self.truth == "commonroad":
            self._check_commonroad()
        if self.lead_in not in LEAD_INS:
            raise BatteryError(
                f"lead_in must be one of {', '.join(map(repr, LEAD_INS))}, got {self.lead_in!r}"
            )
        v = self.lead_in_s
        if (
            isinstance(v, bool)
            or not isinstance(v, (int, float))
            or not math.isfinite(v)
            or not LEAD_IN_MIN <= v <= LEAD_IN_MAX
        ):
            raise BatteryError(
                f"lead_in_s must be a number of seconds in [{LEAD_IN_MIN:g}, {LEAD_IN_MAX:g}], got {v!r}"
            )
        if self.sensor_set not in SENSOR_SETS:
            raise BatteryError(f"sensor_set must be one of {', '.join(SENSOR_SETS)}, got {self.sensor_set!r}")
        if not self.mismatch or any(not isinstance(m, bool) for m in self.mismatch):
            raise BatteryError(f"mismatch must be a non-empty list of true/false, got {self.mismatch!r}")
        try:
            MismatchSpec.from_dict(dict(self.mismatch_factors))
        except MismatchError as exc:
            # the table's name once: "[mismatch_factors] mass must be ...", not "...: mismatch: mass"
            raise BatteryError(f"[mismatch_factors] {str(exc).removeprefix('mismatch: ')}") from exc

    def _check_commonroad(self) -> None:
        for n in self.commonroad_vehicles:
            if isinstance(n, bool) or not isinstance(n, int) or n not in CR.VEHICLE_NUMBERS:
                raise BatteryError(
                    f"commonroad_vehicles must be among {', '.join(map(str, CR.VEHICLE_NUMBERS))}, got {n!r}"
                )
        for name in self.maneuvers:
            if name not in COMMONROAD_MANEUVERS:
                raise BatteryError(
                    "maneuvers of the commonroad truth must be among "
                    f"{', '.join(map(repr, COMMONROAD_MANEUVERS))}, got {name!r}"
                )
        for d in self.directions:
            if d not in DIRECTIONS:
                raise BatteryError(f"directions must be among {', '.join(map(repr, DIRECTIONS))}, got {d!r}")
        for key, values in (("amplitudes_a", self.amplitudes), ("speeds_mph", self.commonroad_speeds)):
            if not values or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0
                for v in values
            ):
                raise BatteryError(
                    f"{key} must be a non-empty list of positive numbers, got {list(values)!r}"
                )
        if tuple(self.mismatch) != (False,):
            raise BatteryError(
                "mismatch must be [false] with the commonroad truth "
                "(the truth already differs from the monitor's model)"
            )
        if self.lead_in != "none":
            raise BatteryError('lead_in must be "none" with the commonroad truth')
        if self.sensor_set != "production":
            raise BatteryError(
                'sensor_set must be "production" with the commonroad truth (its log has no other sensors)'
            )

    @property
    def mismatch_spec(self) -> MismatchSpec:
        """The mismatch ranges of the battery."""
        return MismatchSpec.from_dict(dict(self.mismatch_factors))

    @property
    def size(self) -> int:
        """Number of runs (threshold runs of the combinations that roll over, at most, and
        normal-driving runs; a commonroad battery's grid)."""
        if self.truth == "commonroad":
            normal = len(SC.commonroad_scenarios()) * len(self.normal_seeds) if self.normal_driving else 0
            return len(self.commonroad_vehicles) * (
                len(self.maneuvers)
                * len(self.amplitudes)
                * len(self.commonroad_speeds)
                * len(self.directions)
                * len(self.seeds)
                + normal
            )
        threshold = (
            len(self.vehicles)
            * len(self.maneuvers)
            * len(self.banks)
            * len(self.speed_factors)
            * len(self.seeds)
        )
        normal = (
            len(self.vehicles) * len(SC.scenarios()) * len(self.normal_seeds) if self.normal_driving else 0
        )
        return (threshold + normal) * len(self.mismatch)

    @classmethod
    def from_toml(cls, path: str | Path) -> Battery:
        """Read a battery from a TOML file (docs/battery-format.md).

        Keys, every one optional (the default battery's value otherwise):

        - ``vehicles``: list of presets or vehicle TOML files;
        - ``maneuvers``: list of maneuver names (``rollover.standards.procedures.MANEUVERS``);
        - ``banks_deg`` (or ``banks``): road banks [deg];
        - ``speed_factors``: entry speeds as factors of each combination's critical speed;
        - ``seeds``: sensor-noise seeds (integers);
        - ``duration_s`` (or ``duration``): simulated time a run [s];
        - ``min_speed_kmh``, ``max_speed_kmh``: search range of the critical speed [km/h];
        - ``[monitor]``: ``rollover.monitor.MonitorSettings`` fields;
        - ``lead_in`` (``"none"``, ``"normal"`` or ``"speed-change"``) and ``lead_in_s``: the
          drive before each run (:attr:`Battery.lead_in`); ``lead_in_s`` needs a lead-in;
        - ``truth``: ``"ours"`` (default) or ``"commonroad"``; with ``"commonroad"``:
          ``commonroad_vehicles`` (numbers 1-3), ``amplitudes_a`` (multiples of the truth's
          0.3 g angle), ``speeds_mph`` and ``directions``, and ``mismatch``, ``normal_driving``
          and ``sensor_set`` default to ``[false]``, ``false`` and ``"production"``; the keys
          of our family's grid (``vehicles``, ``banks_deg``, ``speed_factors``, the
          critical-speed range) are refused there, and the commonroad keys without it.

        The old ``min_speed`` / ``max_speed`` (m/s) are refused with a message naming the new
        keys, so a speed's unit is never guessed.

        Parameters
        ----------
        path : str or Path
            The file.

        Returns
        -------
        Battery

        Raises
        ------
        BatteryError
            An unknown or renamed key, a value of the wrong kind, an empty battery, an unknown
            maneuver or bad monitor settings; the message names the file.
        """
        try:
            with open(path, "rb") as fh:
                data = tomllib.load(fh)
        except tomllib.TOMLDecodeError as exc:
            raise BatteryError(f"{path}: not valid TOML: {exc}") from exc
        if not data:
            # an empty file is almost surely a mistake: the default battery is over 200 runs
            raise BatteryError(
                f"{path}: the battery file is empty; leave out --battery for the default battery"
            )
        for old in ("min_speed", "max_speed"):
            if old in data:
                raise BatteryError(
                    f"{path}: {old} is gone (it was in m/s); give {old}_kmh in km/h, e.g. "
                    f"{old}_kmh = {float(data[old]) / KMH:g}"
                    if isinstance(data[old], (int, float))
                    else f"{path}: {old} is gone (it was in m/s); give {old}_kmh in km/h"
                )
        table = validate(_BatteryFile, data, str(path), BatteryError)
        kwargs: dict = {}
        if table.truth == "commonroad":
            kwargs.update(mismatch=(False,), normal_driving=False, sensor_set="production")
        for key in table.model_fields_set:
            value = getattr(table, key)
            if isinstance(value, list):
                # a list keeps its numbers as written (an integer bank stays one)
                value = tuple(float(v) * MPH for v in value) if key == "speeds_mph" else tuple(value)
            elif isinstance(value, float):
                value = value * KMH if key.endswith("_kmh") else value
            kwargs[_FIELDS.get(key, key)] = value
        try:
            battery = cls(**kwargs)
        except BatteryError as exc:
            raise BatteryError(f"{path}: {exc}") from exc
        if battery.size == 0:
            raise BatteryError(f"{path}: the battery has no runs")
        if battery.truth == "ours" and not 0 < battery.min_speed < battery.max_speed:
            raise BatteryError(
                f"{path}: needs 0 < min_speed_kmh < max_speed_kmh, got {battery.min_speed / KMH:g} and "
                f"{battery.max_speed / KMH:g} km/h"
            )
        for name in battery.maneuvers:
            if name not in MANEUVERS:
                raise BatteryError(f"{path}: unknown maneuver {name!r}")
        try:
            MonitorSettings.from_dict(battery.monitor)  # fail early on bad monitor settings
        except ValueError as exc:
            raise BatteryError(f"{path}: [monitor]: {exc}") from exc
        return battery


# a file key to the record field it sets (the others are the field's own name)
_FIELDS = {
    "banks_deg": "banks",
    "duration_s": "duration",
    "min_speed_kmh": "min_speed",
    "max_speed_kmh": "max_speed",
    "amplitudes_a": "amplitudes",
    "speeds_mph": "commonroad_speeds",
}
_OURS_ONLY = ("vehicles", "banks_deg", "banks", "speed_factors", "min_speed_kmh", "max_speed_kmh")
_COMMONROAD_ONLY = ("commonroad_vehicles", "amplitudes_a", "speeds_mph", "directions")

_SENSOR_SET_NAMES = tuple(SENSOR_SETS)

# a list of numbers as written: an integer stays an integer, true is no number
_Numbers = list[int | float]


def _listed(allowed: str) -> Any:
    """An optional list field that says what it accepts."""
    return Field(None, json_schema_extra={"allowed": allowed})


class _BatteryFile(ConfigModel):
    """The schema of a battery file (:meth:`Battery.from_toml`); a key left out is ``None``.

    The values' ranges and the fields' relations are :class:`Battery`'s own checks.
    """

    vehicles: list[str] | None = _listed("a list of strings")
    maneuvers: list[str] | None = _listed("a list of strings")
    banks_deg: _Numbers | None = _listed("a list of numbers")
    banks: _Numbers | None = _listed("a list of numbers")
    speed_factors: _Numbers | None = _listed("a list of numbers")
    seeds: list[int] | None = _listed("a list of integers")
    duration_s: float | None = None
    duration: float | None = None
    min_speed_kmh: float | None = None
    max_speed_kmh: float | None = None
    monitor: dict[str, Any] | None = None
    mismatch: list[bool] | None = _listed("a non-empty list of true/false")
    mismatch_factors: dict[str, Any] | None = None
    normal_driving: bool | None = None
    normal_seeds: list[int] | None = _listed("a list of integers")
    sensor_set: Literal[_SENSOR_SET_NAMES] | None = Field(  # type: ignore[valid-type]
        None, json_schema_extra={"allowed": f"one of {', '.join(SENSOR_SETS)}"}
    )
    lead_in: Literal[LEAD_INS] | None = None  # type: ignore[valid-type]
    lead_in_s: float | None = None
    truth: Literal[TRUTHS] | None = None  # type: ignore[valid-type]
    commonroad_vehicles: list[int] | None = _listed("a list of integers")
    amplitudes_a: _Numbers | None = _listed("a list of numbers")
    speeds_mph: _Numbers | None = _listed("a list of numbers")
    directions: list[str] | None = _listed("a list of strings")

    @model_validator(mode="after")
    def _keys_agree(self) -> _BatteryFile:
        given = self.model_fields_set
        truth = self.truth or "ours"
        for key in _OURS_ONLY if truth == "commonroad" else _COMMONROAD_ONLY:
            if key in given:
                family, instead = (
                    ("ours", "commonroad_vehicles, amplitudes_a, speeds_mph and directions")
                    if truth == "commonroad"
                    else ("commonroad", 'truth = "commonroad"')
                )
                raise ValueError(
                    f"{key} is a key of the {family} truth; with truth = {truth!r} use {instead}"
                )
        for key, name in _FIELDS.items():
            if key in given and name in given:
                raise ValueError(f"{name} given twice (as {key} and {name})")
        if "lead_in_s" in given and (self.lead_in or "none") == "none":
            raise ValueError('lead_in_s needs lead_in = "normal" or "speed-change" (without it: no lead-in)')
        return self
