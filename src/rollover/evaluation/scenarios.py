"""The normal-driving scenarios a battery drives (rollover.evaluation.normal_driving), looked up in one
place: the battery's size, its plan and its runs read ``scenarios`` from this module (a test
swaps the list here)."""

from __future__ import annotations

from .normal_driving import scenarios


def commonroad_scenarios() -> list:
    """The normal-driving scenarios the commonroad truth can drive.

    CommonRoad's multibody model has no road geometry and takes no brake or drive torque
    tables: its normal driving is the lane changes and slaloms of
    :func:`rollover.evaluation.normal_driving.scenarios` (flat road, speed held), without the banked and
    graded highway curves and the braking in a curve.

    Returns
    -------
    list of rollover.evaluation.normal_driving.Scenario
    """
    return [sc for sc in scenarios() if sc.kind in ("double lane change", "slalom")]
