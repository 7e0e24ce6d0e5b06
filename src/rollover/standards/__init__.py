"""Standard test procedures on a simulated vehicle: NHTSA's fishhook (NCAP), FMVSS 126,
ISO 3888-2 and ISO 4138 (``rollover test``), and the vehicle report (``rollover report``).

Each procedure module has ``run(vehicle, ...) -> result`` whose result gives ``as_dict()``
(the CLI's JSON), ``verdict()`` (one line, with its numbers) and ``figure()``. Runs that do
not depend on each other are listed as tasks and handed to :func:`rollover.standards.tasks.run_tasks`
(or any runner with its signature, e.g. a parallel one).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from ..errors import InputError
from ..registries import Registry

PROCEDURES: Registry[Callable[..., object]] = Registry("procedure", InputError)
"""The procedures by CLI name: ``run(vehicle, runner=..., **options) -> result`` each."""


def _module_run(module: str) -> Callable[..., object]:
    """The ``run`` of a procedure module, imported on first use (the CLI starts without them)."""

    def run(vehicle, runner, **options):
        return importlib.import_module(f"{__name__}.{module}").run(vehicle, runner=runner, **options)

    return run


PROCEDURES.register("ncap-fishhook", _module_run("ncap_fishhook"))
PROCEDURES.register("fmvss126", _module_run("fmvss126"))
PROCEDURES.register("iso3888-2", _module_run("iso3888_2"))
PROCEDURES.register("iso4138", _module_run("iso4138"))


def run_procedure(name: str, vehicle, runner=None, **options):
    """Run one procedure by its CLI name.

    Parameters
    ----------
    name : str
        A registered procedure (``PROCEDURES``).
    vehicle : Vehicle
        The vehicle.
    runner : callable, optional
        Task runner, ``runner(function, tasks) -> list`` (default the serial one).
    **options
        Passed to the procedure's ``run``.

    Returns
    -------
    object
        The procedure's result.
    """
    from .tasks import run_tasks

    procedure = PROCEDURES[name]  # an unknown name: InputError naming the known ones
    return procedure(vehicle, runner=runner or run_tasks, **options)
