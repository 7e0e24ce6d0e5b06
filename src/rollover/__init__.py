"""rollover: vehicle rollover simulation, roll-state estimation and rollover prediction.

The package follows the documents of ``docs/``: the full-car model of Hsu (2006) on a
banked, graded, curved road, with the estimation and indices of Rajamani et al. (2011).
"""

# first, before the heavy imports: Ctrl-C while the command line starts exits 130, quietly
from .interrupts import guard_startup as _guard_startup

_guard_startup()

from .driver import Maneuver  # noqa: E402
from .procedures import build, reference_steer_angle  # noqa: E402
from .road import Road  # noqa: E402
from .simulate import SimulationResult, simulate  # noqa: E402
from .vehicle import DEFAULT_VEHICLE, Vehicle, VehicleError, load_vehicle, preset_names  # noqa: E402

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
