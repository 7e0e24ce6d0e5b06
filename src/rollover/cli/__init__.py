"""The ``rollover`` command line: one module a command group, thin commands over the library.

Degrees, km/h and other display units live only here; everything below is SI. The
conventions every command follows (stdout/stderr, exit codes, ``--json`` keys, tables) are
in :mod:`rollover.cli._common` and the README's "The command line".
"""

from __future__ import annotations

import os

import click

from ._common import RolloverGroup
from .analysis import lyapunov_cmd, observability_cmd, sensors_group
from .cases import cases_cmd
from .compile import compile_cmd
from .convert import convert_cmd
from .estimate import estimate_cg_cmd, estimate_cmd
from .evaluate import evaluate_cmd
from .run import run_cmd
from .simulate import compare_models_cmd, simulate_cmd
from .standards import report_cmd, test_cmd
from .sweep import sweep_cmd
from .vehicles import vehicle_group, vehicles_cmd


@click.group(cls=RolloverGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="rollover")
def main() -> None:
    """Vehicle rollover: simulate, estimate, predict and warn.

    Results go to stdout, progress and warnings to stderr. Exit status: 0 done, 1 the input
    (a file, a vehicle, a log) or the run failed, 2 a bad option or argument, 130 Ctrl-C.
    """
    _figure_backend()


def _figure_backend() -> None:
    """Agg for the figures, unless the user chose a backend (``MPLBACKEND``).

    The commands only write figures to files, with or without a display. The environment
    variable is read when matplotlib loads (here or in a worker process), so the command
    imports nothing for it; the library itself never picks a backend.
    """
    os.environ.setdefault("MPLBACKEND", "Agg")


# one line each in ``rollover --help`` (click would cut the first sentence with "...")
_SHORT_HELP = {
    run_cmd: "The rollover monitor over a sensor log (default: the bundled sample).",
    convert_cmd: "Any logger's file (MDF, CAN + DBC, ROS 2 bag) to our log.",
    evaluate_cmd: "A scenario battery: detection, false alarms, lead time.",
    sweep_cmd: "A rollover envelope over speed, amplitude, CG, friction, bank.",
    cases_cmd: "Thesis Cases I-V: the thesis's system against ours.",
    simulate_cmd: "Simulate a vehicle over a maneuver; rollover events.",
    compare_models_cmd: "Several models on one maneuver, their errors.",
    estimate_cmd: "Roll angle and roll rate from a sensor log.",
    estimate_cg_cmd: "The CG height online from a sensor log.",
    observability_cmd: "Observability gramian and its modes.",
    sensors_group: "Sensor selection (thesis 6.2).",
    lyapunov_cmd: "Rajamani's Lyapunov check, corrected.",
    test_cmd: "A standard test procedure (NCAP fishhook, FMVSS 126, ISO).",
    report_cmd: "A vehicle report: the four procedures on one HTML page.",
    vehicles_cmd: "List the bundled vehicle presets.",
    vehicle_group: "Inspect one vehicle; import CommonRoad or .tir files.",
    compile_cmd: "Compile every kernel once, ahead of the first run (optional).",
}
for _command, _help in _SHORT_HELP.items():
    _command.short_help = _help
    main.add_command(_command)

__all__ = ["main"]
