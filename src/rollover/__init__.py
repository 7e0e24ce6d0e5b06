"""rollover: vehicle rollover simulation, roll-state estimation and rollover prediction.

The package follows the documents of ``docs/``: the full-car model of Hsu (2006) on a
banked, graded, curved road, with the estimation and indices of Rajamani et al. (2011).

The public names (``rollover.simulate``, ``rollover.load_vehicle`` ...) load on first use
(PEP 562): ``import rollover`` and the command line's ``--help`` import neither numba nor
pandas nor scipy; ``from rollover import simulate`` works as before.
"""

# first, before anything else: Ctrl-C while the command line starts exits 130, quietly
from .runtime.interrupts import guard_startup as _guard_startup

_guard_startup()

import importlib as _importlib  # noqa: E402

__version__ = "0.1.0"

# public name -> the module that defines it
_PUBLIC = {
    "DEFAULT_VEHICLE": "names",
    "Maneuver": "maneuvers.record",
    "Road": "physics.road",
    "SimulationResult": "sim.results",
    "Vehicle": "vehicle.record",
    "VehicleError": "vehicle.record",
    "build": "standards.procedures",
    "load_vehicle": "vehicle.record",
    "preset_names": "vehicle.record",
    "reference_steer_angle": "standards.procedures",
    "simulate": "sim.simulate",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    """A public name, imported from its module on first use (PEP 562)."""
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(_importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value  # the next lookup is a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))
