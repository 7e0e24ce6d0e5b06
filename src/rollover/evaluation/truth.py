"""A run's truth in our family: the vehicle (the nominal one, or one drawn from the run's
seed), the maneuver the driver steers for the nominal car, the road and the duration; the
monitor battery and the control battery drive the same."""

from __future__ import annotations

from dataclasses import dataclass, replace

from ..maneuvers.record import Maneuver
from ..physics.mismatch import MismatchDraw
from ..physics.mismatch import draw as mismatch_draw
from ..physics.road import Road
from ..standards.procedures import build
from ..vehicle.record import Vehicle
from .battery import Battery
from .normal_driving import build as build_normal
from .plan import RunSpec, _scenario, _vehicle


@dataclass(frozen=True)
class RunTruth:
    """What a run of our truth drives.

    Parameters
    ----------
    nominal : Vehicle
        The monitor's vehicle (the battery's preset or file).
    draw : MismatchDraw
        The drawn mismatch (the nominal draw without mismatch).
    vehicle : Vehicle
        The truth: ``draw`` applied to ``nominal``.
    maneuver : Maneuver
        The driver's inputs, steered for the nominal vehicle.
    road : Road
        The road, with the drawn friction.
    duration : float
        Simulated time [s].
    """

    nominal: Vehicle
    draw: MismatchDraw
    vehicle: Vehicle
    maneuver: Maneuver
    road: Road
    duration: float


def run_truth(spec: RunSpec, battery: Battery) -> RunTruth:
    """The truth of one run of our family.

    Parameters
    ----------
    spec : RunSpec
        The run (``truth = "ours"``).
    battery : Battery
        Duration and mismatch ranges.

    Returns
    -------
    RunTruth
    """
    nominal = _vehicle(spec.vehicle)
    draw = mismatch_draw(nominal, battery.mismatch_spec, spec.seed) if spec.mismatched else MismatchDraw()
    if spec.kind == "normal":
        sc = _scenario(spec.maneuver)
        man = build_normal(nominal, sc)  # the driver steers for the nominal car
        # the scenario's road, with the drawn friction everywhere
        road = replace(
            sc.road, friction=None if draw.friction == 1.0 else (draw.friction,) * len(sc.road.key)
        )
        duration = sc.duration
    else:
        man = build(spec.maneuver, nominal, spec.speed)
        road = Road.constant(bank=spec.bank, friction=draw.friction)
        duration = battery.duration
    return RunTruth(nominal, draw, draw.vehicle(nominal), man, road, duration)
