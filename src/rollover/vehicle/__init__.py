"""The vehicle: its records and TOML files, .tir tire files, the CommonRoad import and the MF 6.1
fit.

The names users reach for most are re-exported here from ``record``."""

from .record import (
    DEFAULT_VEHICLE,
    Body,
    Drivetrain,
    Steering,
    Suspension,
    Tire,
    Vehicle,
    VehicleError,
    load_vehicle,
    preset_names,
    vehicle_from_dict,
)

__all__ = [
    "Body",
    "DEFAULT_VEHICLE",
    "Drivetrain",
    "Steering",
    "Suspension",
    "Tire",
    "Vehicle",
    "VehicleError",
    "load_vehicle",
    "preset_names",
    "vehicle_from_dict",
]
