"""The schema of a vehicle file: the fields of every section, their bounds and their defaults.

One pydantic schema a section record of :mod:`rollover.vehicle.record` (``[body]``,
``[suspension]``, ``[tire]``, ``[steering]``, ``[drivetrain]``) and one for the whole file;
:func:`rollover.vehicle.record.vehicle_from_dict` validates a file through them and
:func:`rollover.vehicle.record.validate` a record.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from ..config import ConfigModel

# The schemas of the sections: one a record, the layout of its TOML table. Bounds are
# inclusive and generous: they catch a wrong unit (mm for m, g for kg) or a sign error, not
# an unusual vehicle. Defaults are the records' own (tests/test_config.py checks).


def _within(lo: float, hi: float, default: Any = ...) -> Any:
    """A number in ``[lo, hi]`` (required without ``default``)."""
    return Field(default, ge=lo, le=hi)


def _three() -> Any:
    """Three numbers: a load polynomial or a spring's (C1, C2, C3)."""
    return Field(min_length=3, max_length=3, json_schema_extra={"allowed": "a list of 3 numbers"})


class _BodySchema(ConfigModel):
    """The schema of :class:`~rollover.vehicle.record.Body`, the ``[body]`` table."""

    mass: float = _within(100.0, 60000.0)
    sprung_mass: float = _within(50.0, 60000.0)
    unsprung_mass_front: float = _within(1.0, 2000.0)
    unsprung_mass_rear: float = _within(1.0, 2000.0)
    roll_inertia: float = _within(10.0, 1e6)
    pitch_inertia: float = _within(10.0, 1e7)
    yaw_inertia: float = _within(10.0, 1e7)
    cg_to_front_axle: float = _within(0.1, 10.0)
    cg_to_rear_axle: float = _within(0.1, 10.0)
    track_front: float = _within(0.5, 3.5)
    track_rear: float = _within(0.5, 3.5)
    cg_height: float = _within(0.15, 3.0)
    mount_below_cg: float = _within(0.0, 2.0)


class _SuspensionSchema(ConfigModel):
    """The schema of :class:`~rollover.vehicle.record.Suspension`, the ``[suspension]`` table."""

    spring_front: list[float] = _three()
    spring_rear: list[float] = _three()
    damping_front: float = _within(1.0, 1e6)
    damping_rear: float = _within(1.0, 1e6)
    anti_roll_front: float = _within(0.0, 1e7)
    anti_roll_rear: float = _within(0.0, 1e7)
    bump_travel: float = _within(0.005, 1.0)
    bump_stiffness: float = _within(0.0, 1e9)
    rebound_travel: float = _within(0.005, 1.0)
    rebound_stiffness: float = _within(0.0, 1e9)
    roll_steer_front: float = _within(-1.0, 1.0)
    roll_steer_rear: float = _within(-1.0, 1.0)


class _TireSchema(ConfigModel):
    """The schema of :class:`~rollover.vehicle.record.Tire`, the ``[tire]`` table."""

    radius: float = _within(0.1, 2.0)
    wheel_inertia: float = _within(0.05, 500.0)
    vertical_stiffness: float = _within(1e4, 1e8)
    camber_thrust: float = _within(-1e6, 1e6)
    nominal_load: float = _within(100.0, 1e6)
    lateral_b: list[float] = _three()
    lateral_c: list[float] = _three()
    lateral_d: list[float] = _three()
    lateral_e: list[float] = _three()
    tracking_b: list[float] = _three()
    tracking_c: list[float] = _three()
    tracking_d: list[float] = _three()
    tracking_e: list[float] = _three()
    braking_b: list[float] = _three()
    braking_c: list[float] = _three()
    braking_d: list[float] = _three()
    braking_e: list[float] = _three()
    friction_ellipse: bool = True
    rolling_radius_load_share: float = _within(0.0, 1.0, 0.0)
    lateral_compliance: float = _within(0.0, 1e-3, 0.0)
    model: Literal["thesis", "mf61"] = "thesis"
    file: str = ""
    file_rear: str = ""


class _SteeringSchema(ConfigModel):
    """The schema of :class:`~rollover.vehicle.record.Steering`, the ``[steering]`` table."""

    ratio: float = _within(1.0, 50.0)
    ackermann: bool = True
    max_road_wheel_angle: float = _within(0.05, 1.2, 0.6)


class _DrivetrainSchema(ConfigModel):
    """The schema of :class:`~rollover.vehicle.record.Drivetrain`, the ``[drivetrain]`` table."""

    driven_axle: Literal["front", "rear", "all"] = "front"
    brake_front_share: float = _within(0.0, 1.0, 0.65)
    max_drive_torque: float = _within(0.0, 1e6, 4000.0)
    speed_hold_gain: float = _within(0.0, 100.0, 2.0)


class _VehicleFile(ConfigModel):
    """The schema of a vehicle file: its top-level keys and one table a section."""

    name: str = Field("unnamed", min_length=1, json_schema_extra={"allowed": "a non-empty string"})
    description: str = ""
    sources: dict[str, str] = Field(default_factory=dict)
    body: _BodySchema
    suspension: _SuspensionSchema
    tire: _TireSchema
    steering: _SteeringSchema | None = None
    drivetrain: _DrivetrainSchema | None = None
