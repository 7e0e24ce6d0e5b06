"""The driver's open-loop program (the Maneuver record) and the standard maneuvers.

The names users reach for most are re-exported here from ``record``, ``standard``,
``steering_robot`` and ``user_table``."""

from .record import Maneuver, ManeuverError
from .standard import (
    accelerate_brake,
    constant_steer,
    double_lane_change,
    fishhook,
    iso_lane_change_path,
    j_turn,
    ramp_steer,
    sine_with_dwell,
    step_steer,
    straight,
    swept_steer,
)
from .steering_robot import HANDWHEEL_RATE_LIMIT, rate_limited
from .user_table import from_csv

__all__ = [
    "HANDWHEEL_RATE_LIMIT",
    "Maneuver",
    "ManeuverError",
    "accelerate_brake",
    "constant_steer",
    "double_lane_change",
    "fishhook",
    "from_csv",
    "iso_lane_change_path",
    "j_turn",
    "ramp_steer",
    "rate_limited",
    "sine_with_dwell",
    "step_steer",
    "straight",
    "swept_steer",
]
