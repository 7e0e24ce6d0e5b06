"""The driver's open-loop program (the Maneuver record) and the standard maneuvers.

The names users reach for most are re-exported here from ``record`` and ``standard``."""

from .record import Maneuver, ManeuverError
from .standard import (
    accelerate_brake,
    constant_steer,
    double_lane_change,
    fishhook,
    from_csv,
    iso_lane_change_path,
    j_turn,
    ramp_steer,
    sine_with_dwell,
    step_steer,
    straight,
    swept_steer,
)

__all__ = [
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
    "sine_with_dwell",
    "step_steer",
    "straight",
    "swept_steer",
]
