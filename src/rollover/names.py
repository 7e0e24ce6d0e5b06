"""The names the command line offers before the library loads: built-in choices and defaults.

``rollover --help`` and every command's ``--help`` list their choices (models, maneuvers,
procedures, controllers, observers) from here, so that asking for help imports neither numba
nor pandas nor scipy (issue 28: no user waits on a compiler). Each registry registers these
names, in this order, when its own module loads, and may gain more later (a plug-in, a
test's ``with REG.registered(...)``); a command checks a value against the registry itself.
tests/test_cli_startup.py checks that the two agree.
"""

from __future__ import annotations

# the preset a command uses without --vehicle (rollover.vehicle.record re-exports it)
DEFAULT_VEHICLE = "thesis"

# rollover.standards.procedures.MANEUVERS: the driver programs of --maneuver
MANEUVERS = (
    "straight",
    "step",
    "constant",
    "ramp",
    "swept",
    "j-turn",
    "sine-with-dwell",
    "fishhook",
    "double-lane-change",
    "table",
)
# rollover.sim.model_specs.MODELS: the vehicle models of --model
MODELS = ("full", "yaw-roll", "separated", "separated-pitch", "roll-plane")
# rollover.standards.PROCEDURES: rollover test PROCEDURE
PROCEDURES = ("ncap-fishhook", "fmvss126", "iso3888-2", "iso4138")
# rollover.control.controllers.CONTROLLERS: --controller
CONTROLLERS = ("none", "rsc", "reactive", "esc", "esc+rsc")
# rollover.estimation.runner.OBSERVER_BUILDERS: rollover estimate --observer
OBSERVERS = ("kinematic", "dynamic", "integrator", "ekf", "iekf", "ukf", "ekf-full", "thesis")
# rollover.jobs.precompile.GROUPS: rollover compile --only, in the order they compile
KERNEL_GROUPS = (
    "full-car",
    "tilt-table",
    "models",
    "adaptive",
    "mf61",
    "monitor",
    "observers",
    "cg-height",
    "cases",
    "closed-loop",
    "battery",
    "analysis",
)
