"""rollover: vehicle rollover simulation, roll-state estimation and rollover prediction.

The package follows the documents of ``docs/``: the full-car model of Hsu (2006) on a
banked, graded, curved road, with the estimation and indices of Rajamani et al. (2011).
"""

from .driver import Maneuver
from .procedures import build, reference_steer_angle
from .road import Road
from .simulate import SimulationResult, simulate
from .vehicle import DEFAULT_VEHICLE, Vehicle, VehicleError, load_vehicle, preset_names

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_VEHICLE",
    "Maneuver",
    "Road",
    "SimulationResult",
    "Vehicle",
    "VehicleError",
    "build",
    "load_vehicle",
    "preset_names",
    "reference_steer_angle",
    "simulate",
]
