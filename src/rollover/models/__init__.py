"""Vehicle models: each module names its state slots once and exposes rhs and outputs.

``MODELS`` maps the command-line names to a :class:`ModelSpec`: the right-hand side, the
state and output layouts, how to pack the parameters, and the state split used by the
switching scheme.

- ``full``: the 21-state full-car model, thesis ch. 2;
- ``yaw-roll``: the integrated yaw-roll model, the full car with Euler pitch neglected
  (thesis 3.4; 21 states with pitch held at zero);
- ``separated``: the yaw model and the roll model with imaginary tires (thesis 4.1), 15 states,
  integrated by the switching scheme;
- ``separated-pitch``: thesis 6.2's yaw-roll-pitch model: the full car's own equations split
  into a planar group (position, yaw, wheel spin) and a body group (heave, roll, pitch,
  suspensions), integrated by the switching scheme;
- ``roll-plane``: the yaw model with Rajamani's roll-plane model (15) for roll.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..inputs import ModelOptions, model_options
from . import full_car, roll_plane, separated
from .roll_plane import RollPlaneParams


@dataclass(frozen=True)
class ModelSpec:
    """How to run one model.

    Parameters
    ----------
    name : str
        Command-line name.
    description : str
        One line for reports.
    rhs : callable
        Compiled right-hand side with the common signature.
    state_names : tuple of str
        Names of the state slots.
    aux_names : dict
        Output name to slot.
    n_aux : int
        Length of the output vector.
    roll_slot, roll_rate_slot : int
        Slots of roll and roll rate.
    initial_state : callable
        ``(vehicle, speed, p) -> x0``.
    pitch_locked : bool
        Pack the parameters with Euler pitch neglected.
    group : numpy.ndarray or None
        1.0 for the rows of the first switching group; None for a monolithic model.
    side_deflections : callable
        ``table -> (left, right)`` arrays that fall to <= 0 when a side's tires have lifted.
    """

    name: str
    description: str
    rhs: Callable
    state_names: tuple[str, ...]
    aux_names: dict
    n_aux: int
    roll_slot: int
    roll_rate_slot: int
    initial_state: Callable
    pitch_locked: bool
    group: np.ndarray | None
    side_deflections: Callable
    uses_roll_plane: bool = False

    def options(self, vehicle, roll_plane=None) -> ModelOptions:
        """The model's options for a vehicle.

        Parameters
        ----------
        vehicle : Vehicle
            The vehicle.
        roll_plane : RollPlaneParams, optional
            Parameters of the roll-plane model (models that use one); default the vehicle's
            equivalent.

        Returns
        -------
        ModelOptions
        """
        rp = None
        if self.uses_roll_plane:
            rp = (roll_plane or RollPlaneParams.from_vehicle(vehicle)).pack()
        return model_options(pitch_locked=self.pitch_locked, roll_plane=rp)

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.state_names)


def _full_sides(columns):
    left = np.maximum(np.asarray(columns["tire_defl_fl"]), np.asarray(columns["tire_defl_rl"]))
    right = np.maximum(np.asarray(columns["tire_defl_fr"]), np.asarray(columns["tire_defl_rr"]))
    return left, right


def _separated_sides(columns):
    return np.asarray(columns["tire_defl_left"]), np.asarray(columns["tire_defl_right"])


# full car split for the yaw-roll-pitch model: planar rows first group, body rows second
PLANAR_GROUP = np.zeros(full_car.N_STATES)
for _slot in (
    full_car.X,
    full_car.VX_ROAD,
    full_car.Y,
    full_car.VY_ROAD,
    full_car.YAW,
    full_car.YAW_RATE,
    full_car.ROAD_YAW,
    *range(full_car.WHEEL_SPEED, full_car.WHEEL_SPEED + 4),
):
    PLANAR_GROUP[_slot] = 1.0
PLANAR_GROUP.setflags(write=False)

_FULL = {
    "rhs": full_car.full_car_rhs,
    "state_names": full_car.STATE_NAMES,
    "aux_names": full_car.AUX_NAMES,
    "n_aux": full_car.N_AUX,
    "roll_slot": full_car.ROLL,
    "roll_rate_slot": full_car.ROLL_RATE,
    "initial_state": full_car.initial_state,
    "side_deflections": _full_sides,
}
_SEPARATED = {
    "state_names": separated.STATE_NAMES,
    "aux_names": separated.AUX_NAMES,
    "n_aux": separated.N_AUX,
    "roll_slot": separated.ROLL,
    "roll_rate_slot": separated.ROLL_RATE,
    "initial_state": separated.initial_state,
    "side_deflections": _separated_sides,
}

MODELS: dict[str, ModelSpec] = {
    "full": ModelSpec("full", "full-car model (21 states)", pitch_locked=False, group=None, **_FULL),
    "yaw-roll": ModelSpec(
        "yaw-roll", "integrated yaw-roll model (pitch neglected)", pitch_locked=True, group=None, **_FULL
    ),
    "separated": ModelSpec(
        "separated",
        "separated yaw-roll model (switching)",
        rhs=separated.separated_rhs,
        pitch_locked=True,
        group=separated.YAW_GROUP,
        **_SEPARATED,
    ),
    "separated-pitch": ModelSpec(
        "separated-pitch",
        "separated yaw-roll-pitch model (switching)",
        pitch_locked=False,
        group=PLANAR_GROUP,
        **_FULL,
    ),
    "roll-plane": ModelSpec(
        "roll-plane",
        "yaw model + Rajamani roll-plane model (15)",
        rhs=roll_plane.roll_plane_rhs,
        pitch_locked=True,
        group=None,
        uses_roll_plane=True,
        **_SEPARATED,
    ),
}
