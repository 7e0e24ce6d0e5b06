"""The records a compiled model is called with: :class:`RhsArgs` and :class:`ModelOptions`.

Every model right-hand side has the signature ``rhs(t, x, args, aux, dx)``: ``args`` is one
:class:`RhsArgs` (a named tuple, which numba passes by value and caches), ``aux`` receives
the outputs and ``dx`` the derivatives. :func:`rhs_arguments` builds it from the packed
vehicle parameters, the road and the driver's maneuver; the model's own options (pitch lock,
roll-plane parameters, free-rolling wheels, the filters' sub-steps) travel in a
:class:`ModelOptions` inside it, so that the vehicle vector stays vehicle data only and the
driver settings vector driver data only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..maneuvers.record import NEVER, Maneuver
from ..physics.command import open_loop_command
from ..physics.road import Road

N_ROLL_PLANE = 8  # slots of the roll-plane parameters (rollover.models.roll_plane.RP_*)
DEFAULT_SUBSTEPS = 4  # RK4 sub-steps a filter sample: keeps the wheel-spin mode stable at 100 Hz


class ModelOptions(NamedTuple):
    """Options of a model that are neither vehicle data nor driver input.

    Build one with :func:`model_options`, which fixes the field types (numba compiles one
    specialisation per combination of types).

    Attributes
    ----------
    pitch_locked : bool
        Euler pitch neglected: the integrated yaw-roll model of thesis 3.4.
    free_rolling : bool
        Wheel spin quasi-static, no longitudinal slip (the coasting predictor's setting): the
        wheel-spin mode, several hundred 1/s under load, then no longer limits the step.
    roll_plane : numpy.ndarray
        The roll-plane model's parameters (``rollover.models.roll_plane.RP_*`` slots);
        zeros for the other models.
    substeps : int
        RK4 sub-steps a sample of the filters' transition functions.
    """

    pitch_locked: bool
    free_rolling: bool
    roll_plane: np.ndarray
    substeps: int


def model_options(
    pitch_locked: bool = False,
    free_rolling: bool = False,
    roll_plane: np.ndarray | None = None,
    substeps: int = DEFAULT_SUBSTEPS,
) -> ModelOptions:
    """A :class:`ModelOptions` with its field types fixed.

    Parameters
    ----------
    pitch_locked : bool
        Neglect the Euler pitch.
    free_rolling : bool
        Hold the wheels at free rolling.
    roll_plane : numpy.ndarray, optional
        The packed roll-plane parameters (``RollPlaneParams.pack()``); zeros by default.
    substeps : int
        RK4 sub-steps a filter sample.

    Returns
    -------
    ModelOptions
    """
    rp = np.zeros(N_ROLL_PLANE) if roll_plane is None else np.array(roll_plane, dtype=np.float64)
    if rp.shape != (N_ROLL_PLANE,):
        raise ValueError(f"roll_plane must hold {N_ROLL_PLANE} numbers, got shape {rp.shape}")
    rp.setflags(write=False)
    return ModelOptions(bool(pitch_locked), bool(free_rolling), rp, int(substeps))


class RhsArgs(NamedTuple):
    """What every model right-hand side reads besides time and state.

    Attributes
    ----------
    p : numpy.ndarray
        Packed vehicle parameters (``rollover.physics.params``), read-only.
    road : numpy.ndarray
        Road table (``Road.table()``).
    road_by_time : bool
        Look the road up by time instead of by distance.
    steer, steer_after, brake, drive : numpy.ndarray
        The maneuver's (2, n) tables (``rollover.maneuvers.record.Maneuver``).
    settings : numpy.ndarray
        The maneuver's settings vector (``rollover.maneuvers.record`` slots).
    switch : numpy.ndarray
        One element: the time the countersteer switch fired (``NEVER`` before); the runners
        write it.
    options : ModelOptions
        The model's options.
    command : numpy.ndarray
        The closed loop's commands (``rollover.physics.command`` slots); a closed loop writes them
        between integration segments, :func:`rollover.physics.command.open_loop_command` leaves the
        maneuver in charge.
    """

    p: np.ndarray
    road: np.ndarray
    road_by_time: bool
    steer: np.ndarray
    steer_after: np.ndarray
    brake: np.ndarray
    drive: np.ndarray
    settings: np.ndarray
    switch: np.ndarray
    options: ModelOptions
    command: np.ndarray


def rhs_arguments(
    p: np.ndarray, road: Road, maneuver: Maneuver, speed: float, options: ModelOptions | None = None
) -> RhsArgs:
    """The record every model right-hand side takes after (t, x).

    Parameters
    ----------
    p : numpy.ndarray
        Packed vehicle parameters.
    road : Road
        The road.
    maneuver : Maneuver
        Driver inputs.
    speed : float
        Entry speed, the speed-hold target [m/s].
    options : ModelOptions, optional
        The model's options; the defaults of :func:`model_options` when omitted.

    Returns
    -------
    RhsArgs
        With a fresh settings vector, a fresh switch (``NEVER`` until the switch fires) and
        an open-loop command vector.
    """
    return RhsArgs(
        p,
        road.table(),
        bool(road.by_time),
        maneuver.steer,
        maneuver.steer_after,
        maneuver.brake,
        maneuver.drive,
        maneuver.settings(speed),
        np.array([NEVER]),
        model_options() if options is None else options,
        open_loop_command(),
    )
