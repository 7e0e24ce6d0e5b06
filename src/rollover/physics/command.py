"""Commands a closed loop writes into a running model: the slots of the command vector.

A driver model that follows a path, or a controller that brakes a wheel, acts on the truth
model between integration segments (``rollover.sim.simulate.simulate(..., controller=)``). It
writes a small vector that the model reads at every right-hand-side call, beside the
maneuver's open-loop tables (``rollover.maneuvers.record``):

- ``STEER_ACTIVE`` / ``HANDWHEEL``: when the flag is 1, the handwheel angle [rad] replaces
  the maneuver's steer table (a path-following driver);
- ``BRAKE`` (4 slots, wheels FL, FR, RR, RL): brake torque [N m] at each wheel, added to the
  driver's brake (a stability controller's actuator output, after its hydraulics);
- ``DRIVE_ACTIVE`` / ``DRIVE``: when the flag is 1, the total drive torque at the wheels
  [N m] replaces the maneuver's drive table and speed hold (a speed controller);
- ``DRIVE_LIMIT``: upper bound on the total drive torque [N m] (an engine torque cut);
- ``THROTTLE``, ``ENGINE_TORQUE``, ``GEAR``: the powertrain's state (``rollover.physics.actuators``),
  written for the record only: the model reads the torque at the wheels from ``DRIVE``.

As in ``rollover.maneuvers.record``, no NaN serves as a sentinel (the kernels run with fast-math):
"off" is a flag and "no limit" is ``NO_LIMIT``.
"""

from __future__ import annotations

import numpy as np

NO_LIMIT = 1e300

STEER_ACTIVE = 0
HANDWHEEL = 1  # rad
BRAKE = 2  # 4 slots, N m, wheels FL, FR, RR, RL
DRIVE_ACTIVE = 6
DRIVE = 7  # N m, total at the wheels
DRIVE_LIMIT = 8  # N m
THROTTLE = 9  # driver's throttle, 0 to 1 (record only)
ENGINE_TORQUE = 10  # N m (record only)
GEAR = 11  # gear engaged, 1 for first (record only)
N_COMMAND = 12


def open_loop_command() -> np.ndarray:
    """A command vector that leaves the maneuver in charge: no override, no brake, no limit.

    Returns
    -------
    numpy.ndarray
        ``N_COMMAND`` slots, writable (a closed loop writes into it while the model runs).
    """
    command = np.zeros(N_COMMAND)
    command[DRIVE_LIMIT] = NO_LIMIT
    return command
