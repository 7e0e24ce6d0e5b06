"""Standard test procedures on a simulated vehicle: NHTSA's fishhook (NCAP), FMVSS 126,
ISO 3888-2 and ISO 4138 (``rollover test``), and the vehicle report (``rollover report``).

Each procedure module has ``run(vehicle, ...) -> result`` whose result gives ``as_dict()``
(the CLI's JSON), ``verdict()`` (one line, with its numbers) and ``figure()``. Runs that do
not depend on each other are listed as tasks and handed to :func:`rollover.standards.tasks.run_tasks`
(or any runner with its signature, e.g. a parallel one).
"""

from __future__ import annotations

from ..errors import InputError

PROCEDURES = ("ncap-fishhook", "fmvss126", "iso3888-2", "iso4138")


def run_procedure(name: str, vehicle, runner=None, **options):
    """Run one procedure by its CLI name.

    Parameters
    ----------
    name : str
        One of ``PROCEDURES``.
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
    from . import fmvss126, iso3888_2, iso4138, ncap_fishhook
    from .tasks import run_tasks

    modules = {
        "ncap-fishhook": ncap_fishhook,
        "fmvss126": fmvss126,
        "iso3888-2": iso3888_2,
        "iso4138": iso4138,
    }
    if name not in modules:
        raise InputError(f"unknown procedure {name!r}; known: {', '.join(PROCEDURES)}")
    return modules[name].run(vehicle, runner=runner or run_tasks, **options)
